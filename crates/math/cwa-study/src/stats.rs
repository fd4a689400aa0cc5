//! Sample statistics and the two-sample t-test with the semantics of
//! MATLAB's `ttest2` (the thesis's Tables 5.1–5.4 and section 3.8.5).
//!
//! - the sample standard deviation uses `n − 1` (MATLAB's `std`);
//! - `ttest2(x, y, 'Tail', t, 'Vartype', v)`: `t = (x̄ − ȳ)/s_d` with
//!   - `equal`: the pooled variance
//!     `s_p² = ((n_x − 1)s_x² + (n_y − 1)s_y²)/(n_x + n_y − 2)`,
//!     `s_d = s_p √(1/n_x + 1/n_y)`, `df = n_x + n_y − 2`;
//!   - `unequal` (Welch–Satterthwaite): `s_d = √(s_x²/n_x + s_y²/n_y)`,
//!     `df = s_d⁴ / ((s_x²/n_x)²/(n_x − 1) + (s_y²/n_y)²/(n_y − 1))`;
//! - the tail: `both` gives `p = 2·P(T ≥ |t|)`, `right` (mean x > mean y)
//!   gives `P(T ≥ t)`, `left` (mean x < mean y) gives `P(T ≤ t)`, with `T`
//!   Student's t with `df` degrees of freedom (statrs);
//! - `h = 1` when `p < α`.

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};
use thiserror::Error;

/// A sample that cannot be tested.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StatsError {
    /// Fewer than two values (no sample variance).
    #[error("{which}: at least 2 values are needed, got {n}")]
    TooFew {
        /// Which sample.
        which: &'static str,
        /// How many values it has.
        n: usize,
    },
    /// A value that is not finite.
    #[error("{which}: value {index} is not finite ({value})")]
    NonFinite {
        /// Which sample.
        which: &'static str,
        /// Its index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Summary statistics out of range.
    #[error("{which}: {message}")]
    Summary {
        /// Which sample.
        which: &'static str,
        /// What is wrong.
        message: String,
    },
    /// `α` outside (0, 1).
    #[error("alpha must be in (0, 1), got {0}")]
    Alpha(f64),
    /// Both samples without spread: `t` is undefined.
    #[error("both samples have zero variance: t is undefined")]
    NoVariance,
}

/// A sample's summary: mean, sample SD (`n − 1`), size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation, `n − 1` in the denominator.
    pub sd: f64,
    /// Size.
    pub n: usize,
}

impl Summary {
    /// The summary of `values` (`which` names it in errors).
    pub fn of(values: &[f64], which: &'static str) -> Result<Self, StatsError> {
        for (index, &value) in values.iter().enumerate() {
            if !value.is_finite() {
                return Err(StatsError::NonFinite {
                    which,
                    index,
                    value,
                });
            }
        }
        let n = values.len();
        if n < 2 {
            return Err(StatsError::TooFew { which, n });
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let ss: f64 = values.iter().map(|v| (v - mean).powi(2)).sum();
        Ok(Self {
            mean,
            sd: (ss / (n - 1) as f64).sqrt(),
            n,
        })
    }

    /// A summary given by hand: finite mean, SD ≥ 0, n ≥ 2.
    pub fn given(mean: f64, sd: f64, n: usize, which: &'static str) -> Result<Self, StatsError> {
        let bad = |message: String| StatsError::Summary { which, message };
        if !mean.is_finite() {
            return Err(bad(format!("mean must be finite, got {mean}")));
        }
        if !(sd.is_finite() && sd >= 0.0) {
            return Err(bad(format!("sd must be finite and ≥ 0, got {sd}")));
        }
        if n < 2 {
            return Err(bad(format!("n must be at least 2, got {n}")));
        }
        Ok(Self { mean, sd, n })
    }
}

/// The alternative hypothesis (MATLAB's `'Tail'`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Tail {
    /// Means differ.
    Both,
    /// Mean of the first is greater.
    Right,
    /// Mean of the first is smaller.
    Left,
}

/// The variance assumption (MATLAB's `'Vartype'`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VarType {
    /// Equal variances: the pooled test.
    Equal,
    /// Unequal variances: Welch–Satterthwaite.
    Unequal,
}

/// A t-test's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TTest {
    /// The statistic.
    pub t: f64,
    /// Degrees of freedom.
    pub df: f64,
    /// The p-value.
    pub p: f64,
    /// 1 if the null hypothesis is rejected at `α`, else 0.
    pub h: u8,
}

