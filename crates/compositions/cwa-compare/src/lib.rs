//! The thesis's comparisons, reproduced on the simulator.
//!
//! Each comparison runs the simulator over a small grid of parameters round
//! a reconstruction of the thesis's figure (the thesis does not give every
//! parameter), measures what the figure claims, draws PNG figures and
//! writes its part of `REPORT.md`. Every comparison runs twice: with the
//! thesis's own presets and units (`Setting::Thesis`) and with the `chair`
//! preset and its physical limits (`Setting::Chair`). A claim that does not
//! hold somewhere in the grid is reported with its numbers, never hidden.
//!
//! | name | figure | what it compares |
//! |---|---|---|
//! | `fig3-28` | Fig. 3.28 | Brent's original (old) EPC vs the new EPC under a switching sideways push |
//! | `fig3-20` | Fig. 3.20 | initial angular error vs distance to reach the path |
//! | `fig4-3` | Fig. 4.3 | the nonlinear EPC's steady restoring force vs distance |
//! | `fig4-7` | Figs. 4.5, 4.7 | linear vs nonlinear EPC under a steady full push |
//! | `fig4-6` | Fig. 4.6 | the nearest-point reset on a sharp bend |
//! | `samson` | sections 3.5.1, 3.5.3 | Samson's controller vs the new EPC on a curve, centre of curvature included |
//! | `h2-disturbance` | section 4.2 | the H2 cost under an equivalent disturbance over a grid of gains, and at equal control effort |
//! | `eq3-26` | eq. 3.26 | the steady offset under a sideways push on arcs, for each pairing of desired point and bias |
//!
//! Every claim is decided by a measure that a wrong implementation would
//! fail, stated in the report's "How each claim is decided"; every
//! simulating comparison also checks the exit guard: no guarded
//! run enters the singular region more than once per start or push
//! reversal ([`runner::guard_claim`]).

mod comparison;
mod eq3_26;
mod error;
mod fig3_20;
mod fig3_28;
mod fig4_3;
mod fig4_6;
mod fig4_7;
mod figures;
mod h2_disturbance;
mod metrics;
mod obstacle_force_plot;
mod report;
pub mod runner;
mod samson_vs_epc;
mod tune_h2;
mod verdict;

pub use comparison::{Claim, Comparison, Figure, Setting, Table};
pub use cwa_sim::plot::draw_figure;
pub use eq3_26::anti_stiffness_offset;
pub use error::CompareError;
pub use obstacle_force_plot::obstacle_force;
pub use report::write_report;
pub use tune_h2::{tune_h2, H2Request};
pub use verdict::{all_hold, failing_claims, summary_lines};

/// The names of the shipped comparisons, in report order.
pub const COMPARISONS: [&str; 8] = [
    "fig3-28",
    "fig3-20",
    "eq3-26",
    "fig4-3",
    "fig4-7",
    "fig4-6",
    "samson",
    "h2-disturbance",
];

/// Every comparison with what it compares, in report order (the names are
/// [`COMPARISONS`]).
pub const DESCRIPTIONS: [(&str, &str); 8] = [
    (
        "fig3-28",
        "old (Brent's original) vs new EPC under a switching sideways push",
    ),
    (
        "fig3-20",
        "initial angular error vs distance to reach the path",
    ),
    (
        "eq3-26",
        "the steady offset under a sideways push on arcs, each desired-point/bias pairing",
    ),
    (
        "fig4-3",
        "the nonlinear EPC's steady restoring force vs distance",
    ),
    (
        "fig4-7",
        "linear vs nonlinear EPC under a steady full push (Figs. 4.5, 4.7)",
    ),
    ("fig4-6", "the nearest-point reset on a sharp bend"),
    (
        "samson",
        "Samson's controller vs the new EPC on a curve, centre of curvature included",
    ),
    (
        "h2-disturbance",
        "the H2 cost under a seeded disturbance: a grid of gains, and equal effort",
    ),
];

/// A comparison file: which comparison and in which settings.
///
/// ```toml
/// comparison = "fig4-7"
/// settings = ["thesis", "chair"]
/// ```
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparisonFile {
    /// One of [`COMPARISONS`], or `all`.
    pub comparison: String,
    /// `thesis`, `chair`, or both (the default).
    #[serde(default = "both")]
    pub settings: Vec<Setting>,
}

