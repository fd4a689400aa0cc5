//! A served session as a test talks to it: `cwa serve` in a test's own
//! folder, and the run's token carried for it (its state, an authorised
//! request, the bearer header, the server's own origin), a wait for a
//! state, and the check that the chair did not move.

use super::{authed, serve_with, state, Reply, Scratch, Served};
use serde_json::Value;
use std::time::{Duration, Instant};

/// `cwa serve` for `seconds` with `extra` flags, in a new folder
/// `cwa-MODULE-NAME-…` (see [`Scratch`]): the server and its folder.
pub fn serve_in(module: &str, name: &str, seconds: f64, extra: &[&str]) -> (Served, Scratch) {
    let dir = Scratch::new(module, name);
    (serve_with(&dir, seconds, extra), dir)
}

impl Served {
    /// `GET /state` with the run's token, as JSON.
    pub fn state(&self) -> Value {
        state(&self.http, &self.token)
    }

    /// A request with the run's token (see [`authed`]).
    pub fn authed(&self, method: &str, path: &str, body: Option<&str>) -> Reply {
        authed(&self.http, &self.token, method, path, body)
    }

    /// The run's `Authorization` header's value, `Bearer TOKEN`.
    pub fn bearer(&self) -> String {
        format!("Bearer {}", self.token)
    }

    /// This server's own origin, `http://HOST:PORT`.
    pub fn origin(&self) -> String {
        format!("http://{}", self.http)
    }

    /// The first `/state` (polled every 10 ms) for which `pred` holds;
    /// fails naming `what` when none does within `secs` seconds.
    pub fn wait_state(&self, secs: f64, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
        let t = Instant::now();
        loop {
            let s = self.state();
            if pred(&s) {
                return s;
            }
            assert!(
                t.elapsed().as_secs_f64() < secs,
                "{what}: not within {secs} s: {s}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// The chair stands where it stood in `before`, nobody drives it, and
    /// it is at rest.
    pub fn assert_unmoved(&self, before: &Value) {
        let now = self.state();
        assert_eq!(
            super::pose(&now),
            super::pose(before),
            "the chair moved: {now}"
        );
        assert_eq!(now["v_mps"], 0.0, "{now}");
        assert!(now["client"].is_null(), "somebody drives: {now}");
    }
}
