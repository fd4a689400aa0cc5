//! The replay: the one tick on the recorded inputs, on the simulated plant
//! (or, for a robot's session, on its recorded poses and sonar), every
//! command compared with the recorded one to the bit.

use super::bad_file;
use super::channels::ChangeData;
use super::load::{load, Cyc, Loaded};
use crate::error::SimError;
use crate::plant::{SimBase, SimSensors};
use crate::run::{StreamOutcome, TraceSink};
use cwa_control::Pose2;
use cwa_runtime::{Base, BaseError, Change, Sensors};
use cwa_runtime::{Tick, TickInput, Ticked};
use std::path::Path;
use std::sync::Arc;

/// How a replay compared with the recording.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayOutcome {
    /// Every command the same to the bit.
    BitIdentical {
        /// Cycles compared.
        cycles: u64,
    },
    /// The first cycle whose command differs, with both.
    Differs {
        /// The cycle.
        cycle: u64,
        /// `(v, ω)` recorded.
        recorded: (f64, f64),
        /// `(v, ω)` replayed.
        replayed: (f64, f64),
    },
}

/// Replays `file`: rebuilds the session's tick from its metadata and runs
/// the recorded inputs (the clock, the driver's frames, the base's state,
/// the changes) through it on the simulated chair, comparing each command
/// to the recorded one bit for bit. A damaged or truncated file is an
/// error.
pub fn replay(file: &Path) -> Result<ReplayOutcome, SimError> {
    let loaded = load(file)?;
    Ok(run_replay(&loaded, file, &mut crate::run::NullSink)?.0)
}

/// [`replay`], handing each replayed cycle's trace row to `sink` (as
/// [`crate::run_streaming`] does): the rows of a live session, from its
/// recording.
pub fn replay_rows(file: &Path, sink: &mut dyn TraceSink) -> Result<ReplayOutcome, SimError> {
    let loaded = load(file)?;
    Ok(run_replay(&loaded, file, sink)?.0)
}

/// [`replay`], and when the replay is bit-identical, the session's `cwa
/// sim` outputs (`trace.csv`, `summary.json`, `trajectory.png`) written
/// into `dir` as [`crate::simulate_into`] writes them. When a command
/// differs the outputs are not written (the replay is then not the
/// session) and `None` is returned with the difference.
pub fn replay_into(
    file: &Path,
    dir: &Path,
) -> Result<(ReplayOutcome, Option<crate::output::Outputs>), SimError> {
    let loaded = load(file)?;
    let mut outcome = None;
    let written = crate::output::write_outputs(dir, &loaded.scenario, false, |sink| {
        let (o, stream) = run_replay(&loaded, file, sink)?;
        let keep = matches!(o, ReplayOutcome::BitIdentical { .. });
        outcome = Some(o);
        Ok((stream, keep))
    })?;
    let outcome = outcome.ok_or_else(|| bad_file(file)("the replay did not run".into()))?;
    Ok((outcome, written.map(|(_, out)| out)))
}

/// A robot's base in a replay: its poses are the recorded ones, and a
/// restart is taken as it was.
struct RecordedBase;

impl Base for RecordedBase {
    fn apply(
        &mut self,
        _: cwa_control::Command,
        _: cwa_control::WheelSpeeds,
        _: f64,
    ) -> Result<(), BaseError> {
        Ok(())
    }
    fn odometry(&mut self) -> Result<Pose2, BaseError> {
        Err(BaseError::NoOdometry)
    }
    fn reset_pose(&mut self, _: Pose2) -> Result<(), BaseError> {
        Ok(())
    }
}

/// The change a recorded `/change` message describes.
fn change_of(c: &ChangeData, k: u64, file: &Path) -> Result<Change, SimError> {
    Ok(match c {
        ChangeData::Mode { mode } => Change::Mode(*mode),
        ChangeData::Params { params } => Change::Params(**params),
        ChangeData::SpeedLimit { limit_mps } => Change::SpeedLimit(*limit_mps),
        ChangeData::Restart {
            pose,
            control_points,
        } => Change::Restart {
            pose: (*pose).into(),
            path: match control_points {
                Some(p) => Some(Arc::new(cwa_path::GuidePath::from_xy(p).map_err(|e| {
                    bad_file(file)(format!("cycle {k}: the restart's path: {e}"))
                })?)),
                None => None,
            },
        },
    })
}

/// The plant a replay runs on.
enum Plant {
    Simulated(Box<(SimBase, SimSensors)>),
    Recorded(RecordedBase),
}

impl Plant {
    fn base(&mut self) -> &mut dyn Base {
        match self {
            Plant::Simulated(p) => &mut p.0,
            Plant::Recorded(b) => b,
        }
    }
}

