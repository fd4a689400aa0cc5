//! A percentile bootstrap over subjects: the confidence interval of a
//! statistic of a run's trials.
//!
//! Every virtual subject is drawn from its own seed, so the subjects are
//! the independent units (a subject's trials are not). One resample draws
//! as many subjects as the run has, uniformly with replacement, and takes
//! all the trials of each draw (a subject drawn twice counts twice); the
//! statistic is computed on it. After [`RESAMPLES`] resamples from the
//! fixed seed [`BOOTSTRAP_SEED`] (ChaCha8), the interval is the 2.5 % and
//! 97.5 % percentiles of the statistic over the resamples where it is
//! defined (linear interpolation between order statistics, `q·(m − 1)`).

use crate::files::trials_table::TrialRow;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Resamples per interval.
pub const RESAMPLES: usize = 2000;

/// The bootstrap's seed (fixed: the same run gives the same intervals).
pub const BOOTSTRAP_SEED: u64 = 0x7468_6573_6973;

/// A bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// The 2.5 % percentile.
    pub lo: f64,
    /// The 97.5 % percentile.
    pub hi: f64,
    /// Resamples where the statistic was undefined (left out).
    pub undefined: usize,
}

/// The `q`-quantile (`0 ≤ q ≤ 1`) of `sorted` (ascending, not empty) by
/// linear interpolation at position `q·(m − 1)`; `None` if empty.
pub fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    let last = sorted.len().checked_sub(1)?;
    let pos = q.clamp(0.0, 1.0) * last as f64;
    let i = pos.floor() as usize;
    let j = (i + 1).min(last);
    let w = pos - i as f64;
    Some(sorted[i] + w * (sorted[j] - sorted[i]))
}

/// The 95 % percentile interval of `stat` over `resamples` subject
/// resamples of `trials` from `seed` (module docs). `None` when the run has
/// no subject or `stat` is undefined in every resample.
pub fn subject_bootstrap(
    trials: &[&TrialRow],
    resamples: usize,
    seed: u64,
    stat: impl Fn(&[&TrialRow]) -> Result<f64, String>,
) -> Option<Interval> {
    let mut subjects: Vec<u32> = trials.iter().map(|t| t.subject).collect();
    subjects.sort_unstable();
    subjects.dedup();
    if subjects.is_empty() {
        return None;
    }
    let by_subject: Vec<Vec<&TrialRow>> = subjects
        .iter()
        .map(|s| trials.iter().copied().filter(|t| t.subject == *s).collect())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut values = Vec::with_capacity(resamples);
    let mut sample: Vec<&TrialRow> = Vec::with_capacity(trials.len() * 2);
    for _ in 0..resamples {
        sample.clear();
        for _ in 0..by_subject.len() {
            sample.extend_from_slice(&by_subject[rng.random_range(0..by_subject.len())]);
        }
        if let Ok(v) = stat(&sample) {
            if v.is_finite() {
                values.push(v);
            }
        }
    }
    values.sort_by(f64::total_cmp);
    Some(Interval {
        lo: percentile(&values, 0.025)?,
        hi: percentile(&values, 0.975)?,
        undefined: resamples - values.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_interpolates_between_order_statistics() {
        let v = [1.0, 2.0, 4.0, 8.0, 16.0];
        // Position q·4: 0.25 → 1 + 0.0·(…) at index 1 = 2; 0.375 → 2 + 0.5·2 = 3.
        assert_eq!(percentile(&v, 0.25), Some(2.0));
        assert_eq!(percentile(&v, 0.375), Some(3.0));
        assert_eq!(percentile(&v, 1.0), Some(16.0));
        assert_eq!(percentile(&[], 0.5), None);
    }
}
