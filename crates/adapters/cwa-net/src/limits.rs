//! The process's and the sockets' limits: open files raised to the hard
//! limit, accept errors backed off (no spin when descriptors run out), TCP
//! keepalive so that a peer gone without a word (cable or Wi-Fi lost) is
//! found.

use std::time::Duration;

/// Raises the soft limit of open files to the hard one; returns the limit
/// now in force, or the reason it could not be read or raised.
pub fn raise_nofile_limit() -> Result<u64, String> {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes into the struct we own.
    if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut r) } != 0 {
        return Err(std::io::Error::last_os_error().to_string());
    }
    if r.rlim_cur < r.rlim_max {
        let want = libc::rlimit {
            rlim_cur: r.rlim_max,
            rlim_max: r.rlim_max,
        };
        // SAFETY: setrlimit reads the struct we own.
        if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &want) } != 0 {
            return Err(std::io::Error::last_os_error().to_string());
        }
        r.rlim_cur = r.rlim_max;
    }
    Ok(r.rlim_cur)
}

/// Sets the calling thread's niceness (−20 the highest share of the
/// cores, 19 the lowest); a lower one needs the privilege to raise
/// priority (root or `CAP_SYS_NICE`). Returns the reason it could not.
pub fn set_thread_nice(nice: i32) -> Result<(), String> {
    // SAFETY: gettid has no preconditions; setpriority with
    // PRIO_PROCESS and a thread id changes only that thread (Linux).
    let r = unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, nice)
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// The wait after a failed `accept`: 5 ms, doubling to 1 s, back to 5 ms
/// after a success.
#[derive(Debug, Clone, Copy)]
pub struct AcceptBackoff {
    next: Duration,
}

impl Default for AcceptBackoff {
    fn default() -> Self {
        Self { next: Self::FIRST }
    }
}

impl AcceptBackoff {
    const FIRST: Duration = Duration::from_millis(5);
    const MOST: Duration = Duration::from_secs(1);

    /// The wait before the next try, after a failure.
    pub fn failed(&mut self) -> Duration {
        let d = self.next;
        self.next = (self.next * 2).min(Self::MOST);
        d
    }

    /// An accept succeeded.
    pub fn succeeded(&mut self) {
        self.next = Self::FIRST;
    }
}

/// Turns on TCP keepalive on `stream`: the first probe after 1 s idle,
/// then every 1 s, the connection dropped after 3 unanswered (a peer gone
/// without a word is found in about 4 s), and `TCP_NODELAY`.
pub fn tune_stream(stream: &tokio::net::TcpStream) -> std::io::Result<()> {
    stream.set_nodelay(true)?;
    let ka = socket2::TcpKeepalive::new()
        .with_time(Duration::from_secs(1))
        .with_interval(Duration::from_secs(1))
        .with_retries(3);
    let s = socket2::SockRef::from(stream);
    s.set_tcp_keepalive(&ka)?;
    // Unacknowledged data for more than 4 s ends the connection too.
    s.set_tcp_user_timeout(Some(Duration::from_secs(4)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_to_a_second_and_resets() {
        let mut b = AcceptBackoff::default();
        let waits: Vec<u128> = (0..10).map(|_| b.failed().as_millis()).collect();
        assert_eq!(waits, [5, 10, 20, 40, 80, 160, 320, 640, 1000, 1000]);
        b.succeeded();
        assert_eq!(b.failed().as_millis(), 5);
    }

    #[test]
    fn the_open_files_limit_is_raised_to_the_hard_one() {
        let n = raise_nofile_limit().unwrap();
        let mut r = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: as above.
        assert_eq!(unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut r) }, 0);
        assert_eq!(n, r.rlim_max);
        assert_eq!(r.rlim_cur, r.rlim_max);
    }
}
