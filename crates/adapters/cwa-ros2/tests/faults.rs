//! Each fault on the tick's ports (stale odometry, a refused base, an
//! oversized sonar record, a NaN sensor) through every loop that runs the
//! one body round the tick (`cwa_runtime::drive`): the live loop in real
//! time, `run_driven` on `k·dt`, the replay of the live loop's recording
//! (a robot's, on its recorded base and sensors), and `cwa ros2-sim`'s
//! loop facing the body as `cwa ros2` would, wired in memory (no DDS, no
//! network). The same driver (by cycle: neutral, a push, neutral again, a
//! push) and the same fault (by cycle) give the same outcome in each: the
//! chair moving before the fault, at rest after it, held until the stick
//! has been at neutral, moving again after.

use cwa_control::{Command, Pose2, StickInput, WheelSpeeds};
use cwa_ros2::msgs::geometry::Twist;
use cwa_ros2::sim::{SimLoop, SimPorts, SimSetup};
use cwa_runtime::drive::{self, Clock};
use cwa_runtime::live::{monotonic_ns, queue, write_stick, LiveConfig, LiveLoop, Shared};
use cwa_runtime::{Base, BaseError, Safety, Sensors, StickFrame, Tick, MAX_RECORDED_SENSORS};
use cwa_scenario::Scenario;
use cwa_sim::plant::{SimBase, SimSensors};
use cwa_sim::recording::{record, replay_rows, ReplayOutcome, SessionInfo};
use cwa_sim::{Driver, Observation, SimError, TraceRow, TraceSink};
use cwa_world::{Echo, UltrasonicRing};
use std::cell::{Cell, RefCell};
use std::rc::Rc;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

const SCENARIO: &str = r#"
name = "faults"

[path]
control_points = [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0], [30.0, 0.0]]

[start]
x_m = 0.0
y_m = 0.0
heading_deg = 0.0

[controller]
preset = "chair"
mode = "elastic"

[sim]
dt_s = 0.01
duration_s = 5.0
"#;

/// The step, s (every loop: the live loop at 100 Hz, `[sim] dt_s`,
/// ros2-sim's physics step).
const DT: f64 = 0.01;
/// Cycles each loop runs.
const CYCLES: u64 = 500;
/// The cycle whose ports fail (the stale odometry lasts until
/// [`STALE_UNTIL`]).
const FAULT_AT: u64 = 150;
const STALE_UNTIL: u64 = 350;
/// The stick at neutral over these cycles, pushed forward before and
/// after (and at neutral over the first 20).
const NEUTRAL: std::ops::Range<u64> = 360..380;
/// The staleness limit of the driver's frames, ms: long, so that a busy
/// machine that holds the live loop's thread back (its frames come by
/// cycle) does not make them stale.
const STALE_MS: f64 = 1000.0;

fn stick(k: u64) -> StickInput {
    let push = k >= 20 && !NEUTRAL.contains(&k);
    StickInput::new(if push { 10.0 } else { 0.0 }, 0.0)
}

fn scenario() -> Scenario {
    Scenario::parse(SCENARIO, "faults", None).unwrap()
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    StaleOdometry,
    RefusedBase,
    OversizedSonar,
    NanSensor,
}

/// The cycle the body is in, as the faulty base counts its odometry reads
/// (one a cycle, the body's first act).
type Counter = Rc<Cell<u64>>;

/// A base that fails as `fault` says, from cycle [`FAULT_AT`].
struct FaultyBase<B> {
    inner: B,
    fault: Fault,
    reads: u64,
    cycle: Counter,
}

impl<B: Base> Base for FaultyBase<B> {
    fn apply(&mut self, c: Command, w: WheelSpeeds, dt_s: f64) -> Result<(), BaseError> {
        let r = self.inner.apply(c, w, dt_s);
        if self.fault == Fault::RefusedBase && self.cycle.get() == FAULT_AT {
            return Err(BaseError::Transport {
                what: "motor driver",
                reason: "refused".into(),
            });
        }
        r
    }
    fn odometry(&mut self) -> Result<Pose2, BaseError> {
        self.cycle.set(self.reads);
        self.reads += 1;
        self.inner.odometry()
    }
    fn reset_pose(&mut self, pose: Pose2) -> Result<(), BaseError> {
        self.inner.reset_pose(pose)
    }
    fn stale(&mut self) -> bool {
        let k = self.cycle.get();
        self.inner.stale()
            || (self.fault == Fault::StaleOdometry && (FAULT_AT..STALE_UNTIL).contains(&k))
    }
    fn contact(&self) -> bool {
        self.inner.contact()
    }
    fn touching(&self) -> Option<bool> {
        self.inner.touching()
    }
}

