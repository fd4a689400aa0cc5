//! A finding's statistic and test on a set of trials (the model's side of
//! [`crate::analysis::against_thesis`]): the formulas of [`Comparison`]. A statistic
//! or test that is undefined on the trials (too few, no spread) is an
//! error saying why.

use crate::analysis::findings::{Comparison, Finding};
use crate::files::trials_table::TrialRow;
use cwa_study::stats::{ttest2, Summary, Tail, VarType};
use cwa_study::vartest::vartest2;

/// The finding's metric in the trials of `conditions`, in order.
pub fn values(trials: &[&TrialRow], metric: &str, conditions: &[&str]) -> Vec<f64> {
    trials
        .iter()
        .filter(|t| conditions.contains(&t.condition.as_str()))
        .filter_map(|t| t.value(metric))
        .collect()
}

fn side(trials: &[&TrialRow], f: &Finding, conditions: &[&str]) -> Result<Vec<f64>, String> {
    let v = values(trials, f.metric, conditions);
    if v.is_empty() {
        return Err(format!("no trials in {}", conditions.join("+")));
    }
    Ok(v)
}

fn summary(v: &[f64], conditions: &[&str]) -> Result<Summary, String> {
    Summary::of(v, "the sample").map_err(|e| format!("{}: {e}", conditions.join("+")))
}

/// `Σ v` over the 0/1 metric: how many trials have it set.
fn count(v: &[f64]) -> f64 {
    v.iter().filter(|x| **x != 0.0).count() as f64
}

/// The least-squares slope of `y` on `x`, `Σ(x − x̄)(y − ȳ) / Σ(x − x̄)²`.
fn slope(points: &[(f64, f64)]) -> Result<f64, String> {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    if sxx == 0.0 {
        return Err("a single trial number: no slope".into());
    }
    Ok(points.iter().map(|(x, y)| (x - mx) * (y - my)).sum::<f64>() / sxx)
}

/// The finding's statistic on `trials` ([`Comparison::statistic`]): mean
/// a − mean b, SD a / SD b, count a − count b, count a, or the slope of the
/// metric on the trial number (per trial).
pub fn statistic(f: &Finding, trials: &[&TrialRow]) -> Result<f64, String> {
    match f.comparison {
        Comparison::MeanLess | Comparison::MeanNotDifferent => {
            let (a, b) = (side(trials, f, f.a)?, side(trials, f, f.b)?);
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            Ok(mean(&a) - mean(&b))
        }
        Comparison::SdLess | Comparison::SdNotDifferent => {
            let sa = summary(&side(trials, f, f.a)?, f.a)?;
            let sb = summary(&side(trials, f, f.b)?, f.b)?;
            if sb.sd == 0.0 {
                return Err(format!(
                    "SD of {} is 0: the ratio is undefined",
                    f.b.join("+")
                ));
            }
            Ok(sa.sd / sb.sd)
        }
        Comparison::CountLess => Ok(count(&side(trials, f, f.a)?) - count(&side(trials, f, f.b)?)),
        Comparison::CountZero => Ok(count(&side(trials, f, f.a)?)),
        Comparison::DecreasesWithTrial => {
            let points: Vec<(f64, f64)> = trials
                .iter()
                .filter(|t| f.a.contains(&t.condition.as_str()))
                .filter_map(|t| Some((f64::from(t.trial), t.value(f.metric)?)))
                .collect();
            if points.is_empty() {
                return Err(format!("no trials in {}", f.a.join("+")));
            }
            slope(&points)
        }
    }
}

/// The p-value of the finding's test on `trials` (MATLAB's `ttest2` with
/// pooled variance, or `vartest2`; one-tailed `left` for "less", two-tailed
/// for "not different"); `Ok(None)` for the kinds without a test (counts,
/// trends).
pub fn test_p(f: &Finding, trials: &[&TrialRow]) -> Result<Option<f64>, String> {
    let tail = match f.comparison {
        Comparison::MeanLess | Comparison::SdLess => Tail::Left,
        Comparison::MeanNotDifferent | Comparison::SdNotDifferent => Tail::Both,
        Comparison::CountLess | Comparison::CountZero | Comparison::DecreasesWithTrial => {
            return Ok(None)
        }
    };
    let sa = summary(&side(trials, f, f.a)?, f.a)?;
    let sb = summary(&side(trials, f, f.b)?, f.b)?;
    let p = match f.comparison {
        Comparison::MeanLess | Comparison::MeanNotDifferent => {
            ttest2(sa, sb, tail, VarType::Equal, 0.05).map(|t| t.p)
        }
        _ => vartest2(sa, sb, tail, 0.05).map(|t| t.p),
    };
    p.map(Some).map_err(|e| e.to_string())
}
