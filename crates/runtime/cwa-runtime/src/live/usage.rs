//! What the loop's thread asked of the kernel while it ran: page faults
//! and context switches, from `getrusage(RUSAGE_THREAD)`.
//!
//! A loop that allocates nothing, touches no new page and waits on
//! nothing but its clock switches out once a period (its sleep), never
//! faults, and is never preempted at real-time priority. Any excess names
//! what it waited on: a page fault (memory not locked), a voluntary
//! switch beyond the sleeps (a lock, a futex, a blocking call), or an
//! involuntary one (a thread above it, or no real-time priority).

/// Counters of the calling thread, or their change over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ThreadUsage {
    /// Minor page faults (a page mapped without I/O).
    pub minor_faults: u64,
    /// Major page faults (a page read from disk).
    pub major_faults: u64,
    /// Voluntary context switches (the thread slept or blocked).
    pub voluntary_switches: u64,
    /// Involuntary context switches (the thread was preempted).
    pub involuntary_switches: u64,
}

impl ThreadUsage {
    /// The calling thread's counters now (all 0 where the system cannot
    /// say).
    pub fn now() -> Self {
        // SAFETY: a zeroed rusage is a valid value for getrusage to fill.
        let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
        // SAFETY: getrusage writes into the struct we own.
        let r = unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut ru) };
        if r != 0 {
            return Self::default();
        }
        let n = |v: libc::c_long| u64::try_from(v).unwrap_or(0);
        Self {
            minor_faults: n(ru.ru_minflt),
            major_faults: n(ru.ru_majflt),
            voluntary_switches: n(ru.ru_nvcsw),
            involuntary_switches: n(ru.ru_nivcsw),
        }
    }

    /// The counts from `earlier` to `self`.
    pub fn since(&self, earlier: &Self) -> Self {
        Self {
            minor_faults: self.minor_faults.saturating_sub(earlier.minor_faults),
            major_faults: self.major_faults.saturating_sub(earlier.major_faults),
            voluntary_switches: self
                .voluntary_switches
                .saturating_sub(earlier.voluntary_switches),
            involuntary_switches: self
                .involuntary_switches
                .saturating_sub(earlier.involuntary_switches),
        }
    }

    /// Page faults of either kind.
    pub fn faults(&self) -> u64 {
        self.minor_faults + self.major_faults
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_fresh_memory_is_counted_as_faults_of_this_thread() {
        let before = ThreadUsage::now();
        // 4 MiB of fresh pages, written so that each is mapped.
        let mut v = vec![0u8; 4 << 20];
        for i in (0..v.len()).step_by(4096) {
            v[i] = 1;
        }
        std::hint::black_box(&v);
        let d = ThreadUsage::now().since(&before);
        assert!(d.faults() >= 100, "faults counted: {d:?}");
    }

    #[test]
    fn each_sleep_is_a_voluntary_switch() {
        let before = ThreadUsage::now();
        for _ in 0..5 {
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        let d = ThreadUsage::now().since(&before);
        assert!(d.voluntary_switches >= 5, "switches counted: {d:?}");
    }
}
