//! The replay: the one loop body round the tick on the recorded inputs
//! (the clock, the driver's frames, the base's state), on a recorded base
//! and recorded sensors (the simulated chair and ring driven again, or,
//! for a robot's session, its recorded poses and sonar), every command
//! compared with the recorded one to the bit.

use super::bad_file;
use super::channels::ChangeData;
use super::load::{load, Cyc, Loaded};
use crate::error::SimError;
use crate::plant::{SimBase, SimSensors};
use crate::run::{StreamOutcome, TraceSink};
use cwa_control::Pose2;
use cwa_runtime::drive::{self, Clock, Driven};
use cwa_runtime::{Base, BaseError, Change, Sensors, Tick};
use cwa_world::Echo;
use std::path::Path;
use std::sync::Arc;

/// How a replay compared with the recording.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayOutcome {
    /// Every command the same to the bit.
    BitIdentical {
        /// Cycles compared.
        cycles: u64,
        /// Whether the recording was finished, or where it ends (a killed
        /// session's: its cycles up to its last whole chunk).
        ending: super::Ending,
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

impl std::fmt::Display for ReplayOutcome {
    /// What `cwa replay` prints: `bit-identical (N cycles)`, with a line on
    /// where an unfinished recording ends; or the first cycle that
    /// differs, both commands in full precision.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::BitIdentical { cycles, ending } => {
                write!(f, "bit-identical ({cycles} cycles)")?;
                if let super::Ending::Unfinished {
                    complete_bytes,
                    file_bytes,
                } = ending
                {
                    write!(
                        f,
                        "\nunfinished: the session ended without closing its recording; it ends after cycle {}, and its last {} bytes (a chunk being written) are not read; `cwa recording recover` writes a finished copy",
                        cycles.saturating_sub(1),
                        file_bytes - complete_bytes
                    )?;
                }
                Ok(())
            }
            Self::Differs {
                cycle,
                recorded,
                replayed,
            } => write!(
                f,
                "cycle {cycle} differs: recorded v = {:e} m/s, ω = {:e} rad/s; replayed v = {:e} m/s, ω = {:e} rad/s",
                recorded.0, recorded.1, replayed.0, replayed.1
            ),
        }
    }
}

/// Replays `file`: rebuilds the session's tick from its metadata and runs
/// the recorded inputs (the clock, the driver's frames, the base's state,
/// the changes) through it on the simulated chair, comparing each command
/// to the recorded one bit for bit. An unfinished recording (a killed
/// session's) is replayed up to its last whole chunk, and says so
/// ([`ReplayOutcome::BitIdentical`]'s `ending`); a damaged file is an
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

/// A recorded base: the simulated chair driven again (a simulated
/// session), or the recorded poses (a robot's, `external`), each cycle
/// with the base's recorded state: whether its odometry could be read,
/// whether its inputs were stale, whether it refused the command.
struct ReplayBase {
    /// The simulated chair (`None`: a robot's session).
    sim: Option<SimBase>,
    /// The cycle's recorded pose (a robot's session).
    pose: Pose2,
    /// The cycle's recorded base state.
    pose_read: bool,
    base_stale: bool,
    base_failed: bool,
}

impl Base for ReplayBase {
    /// The simulated chair drives on (and may refuse, as the loop's would
    /// have); a refusal in the recording is one here too.
    fn apply(
        &mut self,
        command: cwa_control::Command,
        wheels: cwa_control::WheelSpeeds,
        dt_s: f64,
    ) -> Result<(), BaseError> {
        if let Some(b) = &mut self.sim {
            b.apply(command, wheels, dt_s)?;
        }
        if self.base_failed {
            return Err(BaseError::Recorded("refusal of the command"));
        }
        Ok(())
    }
    fn odometry(&mut self) -> Result<Pose2, BaseError> {
        if !self.pose_read {
            return Err(BaseError::Recorded("odometry failure"));
        }
        match &mut self.sim {
            Some(b) => b.odometry(),
            None => Ok(self.pose),
        }
    }
    /// A restart moves the simulated chair; a robot's was taken as it was.
    fn reset_pose(&mut self, pose: Pose2) -> Result<(), BaseError> {
        match &mut self.sim {
            Some(b) => b.reset_pose(pose),
            None => Ok(()),
        }
    }
    fn stale(&mut self) -> bool {
        self.base_stale
    }
    fn contact(&self) -> bool {
        self.sim.as_ref().is_some_and(|b| b.contact())
    }
}

