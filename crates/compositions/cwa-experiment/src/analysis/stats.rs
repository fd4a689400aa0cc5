//! The statistics of a run's `trials.csv`: `stats.csv` and `ttests.csv`.
//!
//! - `stats.csv`: `metric,condition,n,mean,sd,min,max` for each metric
//!   (named by its `trials.csv` column; `collided` and `target_unreached`
//!   as 0/1, so their mean is the rate) and condition; `sd` is the sample
//!   SD with `n − 1` (MATLAB's `std`, [`Summary::of`]), empty for `n = 1`
//!   or a value that is not finite.
//! - `ttests.csv`: `metric,condition_a,condition_b,tail,variance,t,df,p`:
//!   MATLAB's `ttest2(a, b)` ([`cwa_study::stats::ttest2`]) for every
//!   metric and every pair of conditions `a` before `b` in the protocol's
//!   order, each tail (`both`, `left`: mean a < mean b, `right`) and each
//!   variance (`equal`: pooled, `unequal`: Welch). Where `t` is undefined
//!   (both samples constant, or fewer than 2 trials), `t`, `df` and `p`
//!   are empty and the report says why.

use crate::files::trials_table::{TrialRow, METRICS};
use cwa_study::stats::{ttest2, StatsError, Summary, Tail, VarType};
use std::fmt::Write as _;

/// One line of `stats.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct StatLine {
    /// The metric.
    pub metric: &'static str,
    /// The condition.
    pub condition: String,
    /// Trials.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample SD (`n − 1`); `None` for one trial or a non-finite value.
    pub sd: Option<f64>,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

/// One line of `ttests.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TTestLine {
    /// The metric.
    pub metric: &'static str,
    /// First sample's condition.
    pub a: String,
    /// Second sample's condition.
    pub b: String,
    /// The tail.
    pub tail: Tail,
    /// The variance assumption.
    pub variance: VarType,
    /// The test, or why it is undefined.
    pub result: Result<cwa_study::stats::TTest, StatsError>,
}

/// The analysis of a run.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The conditions in order (the scene's order; any others after, in
    /// order of appearance).
    pub conditions: Vec<String>,
    /// The trials.
    pub trials: Vec<TrialRow>,
    /// Per metric and condition.
    pub stats: Vec<StatLine>,
    /// Per metric, pair, tail and variance.
    pub ttests: Vec<TTestLine>,
}

impl Analysis {
    /// The values of `metric` in `condition`, in file order.
    pub fn values(&self, metric: &str, condition: &str) -> Vec<f64> {
        self.trials
            .iter()
            .filter(|t| t.condition == condition)
            .filter_map(|t| t.value(metric))
            .collect()
    }

    /// The stats line of `metric` in `condition`.
    pub fn stat(&self, metric: &str, condition: &str) -> Option<&StatLine> {
        self.stats
            .iter()
            .find(|s| s.metric == metric && s.condition == condition)
    }

    /// The t-test of `metric`, `a` against `b`.
    pub fn ttest(
        &self,
        metric: &str,
        a: &str,
        b: &str,
        tail: Tail,
        var: VarType,
    ) -> Option<&TTestLine> {
        self.ttests.iter().find(|t| {
            t.metric == metric && t.a == a && t.b == b && t.tail == tail && t.variance == var
        })
    }
}

/// The statistics of `trials`, conditions in `order` first.
pub fn analyse(trials: Vec<TrialRow>, order: &[String]) -> Analysis {
    let mut conditions: Vec<String> = order
        .iter()
        .filter(|c| trials.iter().any(|t| &t.condition == *c))
        .cloned()
        .collect();
    for t in &trials {
        if !conditions.contains(&t.condition) {
            conditions.push(t.condition.clone());
        }
    }
    let mut a = Analysis {
        conditions,
        trials,
        stats: Vec::new(),
        ttests: Vec::new(),
    };
    for metric in METRICS {
        // Each condition's sample summary (MATLAB's mean and std), made
        // once for its stats line and every t-test it enters.
        let mut summaries = Vec::with_capacity(a.conditions.len());
        for c in &a.conditions {
            let v = a.values(metric, c);
            let summary = Summary::of(&v, "the sample");
            a.stats.push(StatLine {
                metric,
                condition: c.clone(),
                n: v.len(),
                mean: summary
                    .as_ref()
                    .map_or_else(|_| v.iter().sum::<f64>() / v.len() as f64, |s| s.mean),
                sd: summary.as_ref().ok().map(|s| s.sd),
                min: v.iter().copied().fold(f64::INFINITY, f64::min),
                max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            });
            summaries.push(summary);
        }
        for (i, ca) in a.conditions.iter().enumerate() {
            for (j, cb) in a.conditions.iter().enumerate().skip(i + 1) {
                let (sa, sb) = (&summaries[i], &summaries[j]);
                for tail in [Tail::Both, Tail::Left, Tail::Right] {
                    for variance in [VarType::Equal, VarType::Unequal] {
                        let result = match (sa, sb) {
                            (Ok(x), Ok(y)) => ttest2(*x, *y, tail, variance, 0.05),
                            (Err(e), _) | (_, Err(e)) => Err(e.clone()),
                        };
                        a.ttests.push(TTestLine {
                            metric,
                            a: ca.clone(),
                            b: cb.clone(),
                            tail,
                            variance,
                            result,
                        });
                    }
                }
            }
        }
    }
    a
}

