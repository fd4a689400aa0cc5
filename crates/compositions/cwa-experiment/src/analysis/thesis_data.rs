//! The thesis's numbers of its user studies, as printed: the fixture
//! `data/thesis.toml` (compiled in), with every number of Tables 5.1–5.4,
//! the counts of sections 5.5.2–5.5.3 and the figures of the lab task
//! (section 3.8), each with its `source` in the thesis.
//!
//! [`ThesisData::load`] parses and validates it; [`crate::analysis::findings`] builds
//! the thesis's findings from it.

use crate::error::ExperimentError;
use serde::Deserialize;

/// The fixture's text.
pub const THESIS_TOML: &str = include_str!("../../data/thesis.toml");

/// The fixture's name in errors.
const FILE: &str = "crates/compositions/cwa-experiment/data/thesis.toml";

/// The whole fixture.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThesisData {
    /// The lab task's design and outcome (section 3.8).
    pub lab_task: LabTask,
    /// Cases 1–2's design (section 5.5).
    pub case_study: CaseStudy,
    /// The lab task's mean travel times (section 3.8.6).
    pub lab_means: Vec<LabMean>,
    /// Tables 5.1–5.3.
    pub tables: Vec<SummaryTable>,
    /// Collisions and untouched target lines (sections 5.5.2–5.5.3).
    pub counts: Vec<Count>,
    /// The printed p-values (Table 5.4, section 3.8.6).
    pub p_values: Vec<PValue>,
}

/// The lab task of section 3.8.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabTask {
    /// Where in the thesis.
    pub source: String,
    /// Subjects (3.8.2).
    pub subjects: u32,
    /// Youngest subject's age, years (3.8.2).
    pub age_min_years: u32,
    /// Oldest subject's age, years (3.8.2).
    pub age_max_years: u32,
    /// The door's width, m (3.8.3).
    pub door_width_m: f64,
    /// Rounds of FM, CM, EM per subject (3.8.4).
    pub rounds: u32,
    /// The order of the modes in a round (3.8.4).
    pub order: Vec<String>,
    /// Duration per subject, minutes (3.8.4).
    pub minutes_per_subject: u32,
    /// Collisions in all trials (3.8.6).
    pub collisions: u32,
    /// The significance level (3.8.5).
    pub alpha: f64,
}

/// Cases 1–2's design (section 5.5).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseStudy {
    /// Where in the thesis.
    pub source: String,
    /// Subjects.
    pub subjects: u32,
    /// Trials per subject and type.
    pub trials_per_type: u32,
    /// The types (conditions) in order.
    pub types: Vec<String>,
    /// Duration of the whole procedure, minutes.
    pub minutes: u32,
    /// Trials per type, all subjects ("out of the 30 trials").
    pub trials_per_type_total: u32,
}

/// A mean given in the text.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabMean {
    /// Where in the thesis.
    pub source: String,
    /// The `trials.csv` metric.
    pub metric: String,
    /// The condition.
    pub condition: String,
    /// The mean, in the metric's unit.
    pub mean: f64,
}

/// One of Tables 5.1–5.3.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SummaryTable {
    /// The table's number, e.g. `5.1`.
    pub id: String,
    /// Where in the thesis.
    pub source: String,
    /// Its caption.
    pub title: String,
    /// The protocol (`case1-wall`, `case2-obstacle`).
    pub protocol: String,
    /// The `trials.csv` metric.
    pub metric: String,
    /// One row per condition.
    pub rows: Vec<SummaryRow>,
}

/// A row of a summary table: n, mean, sample SD, min, max.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SummaryRow {
    /// The condition (Ty1–Ty4).
    pub condition: String,
    /// Trials.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample SD (`n − 1`).
    pub sd: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

/// A count in the text: `count` of `of` trials.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Count {
    /// Where in the thesis.
    pub source: String,
    /// The protocol.
    pub protocol: String,
    /// The `trials.csv` 0/1 column counted (`collided`, `target_unreached`).
    pub metric: String,
    /// The condition.
    pub condition: String,
    /// How many.
    pub count: u32,
    /// Out of.
    pub of: u32,
}