fn both() -> Vec<Setting> {
    vec![Setting::Thesis, Setting::Chair]
}

impl ComparisonFile {
    /// Parses a comparison file's text; `label` names it in errors.
    pub fn parse(text: &str, label: &str) -> Result<Self, CompareError> {
        let f: Self = toml::from_str(text).map_err(|e| CompareError::FileSyntax {
            file: label.to_string(),
            message: e.message().to_string(),
        })?;
        if f.comparison != "all" && !COMPARISONS.contains(&f.comparison.as_str()) {
            return Err(CompareError::File {
                file: label.to_string(),
                key: "comparison",
                message: format!(
                    "unknown {:?}; use one of {} or all",
                    f.comparison,
                    COMPARISONS.join(", ")
                ),
            });
        }
        if f.settings.is_empty() {
            return Err(CompareError::File {
                file: label.to_string(),
                key: "settings",
                message: "give at least one of thesis, chair".to_string(),
            });
        }
        Ok(f)
    }

    /// The comparison the command line asks for: `name` (`all` if none)
    /// in `settings` (`thesis`, `chair`, or anything else for both).
    pub fn of_flags(name: Option<&str>, settings: &str) -> Self {
        Self {
            comparison: name.unwrap_or("all").to_string(),
            settings: match settings {
                "thesis" => vec![Setting::Thesis],
                "chair" => vec![Setting::Chair],
                _ => both(),
            },
        }
    }

    /// What `cwa compare` asks for: the comparison file at `file` when one
    /// is given (read and [`Self::parse`]d), else [`Self::of_flags`].
    pub fn of_args(
        name: Option<&str>,
        file: Option<&std::path::Path>,
        settings: &str,
    ) -> Result<Self, CompareError> {
        match file {
            Some(f) => Self::parse(
                &cwa_scenario::files::read_text(f)
                    .map_err(|source| CompareError::ReadFile { source })?,
                &f.display().to_string(),
            ),
            None => Ok(Self::of_flags(name, settings)),
        }
    }

    /// The comparisons it names: every one of [`COMPARISONS`] for `all`.
    pub fn names(&self) -> Vec<&str> {
        if self.comparison == "all" {
            COMPARISONS.to_vec()
        } else {
            vec![self.comparison.as_str()]
        }
    }
}

/// Runs comparison `name` in `setting`.
pub fn run(name: &str, setting: Setting) -> Result<Comparison, CompareError> {
    match name {
        "fig3-28" => fig3_28::run(setting),
        "fig3-20" => fig3_20::run(setting),
        "eq3-26" => eq3_26::run(setting),
        "fig4-3" => fig4_3::run(setting),
        "fig4-7" => fig4_7::run(setting),
        "fig4-6" => fig4_6::run(setting),
        "samson" => samson_vs_epc::run(setting),
        "h2-disturbance" => h2_disturbance::run(setting),
        _ => Err(CompareError::UnknownComparison {
            name: name.to_string(),
        }),
    }
}

/// `cwa compare --help`'s after-text, from the comparisons' own list.
pub fn help() -> String {
    let mut s = String::from("COMPARISONS\n");
    for (name, what) in DESCRIPTIONS {
        s.push_str(&format!("  {name:<15} {what}\n"));
    }
    s.push_str(
        "
Each runs with the thesis's presets (setting \"thesis\") and with the chair presets
and their physical limits (\"chair\"), over a small grid round the reconstruction.
The report states which claims hold, with the numbers, and how each is decided.
Every simulating comparison also checks that no run with the exit guard enters the
singular region more than once per start or push reversal.
With --strict the command exits 1 after the report, naming each claim that does
not hold; without it, it exits 0 either way.

COMPARISON FILE (TOML)
  comparison = \"fig4-7\"          # or \"all\"
  settings = [\"thesis\", \"chair\"]
",
    );
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn descriptions_name_every_comparison_in_order() {
        let names: Vec<&str> = super::DESCRIPTIONS.iter().map(|d| d.0).collect();
        assert_eq!(names, super::COMPARISONS.to_vec());
    }
}