/// Sensors that fail as `fault` says at cycle [`FAULT_AT`].
struct FaultySensors<S> {
    inner: S,
    fault: Fault,
    cycle: Counter,
    bad: Vec<Echo>,
}

impl<S: Sensors> Sensors for FaultySensors<S> {
    fn read(&mut self, t_s: f64, pose: Pose2) -> Option<&[Echo]> {
        let now = self.cycle.get() == FAULT_AT;
        match self.fault {
            Fault::OversizedSonar if now => {
                self.bad = vec![Echo::NoEcho; MAX_RECORDED_SENSORS + 1];
                Some(&self.bad)
            }
            Fault::NanSensor if now => {
                self.bad = vec![Echo::NoEcho; 24];
                self.bad[3] = Echo::Range(f64::NAN);
                Some(&self.bad)
            }
            _ => self.inner.read(t_s, pose),
        }
    }
    fn updated(&self) -> bool {
        self.inner.updated()
    }
}

fn faulty<B: Base, S: Sensors>(
    base: B,
    sensors: S,
    fault: Fault,
) -> (FaultyBase<B>, FaultySensors<S>) {
    let cycle = Counter::default();
    (
        FaultyBase {
            inner: base,
            fault,
            reads: 0,
            cycle: cycle.clone(),
        },
        FaultySensors {
            inner: sensors,
            fault,
            cycle,
            bad: Vec::new(),
        },
    )
}

/// One loop's outcome: each cycle's speed, and its safety where the loop
/// shows it.
#[derive(Debug, Default)]
struct Outcome {
    v_mps: Vec<f64>,
    safety: Vec<Safety>,
}

/// The outcome every loop must give for `fault`.
fn check(fault: Fault, loop_name: &str, o: &Outcome) {
    let at = |k: u64| o.v_mps[k as usize];
    let what = format!("{fault:?} through {loop_name}");
    assert!(
        o.v_mps.len() as u64 >= CYCLES,
        "{what}: ran {}",
        o.v_mps.len()
    );
    assert!(at(FAULT_AT - 10) > 0.1, "{what}: moving before the fault");
    assert_eq!(at(STALE_UNTIL - 10), 0.0, "{what}: at rest after the fault");
    assert_eq!(at(NEUTRAL.start - 5), 0.0, "{what}: held until neutral");
    assert!(at(CYCLES - 20) > 0.1, "{what}: moving again after neutral");
    if o.safety.is_empty() {
        return;
    }
    let s = |k: u64| o.safety[k as usize];
    assert_eq!(s(FAULT_AT - 10), Safety::Ok, "{what}");
    let (during, after) = match fault {
        Fault::StaleOdometry => (Safety::Stale, Safety::Inhibited),
        _ => (Safety::Fault, Safety::Fault),
    };
    assert_eq!(s(FAULT_AT + 1), during, "{what}: the cycle after");
    assert_eq!(s(STALE_UNTIL - 10), during, "{what}");
    assert_eq!(s(NEUTRAL.start - 5), after, "{what}: held until neutral");
    assert_eq!(s(CYCLES - 20), Safety::Ok, "{what}: through neutral");
}

/// A base that writes the driver's next frame into the live loop's input
/// slot as each cycle ends (fresh at the next cycle's start), so that the
/// live loop's driver goes by cycle as every other loop's does.
struct Feed<B> {
    inner: B,
    shared: Arc<Shared>,
    k: u64,
}

impl<B: Base> Base for Feed<B> {
    fn apply(&mut self, c: Command, w: WheelSpeeds, dt_s: f64) -> Result<(), BaseError> {
        let r = self.inner.apply(c, w, dt_s);
        self.k += 1;
        write_stick(&self.shared.input, stick(self.k), monotonic_ns(), 1);
        r
    }
    fn odometry(&mut self) -> Result<Pose2, BaseError> {
        self.inner.odometry()
    }
    fn reset_pose(&mut self, pose: Pose2) -> Result<(), BaseError> {
        self.inner.reset_pose(pose)
    }
    fn stale(&mut self) -> bool {
        self.inner.stale()
    }
    fn contact(&self) -> bool {
        self.inner.contact()
    }
}

