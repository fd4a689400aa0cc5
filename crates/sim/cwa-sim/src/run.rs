//! The fixed-step simulation loop: the simulated chair and ring round the
//! runtime's one [`Cycle`].

use crate::driver::{Driver, Observation};
use crate::error::SimError;
use crate::plant::{SimBase, SimSensors};
use crate::summary::{Summary, SummaryBuilder};
use crate::trace::{SensorLog, Trace, TraceRow};
use crate::trail::Trail;
use cwa_control::Status;
use cwa_runtime::drive::{self, Clock};
use cwa_runtime::tick::offline_frame_at;
use cwa_runtime::{Base, Sensors, Tick};
use cwa_scenario::Scenario;
use cwa_world::Echo;

/// Where a run's rows go as they are made: memory ([`run`]), a file
/// (`cwa sim`, [`crate::simulate_into`]), or nowhere.
pub trait TraceSink {
    /// One step's row.
    fn row(&mut self, row: &TraceRow) -> Result<(), SimError>;
    /// One update of the sensor ring (only with `[sim] sensors_csv`).
    fn sensors(&mut self, _t_s: f64, _readings: &[Echo]) -> Result<(), SimError> {
        Ok(())
    }
    /// Whether the run should end after the last row (a trial's end
    /// rule); checked after every row. Default: never.
    fn done(&self) -> bool {
        false
    }
    /// Whether the next row needs its `min_clearance_m`, the costliest
    /// measure of the ground truth (a distance query per obstacle the
    /// broad phase cannot rule out). Default: yes. A sink that says no gets
    /// that row with `min_clearance_m` NaN (not measured) and its
    /// `collided` still exact ([`GroundTruth::row_without_clearance`]); the run's
    /// summary then has no clearance from that row. Asked before every row.
    fn wants_clearance(&self) -> bool {
        true
    }
}

/// A sink that keeps nothing (for long runs measured by their summary).
#[derive(Debug, Default)]
pub struct NullSink;

impl TraceSink for NullSink {
    fn row(&mut self, _row: &TraceRow) -> Result<(), SimError> {
        Ok(())
    }
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Every step.
    pub trace: Trace,
    /// The summary.
    pub summary: Summary,
    /// Sensor readings, when `[sim] sensors_csv = true`.
    pub sensors: Option<SensorLog>,
}

/// What a streamed run keeps: its summary and a decimated trail of the
/// chair's positions for the plot (bounded, see [`Trail`]).
#[derive(Debug, Clone)]
pub struct StreamOutcome {
    /// The summary.
    pub summary: Summary,
    /// Positions, thinned to at most a few thousand.
    pub trail: Trail,
}

/// A summary of a run of `scenario` at step `dt_s`: the end of the path
/// counts as reached within `max(1.5·l_max, 1 m)`.
pub(crate) fn summary_for(scenario: &Scenario, dt_s: f64) -> SummaryBuilder {
    let reach = (1.5 * scenario.params().l_max_m()).max(1.0);
    SummaryBuilder::new(scenario.name(), dt_s, scenario.path().length_m(), reach)
}

/// The simulated world's ground truth beside a cycle: clearance,
/// collision and distance to the target line, measured and never fed back.
/// It makes the trace row of a cycle from the pose it used, the stick and
/// its report (the simulator, a replay, a live session's watcher).
pub struct GroundTruth<'a> {
    world: &'a cwa_world::World,
    footprint: cwa_world::Footprint,
    target: Option<&'a str>,
}

impl<'a> GroundTruth<'a> {
    /// The ground truth of `scenario`'s world, footprint and target line.
    pub fn of(scenario: &'a Scenario) -> Self {
        Self {
            world: scenario.world(),
            footprint: scenario.footprint(),
            target: scenario.target_line(),
        }
    }

    /// The trace row of one cycle at `t_s`, from the pose it used, the
    /// stick it was given, its report, and whether the chair was stopped
    /// by contact with an obstacle (a collision too); every measure taken.
    pub fn row(
        &self,
        t_s: f64,
        pose: cwa_control::Pose2,
        stick: cwa_control::StickInput,
        rep: &cwa_runtime::CycleReport,
        contact: bool,
    ) -> TraceRow {
        let (min_clearance_m, touching) = if self.world.is_empty() {
            (f64::NAN, false)
        } else {
            let c =
                self.world
                    .clearance(&self.footprint, pose.position_in_world(), pose.heading_rad);
            (c.min_m, c.collided)
        };
        self.row_with(t_s, pose, stick, rep, min_clearance_m, contact || touching)
    }

    /// [`GroundTruth::row`] without the clearance (`min_clearance_m` NaN,
    /// not measured), its `collided` given: the caller's `contact ||`
    /// [`GroundTruth::touching`] at `pose` (or the plant's answer to the
    /// same question, [`Base::touching`]) is the clearance's truth value
    /// (`min_m ≤` the contact tolerance for some obstacle: the same parry2d
    /// distance, asked of every obstacle whose box lies within the
    /// tolerance), at the cost of a box test for most poses.
    pub fn row_without_clearance(
        &self,
        t_s: f64,
        pose: cwa_control::Pose2,
        stick: cwa_control::StickInput,
        rep: &cwa_runtime::CycleReport,
        collided: bool,
    ) -> TraceRow {
        self.row_with(t_s, pose, stick, rep, f64::NAN, collided)
    }

