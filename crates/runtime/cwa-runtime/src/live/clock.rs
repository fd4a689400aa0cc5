//! The loop's clock and its thread: the monotonic clock, absolute-deadline
//! sleeps, the ticker both the live loop and its bare floor run on,
//! real-time priority and core pinning.

use super::stats::PeriodStats;
use std::sync::atomic::{AtomicBool, Ordering};

/// Nanoseconds on the monotonic clock.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until the absolute monotonic time `deadline_ns`.
fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    // EINTR just wakes early, and the loop goes round again to the same
    // deadline.
    loop {
        // SAFETY: a plain system call on values we own.
        let r = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if r != libc::EINTR {
            break;
        }
    }
}

/// Absolute deadlines `start + k·T` on the monotonic clock, and the period
/// each wake-up ends: the one timing that the live loop and its floor
/// [`bare_loop`] share.
///
/// `start` is the next whole multiple of `T` on the monotonic clock, so
/// that two loops at one rate share their deadlines: side by side on one
/// core they then meet the same disturbances (a stalled virtual CPU wakes
/// both at once), and the one of higher priority runs first.
pub(crate) struct Ticker {
    start_ns: u64,
    period_ns: u64,
    last_ns: u64,
}

impl Ticker {
    pub(crate) fn new(rate_hz: f64) -> Self {
        let now_ns = monotonic_ns();
        let period_ns = ((1e9 / rate_hz) as u64).max(1);
        Self {
            start_ns: now_ns.div_ceil(period_ns) * period_ns,
            period_ns,
            last_ns: now_ns,
        }
    }

    /// Sleeps until deadline `k`; returns the time of waking (ns), the
    /// period since the last wake-up (µs), and whether deadline `k` was
    /// missed by more than a period (an overrun).
    pub(crate) fn wait(&mut self, k: u64) -> (u64, f64, bool) {
        let deadline = self.start_ns + k * self.period_ns;
        sleep_until(deadline);
        let now = monotonic_ns();
        let period_us = (now - self.last_ns) as f64 / 1e3;
        self.last_ns = now;
        (now, period_us, now > deadline + self.period_ns)
    }
}

/// The floor a loop's timing is measured against: the same clock, the
/// same absolute-deadline sleep and the same statistics as the live loop,
/// and no work, for `cycles` periods at `rate_hz` (`stop` ends it early).
/// The caller chooses the thread's priority.
pub fn bare_loop(rate_hz: f64, cycles: u64, stop: &AtomicBool) -> PeriodStats {
    let mut stats = PeriodStats::default();
    if !(rate_hz.is_finite() && (1.0..=1000.0).contains(&rate_hz)) {
        return stats;
    }
    let mut ticker = Ticker::new(rate_hz);
    for k in 0..=cycles {
        let (_, period_us, overrun) = ticker.wait(k);
        if k > 0 {
            stats.record(period_us, overrun);
        }
        if stop.load(Ordering::Relaxed) {
            break;
        }
    }
    stats
}

/// Asks for real-time priority (SCHED_FIFO) for the calling thread;
/// returns the reason when the process may not have it.
pub fn try_realtime(priority: i32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: sets the scheduling policy of this thread (pid 0).
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// Locks the process's memory, present and future, in RAM
/// (`mlockall(MCL_CURRENT | MCL_FUTURE)`), so that the loop never waits
/// for a page: its stack, its code, the slots and the queues. Returns the
/// reason when it cannot: only where the lock cannot run out (root, or an
/// unlimited `RLIMIT_MEMLOCK`) is it asked for, since with a finite limit a
/// later allocation beyond it would fail.
pub fn lock_memory() -> Result<(), String> {
    // SAFETY: getrlimit writes into the struct we own.
    let unlimited = unsafe {
        let mut lim: libc::rlimit = std::mem::zeroed();
        libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut lim) == 0 && lim.rlim_cur == libc::RLIM_INFINITY
    };
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc::geteuid() } == 0;
    if !(root || unlimited) {
        return Err("RLIMIT_MEMLOCK is finite (`ulimit -l unlimited`, or run as root)".into());
    }
    // SAFETY: a plain system call on this process.
    let r = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// Keeps the calling thread on CPU `cpu` (for a loop on an isolated core,
/// and for side-by-side benchmarks that must see the same core's
/// disturbances); returns the reason when it cannot.
pub fn pin_to_cpu(cpu: usize) -> Result<(), String> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(format!("CPU {cpu} is beyond the set size"));
    }
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes inside
    // it (checked above); sched_setaffinity reads it for this thread.
    let r = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_tickers_at_one_rate_share_their_deadlines() {
        let a = Ticker::new(100.0);
        // Started 3.3 ms later, off the period's phase.
        std::thread::sleep(std::time::Duration::from_micros(3_300));
        let b = Ticker::new(100.0);
        assert_eq!(a.period_ns, 10_000_000);
        assert_eq!(a.start_ns % a.period_ns, 0, "on a whole period");
        assert_eq!(b.start_ns % b.period_ns, 0, "on a whole period");
        assert!(a.start_ns >= a.last_ns && a.start_ns - a.last_ns < a.period_ns);
        assert!(b.start_ns >= a.start_ns);
    }

    #[test]
    fn a_loop_at_1_khz_never_wakes_before_its_deadline() {
        let mut t = Ticker::new(1000.0);
        let start = t.start_ns;
        for k in 0..20 {
            let (now, _, _) = t.wait(k);
            assert!(now >= start + k * t.period_ns, "woke before deadline {k}");
        }
    }
}
