//! The state as `/state` and `/ws` send it: typed, with its JSON schema
//! generated from the types ([`state_schema`]), so that what the server
//! writes, what the schema says and what the page reads cannot drift
//! apart (a test reads the page's modules for the fields they use).
//!
//! Numbers that may be undefined (a pose after a failed odometry read, a
//! sensor without echo, the age of a stick nobody moves) are `null`.

use cwa_runtime::live::LiveState;
use cwa_world::feedback::F_MAX;
use schemars::JsonSchema;
use serde::Serialize;

/// A finite number, or `None`.
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The chair's pose, world frame.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct PoseView {
    /// x, m.
    pub x_m: Option<f64>,
    /// y, m.
    pub y_m: Option<f64>,
    /// Heading, rad (counter-clockwise from x).
    pub heading_rad: Option<f64>,
}

/// A point, world frame.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct PointView {
    /// x, m.
    pub x_m: Option<f64>,
    /// y, m.
    pub y_m: Option<f64>,
}

/// The wheels' rim speeds.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct WheelsView {
    /// Left, m/s.
    pub left_mps: f64,
    /// Right, m/s.
    pub right_mps: f64,
}

/// The stick the cycle applied.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct StickView {
    /// Forward force.
    pub fx: f64,
    /// Sideways (normal) force.
    pub fy: f64,
    /// Age of the driver's last frame, ms (`null`: nobody drives).
    pub age_ms: Option<f64>,
}

/// The last stale gap of the driver's frames in this session: how long
/// the chair had no fresh frame, and whether it drove on after.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct LinkGapView {
    /// From the last frame before the gap to the first after it, ms.
    pub ms: f64,
    /// The chair drove on when the frames came back (the gap was within
    /// the resume window); `false`: the stick must return to the centre
    /// first (the switch-on inhibit was armed again).
    pub resumed: bool,
    /// Stale gaps in this driver's session so far (a new gap has a new
    /// count).
    pub count: u64,
}

/// The force on the joystick, chair frame.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct FeedbackView {
    /// Forward component.
    pub fx: f64,
    /// Sideways component.
    pub fy: f64,
    /// The force's saturation `F_max` (the page's scale).
    pub f_max: f64,
}

/// The controller's parameters in effect (as the loop holds them).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct ParamsView {
    /// The elastic coefficient's scale `β` (eq. 3.24).
    pub beta: f64,
    /// The steady offset at full push, `l_max = β F_ymax / P`, m.
    pub l_max_m: f64,
    /// The stick's forward full scale.
    pub fx_max: f64,
    /// The stick's sideways full scale.
    pub fy_max: f64,
    /// The forward speed in Auto mode, m/s.
    pub auto_speed_mps: f64,
}

/// The loop's timing.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct LoopView {
    /// Cycles per second, Hz.
    pub rate_hz: f64,
    /// Period, median, µs.
    pub period_p50_us: f64,
    /// Period, 99th percentile, µs.
    pub period_p99_us: f64,
    /// Period, largest, µs.
    pub period_max_us: f64,
    /// Missed deadlines.
    pub overruns: u64,
}

