//! A run beside the thesis: each finding of the run's protocol
//! ([`crate::analysis::findings`]) measured in its trials, with a 95 % interval over
//! subjects ([`crate::analysis::bootstrap`]) and a verdict. `cwa experiment analyze
//! DIR --against-thesis` writes `thesis.md` and `thesis.csv`.
//!
//! A finding **holds** when, on the run's trials:
//!
//! - mean a < mean b: the one-tailed pooled `ttest2(a, b, 'left')` gives
//!   p < 0.05 and the interval of mean a − mean b lies below 0;
//! - SD a < SD b: the one-tailed `vartest2(a, b, 'left')` gives p < 0.05
//!   and the interval of SD a / SD b lies below 1;
//! - "not different" (means or SDs): the two-tailed test gives p ≥ 0.05
//!   (the interval is reported, not used);
//! - count a < count b: count a − count b < 0 and its interval lies
//!   below 0;
//! - count a = 0: no trial of a has the metric set;
//! - decreases with the trial number: the slope is < 0 and its interval
//!   lies below 0.
//!
//! A finding whose statistic, test or interval is undefined on the run
//! (no trials of a condition, an SD of 0, a single trial number) is
//! reported as undefined with the reason and counted as not holding.

use crate::analysis::bootstrap::{subject_bootstrap, Interval, BOOTSTRAP_SEED, RESAMPLES};
use crate::analysis::finding_list::findings_of;
use crate::analysis::finding_stat::{statistic, test_p};
use crate::analysis::findings::{Comparison, Finding};
use crate::analysis::thesis_data::ThesisData;
use crate::error::ExperimentError;
use crate::files::trials_table::TrialRow;
use std::fmt::Write as _;

/// The model's side of a finding.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The statistic on all the run's trials.
    pub statistic: f64,
    /// The test's p-value (none for counts and trends).
    pub p: Option<f64>,
    /// The 95 % bootstrap interval over subjects.
    pub ci: Interval,
    /// Whether the finding holds (module docs).
    pub holds: bool,
}

/// A finding and what the run makes of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The finding.
    pub finding: Finding,
    /// The model's value, or why it is undefined.
    pub model: Result<Model, String>,
}

impl Verdict {
    /// Whether it holds (an undefined finding does not).
    pub fn holds(&self) -> bool {
        self.model.as_ref().is_ok_and(|m| m.holds)
    }
}

/// The rule of the module docs.
fn holds(c: Comparison, statistic: f64, p: Option<f64>, ci: &Interval) -> bool {
    let significant = p.is_some_and(|p| p < 0.05);
    match c {
        Comparison::MeanLess => significant && ci.hi < 0.0,
        Comparison::SdLess => significant && ci.hi < 1.0,
        Comparison::MeanNotDifferent | Comparison::SdNotDifferent => p.is_some_and(|p| p >= 0.05),
        Comparison::CountLess | Comparison::DecreasesWithTrial => statistic < 0.0 && ci.hi < 0.0,
        Comparison::CountZero => statistic == 0.0,
    }
}

/// Measures `f` on `trials` with `resamples` bootstrap resamples.
pub fn judge(f: &Finding, trials: &[&TrialRow], resamples: usize) -> Verdict {
    let model = (|| {
        let s = statistic(f, trials)?;
        let p = test_p(f, trials)?;
        let ci = subject_bootstrap(trials, resamples, BOOTSTRAP_SEED, |t| statistic(f, t))
            .ok_or("the statistic is undefined in every bootstrap resample")?;
        Ok(Model {
            statistic: s,
            p,
            ci,
            holds: holds(f.comparison, s, p, &ci),
        })
    })();
    Verdict {
        finding: f.clone(),
        model,
    }
}

/// The verdicts of every finding of the trials' protocol (the first row's
/// `protocol`; rows of other protocols are left out), with [`RESAMPLES`]
/// resamples. Empty when the thesis has no findings for it.
pub fn compare(data: &ThesisData, trials: &[TrialRow]) -> Result<Vec<Verdict>, ExperimentError> {
    let Some(protocol) = trials.first().map(|t| t.protocol.as_str()) else {
        return Ok(Vec::new());
    };
    let rows: Vec<&TrialRow> = trials.iter().filter(|t| t.protocol == protocol).collect();
    Ok(findings_of(data, protocol)?
        .iter()
        .map(|f| judge(f, &rows, RESAMPLES))
        .collect())
}

/// A number of the table: whole numbers as such, small values in
/// e-notation, others with 4 decimals.
fn num(v: f64) -> String {
    if v == v.round() && v.abs() < 1e9 {
        format!("{v:.0}")
    } else if v.abs() < 1e-3 {
        format!("{v:.2e}")
    } else {
        format!("{v:.4}")
    }
}

fn conditions(f: &Finding) -> String {
    if f.b.is_empty() {
        f.a.join("+")
    } else {
        format!("a = {}, b = {}", f.a.join("+"), f.b.join("+"))
    }
}

fn verdict_word(v: &Verdict) -> &'static str {
    if v.holds() {
        "**holds**"
    } else {
        "**does not hold**"
    }
}