/// The two-sample t-test of the module docs on two summaries.
pub fn ttest2(
    a: Summary,
    b: Summary,
    tail: Tail,
    var: VarType,
    alpha: f64,
) -> Result<TTest, StatsError> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(StatsError::Alpha(alpha));
    }
    let (na, nb) = (a.n as f64, b.n as f64);
    let (va, vb) = (a.sd * a.sd, b.sd * b.sd);
    let (se, df) = match var {
        VarType::Equal => {
            let df = na + nb - 2.0;
            let sp2 = ((na - 1.0) * va + (nb - 1.0) * vb) / df;
            ((sp2 * (1.0 / na + 1.0 / nb)).sqrt(), df)
        }
        VarType::Unequal => {
            let (qa, qb) = (va / na, vb / nb);
            let se2 = qa + qb;
            (
                se2.sqrt(),
                se2 * se2 / (qa * qa / (na - 1.0) + qb * qb / (nb - 1.0)),
            )
        }
    };
    if se == 0.0 || !df.is_finite() {
        return Err(StatsError::NoVariance);
    }
    let t = (a.mean - b.mean) / se;
    let dist = StudentsT::new(0.0, 1.0, df).map_err(|_| StatsError::NoVariance)?;
    let p = match tail {
        Tail::Both => 2.0 * dist.cdf(-t.abs()),
        Tail::Right => dist.cdf(-t),
        Tail::Left => dist.cdf(t),
    }
    .clamp(0.0, 1.0);
    Ok(TTest {
        t,
        df,
        p,
        h: u8::from(p < alpha),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values computed independently with SciPy 1.17.1,
    /// `scipy.stats.ttest_ind(a, b, equal_var=…, alternative=…)` (its
    /// `less` is MATLAB's `left`, `greater` is `right`), printed with
    /// `repr(float(…))`: (pair, vartype, tail, t, df, p).
    const REFERENCE: &[(&str, VarType, Tail, f64, f64, f64)] = &[
        (
            "a",
            VarType::Equal,
            Tail::Both,
            4.1306547275267125,
            9.0,
            0.00255699140721378,
        ),
        (
            "a",
            VarType::Equal,
            Tail::Left,
            4.1306547275267125,
            9.0,
            0.9987215042963931,
        ),
        (
            "a",
            VarType::Equal,
            Tail::Right,
            4.1306547275267125,
            9.0,
            0.00127849570360689,
        ),
        (
            "a",
            VarType::Unequal,
            Tail::Both,
            4.004466447217169,
            7.197260770278998,
            0.004874295467879181,
        ),
        (
            "a",
            VarType::Unequal,
            Tail::Left,
            4.004466447217169,
            7.197260770278998,
            0.9975628522660605,
        ),
        (
            "a",
            VarType::Unequal,
            Tail::Right,
            4.004466447217169,
            7.197260770278998,
            0.0024371477339395907,
        ),
        (
            "b",
            VarType::Equal,
            Tail::Both,
            -2.1718192359682864,
            11.0,
            0.05261007172330078,
        ),
        (
            "b",
            VarType::Equal,
            Tail::Left,
            -2.1718192359682864,
            11.0,
            0.02630503586165039,
        ),
        (
            "b",
            VarType::Equal,
            Tail::Right,
            -2.1718192359682864,
            11.0,
            0.9736949641383497,
        ),
        (
            "b",
            VarType::Unequal,
            Tail::Both,
            -2.148469786989143,
            8.337271070045807,
            0.06256265926061105,
        ),
        (
            "b",
            VarType::Unequal,
            Tail::Left,
            -2.148469786989143,
            8.337271070045807,
            0.03128132963030553,
        ),
        (
            "b",
            VarType::Unequal,
            Tail::Right,
            -2.148469786989143,
            8.337271070045807,
            0.9687186703696945,
        ),
        (
            "c",
            VarType::Equal,
            Tail::Both,
            -2.4447445584936176,
            10.0,
            0.03456723739481038,
        ),
        (
            "c",
            VarType::Equal,
            Tail::Left,
            -2.4447445584936176,
            10.0,
            0.01728361869740519,
        ),
        (
            "c",
            VarType::Equal,
            Tail::Right,
            -2.4447445584936176,
            10.0,
            0.9827163813025948,
        ),
        (
            "c",
            VarType::Unequal,
            Tail::Both,
            -2.809757434745082,
            8.037105751391467,
            0.02274725527967092,
        ),
        (
            "c",
            VarType::Unequal,
            Tail::Left,
            -2.809757434745082,
            8.037105751391467,
            0.01137362763983546,
        ),
        (
            "c",
            VarType::Unequal,
            Tail::Right,
            -2.809757434745082,
            8.037105751391467,
            0.9886263723601645,
        ),
    ];

    fn pair(name: &str) -> (Vec<f64>, Vec<f64>) {
        match name {
            "a" => (
                vec![12.1, 11.4, 13.2, 12.8, 11.9],
                vec![10.2, 10.9, 11.5, 10.1, 10.7, 11.0],
            ),
            "b" => (
                vec![0.31, 0.28, 0.40, 0.35, 0.22, 0.30, 0.27, 0.33],
                vec![0.36, 0.41, 0.29, 0.44, 0.38],
            ),
            _ => (
                vec![1.0, 2.0, 3.0, 4.0, 5.0],
                vec![2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0],
            ),
        }
    }

    #[test]
    fn ttest2_matches_scipy_for_both_tails_and_variance_types() {
        for &(name, var, tail, t, df, p) in REFERENCE {
            let (a, b) = pair(name);
            let r = ttest2(
                Summary::of(&a, "a").unwrap(),
                Summary::of(&b, "b").unwrap(),
                tail,
                var,
                0.05,
            )
            .unwrap();
            assert!(
                (r.t - t).abs() < 1e-10 * t.abs().max(1.0),
                "{name} {var:?} {tail:?}: t {} vs {t}",
                r.t
            );
            assert!(
                (r.df - df).abs() < 1e-9 * df,
                "{name} {var:?}: df {} vs {df}",
                r.df
            );
            assert!(
                (r.p - p).abs() < 1e-9 + 1e-7 * p,
                "{name} {var:?} {tail:?}: p {} vs {p}",
                r.p
            );
            assert_eq!(r.h, u8::from(p < 0.05));
        }
    }

    /// From summary statistics, as `scipy.stats.ttest_ind_from_stats(5.2,
    /// 1.1, 12, 4.4, 1.6, 15, …)` (SciPy 1.17.1).
    #[test]
    fn ttest2_from_summaries_matches_scipy() {
        let a = Summary::given(5.2, 1.1, 12, "a").unwrap();
        let b = Summary::given(4.4, 1.6, 15, "b").unwrap();
        let r = ttest2(a, b, Tail::Both, VarType::Unequal, 0.05).unwrap();
        assert!(
            (r.t - 1.5353417865326584).abs() < 1e-12 && (r.p - 0.1374980840514282).abs() < 1e-9,
            "{r:?}"
        );
        let r = ttest2(a, b, Tail::Right, VarType::Equal, 0.05).unwrap();
        assert!(
            (r.t - 1.4731690994789242).abs() < 1e-12 && (r.p - 0.0765927970774845).abs() < 1e-9,
            "{r:?}"
        );
    }

    #[test]
    fn sample_sd_uses_n_minus_1_and_bad_input_is_named() {
        // [2, 4, 4, 4, 5, 5, 7, 9]: mean 5, Σ(x − 5)² = 32, sd = √(32/7).
        let s = Summary::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0], "x").unwrap();
        assert_eq!(s.mean, 5.0);
        assert!((s.sd - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);
        assert_eq!(
            Summary::of(&[1.0], "x"),
            Err(StatsError::TooFew { which: "x", n: 1 })
        );
        assert!(matches!(
            Summary::of(&[1.0, f64::NAN], "y"),
            Err(StatsError::NonFinite {
                which: "y",
                index: 1,
                ..
            })
        ));
        let a = Summary::given(1.0, 0.0, 3, "a").unwrap();
        assert_eq!(
            ttest2(a, a, Tail::Both, VarType::Equal, 0.05),
            Err(StatsError::NoVariance)
        );
        assert_eq!(
            ttest2(a, a, Tail::Both, VarType::Equal, 1.5),
            Err(StatsError::Alpha(1.5))
        );
        assert!(Summary::given(1.0, -1.0, 3, "b")
            .unwrap_err()
            .to_string()
            .contains("sd"));
    }
}
