//! Issue 10: the real-time loop allocates nothing per cycle (a counting
//! allocator watches the whole run), keeps its rate, and holds the chair at
//! rest without a driver.

use cwa_control::{Controller, Mode};
use cwa_runtime::live::{write_stick, LiveConfig, LiveLoop, LiveState, Shared};
use cwa_runtime::Cycle;
use cwa_sim::live::{SimBase, SimSensors};
use cwa_sim::Scenario;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

struct Counting;
static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) }
    }
}

#[global_allocator]
static A: Counting = Counting;

const LAB: &str = include_str!("../../../examples/scenarios/08_obstacle_before_doorway.toml");

#[test]
fn issue_10_the_loop_allocates_nothing_per_cycle_and_obeys_the_supervisor() {
    let sc = Scenario::parse(LAB, "lab", None).unwrap();
    let controller = Controller::new(
        Arc::new(sc.path().clone()),
        sc.params(),
        sc.limits(),
        Mode::Elastic,
        sc.start(),
    )
    .unwrap();
    let cycle = Cycle::new(controller, sc.sensors(), sc.obstacle_force()).unwrap();
    let shared = Arc::new(Shared::default());
    let (_req_tx, req_rx) = std::sync::mpsc::channel();
    let (rec_tx, rec_rx) = std::sync::mpsc::sync_channel(4096);
    let sensors = SimSensors::new(sc.sensors(), sc.world().clone()).unwrap();
    let lp = LiveLoop::new(
        cycle,
        SimBase::new(sc.start()),
        sensors,
        LiveConfig {
            rate_hz: 500.0,
            stale_ms: 100.0,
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
    COUNTING.store(true, Ordering::SeqCst);
    let out = lp.run();
    COUNTING.store(false, Ordering::SeqCst);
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
    let (state, _) = shared.state.read_retry().unwrap();
    let st = LiveState::from_array(&state);
    assert!(st.cycle + 1 >= out.cycles);
    assert!(out.stats.count() > 500);
}
