//! One simulated trial: the protocol's scenario in the trial's condition,
//! a virtual driver on the stick, the metrics measured as it runs.

use crate::driver::population::SubjectParams;
use crate::driver::virtual_driver::{Setting, VirtualDriver};
use crate::error::ExperimentError;
use crate::files::traces_file::TraceColumns;
use crate::run::metrics::{Monitor, MonitorSpec, TrialMetrics};
use crate::run::protocol::{PlannedTrial, Protocol};
use crate::run::seeds::trial_seed;
use cwa_scenario::Scenario;
use cwa_sim::{run_driven, GroundTruth, SimError, TraceRow, TraceSink, TRACE_HEADER};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// A trial's result.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialResult {
    /// Which trial.
    pub planned: PlannedTrial,
    /// Its seed.
    pub seed: u64,
    /// Its metrics.
    pub metrics: TrialMetrics,
    /// The control cycles it ran.
    pub cycles: u64,
}

/// Measures every row, and keeps the trace (as CSV text or column by
/// column) if asked.
struct TrialSink<'a> {
    monitor: Monitor,
    csv: Option<String>,
    columns: Option<KeptRows<'a>>,
    seen: u64,
}

/// The rows a trial's trace keeps (every `every`-th from the first, and
/// the last), with the ground truth that measures a kept row's clearance
/// when the run did not (see [`TraceSink::wants_clearance`]).
struct KeptRows<'a> {
    columns: TraceColumns,
    every: u64,
    truth: GroundTruth<'a>,
}

impl KeptRows<'_> {
    /// Keeps `row`, its `min_clearance_m` measured now if the run left it
    /// out: the value the run would have written (the same query at the
    /// same pose).
    fn keep(&mut self, row: &TraceRow) {
        if row.min_clearance_m.is_nan() {
            let pose = cwa_control::Pose2::new(row.x_m, row.y_m, row.heading_rad);
            let measured = TraceRow {
                min_clearance_m: self.truth.min_clearance_m(pose),
                ..row.clone()
            };
            self.columns.push(&measured);
        } else {
            self.columns.push(row);
        }
    }
}

impl TraceSink for TrialSink<'_> {
    fn row(&mut self, row: &TraceRow) -> Result<(), SimError> {
        self.monitor.push(row);
        if let Some(out) = self.csv.as_mut() {
            row.write_csv(out);
        }
        if let Some(kept) = self.columns.as_mut() {
            if self.seen % kept.every == 0 || self.monitor.done() {
                kept.keep(row);
            }
        }
        self.seen += 1;
        Ok(())
    }
    fn done(&self) -> bool {
        self.monitor.done()
    }
    /// Only for a row the monitor measures by it (no measured obstacle),
    /// the CSV text, or one the trace keeps by its count (the last row's
    /// is measured when kept, [`KeptRows::keep`]).
    fn wants_clearance(&self) -> bool {
        self.monitor.needs_clearance()
            || self.csv.is_some()
            || self
                .columns
                .as_ref()
                .is_some_and(|k| self.seen % k.every == 0)
    }
}

/// The parts of a trial that do not change between its trials: the
/// scenario of each condition (its mode and parameters), and the world,
/// path and measured obstacle all conditions share, built once.
#[derive(Debug, Clone)]
pub struct TrialBench {
    scenarios: Vec<Scenario>,
    world: Arc<cwa_world::World>,
    path: Arc<cwa_path::GuidePath>,
    obstacle: Option<usize>,
}

impl TrialBench {
    /// Prepares `protocol`'s conditions (each with its mode), with the
    /// controller parameters replaced by `params` if given (a sweep).
    pub fn new(
        protocol: &Protocol,
        params: Option<cwa_control::EpcParams>,
    ) -> Result<Self, ExperimentError> {
        let mut scenarios = Vec::new();
        for i in 0..protocol.conditions().len() {
            let mut s = protocol.scenario_for(i);
            if let Some(p) = params {
                s = s.with_params(p)?;
            }
            scenarios.push(s);
        }
        let world = protocol.scenario.world();
        Ok(Self {
            scenarios,
            obstacle: measured_obstacle(protocol, world),
            world: Arc::new(world.clone()),
            path: Arc::new(protocol.scenario.path().clone()),
        })
    }

    /// The scenario of condition `i`.
    pub fn scenario(&self, i: usize) -> Option<&Scenario> {
        self.scenarios.get(i)
    }

    /// The world all conditions share.
    pub fn world(&self) -> std::sync::Arc<cwa_world::World> {
        self.world.clone()
    }

    /// What the driver of condition `i`'s trials is told and drives in.
    pub fn setting(&self, i: usize) -> Option<Setting> {
        let scenario = self.scenarios.get(i)?;
        Some(Setting {
            path: self.path.clone(),
            world: self.world.clone(),
            footprint: scenario.footprint(),
            obstacle: self.obstacle,
            params: scenario.params(),
            limits: scenario.limits(),
            mode: scenario.mode(),
            force_curve: scenario.obstacle_force(),
            start: scenario.start(),
            dt_s: scenario.sim().dt_s,
        })
    }
}