/// The state after the loop's latest cycle.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct StateView {
    /// Nominal time, s.
    pub t_s: f64,
    /// Cycle number from 0.
    pub cycle: u64,
    /// Mode: `free`, `constrained`, `elastic` or `auto`.
    pub mode: &'static str,
    /// The chair's pose.
    pub pose: PoseView,
    /// Forward speed commanded, m/s.
    pub v_mps: f64,
    /// Turn rate commanded, rad/s.
    pub omega_radps: f64,
    /// Wheel speeds.
    pub wheels: WheelsView,
    /// The desired point's arc length, m.
    pub s_d_m: f64,
    /// The desired point, world frame.
    pub desired: PointView,
    /// Lateral error, m.
    pub lateral_error_m: f64,
    /// Elastic coefficient λ.
    pub lambda: f64,
    /// The stick applied.
    pub stick: StickView,
    /// The feedback force.
    pub feedback: FeedbackView,
    /// Whether the joystick is sent the force.
    pub feedback_on: bool,
    /// Safety state: `ok`, `inhibited`, `stale`, `no-client`, `fault`.
    pub safety: &'static str,
    /// The last stale gap of the driver's frames (`null`: none in this
    /// driver's session, or nobody drives).
    pub link_gap: Option<LinkGapView>,
    /// While `safety` is `inhibited`, what armed the inhibit:
    /// `new-session` (a driver's session began: connected, back after a
    /// lost connection, or the seat taken again after frames too sparse to
    /// keep it), `link-gap` (a stale gap outlasted the resume window) or
    /// `odometry` (the base's odometry went stale); `null` otherwise.
    pub inhibit: Option<&'static str>,
    /// An obstacle is inside the security region.
    pub danger: bool,
    /// The driving client's address, if any.
    pub client: Option<String>,
    /// Each sensor's range, m (`null`: no echo).
    pub sonar_m: Vec<Option<f64>>,
    /// The controller's parameters in effect.
    pub params: ParamsView,
    /// The loop's timing.
    #[serde(rename = "loop")]
    pub loop_: LoopView,
    /// When the state was read, ms since the Unix epoch (wall clock).
    pub server_ms: f64,
    /// Why the session's recording stopped before the session (a write
    /// failed: the disk full, a quota, an I/O error), in one line; `null`
    /// while it records. The chair goes on as before either way.
    pub recording_stopped: Option<String>,
}

impl StateView {
    /// The view of `s`, with who drives, the sonar's ranges, the feedback
    /// switch and the wall clock's reading.
    pub fn of(
        s: &LiveState,
        client: Option<String>,
        sonar: &[f64],
        feedback_on: bool,
        server_ms: f64,
    ) -> Self {
        let p = &s.params;
        Self {
            t_s: s.t_s,
            cycle: s.cycle,
            mode: s.mode.as_str(),
            pose: PoseView {
                x_m: finite(s.pose.x_m),
                y_m: finite(s.pose.y_m),
                heading_rad: finite(s.pose.heading_rad),
            },
            v_mps: s.command.v_mps,
            omega_radps: s.command.omega_radps,
            wheels: WheelsView {
                left_mps: s.wheels.0,
                right_mps: s.wheels.1,
            },
            s_d_m: s.s_d_m,
            desired: PointView {
                x_m: finite(s.desired_in_world[0]),
                y_m: finite(s.desired_in_world[1]),
            },
            lateral_error_m: s.lateral_error_m,
            lambda: s.lambda,
            stick: StickView {
                fx: s.stick.fx,
                fy: s.stick.fy,
                age_ms: s.age_ms.and_then(finite),
            },
            feedback: FeedbackView {
                fx: s.feedback[0],
                fy: s.feedback[1],
                f_max: F_MAX,
            },
            feedback_on,
            safety: s.safety.as_str(),
            link_gap: s.link_gap.map(|g| LinkGapView {
                ms: g.ms,
                resumed: g.resumed,
                count: g.count,
            }),
            inhibit: s.inhibit.map(|i| i.as_str()),
            danger: s.danger,
            client,
            sonar_m: sonar.iter().map(|&r| finite(r)).collect(),
            params: ParamsView {
                beta: p.elastic.beta,
                l_max_m: p.l_max_m(),
                fx_max: p.stick.fx_max,
                fy_max: p.stick.fy_max,
                auto_speed_mps: p.auto_speed_mps,
            },
            loop_: LoopView {
                rate_hz: s.rate_hz,
                period_p50_us: s.period_us[0],
                period_p99_us: s.period_us[1],
                period_max_us: s.period_us[2],
                overruns: s.overruns,
            },
            server_ms,
            recording_stopped: None,
        }
    }
}

/// The JSON schema of [`StateView`], from the types.
pub fn state_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(StateView)).unwrap_or_default()
}