/// The live loop at 100 Hz on the simulated chair and ring with `fault`:
/// its outcome and its records.
fn through_the_live_loop(fault: Fault) -> (Outcome, Vec<cwa_runtime::live::Record>) {
    let sc = scenario();
    let shared = Arc::new(Shared::default());
    let (base, sensors) = faulty(SimBase::of(&sc), SimSensors::of(&sc).unwrap(), fault);
    let base = Feed {
        inner: base,
        shared: shared.clone(),
        k: 0,
    };
    let (_tx, rx) = std::sync::mpsc::channel();
    let (rec_tx, mut rec_rx) = queue(4096);
    let lp = LiveLoop::new(
        cwa_scenario::cycle_for(&sc).unwrap(),
        base,
        sensors,
        LiveConfig {
            rate_hz: 1.0 / DT,
            stale_ms: STALE_MS,
            resume_window_s: 0.0,
            max_cycles: Some(CYCLES),
        },
        shared.clone(),
        rx,
        Some(rec_tx),
    )
    .unwrap();
    write_stick(&shared.input, stick(0), monotonic_ns(), 1);
    let out = lp.run();
    let records: Vec<_> = rec_rx.try_iter().collect();
    assert_eq!(records.len() as u64, out.cycles);
    let o = Outcome {
        v_mps: records
            .iter()
            .map(|r| r.report.step.command.v_mps)
            .collect(),
        safety: records.iter().map(|r| r.safety).collect(),
    };
    (o, records)
}

/// The driver by cycle (`k = t/dt`).
struct ByCycle;

impl Driver for ByCycle {
    fn stick(&mut self, obs: &Observation<'_>) -> StickInput {
        stick((obs.t_s / DT).round() as u64)
    }
}

/// The rows' speeds.
#[derive(Default)]
struct Speeds(Vec<f64>);

impl TraceSink for Speeds {
    fn row(&mut self, row: &TraceRow) -> Result<(), SimError> {
        self.0.push(row.v_mps);
        Ok(())
    }
}

/// `run_driven` on the simulated chair and ring with `fault`.
fn through_run_driven(fault: Fault) -> Outcome {
    let sc = scenario();
    let (mut base, mut sensors) = faulty(SimBase::of(&sc), SimSensors::of(&sc).unwrap(), fault);
    let mut rows = Speeds::default();
    cwa_sim::run_driven_on(&sc, &mut ByCycle, &mut rows, &mut base, &mut sensors).unwrap();
    Outcome {
        v_mps: rows.0,
        safety: Vec::new(),
    }
}

/// The replay of the live loop's `records`, as a robot's session (its
/// recorded poses and sonar): bit-identical, and its rows' speeds.
fn through_replay(records: Vec<cwa_runtime::live::Record>, fault: Fault) -> Outcome {
    let guard = tempfile::Builder::new()
        .prefix(&format!("cwa-faults-{fault:?}-"))
        .tempdir()
        .unwrap();
    let dir = guard.path().join("out");
    let file = dir.join("session.mcap");
    let info = SessionInfo {
        scenario_toml: SCENARIO.into(),
        scenario_dir: None,
        rate_hz: 1.0 / DT,
        stale_ms: STALE_MS,
        resume_window_s: 0.0,
        external_base: true,
    };
    let n = records.len() as u64;
    record(&file, &info, records).unwrap();
    let mut rows = Speeds::default();
    let replayed = replay_rows(&file, &mut rows).unwrap();
    assert_eq!(
        replayed,
        ReplayOutcome::BitIdentical {
            cycles: n,
            ending: cwa_sim::recording::Ending::Finished
        },
        "{fault:?}"
    );
    Outcome {
        v_mps: rows.0,
        safety: Vec::new(),
    }
}

/// What passes between ros2-sim and the controller: `cmd_vel` one way,
/// `odom` and the ring's ranges the other.
#[derive(Default)]
struct Wire {
    cmd_vel: Vec<Twist>,
    odom: Option<Pose2>,
    ranges: Option<Vec<Echo>>,
}

/// ros2-sim's ports, in memory.
struct SimSide(Rc<RefCell<Wire>>);

impl SimPorts for SimSide {
    fn commands(&mut self, take: &mut dyn FnMut(&Twist)) {
        for tw in self.0.borrow_mut().cmd_vel.drain(..) {
            take(&tw);
        }
    }
    fn odometry(&mut self, _t_s: f64, _pose: Pose2, odom_pose: Pose2, _applied: Command) {
        self.0.borrow_mut().odom = Some(odom_pose);
    }
    fn ring(&mut self, ring: &UltrasonicRing, _pose: Pose2) {
        self.0.borrow_mut().ranges = Some(ring.readings().to_vec());
    }
}

/// The controller's base, as `cwa ros2`'s: the latest odometry (the
/// start, held stale, before the first), commands to `cmd_vel`.
struct RobotBase {
    wire: Rc<RefCell<Wire>>,
    start: Pose2,
}

impl Base for RobotBase {
    fn apply(&mut self, c: Command, _w: WheelSpeeds, _dt_s: f64) -> Result<(), BaseError> {
        self.wire
            .borrow_mut()
            .cmd_vel
            .push(cwa_ros2::convert::twist(c));
        Ok(())
    }
    fn odometry(&mut self) -> Result<Pose2, BaseError> {
        Ok(self.wire.borrow().odom.unwrap_or(self.start))
    }
    fn reset_pose(&mut self, _pose: Pose2) -> Result<(), BaseError> {
        Ok(())
    }
    fn stale(&mut self) -> bool {
        self.wire.borrow().odom.is_none()
    }
}