fn word_tail(t: Tail) -> &'static str {
    match t {
        Tail::Both => "both",
        Tail::Left => "left",
        Tail::Right => "right",
    }
}

fn word_var(v: VarType) -> &'static str {
    match v {
        VarType::Equal => "equal",
        VarType::Unequal => "unequal",
    }
}

/// `stats.csv`.
pub fn stats_csv(a: &Analysis) -> String {
    let mut out = String::from("metric,condition,n,mean,sd,min,max\n");
    for s in &a.stats {
        let sd = s.sd.map_or(String::new(), |v| v.to_string());
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{}",
            s.metric, s.condition, s.n, s.mean, sd, s.min, s.max
        );
    }
    out
}

/// `ttests.csv`.
pub fn ttests_csv(a: &Analysis) -> String {
    let mut out = String::from("metric,condition_a,condition_b,tail,variance,t,df,p\n");
    for t in &a.ttests {
        let (tt, df, p) = match &t.result {
            Ok(r) => (r.t.to_string(), r.df.to_string(), r.p.to_string()),
            Err(_) => (String::new(), String::new(), String::new()),
        };
        let _ = writeln!(
            out,
            "{},{},{},{},{},{tt},{df},{p}",
            t.metric,
            t.a,
            t.b,
            word_tail(t.tail),
            word_var(t.variance)
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::files::trials_table::tests::row;
    use crate::run::metrics::Outcome;

    #[test]
    fn stats_are_mean_sample_sd_min_max_by_hand() {
        // A: d = 1, 2, 4 → mean 7/3, SD √(((−4/3)² + (−1/3)² + (5/3)²)/2) = √(7/3).
        let rows = vec![
            row("A", 1, 1, 1.0, Outcome::Success),
            row("A", 1, 2, 2.0, Outcome::Success),
            row("A", 2, 1, 4.0, Outcome::Success),
            row("B", 1, 1, 3.0, Outcome::Success),
            row("B", 2, 1, 3.0, Outcome::Success),
        ];
        let a = analyse(rows, &["B".into(), "A".into()]);
        assert_eq!(a.conditions, ["B", "A"]);
        let s = a.stat("min_distance_m", "A").unwrap();
        assert_eq!(s.n, 3);
        assert!((s.mean - 7.0 / 3.0).abs() < 1e-12);
        assert!((s.sd.unwrap() - (7.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!((s.min, s.max), (1.0, 4.0));
        // B is constant in every metric and A is constant in all but two:
        // those t-tests are undefined and their cells empty.
        let csv = ttests_csv(&a);
        assert!(csv.contains("parallel_move,B,A,both,equal,,,\n"), "{csv}");
        let t = a
            .ttest("min_distance_m", "B", "A", Tail::Both, VarType::Equal)
            .unwrap();
        let r = t.result.as_ref().unwrap();
        // Pooled: s_p² = (0 + 2·7/3)/3, t = (3 − 7/3)/√(s_p²(1/2 + 1/3)).
        let sp2: f64 = 2.0 * 7.0 / 3.0 / 3.0;
        let t_hand = (3.0 - 7.0 / 3.0) / (sp2 * (0.5 + 1.0 / 3.0)).sqrt();
        assert!((r.t - t_hand).abs() < 1e-12 && r.df == 3.0);
        let stats = stats_csv(&a);
        assert!(
            stats.starts_with("metric,condition,n,mean,sd,min,max\ntravel_time_s,B,2,13,0,13,13\n"),
            "{stats}"
        );
    }
}
