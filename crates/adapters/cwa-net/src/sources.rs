//! Per-source limits on TLS handshakes: at most a few in progress from one
//! address at a time, and a token bucket of handshakes a second per
//! address, so that strangers share a bounded slice of the handshake
//! thread and a joystick reconnecting from its own address still gets a
//! place at once.
//!
//! Time is given by the caller (seconds on any monotonic clock), so the
//! rules are tested without waiting.

use std::collections::HashMap;
use std::net::IpAddr;
use std::sync::{Arc, Mutex};

/// The limits of one source address.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceRules {
    /// Handshakes in progress from one address at most.
    pub in_progress_max: usize,
    /// Handshakes a second one address may start, on average.
    pub rate_per_s: f64,
    /// Handshakes one address may start at once after a quiet while (the
    /// bucket's depth, at least 1).
    pub burst: f64,
    /// Addresses remembered at most; past it, the full buckets of the
    /// addresses with nothing in progress are forgotten.
    pub sources_max: usize,
}

impl Default for SourceRules {
    /// 4 in progress, 8 a second, bursts of 8, 4096 addresses: a joystick
    /// reconnecting after a lost link needs one handshake, a flood from one
    /// address gets 8 a second.
    fn default() -> Self {
        Self {
            in_progress_max: 4,
            rate_per_s: 8.0,
            burst: 8.0,
            sources_max: 4096,
        }
    }
}

/// Why a source may not start a handshake now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// As many handshakes from it are in progress as allowed.
    InProgress,
    /// Its bucket is empty: it started too many a second.
    Rate,
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    in_progress: usize,
    tokens: f64,
    at_s: f64,
}

/// The sources' state (shared by the accept loop and the handshakes it
/// starts).
#[derive(Debug)]
pub struct Sources {
    rules: SourceRules,
    inner: Mutex<HashMap<IpAddr, Entry>>,
}

/// A handshake in progress from one source; the place is given back when
/// it is dropped.
#[derive(Debug)]
pub struct InProgress {
    sources: Arc<Sources>,
    ip: IpAddr,
}

impl Drop for InProgress {
    fn drop(&mut self) {
        if let Ok(mut g) = self.sources.inner.lock() {
            if let Some(e) = g.get_mut(&self.ip) {
                e.in_progress = e.in_progress.saturating_sub(1);
            }
        }
    }
}

impl Sources {
    /// The sources under `rules`.
    pub fn new(rules: SourceRules) -> Arc<Self> {
        Arc::new(Self {
            rules,
            inner: Mutex::new(HashMap::new()),
        })
    }

    /// A handshake from `ip` at `now_s` (seconds, monotonic): its place,
    /// or why not (nothing is taken then).
    pub fn start(self: &Arc<Self>, ip: IpAddr, now_s: f64) -> Result<InProgress, Refusal> {
        let r = self.rules;
        let burst = r.burst.max(1.0);
        let Ok(mut g) = self.inner.lock() else {
            return Err(Refusal::InProgress);
        };
        if g.len() >= r.sources_max.max(1) && !g.contains_key(&ip) {
            forget_idle(&mut g, r, now_s);
        }
        let e = g.entry(ip).or_insert(Entry {
            in_progress: 0,
            tokens: burst,
            at_s: now_s,
        });
        let dt_s = (now_s - e.at_s).max(0.0);
        e.tokens = (e.tokens + dt_s * r.rate_per_s.max(0.0)).min(burst);
        e.at_s = e.at_s.max(now_s);
        if e.in_progress >= r.in_progress_max.max(1) {
            return Err(Refusal::InProgress);
        }
        if e.tokens < 1.0 {
            return Err(Refusal::Rate);
        }
        e.tokens -= 1.0;
        e.in_progress += 1;
        Ok(InProgress {
            sources: self.clone(),
            ip,
        })
    }

    /// Addresses remembered now.
    pub fn remembered(&self) -> usize {
        self.inner.lock().map_or(0, |g| g.len())
    }
}