/// `thesis.md`: the table, the summary line and the misses.
pub fn thesis_md(protocol: &str, subjects: usize, verdicts: &[Verdict]) -> String {
    let mut out = format!("# {protocol}: the thesis side by side\n\n");
    let _ = writeln!(
        out,
        "{subjects} subjects. The model's value is the statistic on all trials; the interval is the \
         95 % percentile bootstrap over subjects ({RESAMPLES} resamples, fixed seed). A directional \
         finding holds when its one-sided test gives p < 0.05 and the interval lies on the thesis's \
         side; a \"not different\" finding when the two-tailed test gives p ≥ 0.05 (see \
         `cwa_experiment::analysis::against_thesis`).\n"
    );
    if verdicts.is_empty() {
        let _ = writeln!(out, "The thesis has no findings for protocol {protocol}.");
        return out;
    }
    out.push_str("| id | finding | where | metric | conditions | statistic | thesis's value | model | 95 % CI | p | verdict |\n");
    out.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for v in verdicts {
        let f = &v.finding;
        let thesis = match f.thesis.statistic {
            Some(s) => format!("{} ({})", num(s), f.thesis.text),
            None => f.thesis.text.clone(),
        };
        let (model, ci, p) = match &v.model {
            Ok(m) => (
                num(m.statistic),
                format!("[{}, {}]", num(m.ci.lo), num(m.ci.hi)),
                m.p.map_or("–".into(), num),
            ),
            Err(why) => (format!("undefined ({why})"), "–".into(), "–".into()),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {thesis} | {model} | {ci} | {p} | {} |",
            f.id,
            f.statement,
            f.source,
            f.metric,
            conditions(f),
            f.comparison.statistic(),
            verdict_word(v)
        );
    }
    let held = verdicts.iter().filter(|v| v.holds()).count();
    let _ = writeln!(out, "\n{held} of {} findings hold.", verdicts.len());
    let misses: Vec<&Verdict> = verdicts.iter().filter(|v| !v.holds()).collect();
    if !misses.is_empty() {
        out.push_str("\nDo not hold:\n\n");
        for v in misses {
            let why = v
                .model
                .as_ref()
                .err()
                .map_or(String::new(), |w| format!(" (undefined: {w})"));
            let _ = writeln!(out, "- `{}`: {}{why}", v.finding.id, v.finding.statement);
        }
    }
    out
}

/// `thesis.csv`: one row a finding,
/// `id,protocol,metric,a,b,comparison,thesis_statistic,model_statistic,ci_lo,ci_hi,p,holds,undefined`
/// (`a`, `b` conditions joined by `+`; empty cells where a value does not
/// exist; `undefined` says why).
pub fn thesis_csv(verdicts: &[Verdict]) -> String {
    let mut out = String::from("id,protocol,metric,a,b,comparison,thesis_statistic,model_statistic,ci_lo,ci_hi,p,holds,undefined\n");
    for v in verdicts {
        let f = &v.finding;
        let opt = |x: Option<f64>| x.map_or(String::new(), |x| x.to_string());
        let (m, lo, hi, p, why) = match &v.model {
            Ok(m) => (
                m.statistic.to_string(),
                m.ci.lo.to_string(),
                m.ci.hi.to_string(),
                opt(m.p),
                String::new(),
            ),
            Err(w) => (
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                w.replace([',', '"', '\n'], " "),
            ),
        };
        let _ = writeln!(
            out,
            "{},{},{},{},{},{:?},{},{m},{lo},{hi},{p},{},{why}",
            f.id,
            f.protocol,
            f.metric,
            f.a.join("+"),
            f.b.join("+"),
            f.comparison,
            opt(f.thesis.statistic),
            v.holds()
        );
    }
    out
}

/// What `--against-thesis` found: `held` of `total` findings of `protocol`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ThesisSummary {
    /// The run's protocol.
    pub protocol: String,
    /// Findings that hold.
    pub held: usize,
    /// Findings of the protocol.
    pub total: usize,
}

impl std::fmt::Display for ThesisSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} of {} findings hold", self.held, self.total)
    }
}

/// Compares `trials` with the thesis and writes `dir/thesis.md` and
/// `dir/thesis.csv` (atomically).
pub fn write_against_thesis(
    dir: &std::path::Path,
    trials: &[TrialRow],
) -> Result<ThesisSummary, ExperimentError> {
    use crate::files::run_files::{THESIS_CSV, THESIS_MD};
    let data = ThesisData::load()?;
    let verdicts = compare(&data, trials)?;
    let protocol = trials.first().map_or(String::new(), |t| t.protocol.clone());
    let mut subjects: Vec<u32> = trials.iter().map(|t| t.subject).collect();
    subjects.sort_unstable();
    subjects.dedup();
    let md = thesis_md(&protocol, subjects.len(), &verdicts);
    cwa_scenario::files::write_atomic(&dir.join(THESIS_MD), md.as_bytes())?;
    cwa_scenario::files::write_atomic(&dir.join(THESIS_CSV), thesis_csv(&verdicts).as_bytes())?;
    Ok(ThesisSummary {
        protocol,
        held: verdicts.iter().filter(|v| v.holds()).count(),
        total: verdicts.len(),
    })
}