/// The controller's sensors, as `cwa ros2`'s: the latest ranges.
struct RobotSensors {
    wire: Rc<RefCell<Wire>>,
    latest: Vec<Echo>,
}

impl Sensors for RobotSensors {
    fn read(&mut self, _t_s: f64, _pose: Pose2) -> Option<&[Echo]> {
        let w = self.wire.borrow();
        let r = w.ranges.as_ref()?;
        self.latest.clear();
        self.latest.extend_from_slice(r);
        drop(w);
        Some(&self.latest)
    }
}

/// ros2-sim's loop on the simulated chair (contact stop), one step each
/// cycle, facing the one body as `cwa ros2` runs it (the live tick, the
/// clock `k·dt`), with `fault` on the body's ports.
fn through_ros2_sim(fault: Fault) -> Outcome {
    let sc = scenario();
    let setup = SimSetup {
        config: cwa_ros2::Ros2Config::default(),
        scenario: sc.clone(),
        joy_script: None,
        odom_hz: 1.0 / DT,
        duration_s: None,
        stop: Arc::new(AtomicBool::new(false)),
        paths: Vec::new(),
        localiser: None,
        publish_map: false,
        contact_stop: true,
    };
    let mut plant = SimBase::of(&sc);
    let mut sim = SimLoop::new(&setup, &mut plant).unwrap();
    let wire = Rc::new(RefCell::new(Wire::default()));
    let mut ports = SimSide(wire.clone());
    let (mut base, mut sensors) = faulty(
        RobotBase {
            wire: wire.clone(),
            start: sc.start(),
        },
        RobotSensors {
            wire,
            latest: Vec::new(),
        },
        fault,
    );
    let mut tick =
        Tick::new(cwa_scenario::cycle_for(&sc).unwrap(), STALE_MS, DT).with_resume_window_s(0.0);
    let mut o = Outcome::default();
    for k in 0..CYCLES {
        assert!(sim.step(&mut ports).unwrap());
        let now_ns = (k as f64 * DT * 1e9) as u64;
        let frame = StickFrame {
            stick: stick(k),
            received_ns: now_ns,
            session: 1,
            neutrals: 0,
            seq: None,
        };
        let d = drive::cycle(
            &mut tick,
            &mut base,
            &mut sensors,
            &mut |_: Option<Pose2>| Some(frame),
            Clock {
                now_ns,
                stop_asked: false,
            },
        );
        o.v_mps.push(d.ticked.report.step.command.v_mps);
        o.safety.push(d.ticked.safety);
    }
    assert!(sim.outcome().commands > 0, "ros2-sim followed the body");
    o
}

/// The same speeds as the live loop's, cycle by cycle, within `tol_mps`
/// (the plants differ only in when a command reaches the chair:
/// ros2-sim's a step later), and the same safety where both show it.
fn same(fault: Fault, name: &str, live: &Outcome, o: &Outcome, tol_mps: f64) {
    let n = CYCLES as usize;
    for k in 0..n {
        let (a, b) = (live.v_mps[k], o.v_mps[k]);
        assert!(
            (a - b).abs() <= tol_mps,
            "{fault:?}: {name} at cycle {k}: {b} m/s, the live loop {a}"
        );
    }
    if !o.safety.is_empty() {
        assert_eq!(
            live.safety[..n],
            o.safety[..n],
            "{fault:?}: {name}'s safety"
        );
    }
}

fn through_every_loop(fault: Fault) {
    let (live, records) = through_the_live_loop(fault);
    check(fault, "the live loop", &live);
    let replayed = through_replay(records, fault);
    check(fault, "the replay", &replayed);
    assert_eq!(
        replayed.v_mps, live.v_mps,
        "{fault:?}: the replay is the session"
    );
    let driven = through_run_driven(fault);
    check(fault, "run_driven", &driven);
    same(fault, "run_driven", &live, &driven, 1e-9);
    let ros2 = through_ros2_sim(fault);
    check(fault, "ros2-sim", &ros2);
    same(fault, "ros2-sim", &live, &ros2, 0.02);
}

#[test]
fn stale_odometry_through_every_loop() {
    through_every_loop(Fault::StaleOdometry);
}

#[test]
fn a_refused_base_through_every_loop() {
    through_every_loop(Fault::RefusedBase);
}

#[test]
fn an_oversized_sonar_record_through_every_loop() {
    through_every_loop(Fault::OversizedSonar);
}

#[test]
fn a_nan_sensor_through_every_loop() {
    through_every_loop(Fault::NanSensor);
}