/// A printed p-value of a comparison of means (MATLAB's `ttest2`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PValue {
    /// An id, e.g. `5.4-ty4-ty2`.
    pub id: String,
    /// Where in the thesis.
    pub source: String,
    /// The protocol.
    pub protocol: String,
    /// The `trials.csv` metric.
    pub metric: String,
    /// The first sample's condition.
    pub a: String,
    /// The second sample's condition.
    pub b: String,
    /// The claim: `less` (mean a < mean b) or `not-different`.
    pub relation: String,
    /// The tail that gives the printed number: `both` or `left`.
    pub tail: String,
    /// As printed, e.g. `p < 0.036`; empty when the thesis prints none.
    pub printed: String,
}

impl PValue {
    /// The printed bound: (`<` or `>`, the number, its decimals); `None`
    /// when none is printed.
    pub fn bound(&self) -> Option<(char, f64, usize)> {
        let rest = self.printed.strip_prefix("p ")?;
        let mut chars = rest.chars();
        let op = chars.next()?;
        let number = chars.as_str().trim();
        let decimals = number.split('.').nth(1).map_or(0, str::len);
        Some((op, number.parse().ok()?, decimals))
    }
}

impl ThesisData {
    /// Parses and validates the compiled-in fixture.
    pub fn load() -> Result<Self, ExperimentError> {
        let data: Self = toml::from_str(THESIS_TOML).map_err(|e| ExperimentError::Data {
            file: FILE.into(),
            line: 0,
            message: e.to_string(),
        })?;
        data.validate()?;
        Ok(data)
    }

    /// Checks each entry: known protocols, n ≥ 2, SD ≥ 0,
    /// min ≤ mean ≤ max, count ≤ of, a printed p of the form `p < x` or
    /// `p > x`, relations and tails known. Errors name the entry.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        let bad = |key: String, message: String| ExperimentError::Protocol {
            file: FILE.into(),
            key,
            message,
        };
        let known = ["lab-task", "case1-wall", "case2-obstacle"];
        for t in &self.tables {
            if !known.contains(&t.protocol.as_str()) {
                return Err(bad(
                    format!("tables[{}].protocol", t.id),
                    t.protocol.clone(),
                ));
            }
            for (i, r) in t.rows.iter().enumerate() {
                let ok = r.n >= 2 && r.sd >= 0.0 && r.min <= r.mean && r.mean <= r.max;
                if !ok {
                    return Err(bad(
                        format!("tables[{}].rows[{i}]", t.id),
                        "needs n ≥ 2, sd ≥ 0 and min ≤ mean ≤ max".into(),
                    ));
                }
            }
        }
        for (i, c) in self.counts.iter().enumerate() {
            if c.count > c.of || !known.contains(&c.protocol.as_str()) {
                return Err(bad(
                    format!("counts[{i}]"),
                    "needs count ≤ of and a known protocol".into(),
                ));
            }
        }
        for p in &self.p_values {
            let relation_ok = ["less", "not-different"].contains(&p.relation.as_str());
            let tail_ok = ["both", "left"].contains(&p.tail.as_str());
            let printed_ok =
                p.printed.is_empty() || p.bound().is_some_and(|(op, _, _)| op == '<' || op == '>');
            if !(relation_ok && tail_ok && printed_ok && known.contains(&p.protocol.as_str())) {
                return Err(bad(
                    format!("p_values[{}]", p.id),
                    "relation less|not-different, tail both|left, printed 'p < x' or 'p > x', a known protocol".into(),
                ));
            }
        }
        Ok(())
    }

    /// The row of table `id` (e.g. `5.1`) for `condition`.
    pub fn row(&self, id: &str, condition: &str) -> Option<&SummaryRow> {
        self.tables
            .iter()
            .find(|t| t.id == id)?
            .rows
            .iter()
            .find(|r| r.condition == condition)
    }

    /// The count of `metric` in `condition` of `protocol`.
    pub fn count(&self, protocol: &str, metric: &str, condition: &str) -> Option<&Count> {
        self.counts
            .iter()
            .find(|c| c.protocol == protocol && c.metric == metric && c.condition == condition)
    }

    /// The printed p-value `id`.
    pub fn p_value(&self, id: &str) -> Option<&PValue> {
        self.p_values.iter().find(|p| p.id == id)
    }

    /// The lab task's mean of `metric` in `condition`.
    pub fn lab_mean(&self, metric: &str, condition: &str) -> Option<f64> {
        self.lab_means
            .iter()
            .find(|m| m.metric == metric && m.condition == condition)
            .map(|m| m.mean)
    }
}
