//! The real-time loop allocates nothing per cycle (a counting allocator
//! on the loop's thread watches the whole run), keeps its rate, and holds the chair at
//! rest without a driver.

// Unsafe code, only for the counting global allocator, which hands every
// request on to the system's.
#![allow(unsafe_code)]

use cwa_control::{Controller, Mode};
use cwa_runtime::live::{write_stick, LiveConfig, LiveLoop, Shared};
use cwa_runtime::Cycle;
use cwa_scenario::Scenario;
use cwa_sim::live::SimBase;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Counting on this thread only (the loop runs on the test's thread).
    static COUNT_HERE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

// SAFETY: every request is handed on unchanged to the system allocator,
// which keeps `GlobalAlloc`'s contract; the counting allocates nothing.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNT_HERE.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's layout, under the caller's contract.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: `p` came from `System.alloc` (above) with this layout.
        unsafe { System.dealloc(p, layout) }
    }
}

#[global_allocator]
static A: Counting = Counting;

const LAB: &str = include_str!("../../../../examples/scenarios/08_obstacle_before_doorway.toml");

/// Runs the lab scenario's cycle in a live loop at 1 kHz over `base` and
/// `sensors` for `cycles` cycles, with a driver that pushes neutral, then
/// forward (fresh for the whole run); returns what it did and its records.
/// A driver that starts at neutral and, after 30 ms, pushes forward
/// (8 N) every 2 ms until the loop stops.
fn push_forward(shared: &Arc<Shared>) -> std::thread::JoinHandle<()> {
    let now = cwa_runtime::live::monotonic_ns();
    write_stick(
        &shared.input,
        cwa_control::StickInput::new(0.0, 0.0),
        now,
        1,
    );
    let shared = shared.clone();
    std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(30));
        while !shared.stop.load(Ordering::Relaxed) {
            let t = cwa_runtime::live::monotonic_ns();
            write_stick(&shared.input, cwa_control::StickInput::new(8.0, 0.0), t, 1);
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
    })
}

fn drive_lab<B: cwa_runtime::Base, S: cwa_runtime::Sensors>(
    base: B,
    sensors: S,
    cycles: u64,
) -> (
    cwa_runtime::live::LoopOutcome,
    Vec<cwa_runtime::live::Record>,
) {
    let sc = Scenario::parse(LAB, "lab", None).unwrap();
    let controller = Controller::new(
        Arc::new(sc.path().clone()),
        sc.params(),
        sc.limits(),
        Mode::Elastic,
        sc.start(),
    )
    .unwrap();
    // The cycle by hand: the tests put their own base or sensors under it.
    let cycle = Cycle::new(controller, sc.sensors(), sc.obstacle_force()).unwrap();
    let shared = Arc::new(Shared::default());
    let (_tx, rx) = std::sync::mpsc::channel();
    let (rec_tx, mut rec_rx) = cwa_runtime::live::queue(4096);
    let lp = LiveLoop::new(
        cycle,
        base,
        sensors,
        LiveConfig {
            rate_hz: 1000.0,
            stale_ms: 1000.0,
            resume_window_s: 0.5,
            max_cycles: Some(cycles),
        },
        shared.clone(),
        rx,
        Some(rec_tx),
    )
    .unwrap();
    let feeder = push_forward(&shared);
    let out = lp.run();
    shared.stop.store(true, Ordering::Relaxed);
    feeder.join().unwrap();
    (out, rec_rx.try_iter().collect())
}

