//! The machine's own pauses, measured beside a test: a thread on each CPU
//! that sleeps 2 ms at a time and notes every wake-up later than [`PAUSE`].
//!
//! A virtual machine whose host caps its CPU time (CFS bandwidth on the
//! host, a 100 ms period) or shares its cores with other guests has its
//! vCPUs stopped for up to 100 ms once both cores have been busy for their
//! share: the control loop, its driver and the watcher on that CPU stand
//! still. After such a pause the driver's
//! last frame is older than the 100 ms staleness limit and the chair rightly
//! stops (`stale`). Measured on the 2-core CI machine: none with one core
//! busy, 4 to 8 pauses of about 100 ms in 8 s with both busy, even for a
//! SCHED_FIFO sleeper beside two niceness-19 spinners. A test that asserts
//! "never stale" on a loaded machine therefore counts only the stale
//! replies this watcher does not explain.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A wake-up this much later than asked for is a pause.
pub const PAUSE: Duration = Duration::from_millis(30);

/// How long after a pause ends the chair may still say `stale`: the loop's
/// next cycle finds the old frame, and the frames must flow again (two
/// fresh ones) before it drives on.
pub const AFTER: Duration = Duration::from_millis(250);

/// The watcher; stops when dropped.
pub struct Pauses {
    seen: Arc<Mutex<Vec<(Instant, Instant)>>>,
    stop: Arc<AtomicBool>,
}

impl Pauses {
    /// Starts watching: one sleeper on each CPU (a host may take one vCPU
    /// away while the other runs on).
    pub fn watch() -> Self {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let cpus = std::thread::available_parallelism().map_or(2, |n| n.get());
        for cpu in 0..cpus {
            let (s, st) = (seen.clone(), stop.clone());
            std::thread::spawn(move || {
                let _ = cwa_runtime::live::pin_to_cpu(cpu);
                let tick = Duration::from_millis(2);
                let mut before = Instant::now();
                while !st.load(Ordering::Relaxed) {
                    std::thread::sleep(tick);
                    let now = Instant::now();
                    if now - before > tick + PAUSE {
                        s.lock().unwrap().push((before, now));
                    }
                    before = now;
                }
            });
        }
        Self { seen, stop }
    }

    /// The pauses so far: (start, end).
    pub fn seen(&self) -> Vec<(Instant, Instant)> {
        self.seen.lock().unwrap().clone()
    }

    /// Whether a reply received at `at` may be stale because of a pause
    /// of the machine: one that ended at most [`AFTER`] before it (or is
    /// still going on: the watcher notes a pause when it ends, so `at` is
    /// checked again a little later).
    pub fn explain(&self, at: Instant) -> bool {
        std::thread::sleep(PAUSE);
        self.seen()
            .iter()
            .any(|&(start, end)| start <= at && at <= end + AFTER)
    }

    /// One line for the test's output.
    pub fn summary(&self) -> String {
        let p = self.seen();
        let longest = p
            .iter()
            .map(|(s, e)| (*e - *s).as_secs_f64() * 1e3)
            .fold(0.0, f64::max);
        format!(
            "{} pauses of the machine (the longest {longest:.0} ms)",
            p.len()
        )
    }
}

impl Drop for Pauses {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

#[test]
fn a_pause_explains_only_the_replies_just_after_it() {
    let p = Pauses::watch();
    let t0 = Instant::now();
    p.seen
        .lock()
        .unwrap()
        .push((t0, t0 + Duration::from_millis(100)));
    assert!(p.explain(t0 + Duration::from_millis(50)));
    assert!(p.explain(t0 + Duration::from_millis(300)));
    assert!(!p.explain(t0 + Duration::from_millis(400)));
    assert!(!p.explain(t0 - Duration::from_millis(1)));
}