/// One recorded cycle through the tick: its change first, then the tick on
/// the recorded inputs.
fn tick_cycle(
    tick: &mut Tick,
    plant: &mut Plant,
    k: u64,
    c: &Cyc,
    t: f64,
    file: &Path,
) -> Result<(Ticked, bool), SimError> {
    let bad = bad_file(file);
    let Some(rec) = &c.tick else {
        return Err(bad(format!("cycle {k} has no /tick: truncated or damaged")));
    };
    if let Some(ch) = &c.change {
        let change = change_of(ch, k, file)?;
        tick.apply(&change, plant.base()).map_err(|e| {
            bad(format!(
                "cycle {k}: the recorded change was refused on replay: {e}"
            ))
        })?;
    }
    let (pose, echoes, contact) = match plant {
        Plant::Recorded(_) => {
            let pose = c
                .pose
                .ok_or_else(|| bad(format!("cycle {k} has no pose: truncated or damaged")))?;
            (
                pose,
                (!c.sonar.is_empty()).then_some(c.sonar.as_slice()),
                false,
            )
        }
        Plant::Simulated(p) => {
            let (base, sensors) = &mut **p;
            let pose = base.odometry().map_err(|e| bad(e.to_string()))?;
            (pose, sensors.read(t, pose), base.contact())
        }
    };
    let out = tick.step(&TickInput {
        now_ns: rec.now_ns,
        frame: rec.frame.map(Into::into),
        pose: rec.pose_read.then_some(pose),
        base_stale: rec.base_stale,
        echoes,
        stop_asked: rec.stop_asked,
    });
    if out.sonar.is_none() {
        tick.fault();
    }
    if rec.base_failed {
        tick.fault();
    }
    Ok((out, contact))
}

/// Runs the loaded cycles, each row into `sink`, until the end or the
/// first command that differs.
fn run_replay(
    loaded: &Loaded,
    file: &Path,
    sink: &mut dyn TraceSink,
) -> Result<(ReplayOutcome, StreamOutcome), SimError> {
    let bad = bad_file(file);
    let scenario = &loaded.scenario;
    let dt = 1.0 / loaded.rate_hz;
    let mut tick = Tick::new(crate::live::cycle_for(scenario)?, loaded.stale_ms, dt)
        .with_resume_window_s(loaded.resume_window_s);
    let mut plant = if loaded.external_base {
        Plant::Recorded(RecordedBase)
    } else {
        Plant::Simulated(Box::new((SimBase::of(scenario), SimSensors::of(scenario)?)))
    };
    let truth = crate::run::GroundTruth::of(scenario);
    let mut summary = crate::run::summary_for(scenario, dt);
    let mut trail = crate::trail::Trail::new(4000);
    let mut n = 0u64;
    for (expect_k, (k, c)) in loaded.cycles.iter().enumerate() {
        if *k != expect_k as u64 {
            return Err(bad(format!(
                "the recording skips from cycle {} to {k}: truncated or damaged",
                expect_k.saturating_sub(1)
            )));
        }
        let Some(recorded) = c.command else {
            return Err(bad(format!(
                "cycle {k} has no command: truncated or damaged"
            )));
        };
        let t = *k as f64 * dt;
        let (out, contact) = tick_cycle(&mut tick, &mut plant, *k, c, t, file)?;
        let row = truth.row(t, out.pose, out.decision.stick, &out.report, contact);
        summary.push(&row);
        trail.push(out.pose.x_m, out.pose.y_m);
        sink.row(&row)?;
        let step = out.report.step;
        let got = (step.command.v_mps, step.command.omega_radps);
        let want = (recorded.v_mps, recorded.omega_radps);
        if got.0.to_bits() != want.0.to_bits() || got.1.to_bits() != want.1.to_bits() {
            let stream = StreamOutcome {
                summary: summary.finish(),
                trail,
            };
            return Ok((
                ReplayOutcome::Differs {
                    cycle: *k,
                    recorded: want,
                    replayed: got,
                },
                stream,
            ));
        }
        if let Plant::Simulated(p) = &mut plant {
            let base = &mut p.0;
            // A refusal is in the recording (`base_failed`), and the tick
            // took it as the loop did.
            let _ = base.apply(step.command, step.wheels, dt);
        }
        n += 1;
    }
    if n == 0 {
        return Err(bad("the recording holds no cycle".into()));
    }
    Ok((
        ReplayOutcome::BitIdentical { cycles: n },
        StreamOutcome {
            summary: summary.finish(),
            trail,
        },
    ))
}
