//! The two-sample F-test for equal variances, with the semantics of
//! MATLAB's `vartest2`: the thesis compares the SDs of the shortest
//! distance between conditions (Tables 5.1, 5.2: "the SD in Ty2 is
//! significantly smaller than that in Ty1").
//!
//! `F = s_a² / s_b²` with `(n_a − 1, n_b − 1)` degrees of freedom; `both`
//! gives `p = 2·min(P(F' ≤ F), P(F' ≥ F))`, `right` (variance a > b) gives
//! `P(F' ≥ F)`, `left` gives `P(F' ≤ F)`, with `F'` Fisher–Snedecor
//! (statrs).

use crate::stats::{StatsError, Summary, Tail};
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, FisherSnedecor};

/// An F-test's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FTest {
    /// `s_a² / s_b²`.
    pub f: f64,
    /// Numerator degrees of freedom, `n_a − 1`.
    pub df_a: f64,
    /// Denominator degrees of freedom, `n_b − 1`.
    pub df_b: f64,
    /// The p-value.
    pub p: f64,
    /// 1 if equal variances are rejected at `α`.
    pub h: u8,
}

/// The F-test of the module docs on two summaries. Errors: `α` outside
/// (0, 1), or `s_b = 0` (F undefined).
pub fn vartest2(a: Summary, b: Summary, tail: Tail, alpha: f64) -> Result<FTest, StatsError> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(StatsError::Alpha(alpha));
    }
    if b.sd == 0.0 {
        return Err(StatsError::NoVariance);
    }
    let (df_a, df_b) = (a.n as f64 - 1.0, b.n as f64 - 1.0);
    let f = (a.sd * a.sd) / (b.sd * b.sd);
    let dist = FisherSnedecor::new(df_a, df_b).map_err(|_| StatsError::NoVariance)?;
    let (lower, upper) = (dist.cdf(f), dist.sf(f));
    let p = match tail {
        Tail::Both => 2.0 * lower.min(upper),
        Tail::Right => upper,
        Tail::Left => lower,
    }
    .clamp(0.0, 1.0);
    Ok(FTest {
        f,
        df_a,
        df_b,
        p,
        h: u8::from(p < alpha),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values computed independently with SciPy 1.17.1 from the
    /// SDs of Tables 5.1 and 5.2 (n = 30 each): `F = s_a²/s_b²`,
    /// `scipy.stats.f.sf(F, 29, 29)` (right), `f.cdf` (left) and twice the
    /// smaller (both), printed with `repr`: (s_a, s_b, F, both, right, left).
    const REFERENCE: &[(f64, f64, f64, f64, f64, f64)] = &[
        // Table 5.1, Ty1 against Ty2.
        (
            0.4385,
            0.1978,
            4.914582398292235,
            5.0161069278852325e-05,
            2.5080534639426162e-05,
            0.9999749194653605,
        ),
        // Table 5.1, Ty2 against Ty4.
        (
            0.1978,
            0.1358,
            2.121548842727653,
            0.04713370142340528,
            0.02356685071170264,
            0.9764331492882974,
        ),
        // Table 5.1, Ty3 against Ty4.
        (
            0.0707,
            0.1358,
            0.2710436815814645,
            0.0007440709340343479,
            0.9996279645329829,
            0.00037203546701717395,
        ),
        // Table 5.2, Ty1 against Ty2.
        (
            0.5639,
            0.1995,
            7.989477704285775,
            2.66453982004277e-07,
            1.332269910021385e-07,
            0.999999866773009,
        ),
    ];

    #[test]
    fn matches_scipy_on_the_thesis_tables() {
        for &(sa, sb, f, both, right, left) in REFERENCE {
            let a = Summary::given(0.0, sa, 30, "a").unwrap();
            let b = Summary::given(0.0, sb, 30, "b").unwrap();
            for (tail, p) in [(Tail::Both, both), (Tail::Right, right), (Tail::Left, left)] {
                let r = vartest2(a, b, tail, 0.05).unwrap();
                assert!((r.f - f).abs() <= 1e-12 * f, "F {} vs {f}", r.f);
                assert!(
                    (r.p - p).abs() <= 1e-9 * p.max(1e-300) + 1e-15,
                    "{tail:?}: p {} vs {p}",
                    r.p
                );
                assert_eq!((r.df_a, r.df_b), (29.0, 29.0));
            }
        }
    }

    #[test]
    fn a_constant_second_sample_is_refused() {
        let a = Summary::given(1.0, 0.5, 5, "a").unwrap();
        let b = Summary::given(1.0, 0.0, 5, "b").unwrap();
        assert!(matches!(
            vartest2(a, b, Tail::Both, 0.05),
            Err(StatsError::NoVariance)
        ));
        assert!(matches!(
            vartest2(a, a, Tail::Both, 1.5),
            Err(StatsError::Alpha(_))
        ));
    }
}