/// The index of the protocol's measured obstacle in `world`.
fn measured_obstacle(protocol: &Protocol, world: &cwa_world::World) -> Option<usize> {
    protocol
        .file
        .measure
        .obstacle
        .as_deref()
        .and_then(|n| world.obstacle_index(n))
}

/// The monitor of `protocol`'s trials in `world` (the protocol's, shared)
/// at cycle length `dt_s` (`start_on_stick`: see
/// [`MonitorSpec::start_on_stick`]).
pub fn monitor_spec(
    protocol: &Protocol,
    world: Arc<cwa_world::World>,
    dt_s: f64,
    start_on_stick: bool,
) -> MonitorSpec {
    MonitorSpec {
        obstacle: measured_obstacle(protocol, &world),
        world,
        footprint: protocol.scenario.footprint(),
        target: protocol.target.clone(),
        band_m: protocol.file.measure.oscillation_band_m,
        dt_s,
        end: protocol.file.end,
        start_on_stick,
    }
}

/// Measures a live session of `protocol` (in its `world`) from its
/// recording (`cwa experiment serve`): the recorded inputs are replayed through the cycle
/// ([`cwa_sim::recording::replay_rows`]) and every row measured, the trial
/// starting at the first stick off neutral. Returns the metrics, the
/// cycles measured, the trace's CSV text and the replay's outcome (a
/// replay that differs from the recording is reported, not hidden).
pub fn measure_recording(
    protocol: &Protocol,
    world: Arc<cwa_world::World>,
    recording: &std::path::Path,
    rate_hz: f64,
) -> Result<(TrialMetrics, u64, String, cwa_sim::recording::ReplayOutcome), ExperimentError> {
    let mut csv = String::from(TRACE_HEADER);
    csv.push('\n');
    let mut sink = TrialSink {
        monitor: Monitor::new(monitor_spec(protocol, world, 1.0 / rate_hz, true)),
        csv: Some(csv),
        columns: None,
        seen: 0,
    };
    let outcome = cwa_sim::recording::replay_rows(recording, &mut sink)?;
    let csv = sink.csv.take().unwrap_or_default();
    Ok((sink.monitor.metrics(), sink.monitor.rows(), csv, outcome))
}

/// The scenario, seed and virtual driver of `planned` (a trial of
/// `protocol`) for a subject with `subject` parameters in a run seeded
/// `seed`: the trial's perception errors drawn from its own seed, its
/// motor noise from another derived from it.
pub fn trial_driver<'b>(
    protocol: &Protocol,
    bench: &'b TrialBench,
    subject: &SubjectParams,
    planned: &PlannedTrial,
    seed: u64,
) -> Result<(&'b Scenario, u64, VirtualDriver), ExperimentError> {
    let c = planned.condition;
    let (Some(scenario), Some(setting), Some(condition)) = (
        bench.scenarios.get(c),
        bench.setting(c),
        protocol.conditions().get(c),
    ) else {
        return Err(ExperimentError::Parameter {
            name: "condition".into(),
            message: format!("no condition {c} in the protocol"),
        });
    };
    let tseed = trial_seed(seed, planned.subject, c, planned.trial);
    let errors = subject.trial_errors(&mut ChaCha8Rng::seed_from_u64(tseed));
    let driver = VirtualDriver::new(
        *subject,
        errors,
        condition,
        protocol.file.intent,
        setting,
        planned.sequence,
        tseed ^ 0x6D6F_746F_725F_6E6F,
    );
    Ok((scenario, tseed, driver))
}

/// Runs one planned trial of `protocol` for a subject with `subject`
/// parameters, in a run seeded `seed`. With `trace_every = Some(k)`, the
/// trace (every `k`-th cycle's row from the first, and the last, column by
/// column, for [`crate::files::traces_file`]) is returned too.
pub fn run_trial(
    protocol: &Protocol,
    bench: &TrialBench,
    subject: &SubjectParams,
    planned: &PlannedTrial,
    seed: u64,
    trace_every: Option<u32>,
) -> Result<(TrialResult, Option<TraceColumns>), ExperimentError> {
    let (scenario, tseed, mut driver) = trial_driver(protocol, bench, subject, planned, seed)?;
    let mut sink = TrialSink {
        monitor: Monitor::new(monitor_spec(
            protocol,
            bench.world.clone(),
            scenario.sim().dt_s,
            false,
        )),
        csv: None,
        columns: trace_every.map(|every| KeptRows {
            columns: TraceColumns::with_capacity(scenario.steps() as usize),
            every: u64::from(every.max(1)),
            truth: GroundTruth::of(scenario),
        }),
        seen: 0,
    };
    run_driven(scenario, &mut driver, &mut sink)?;
    Ok((
        TrialResult {
            planned: planned.clone(),
            seed: tseed,
            metrics: sink.monitor.metrics(),
            cycles: sink.monitor.rows(),
        },
        sink.columns.map(|k| k.columns),
    ))
}