    /// Whether the footprint at `pose` touches or overlaps an obstacle
    /// ([`cwa_world::World::in_contact`]; `false` with no obstacles).
    pub fn touching(&self, pose: cwa_control::Pose2) -> bool {
        !self.world.is_empty()
            && self
                .world
                .in_contact(&self.footprint, pose.position_in_world(), pose.heading_rad)
    }

    /// The shortest distance, m, from the footprint at `pose` to any
    /// obstacle ([`cwa_world::World::clearance`]; NaN with no obstacles):
    /// a row's `min_clearance_m`.
    pub fn min_clearance_m(&self, pose: cwa_control::Pose2) -> f64 {
        if self.world.is_empty() {
            return f64::NAN;
        }
        self.world
            .clearance(&self.footprint, pose.position_in_world(), pose.heading_rad)
            .min_m
    }

    /// The row, its world measures given.
    fn row_with(
        &self,
        t_s: f64,
        pose: cwa_control::Pose2,
        stick: cwa_control::StickInput,
        rep: &cwa_runtime::CycleReport,
        min_clearance_m: f64,
        collided: bool,
    ) -> TraceRow {
        let step = &rep.step;
        let position = pose.position_in_world();
        let front = self
            .target
            .and_then(|name| {
                self.world
                    .front_to_line(&self.footprint, position, pose.heading_rad, name)
            })
            .unwrap_or(f64::NAN);
        TraceRow {
            t_s,
            x_m: pose.x_m,
            y_m: pose.y_m,
            heading_rad: pose.heading_rad,
            v_mps: step.command.v_mps,
            omega_radps: step.command.omega_radps,
            left_mps: step.wheels.left_mps,
            right_mps: step.wheels.right_mps,
            velocity_ratio: step.velocity_ratio.unwrap_or(f64::NAN),
            wheel_limited: step.wheel_limited,
            s_d_m: step.s_d_m,
            lateral_error_m: step.lateral_error_m,
            error_norm_m: (position - step.desired_position_in_world).norm(),
            lambda: step.lambda,
            fx: stick.fx,
            fy: stick.fy,
            mode: step.mode,
            singular: step.singular,
            saturated: step.saturated,
            limited: step.limited,
            delta_theta_rad: step.delta_theta_rad,
            curvature_per_m: step.curvature_per_m,
            status: step.status,
            reset: step.reset,
            min_clearance_m,
            collided,
            f_ob_in_chair: rep.f_ob_in_chair,
            f_fb_in_chair: rep.f_fb_in_chair,
            front_to_target_m: front,
            singular_case: step.singular_case.map_or(0, |c| c.number()),
            danger: rep.danger,
        }
    }
}

/// The row of the cycle `out` (at its time, from the pose it used): measured
/// in full if `clearance`, else without the clearance, its `collided` from
/// the plant's contact as the cycle began (`contact`) and its last contact
/// test of the pose (`touching`: asked once per step, [`Base::touching`])
/// or, when it has not asked, the world's.
fn measured_row(
    truth: &GroundTruth<'_>,
    out: &cwa_runtime::Ticked,
    contact: bool,
    touching: Option<bool>,
    clearance: bool,
) -> TraceRow {
    let (t_s, pose, stick) = (out.t_s, out.pose, out.decision.stick);
    if clearance {
        return truth.row(t_s, pose, stick, &out.report, contact);
    }
    let touching = touching.unwrap_or_else(|| truth.touching(pose));
    truth.row_without_clearance(t_s, pose, stick, &out.report, contact || touching)
}

/// The most steps [`run`] keeps in memory; longer runs stream
/// ([`run_streaming`]).
pub const MAX_IN_MEMORY_STEPS: u64 = 2_000_000;

struct Collect {
    trace: Trace,
    sensors: Option<SensorLog>,
}

impl TraceSink for Collect {
    fn row(&mut self, row: &TraceRow) -> Result<(), SimError> {
        self.trace.rows.push(row.clone());
        Ok(())
    }
    fn sensors(&mut self, t_s: f64, readings: &[Echo]) -> Result<(), SimError> {
        if let Some(log) = self.sensors.as_mut() {
            log.rows
                .push((t_s, readings.iter().map(|e| e.range_m()).collect()));
        }
        Ok(())
    }
}

/// Runs `scenario` and keeps every row in memory (at most
/// [`MAX_IN_MEMORY_STEPS`] steps; longer scenarios are refused, use
/// [`run_streaming`]). See [`run_streaming`] for the loop.
pub fn run(scenario: &Scenario) -> Result<RunResult, SimError> {
    if scenario.steps() > MAX_IN_MEMORY_STEPS {
        return Err(SimError::TooLongForMemory {
            scenario: scenario.name().to_string(),
            steps: scenario.steps(),
            max: MAX_IN_MEMORY_STEPS,
        });
    }
    let mut sink = Collect {
        trace: Trace {
            rows: Vec::with_capacity(scenario.steps() as usize + 1),
        },
        sensors: scenario.sim().sensors_csv.then(SensorLog::default),
    };
    let out = run_streaming(scenario, &mut sink)?;
    Ok(RunResult {
        trace: sink.trace,
        summary: out.summary,
        sensors: sink.sensors,
    })
}

