//! Whether a driver's input is fresh: a duty of fresh frames over the last
//! second, so that a trickle of frames does not keep the driver's seat.
//!
//! An instant `t` is *covered* when a frame arrived within `stale_ms`
//! before it (`t ∈ [t_i, t_i + stale]` for a frame at `t_i`): the loop
//! would find the input fresh then. The input is fresh at `now` when at
//! least [`FRESH_DUTY`] (half) of the window `[now − 1 s, now]` is
//! covered. A driver at 50 Hz covers all of it; a pair of frames every
//! 2.9 s covers at most 10 % of a second (`stale_ms` at the default
//! 100 ms), and never makes the input fresh. Half, not more: a page on a
//! busy machine, whose timer fires late, still covers 60–70 % of a second
//! with its frames every 150 ms, and keeps the seat (losing it and taking
//! it again would be a new session, and so the switch-on inhibit while the
//! person holds the stick).

use std::collections::VecDeque;

/// The share of the last second that must be covered, 0.5.
pub const FRESH_DUTY: f64 = 0.5;

/// The window over which the duty is measured, ns (1 s).
pub const DUTY_WINDOW_NS: u64 = 1_000_000_000;

/// Intervals kept at most. Two intervals are at least `stale_ms` apart
/// (a frame within `stale_ms` of the last extends it), so a second holds
/// at most `1 s / stale_ms + 1` of them: 1 001 at the smallest `stale_ms`
/// of 1 ms; the oldest are dropped first, and only ever under-count.
const MAX_INTERVALS: usize = 1024;

/// The covered intervals of the last second, merged, oldest first.
#[derive(Debug, Clone, Default)]
pub struct Duty {
    covered: VecDeque<(u64, u64)>,
}

impl Duty {
    /// Counts a frame that arrived at `t_ns`, which covers
    /// `[t_ns, t_ns + stale_ns]`.
    pub fn frame(&mut self, t_ns: u64, stale_ns: u64) {
        let end = t_ns.saturating_add(stale_ns);
        match self.covered.back_mut() {
            Some((_, e)) if t_ns <= *e => *e = (*e).max(end),
            _ => {
                if self.covered.len() >= MAX_INTERVALS {
                    self.covered.pop_front();
                }
                self.covered.push_back((t_ns, end));
            }
        }
    }

    /// The covered share of `[now_ns − 1 s, now_ns]`, in [0, 1]; intervals
    /// that ended before the window are forgotten.
    pub fn share(&mut self, now_ns: u64) -> f64 {
        let from = now_ns.saturating_sub(DUTY_WINDOW_NS);
        while self.covered.front().is_some_and(|&(_, e)| e < from) {
            self.covered.pop_front();
        }
        let covered: u64 = self
            .covered
            .iter()
            .map(|&(s, e)| e.min(now_ns).saturating_sub(s.max(from)))
            .sum();
        covered as f64 / DUTY_WINDOW_NS as f64
    }

    /// Whether the input is fresh at `now_ns` (a share of at least
    /// [`FRESH_DUTY`]).
    pub fn fresh(&mut self, now_ns: u64) -> bool {
        self.share(now_ns) >= FRESH_DUTY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const MS: u64 = 1_000_000;

    /// The covered share by brute force: the window sampled every 10 µs,
    /// each sample checked against every frame.
    fn dense_share(frames: &[u64], stale: u64, now: u64) -> f64 {
        let from = now.saturating_sub(DUTY_WINDOW_NS);
        let step = 10_000;
        let mut hit = 0u64;
        let mut total = 0u64;
        let mut t = from + step / 2;
        while t < now {
            total += 1;
            if frames.iter().any(|&f| f <= t && t <= f + stale) {
                hit += 1;
            }
            t += step;
        }
        hit as f64 / total as f64
    }

    #[test]
    fn a_steady_driver_is_fresh_and_a_trickle_is_not() {
        let stale = 100 * MS;
        let mut d = Duty::default();
        let start = 10_000 * MS;
        for k in 0..100 {
            d.frame(start + k * 20 * MS, stale);
        }
        assert!(d.fresh(start + 99 * 20 * MS));
        // A pair 1 ms apart every 2.9 s.
        let mut d = Duty::default();
        for k in 0..6 {
            let t = start + k * 2_900 * MS;
            d.frame(t, stale);
            d.frame(t + MS, stale);
            assert!(!d.fresh(t + MS), "pair {k}");
            assert!(d.share(t + MS) < 0.11);
        }
        // Silence after fresh input: not fresh within 0.7 s.
        let mut d = Duty::default();
        for k in 0..100 {
            d.frame(start + k * 20 * MS, stale);
        }
        assert!(d.fresh(start + 99 * 20 * MS + 400 * MS));
        assert!(!d.fresh(start + 99 * 20 * MS + 700 * MS));
        // A page on a busy machine: a frame every 150 ms (two thirds of
        // each second covered) keeps it fresh; one every 250 ms (40 %)
        // does not.
        for (every_ms, fresh) in [(150, true), (250, false)] {
            let mut d = Duty::default();
            for k in 0..20 {
                d.frame(start + k * every_ms * MS, stale);
            }
            let now = start + 19 * every_ms * MS + 10 * MS;
            assert_eq!(d.fresh(now), fresh, "every {every_ms} ms: {}", d.share(now));
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The share against a dense count, for any arrival pattern.
        #[test]
        fn the_share_is_the_covered_fraction(
            gaps in proptest::collection::vec(0u64..400, 1..60),
            stale_ms in 1u64..200,
            after_ms in 0u64..1500,
        ) {
            let mut frames = Vec::new();
            let mut t = 5_000 * MS;
            for g in gaps {
                t += g * MS;
                frames.push(t);
            }
            let mut d = Duty::default();
            for &f in &frames {
                d.frame(f, stale_ms * MS);
            }
            let now = t + after_ms * MS;
            let want = dense_share(&frames, stale_ms * MS, now);
            prop_assert!((d.share(now) - want).abs() < 0.002, "{} vs {want}", d.share(now));
        }
    }
}