/// Forgets the addresses with nothing in progress whose buckets have
/// refilled by `now_s` (they would start afresh anyway); if none has,
/// every address with nothing in progress.
fn forget_idle(g: &mut HashMap<IpAddr, Entry>, r: SourceRules, now_s: f64) {
    let burst = r.burst.max(1.0);
    let full = |e: &Entry| e.tokens + (now_s - e.at_s).max(0.0) * r.rate_per_s >= burst;
    let before = g.len();
    g.retain(|_, e| e.in_progress > 0 || !full(e));
    if g.len() == before {
        g.retain(|_, e| e.in_progress > 0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ip(last: u8) -> IpAddr {
        IpAddr::from([192, 168, 1, last])
    }

    fn rules() -> SourceRules {
        SourceRules {
            in_progress_max: 2,
            rate_per_s: 4.0,
            burst: 3.0,
            sources_max: 3,
        }
    }

    #[test]
    fn in_progress_is_capped_per_source_and_given_back() {
        let s = Sources::new(SourceRules {
            burst: 100.0,
            ..rules()
        });
        let a = s.start(ip(1), 0.0).unwrap();
        let _b = s.start(ip(1), 0.0).unwrap();
        assert_eq!(s.start(ip(1), 0.0).unwrap_err(), Refusal::InProgress);
        // Another source is not held back by the first.
        let _c = s.start(ip(2), 0.0).unwrap();
        drop(a);
        assert!(s.start(ip(1), 0.0).is_ok());
    }

    #[test]
    fn the_bucket_allows_its_burst_then_its_rate() {
        let s = Sources::new(SourceRules {
            in_progress_max: 100,
            ..rules()
        });
        // A burst of 3 at t = 0, then nothing until a token has refilled
        // (1 / 4 s later; 0.3 s here).
        let mut held = Vec::new();
        for _ in 0..3 {
            held.push(s.start(ip(1), 0.0).unwrap());
        }
        assert_eq!(s.start(ip(1), 0.0).unwrap_err(), Refusal::Rate);
        assert_eq!(s.start(ip(1), 0.2).unwrap_err(), Refusal::Rate);
        assert!(s.start(ip(1), 0.3).is_ok());
        // Over 10 s of tries every 10 ms, the rate allows 4 a second.
        let mut started = 0;
        for i in 1..=1000 {
            if s.start(ip(1), 0.3 + f64::from(i) * 0.01).is_ok() {
                started += 1;
            }
        }
        assert!((39..=41).contains(&started), "{started}");
        // A quiet while refills the bucket to its depth, not beyond.
        let burst: usize = (0..10).filter(|_| s.start(ip(1), 100.0).is_ok()).count();
        assert_eq!(burst, 3);
    }

    #[test]
    fn a_clock_going_back_adds_nothing() {
        let s = Sources::new(SourceRules {
            in_progress_max: 100,
            ..rules()
        });
        let _h: Vec<_> = (0..3).map(|_| s.start(ip(1), 10.0).unwrap()).collect();
        assert_eq!(s.start(ip(1), 5.0).unwrap_err(), Refusal::Rate);
        assert_eq!(s.start(ip(1), 10.1).unwrap_err(), Refusal::Rate);
        assert!(s.start(ip(1), 10.3).is_ok());
    }

    #[test]
    fn many_sources_are_remembered_within_bounds() {
        let s = Sources::new(rules());
        let held = s.start(ip(1), 0.0).unwrap();
        for i in 2..50 {
            let _ = s.start(ip(i), f64::from(i));
            assert!(s.remembered() <= 3, "{}", s.remembered());
        }
        // The source with a handshake in progress was kept.
        let _again = s.start(ip(1), 100.0).unwrap();
        assert_eq!(s.start(ip(1), 100.0).unwrap_err(), Refusal::InProgress);
        drop(held);
    }
}