/// Readings a record cannot hold, standing in for the ones a robot's
/// session could not record (`sonar_failed`): the tick refuses them as
/// the loop did.
const UNRECORDABLE: [Echo; 1] = [Echo::Range(f64::NAN)];

/// Recorded sensors: the simulated ring read again (a simulated session),
/// or each cycle's recorded ranges (a robot's).
struct ReplaySensors {
    /// The simulated ring (`None`: a robot's session).
    sim: Option<SimSensors>,
    /// The cycle's recorded ranges (a robot's session).
    ranges: Vec<Echo>,
    /// The cycle's readings could not be recorded.
    failed: bool,
}

impl Sensors for ReplaySensors {
    fn read(&mut self, t_s: f64, pose: Pose2) -> Option<&[Echo]> {
        match &mut self.sim {
            Some(s) => s.read(t_s, pose),
            None if self.failed => Some(&UNRECORDABLE),
            None => (!self.ranges.is_empty()).then_some(self.ranges.as_slice()),
        }
    }
}

/// The change a recorded `/change` message describes.
fn change_of(c: &ChangeData, k: u64, file: &Path) -> Result<Change, SimError> {
    Ok(match c {
        ChangeData::Mode { mode } => Change::Mode(*mode),
        ChangeData::Params { params } => Change::Params(**params),
        ChangeData::Patch {
            beta,
            auto_speed_mps,
        } => Change::Patch(cwa_runtime::ParamPatch {
            beta: *beta,
            auto_speed_mps: *auto_speed_mps,
        }),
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

/// One recorded cycle through the one body round the tick
/// ([`cwa_runtime::drive::cycle`]): its change first, then the body on the
/// recorded clock, frame and base state, on the recorded base and
/// sensors.
fn tick_cycle(
    tick: &mut Tick,
    base: &mut ReplayBase,
    sensors: &mut ReplaySensors,
    k: u64,
    c: &Cyc,
    file: &Path,
) -> Result<Driven, SimError> {
    let bad = bad_file(file);
    let Some(rec) = &c.tick else {
        return Err(bad(format!("cycle {k} has no /tick: truncated or damaged")));
    };
    if let Some(ch) = &c.change {
        let change = change_of(ch, k, file)?;
        tick.apply(&change, base).map_err(|e| {
            bad(format!(
                "cycle {k}: the recorded change was refused on replay: {e}"
            ))
        })?;
    }
    if base.sim.is_none() {
        base.pose = c
            .pose
            .ok_or_else(|| bad(format!("cycle {k} has no pose: truncated or damaged")))?;
        sensors.ranges.clear();
        sensors.ranges.extend_from_slice(&c.sonar);
        sensors.failed = rec.sonar_failed;
    }
    base.pose_read = rec.pose_read;
    base.base_stale = rec.base_stale;
    base.base_failed = rec.base_failed;
    let frame = rec.frame.map(Into::into);
    Ok(drive::cycle(
        tick,
        base,
        sensors,
        &mut |_: Option<Pose2>| frame,
        Clock {
            now_ns: rec.now_ns,
            stop_asked: rec.stop_asked,
        },
    ))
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
    let mut tick = Tick::new(cwa_scenario::cycle_for(scenario)?, loaded.stale_ms, dt)
        .with_resume_window_s(loaded.resume_window_s);
    let simulated = !loaded.external_base;
    let mut base = ReplayBase {
        sim: simulated.then(|| SimBase::of(scenario)),
        pose: scenario.start(),
        pose_read: true,
        base_stale: false,
        base_failed: false,
    };
    let mut sensors = ReplaySensors {
        sim: if simulated {
            Some(SimSensors::of(scenario)?)
        } else {
            None
        },
        ranges: Vec::new(),
        failed: false,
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
        let d = tick_cycle(&mut tick, &mut base, &mut sensors, *k, c, file)?;
        let out = &d.ticked;
        let row = truth.row(
            out.t_s,
            out.pose,
            out.decision.stick,
            &out.report,
            d.contact,
        );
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
        n += 1;
    }
    if n == 0 {
        return Err(bad("the recording holds no cycle".into()));
    }
    Ok((
        ReplayOutcome::BitIdentical {
            cycles: n,
            ending: loaded.ending.clone(),
        },
        StreamOutcome {
            summary: summary.finish(),
            trail,
        },
    ))
}
