//! The thesis's findings about its user studies, one [`Finding`] each:
//! what the thesis says (in our words), where, the protocol, the metric,
//! the conditions compared, the kind of comparison ([`Comparison`]) and the
//! thesis's own value of the compared statistic (from
//! [`crate::analysis::thesis_data`]); the list itself is in
//! [`crate::analysis::finding_list`]. [`crate::analysis::against_thesis`] measures each in a
//! run.

/// The lab task's protocol name (section 3.8).
pub const LAB_TASK: &str = "lab-task";
/// Case 1's protocol name (section 5.5.2).
pub const CASE1: &str = "case1-wall";
/// Case 2's protocol name (section 5.5.3).
pub const CASE2: &str = "case2-obstacle";

/// How a finding compares its conditions `a` and `b` (each a list of
/// conditions pooled), the statistic it compares, and when it holds (see
/// [`crate::analysis::against_thesis`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparison {
    /// Mean a < mean b. Statistic: mean a − mean b. Test: MATLAB's
    /// `ttest2(a, b, 'Tail', 'left')`, pooled variance, at 5 %.
    MeanLess,
    /// Means not different. Statistic: mean a − mean b. Test: two-tailed
    /// `ttest2`, pooled variance, at 5 %.
    MeanNotDifferent,
    /// SD a < SD b. Statistic: SD a / SD b (sample SDs, `n − 1`). Test:
    /// MATLAB's `vartest2(a, b, 'Tail', 'left')` (the F-test) at 5 %.
    SdLess,
    /// SDs not different. Statistic: SD a / SD b. Test: two-tailed
    /// `vartest2` at 5 %.
    SdNotDifferent,
    /// Fewer trials with the 0/1 metric set in a than in b. Statistic:
    /// count a − count b. No test: the bootstrap interval decides.
    CountLess,
    /// No trial of a with the 0/1 metric set. Statistic: count a.
    CountZero,
    /// The metric decreases with the trial's number (in a). Statistic: the
    /// least-squares slope of the metric on the trial number, per trial.
    DecreasesWithTrial,
}

impl Comparison {
    /// The comparison in words, e.g. `mean a < mean b (t, left, 5 %)`.
    pub fn words(self) -> &'static str {
        match self {
            Self::MeanLess => "mean a < mean b (one-tailed t, 5 %)",
            Self::MeanNotDifferent => "means not different (two-tailed t, 5 %)",
            Self::SdLess => "SD a < SD b (one-tailed F, 5 %)",
            Self::SdNotDifferent => "SDs not different (two-tailed F, 5 %)",
            Self::CountLess => "count a < count b",
            Self::CountZero => "count a = 0",
            Self::DecreasesWithTrial => "decreases with the trial number",
        }
    }

    /// The statistic compared, e.g. `mean a − mean b`.
    pub fn statistic(self) -> &'static str {
        match self {
            Self::MeanLess | Self::MeanNotDifferent => "mean a − mean b",
            Self::SdLess | Self::SdNotDifferent => "SD a / SD b",
            Self::CountLess => "count a − count b",
            Self::CountZero => "count a",
            Self::DecreasesWithTrial => "slope per trial",
        }
    }
}

/// The thesis's value of a finding's statistic.
#[derive(Debug, Clone, PartialEq)]
pub struct ThesisValue {
    /// The statistic from the thesis's numbers, where they give it.
    pub statistic: Option<f64>,
    /// The thesis's numbers as they read, e.g. `0 vs 7 of 30` or
    /// `2.4 vs 3.0, p < 0.036`.
    pub text: String,
}

/// One finding of the thesis.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// A short id, e.g. `case1-sd-ty2-ty1`.
    pub id: &'static str,
    /// What the thesis finds, in our words.
    pub statement: &'static str,
    /// Where in the thesis.
    pub source: &'static str,
    /// The protocol's name ([`LAB_TASK`], [`CASE1`], [`CASE2`]).
    pub protocol: &'static str,
    /// The `trials.csv` metric compared.
    pub metric: &'static str,
    /// The first conditions (pooled).
    pub a: &'static [&'static str],
    /// The second conditions (pooled; empty for one-sample kinds).
    pub b: &'static [&'static str],
    /// The kind of comparison.
    pub comparison: Comparison,
    /// The thesis's value.
    pub thesis: ThesisValue,
}