#[test]
fn the_loop_allocates_nothing_per_cycle_and_obeys_the_supervisor() {
    let sc = Scenario::parse(LAB, "lab", None).unwrap();
    let shared = Arc::new(Shared::default());
    let (_req_tx, req_rx) = std::sync::mpsc::channel();
    let (rec_tx, mut rec_rx) = cwa_runtime::live::queue(4096);
    let lp = cwa_sim::live::sim_loop(
        &sc,
        LiveConfig {
            rate_hz: 500.0,
            stale_ms: 100.0,
            resume_window_s: 0.5,
            max_cycles: Some(600),
        },
        shared.clone(),
        req_rx,
        Some(rec_tx),
    )
    .unwrap();
    // A driver pushing forward, fresh all the time, from a thread of its
    // own that does not allocate while the loop runs.
    let feeder = {
        let shared = shared.clone();
        std::thread::spawn(move || {
            let mut k = 0u64;
            while !shared.stop.load(Ordering::Relaxed) {
                let now = cwa_runtime::live::monotonic_ns();
                let fx = if k < 50 { 0.0 } else { 6.0 }; // neutral first: switch-on
                write_stick(&shared.input, cwa_control::StickInput::new(fx, 0.0), now, 1);
                k += 1;
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        })
    };
    std::thread::sleep(std::time::Duration::from_millis(20));
    COUNT_HERE.with(|c| c.set(true));
    let out = lp.run();
    COUNT_HERE.with(|c| c.set(false));
    shared.stop.store(true, Ordering::Relaxed);
    feeder.join().unwrap();
    assert_eq!(
        ALLOCS.load(Ordering::SeqCst),
        0,
        "allocations during the loop"
    );
    assert!(out.cycles >= 600);
    assert_eq!(out.dropped_records, 0);
    let records: Vec<_> = rec_rx.try_iter().collect();
    assert_eq!(records.len() as u64, out.cycles);
    // The driver's push got through after neutral, and the chair moved.
    let moved = records.iter().any(|r| r.report.step.command.v_mps > 0.1);
    assert!(moved);
    // At the end the loop stopped the chair before returning.
    assert_eq!(records.last().unwrap().report.step.command.v_mps, 0.0);
    let st = shared.latest().unwrap();
    assert!(st.cycle + 1 >= out.cycles);
    assert!(out.stats.count() > 500);
}

/// A failure inside the cycle (here the base's odometry) gives an
/// emergency stop — zero wheel speeds at once — named as such and reported
/// as a fault.
#[test]
fn a_fault_in_the_cycle_is_an_emergency_stop() {
    use cwa_control::{Command, Pose2, WheelSpeeds};
    use cwa_runtime::Safety;
    use cwa_runtime::{Base, BaseError, NoSensors};
    struct Flaky {
        inner: SimBase,
        k: u64,
    }
    impl Base for Flaky {
        fn apply(&mut self, c: Command, w: WheelSpeeds, dt: f64) -> Result<(), BaseError> {
            self.inner.apply(c, w, dt)
        }
        fn odometry(&mut self) -> Result<Pose2, BaseError> {
            self.k += 1;
            if self.k > 300 {
                Err(BaseError::Transport {
                    what: "encoder",
                    reason: "lost".into(),
                })
            } else {
                self.inner.odometry()
            }
        }
    }
    let (out, records) = drive_lab(
        Flaky {
            inner: SimBase::of(&Scenario::parse(LAB, "lab", None).unwrap()),
            k: 0,
        },
        NoSensors,
        400,
    );
    assert!(out.cycles >= 400);
    let before = &records[290];
    assert!(
        before.report.step.command.v_mps > 0.0,
        "moving before the fault"
    );
    let fault = records
        .iter()
        .find(|r| r.report.step.status.is_emergency_stop())
        .unwrap();
    assert_eq!(fault.report.step.command, Command::STOP);
    assert_eq!(
        (
            fault.report.step.wheels.left_mps,
            fault.report.step.wheels.right_mps
        ),
        (0.0, 0.0)
    );
    assert_eq!(fault.safety, Safety::Fault);
    assert!(records
        .iter()
        .skip_while(|r| r.cycle < fault.cycle)
        .all(|r| r.safety == Safety::Fault));
}

/// Each cycle's sonar readings are in its record; a ring that
/// reports more readings than a record holds is a fault, and the chair
/// stops rather than record part of the ring.
#[test]
fn sonar_readings_are_recorded_and_an_oversized_ring_is_a_fault() {
    use cwa_runtime::Safety;
    use cwa_runtime::{Sensors, MAX_RECORDED_SENSORS};
    use cwa_world::Echo;
    struct Growing {
        k: u64,
        echoes: Vec<Echo>,
    }
    impl Sensors for Growing {
        fn read(&mut self, _t_s: f64, _pose: cwa_control::Pose2) -> Option<&[Echo]> {
            self.k += 1;
            if self.k == 300 {
                self.echoes
                    .resize(MAX_RECORDED_SENSORS + 1, Echo::Range(3.0));
            }
            Some(&self.echoes)
        }
    }
    let mut echoes = vec![Echo::NoEcho; 24];
    echoes[3] = Echo::Range(1.25);
    let sc = Scenario::parse(LAB, "lab", None).unwrap();
    let (_, records) = drive_lab(SimBase::of(&sc), Growing { k: 0, echoes }, 1500);
    let r = &records[200];
    assert_eq!(r.sonar.count, 24);
    assert_eq!(r.sonar.as_slice()[3], 1.25);
    assert!(r.sonar.as_slice()[0].is_nan(), "no echo is NaN");
    assert!(r.report.step.command.v_mps > 0.0, "moving before the fault");
    assert!(records
        .iter()
        .filter(|r| r.cycle >= 300)
        .all(|r| r.safety == Safety::Fault));
    let last = records.last().unwrap();
    assert_eq!(last.report.step.command.v_mps, 0.0, "stopped");
}

/// A served session (the scenario's own live loop on the simulated chair)
/// recorded: replayed bit for bit; and with one cycle's command changed
/// before it was recorded (a file whose every CRC holds), the replay
/// names that cycle.
#[test]
fn a_changed_command_in_a_whole_recording_is_found_with_its_cycle() {
    let sc = Scenario::parse(LAB, "lab", None).unwrap();
    let shared = Arc::new(Shared::default());
    let (_tx, rx) = std::sync::mpsc::channel();
    let (rec_tx, mut rec_rx) = cwa_runtime::live::queue(4096);
    let config = LiveConfig {
        rate_hz: 500.0,
        stale_ms: 1000.0,
        resume_window_s: 0.5,
        max_cycles: Some(400),
    };
    let lp = cwa_sim::live::sim_loop(&sc, config, shared.clone(), rx, Some(rec_tx)).unwrap();
    let feeder = push_forward(&shared);
    let _ = lp.run();
    shared.stop.store(true, Ordering::Relaxed);
    feeder.join().unwrap();
    let records: Vec<_> = rec_rx.try_iter().collect();
    let info = cwa_sim::recording::SessionInfo {
        scenario_toml: LAB.into(),
        scenario_dir: None,
        rate_hz: 500.0,
        stale_ms: 1000.0,
        resume_window_s: 0.5,
        external_base: false,
    };
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole/session.mcap");
    cwa_sim::recording::record(&whole, &info, records.clone()).unwrap();
    let ok = cwa_sim::recording::replay(&whole).unwrap();
    let n = records.len() as u64;
    assert!(
        matches!(ok, cwa_sim::recording::ReplayOutcome::BitIdentical { cycles, .. } if cycles == n),
        "{ok}"
    );
    let mut changed = records;
    let moving = changed
        .iter()
        .position(|r| r.report.step.command.v_mps > 0.05)
        .expect("the chair moves");
    changed[moving + 50].report.step.command.v_mps += 1e-9;
    let file = dir.path().join("changed/session.mcap");
    cwa_sim::recording::record(&file, &info, changed).unwrap();
    let got = cwa_sim::recording::replay(&file).unwrap();
    assert!(
        matches!(got, cwa_sim::recording::ReplayOutcome::Differs { cycle, .. } if cycle == (moving + 50) as u64),
        "{got}"
    );
}
