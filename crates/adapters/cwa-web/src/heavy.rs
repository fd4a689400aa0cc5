//! Heavy requests (a path's preview, a walk-through's fit, the path
//! files) run off the async threads, each on a thread of its own at a
//! lower priority (niceness 10), at most one at a time per client (per IP
//! address) and at most [`MAX_JOBS`] in all: a client looping them cannot
//! hold the threads that carry the state stream and the page's link, nor
//! take the cores from the driver's frames. A job's place is given back
//! when the job ends, not when its client stops waiting: a client that
//! hangs up mid-request and asks again is refused until its job is done.

use crate::error;
use axum::http::StatusCode;
use axum::response::Response;
use std::collections::HashSet;
use std::net::IpAddr;
use std::sync::{Arc, Mutex};

/// The niceness of the threads that run heavy jobs (0 is normal, 19 the
/// lowest share of the cores).
pub const HEAVY_NICE: i32 = 10;

/// Heavy jobs at most at a time, whoever asks.
pub const MAX_JOBS: usize = 2;

/// The clients with a heavy job running.
#[derive(Debug, Default)]
pub struct HeavyJobs {
    running: Mutex<HashSet<IpAddr>>,
}

/// A running job's place, given back when the job's thread drops it.
struct Running(Arc<HeavyJobs>, IpAddr);

impl Drop for Running {
    fn drop(&mut self) {
        if let Ok(mut r) = self.0.running.lock() {
            r.remove(&self.1);
        }
    }
}

fn busy() -> Response {
    error(
        StatusCode::TOO_MANY_REQUESTS,
        "one heavy request at a time: wait for the last one's answer",
        None,
    )
}

impl HeavyJobs {
    /// Runs `job` on a thread of its own for the client at `ip`; refused
    /// with 429 while that client has another job running, or while
    /// [`MAX_JOBS`] run.
    pub async fn run<T: Send + 'static>(
        self: &Arc<Self>,
        ip: IpAddr,
        job: impl FnOnce() -> Result<T, Response> + Send + 'static,
    ) -> Result<T, Response> {
        let place = {
            let Ok(mut r) = self.running.lock() else {
                return Err(error(StatusCode::INTERNAL_SERVER_ERROR, "busy", None));
            };
            if r.len() >= MAX_JOBS || !r.insert(ip) {
                return Err(busy());
            }
            Running(self.clone(), ip)
        };
        let (tx, rx) = tokio::sync::oneshot::channel();
        let spawned = std::thread::Builder::new()
            .name("cwa-heavy".into())
            .spawn(move || {
                // Raising one's niceness needs no privilege; a failure only
                // leaves the job at normal priority.
                let _ = cwa_net::limits::set_thread_nice(HEAVY_NICE);
                let result = job();
                // The place first, then the answer: a client that asks
                // again as soon as it is answered finds its place free.
                drop(place);
                let _ = tx.send(result);
            });
        if spawned.is_err() {
            return Err(error(
                StatusCode::SERVICE_UNAVAILABLE,
                "no thread for the request's work",
                None,
            ));
        }
        rx.await.unwrap_or_else(|_| {
            Err(error(
                StatusCode::INTERNAL_SERVER_ERROR,
                "the request's work failed",
                None,
            ))
        })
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
        let jobs = Arc::new(HeavyJobs::default());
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
        while jobs.busy(ip) {
            tokio::task::yield_now().await;
        }
        assert_eq!(jobs.run(ip, || Ok(4)).await.unwrap(), 4);
    }

    #[tokio::test(flavor = "current_thread")]
    async fn a_client_that_hangs_up_keeps_its_place_until_the_job_ends() {
        let jobs = Arc::new(HeavyJobs::default());
        let ip: IpAddr = [127, 0, 0, 1].into();
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        // The request is dropped (the client hung up) while its job runs.
        let j = jobs.clone();
        let req = tokio::spawn(async move {
            j.run(ip, move || {
                let _ = rx.recv();
                Ok(())
            })
            .await
        });
        while !jobs.busy(ip) {
            tokio::task::yield_now().await;
        }
        req.abort();
        let _ = req.await;
        assert!(jobs.busy(ip), "the job still runs, and holds its place");
        assert_eq!(
            jobs.run(ip, || Ok(())).await.unwrap_err().status(),
            StatusCode::TOO_MANY_REQUESTS
        );
        // Two in all: a third client waits too.
        let (tx2, rx2) = std::sync::mpsc::channel::<()>();
        let j = jobs.clone();
        let other = tokio::spawn(async move {
            j.run([10, 0, 0, 2].into(), move || {
                let _ = rx2.recv();
                Ok(())
            })
            .await
        });
        while !jobs.busy([10, 0, 0, 2].into()) {
            tokio::task::yield_now().await;
        }
        assert_eq!(
            jobs.run([10, 0, 0, 3].into(), || Ok(()))
                .await
                .unwrap_err()
                .status(),
            StatusCode::TOO_MANY_REQUESTS
        );
        tx.send(()).unwrap();
        tx2.send(()).unwrap();
        let _ = other.await;
    }
}
