//! The recording's channels: one serde type a channel, its JSON schema
//! generated from the type (schemars), so that what is written, what is
//! read back and what Foxglove is told cannot drift apart.

use cwa_control::{EpcParams, Mode, Pose2, StickInput};
use cwa_runtime::live::Record;
use cwa_runtime::supervisor::{Safety, StickFrame};
use cwa_runtime::Change;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A number that may be NaN, written as `null` (JSON has no NaN).
mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// A stick, controller units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StickMsg {
    /// Forward.
    pub fx: f64,
    /// Leftward.
    pub fy: f64,
}

impl From<StickInput> for StickMsg {
    fn from(s: StickInput) -> Self {
        Self { fx: s.fx, fy: s.fy }
    }
}

impl From<StickMsg> for StickInput {
    fn from(s: StickMsg) -> Self {
        StickInput::new(s.fx, s.fy)
    }
}

/// A pose, world frame (`null`s where odometry failed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseMsg {
    /// x, m.
    #[serde(with = "nan_as_null")]
    #[schemars(with = "Option<f64>")]
    pub x_m: f64,
    /// y, m.
    #[serde(with = "nan_as_null")]
    #[schemars(with = "Option<f64>")]
    pub y_m: f64,
    /// Heading, rad.
    #[serde(with = "nan_as_null")]
    #[schemars(with = "Option<f64>")]
    pub heading_rad: f64,
}

impl From<Pose2> for PoseMsg {
    fn from(p: Pose2) -> Self {
        Self {
            x_m: p.x_m,
            y_m: p.y_m,
            heading_rad: p.heading_rad,
        }
    }
}

impl From<PoseMsg> for Pose2 {
    fn from(p: PoseMsg) -> Self {
        Pose2::new(p.x_m, p.y_m, p.heading_rad)
    }
}

/// The driver's frame as the tick saw it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FrameMsg {
    /// The stick received.
    pub stick: StickMsg,
    /// When it arrived, ns on the loop's clock.
    pub received_ns: u64,
    /// The driver's session.
    pub session: u64,
    /// Neutral frames of the session so far.
    pub neutrals: u64,
    /// The link's frame number.
    pub seq: Option<u64>,
}

impl From<StickFrame> for FrameMsg {
    fn from(f: StickFrame) -> Self {
        Self {
            stick: f.stick.into(),
            received_ns: f.received_ns,
            session: f.session,
            neutrals: f.neutrals,
            seq: f.seq,
        }
    }
}

impl From<FrameMsg> for StickFrame {
    fn from(f: FrameMsg) -> Self {
        StickFrame {
            stick: f.stick.into(),
            received_ns: f.received_ns,
            session: f.session,
            neutrals: f.neutrals,
            seq: f.seq,
        }
    }
}

/// `/tick`: every input the cycle's tick took, and what the supervisor
/// decided.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TickMsg {
    /// The cycle.
    pub cycle: u64,
    /// The loop's clock, ns.
    pub now_ns: u64,
    /// The driver's latest frame (`null`: nobody drove).
    pub frame: Option<FrameMsg>,
    /// Whether odometry could be read.
    pub pose_read: bool,
    /// The base's own inputs were stale.
    pub base_stale: bool,
    /// The session was ending.
    pub stop_asked: bool,
    /// The sonar's readings could not be recorded (more than a record
    /// holds, or a range that is not a finite number): the cycle ran
    /// without them, a fault from the next cycle (absent in recordings
    /// made before it was recorded: `false`).
    #[serde(default)]
    pub sonar_failed: bool,
    /// The base refused the cycle's command.
    pub base_failed: bool,
    /// The stick applied.
    pub applied: StickMsg,
    /// A soft stop in force.
    pub soft_stop: bool,
    /// The safety state.
    #[schemars(with = "String")]
    pub safety: Safety,
}

/// `/state`: where the chair was and what the controller saw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StateMsg {
    /// The cycle.
    pub cycle: u64,
    /// Nominal time, s.
    pub t_s: f64,
    /// The mode.
    #[schemars(with = "String")]
    pub mode: Mode,
    /// The pose the cycle used.
    pub pose: PoseMsg,
    /// The desired point's arc length, m.
    pub s_d_m: f64,
    /// Lateral error, m.
    pub lateral_error_m: f64,
    /// The elastic coefficient.
    pub lambda: f64,
    /// In the danger state.
    pub danger: bool,
    /// The nearest echo, m.
    pub nearest_echo_m: Option<f64>,
    /// The controller's status.
    pub status: String,
}

/// `/command`: the body command.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CommandMsg {
    /// The cycle.
    pub cycle: u64,
    /// Speed, m/s.
    pub v_mps: f64,
    /// Turn rate, rad/s.
    pub omega_radps: f64,
}

/// `/wheels`: the command as wheel rim speeds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WheelsMsg {
    /// The cycle.
    pub cycle: u64,
    /// Left, m/s.
    pub left_mps: f64,
    /// Right, m/s.
    pub right_mps: f64,
}

/// `/feedback`: the forces, chair frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FeedbackMsg {
    /// The cycle.
    pub cycle: u64,
    /// `F_FB`, forward.
    pub fx: f64,
    /// `F_FB`, leftward.
    pub fy: f64,
    /// The obstacle force `[x, y]`.
    pub f_ob: [f64; 2],
    /// The path-error force `[x, y]`.
    pub f_pe: [f64; 2],
}

/// `/sonar`: each sensor's range, `null` for no echo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SonarMsg {
    /// The cycle.
    pub cycle: u64,
    /// Ranges, m.
    pub ranges_m: Vec<Option<f64>>,
}