/// Runs `scenario`, handing each row to `sink` as it is made: memory stays
/// bounded whatever the duration.
///
/// At each step `t = k·dt` the stick script is read, the simulated ring
/// updates at its rate, the runtime's [`Cycle`](cwa_runtime::Cycle) computes the command and
/// the forces from the current pose, and the unicycle is integrated
/// exactly over `dt`, with the `[disturbance]` curvature added. The world's
/// ground truth (clearance, collision, distance to the target line) is
/// measured alongside. Deterministic: the same scenario (and seeds) gives a
/// bit-identical trace. Errors: the controller or cycle cannot be built
/// (never for a validated scenario), or the sink fails.
pub fn run_streaming(
    scenario: &Scenario,
    sink: &mut dyn TraceSink,
) -> Result<StreamOutcome, SimError> {
    run_driven(scenario, &mut scenario.input(), sink)
}

/// Runs `scenario` with `driver` on the stick instead of its `[input]`
/// script (the loop of [`run_streaming`]), on the scenario's simulated
/// chair and ring ([`crate::plant`]): [`run_driven_on`] with them.
/// Deterministic when the driver is.
pub fn run_driven(
    scenario: &Scenario,
    driver: &mut dyn Driver,
    sink: &mut dyn TraceSink,
) -> Result<StreamOutcome, SimError> {
    let mut base = SimBase::of(scenario);
    let mut sensors = SimSensors::of(scenario)?;
    run_driven_on(scenario, driver, sink, &mut base, &mut sensors)
}

/// Runs `scenario` with `driver` on the stick, on `base` and `sensors`
/// (the scenario's simulated chair and ring in [`run_driven`]; any ports,
/// for a test that gives them faults): at each step `t = k·dt` the one
/// body round the tick runs ([`cwa_runtime::drive::cycle`]: odometry, its
/// staleness and the sonar gathered, the tick with every safety rule, the
/// faults, the command applied to `base`), on the clock `k·dt`. Before
/// each cycle the driver observes the chair's pose (the last one read,
/// should odometry fail: the failure is a fault the tick takes) and the
/// previous cycle's report ([`Observation`]). Each step's row is measured
/// from the pose the cycle used, as the cycle began. The run ends at the
/// scenario's duration, at the end of the path (`[sim] stop_at_end`), or
/// when [`TraceSink::done`] says so. Deterministic when the driver and the
/// ports are.
pub fn run_driven_on(
    scenario: &Scenario,
    driver: &mut dyn Driver,
    sink: &mut dyn TraceSink,
    base: &mut dyn Base,
    sensors: &mut dyn Sensors,
) -> Result<StreamOutcome, SimError> {
    let dt = scenario.sim().dt_s;
    let mut tick = Tick::offline(cwa_scenario::cycle_for(scenario)?, dt);
    let log_sensors = scenario.sim().sensors_csv;
    let mut last: Option<cwa_runtime::CycleReport> = None;
    let mut seen = scenario.start();
    let truth = GroundTruth::of(scenario);
    let mut summary = summary_for(scenario, dt);
    let mut trail = Trail::new(4000);
    let mut logged: Vec<Echo> = Vec::new();
    for k in 0..scenario.steps() {
        let t = k as f64 * dt;
        // As the cycle begins: the plant's answers for the pose the cycle
        // will use.
        let touching = base.touching();
        let now_ns = tick.offline_now_ns();
        let d = drive::cycle(
            &mut tick,
            base,
            sensors,
            &mut |pose: Option<cwa_control::Pose2>| {
                seen = pose.unwrap_or(seen);
                let stick = driver.stick(&Observation {
                    t_s: t,
                    pose: seen,
                    last: last.as_ref(),
                });
                Some(offline_frame_at(now_ns, stick))
            },
            Clock {
                now_ns,
                stop_asked: false,
            },
        );
        let out = &d.ticked;
        if let (true, true, Some(s)) = (log_sensors, sensors.updated(), &out.sonar) {
            if s.count > 0 {
                logged.clear();
                logged.extend(s.echoes());
                sink.sensors(t, &logged)?;
            }
        }
        let step = out.report.step;
        let row = measured_row(&truth, out, d.contact, touching, sink.wants_clearance());
        summary.push(&row);
        trail.push(out.pose.x_m, out.pose.y_m);
        sink.row(&row)?;
        last = Some(out.report);
        if sink.done() {
            break;
        }
        if scenario.sim().stop_at_end
            && step.status == Status::EndOfPath
            && step.command.v_mps == 0.0
        {
            break;
        }
    }
    Ok(StreamOutcome {
        summary: summary.finish(),
        trail,
    })
}
