//! Heavy requests (a path's preview, a walk-through's fit, the path
//! files) run off the async threads, on tokio's blocking pool, at a lower
//! priority (niceness 10) and at most one at a time per client (per IP
//! address): a client looping them cannot hold the threads that carry the
//! state stream and the page's link, nor take the cores from the driver's
//! frames.

use crate::error;
use axum::http::StatusCode;
use axum::response::Response;
use std::collections::HashSet;
use std::net::IpAddr;
use std::sync::Mutex;

/// The niceness of the threads that run heavy jobs (0 is normal, 19 the
/// lowest share of the cores).
pub const HEAVY_NICE: i32 = 10;

/// The clients with a heavy job running.
#[derive(Debug, Default)]
pub struct HeavyJobs {
    running: Mutex<HashSet<IpAddr>>,
}

struct Running<'a>(&'a HeavyJobs, IpAddr);

impl Drop for Running<'_> {
    fn drop(&mut self) {
        if let Ok(mut r) = self.0.running.lock() {
            r.remove(&self.1);
        }
    }
}

impl HeavyJobs {
    /// Runs `job` on the blocking pool for the client at `ip`; refused
    /// with 429 while that client has another job running.
    pub async fn run<T: Send + 'static>(
        &self,
        ip: IpAddr,
        job: impl FnOnce() -> Result<T, Response> + Send + 'static,
    ) -> Result<T, Response> {
        let _running = {
            let Ok(mut r) = self.running.lock() else {
                return Err(error(StatusCode::INTERNAL_SERVER_ERROR, "busy", None));
            };
            if !r.insert(ip) {
                return Err(error(
                    StatusCode::TOO_MANY_REQUESTS,
                    "one heavy request at a time: wait for the last one's answer",
                    None,
                ));
            }
            Running(self, ip)
        };
        let niced = move || {
            // Raising one's niceness needs no privilege; a failure only
            // leaves the job at normal priority.
            let _ = cwa_net::limits::set_thread_nice(HEAVY_NICE);
            job()
        };
        match tokio::task::spawn_blocking(niced).await {
            Ok(r) => r,
            Err(_) => Err(error(
                StatusCode::INTERNAL_SERVER_ERROR,
                "the request's work failed",
                None,
            )),
        }
    }

    /// Whether the client at `ip` has a job running.
    pub fn busy(&self, ip: IpAddr) -> bool {
        self.running.lock().map(|r| r.contains(&ip)).unwrap_or(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(flavor = "current_thread")]
    async fn a_second_job_of_one_client_waits_its_turn() {
        let jobs = std::sync::Arc::new(HeavyJobs::default());
        let ip: IpAddr = [127, 0, 0, 1].into();
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let j = jobs.clone();
        let first = tokio::spawn(async move {
            j.run(ip, move || {
                let _ = rx.recv();
                Ok(1)
            })
            .await
        });
        while !jobs.busy(ip) {
            tokio::task::yield_now().await;
        }
        let second = jobs.run(ip, || Ok(2)).await;
        assert_eq!(second.unwrap_err().status(), StatusCode::TOO_MANY_REQUESTS);
        // Another client is not held up.
        assert_eq!(jobs.run([10, 0, 0, 2].into(), || Ok(3)).await.unwrap(), 3);
        tx.send(()).unwrap();
        assert_eq!(first.await.unwrap().unwrap(), 1);
        assert!(!jobs.busy(ip));
        assert_eq!(jobs.run(ip, || Ok(4)).await.unwrap(), 4);
    }
}