/// `/loop`: the period that ended at the cycle's start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LoopMsg {
    /// The cycle.
    pub cycle: u64,
    /// Period, µs.
    pub period_us: f64,
}

/// A change applied before a cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ChangeData {
    /// A mode.
    Mode {
        /// The mode.
        #[schemars(with = "String")]
        mode: Mode,
    },
    /// The parameters.
    Params {
        /// The parameters in full.
        #[schemars(with = "serde_json::Value")]
        params: Box<EpcParams>,
    },
    /// Some parameters changed on the set in effect (the live loop
    /// records a patch as the full set it gave, [`ChangeData::Params`];
    /// this is for a patch recorded as asked).
    Patch {
        /// `β`, if changed.
        beta: Option<f64>,
        /// The Auto mode's speed, m/s, if changed.
        auto_speed_mps: Option<f64>,
    },
    /// A speed limit.
    SpeedLimit {
        /// The limit, m/s.
        limit_mps: f64,
    },
    /// A restart from a pose, on a new path or the same.
    Restart {
        /// The pose.
        pose: PoseMsg,
        /// The new path's control points (`null`: the same path).
        control_points: Option<Vec<[f64; 2]>>,
    },
}

/// `/change`: a change applied just before the cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChangeMsg {
    /// The cycle.
    pub cycle: u64,
    /// The change.
    pub change: ChangeData,
}

impl From<&Change> for ChangeData {
    fn from(c: &Change) -> Self {
        match c {
            Change::Mode(m) => ChangeData::Mode { mode: *m },
            Change::Params(p) => ChangeData::Params {
                params: Box::new(*p),
            },
            Change::Patch(d) => ChangeData::Patch {
                beta: d.beta,
                auto_speed_mps: d.auto_speed_mps,
            },
            Change::SpeedLimit(v) => ChangeData::SpeedLimit { limit_mps: *v },
            Change::Restart { path, pose } => ChangeData::Restart {
                pose: (*pose).into(),
                control_points: path
                    .as_ref()
                    .map(|p| p.control_points().iter().map(|c| [c.x, c.y]).collect()),
            },
        }
    }
}

/// The topics and the JSON schema of each, in the order
/// [`messages`] writes them.
pub fn schemas() -> [(&'static str, String); 8] {
    let s = |schema: schemars::Schema| serde_json::to_string(&schema).unwrap_or_default();
    [
        ("/tick", s(schemars::schema_for!(TickMsg))),
        ("/state", s(schemars::schema_for!(StateMsg))),
        ("/command", s(schemars::schema_for!(CommandMsg))),
        ("/wheels", s(schemars::schema_for!(WheelsMsg))),
        ("/feedback", s(schemars::schema_for!(FeedbackMsg))),
        ("/sonar", s(schemars::schema_for!(SonarMsg))),
        ("/loop", s(schemars::schema_for!(LoopMsg))),
        ("/change", s(schemars::schema_for!(ChangeMsg))),
    ]
}

/// The messages of one record, each with its topic's index in
/// [`schemas`] (the change only when there was one).
pub fn messages(r: &Record) -> Result<Vec<(usize, Vec<u8>)>, serde_json::Error> {
    let step = &r.report.step;
    let k = r.cycle;
    let mut out = vec![
        (
            0,
            serde_json::to_vec(&TickMsg {
                cycle: k,
                now_ns: r.now_ns,
                frame: r.frame.map(Into::into),
                pose_read: r.pose_read,
                base_stale: r.base_stale,
                stop_asked: r.stop_asked,
                sonar_failed: r.sonar_failed,
                base_failed: r.base_failed,
                applied: r.applied.into(),
                soft_stop: r.soft_stop,
                safety: r.safety,
            })?,
        ),
        (
            1,
            serde_json::to_vec(&StateMsg {
                cycle: k,
                t_s: r.t_s,
                mode: step.mode,
                pose: r.pose.into(),
                s_d_m: step.s_d_m,
                lateral_error_m: step.lateral_error_m,
                lambda: step.lambda,
                danger: r.report.danger,
                nearest_echo_m: r.report.nearest_echo_m,
                status: step.status.as_str().to_string(),
            })?,
        ),
        (
            2,
            serde_json::to_vec(&CommandMsg {
                cycle: k,
                v_mps: step.command.v_mps,
                omega_radps: step.command.omega_radps,
            })?,
        ),
        (
            3,
            serde_json::to_vec(&WheelsMsg {
                cycle: k,
                left_mps: step.wheels.left_mps,
                right_mps: step.wheels.right_mps,
            })?,
        ),
        (
            4,
            serde_json::to_vec(&FeedbackMsg {
                cycle: k,
                fx: r.report.f_fb_in_chair[0],
                fy: r.report.f_fb_in_chair[1],
                f_ob: r.report.f_ob_in_chair,
                f_pe: r.report.f_pe_in_chair,
            })?,
        ),
        (
            5,
            serde_json::to_vec(&SonarMsg {
                cycle: k,
                ranges_m: r
                    .sonar
                    .as_slice()
                    .iter()
                    .map(|v| v.is_finite().then_some(*v))
                    .collect(),
            })?,
        ),
        (
            6,
            serde_json::to_vec(&LoopMsg {
                cycle: k,
                period_us: r.period_us,
            })?,
        ),
    ];
    if let Some(c) = &r.change {
        out.push((
            7,
            serde_json::to_vec(&ChangeMsg {
                cycle: k,
                change: c.into(),
            })?,
        ));
    }
    Ok(out)
}
