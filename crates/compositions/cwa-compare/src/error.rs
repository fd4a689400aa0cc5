//! Errors of the comparison layer.

use std::path::PathBuf;
use thiserror::Error;

/// Errors of the comparison layer: each names what failed (the comparison,
/// the run, the file or key) and carries its cause.
#[derive(Debug, Error)]
pub enum CompareError {
    /// Claims that do not hold, when every claim must (`cwa compare
    /// --strict`, [`crate::all_hold`]).
    #[error("{} of {total} claims do not hold: {}", failing.len(), failing.join("; "))]
    ClaimsDoNotHold {
        /// Each claim that does not hold, as `NAME (SETTING): TEXT`.
        failing: Vec<String>,
        /// How many claims were checked.
        total: usize,
    },
    /// A comparison asked for by a name that is not one of
    /// [`crate::COMPARISONS`].
    #[error(
        "unknown comparison {name:?}; use one of {} or all",
        crate::COMPARISONS.join(", ")
    )]
    UnknownComparison {
        /// The name asked for.
        name: String,
    },
    /// A comparison file that is not valid TOML or has a key of the wrong
    /// type or an unknown key (the message names it).
    #[error("{file}: {message}")]
    FileSyntax {
        /// The comparison file.
        file: String,
        /// What the TOML reader found wrong.
        message: String,
    },
    /// A comparison file that could not be read.
    #[error("reading the comparison file: {source}")]
    ReadFile {
        /// Why reading it failed (names the file).
        source: cwa_scenario::ScenarioError,
    },
    /// A comparison file whose key has a value that is not allowed.
    #[error("{file}: {key}: {message}")]
    File {
        /// The comparison file.
        file: String,
        /// The offending key (`comparison`, `settings`).
        key: &'static str,
        /// What is wrong with its value.
        message: String,
    },
    /// A preset a comparison uses is not there.
    #[error("{comparison}: {source}")]
    Preset {
        /// The comparison.
        comparison: &'static str,
        /// The lookup's error (names the preset).
        source: cwa_control::ParamError,
    },
    /// A comparison's guide path could not be built.
    #[error("{comparison} path: {source}")]
    Path {
        /// The comparison.
        comparison: &'static str,
        /// Why the path was refused.
        source: cwa_path::PathError,
    },
    /// The scenario of one run was refused.
    #[error("{run}: {source}")]
    Scenario {
        /// The run's label.
        run: String,
        /// Why it was refused.
        source: cwa_scenario::ScenarioError,
    },
    /// One run failed in the simulator.
    #[error("{run}: {source}")]
    Simulation {
        /// The run's label.
        run: String,
        /// Why it failed.
        source: cwa_sim::SimError,
    },
    /// One run ended before its first step.
    #[error("{run}: the run has no step")]
    EmptyRun {
        /// The run's label.
        run: String,
    },
    /// A run or point a comparison picks out of its grid is not in it.
    #[error("{comparison}: the chosen {what} is not in the grid")]
    NotInGrid {
        /// The comparison.
        comparison: &'static str,
        /// What was chosen (`half-period`, `ramp`, …).
        what: &'static str,
    },
    /// A grid or family of runs a comparison searches is empty.
    #[error("{comparison}: empty {what}")]
    EmptyGrid {
        /// The comparison.
        comparison: &'static str,
        /// Which grid (`grid`, `family`).
        what: &'static str,
    },
    /// The report's directory could not be made.
    #[error("{}: {source}", path.display())]
    Io {
        /// The directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error("figure {file}: {source}")]
    Figure {
        /// The figure's file name within the report's directory.
        file: String,
        /// Why drawing it failed (names the image file).
        source: cwa_sim::SimError,
    },
    /// A flag's value out of its range (`cwa tune h2`).
    #[error("{flag}: {message}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// What is wrong with its value.
        message: String,
    },
    /// The H2 tuning refused its inputs or failed.
    #[error("H2 tuning: {source}")]
    Tuning {
        /// Why.
        source: cwa_control::tuning::TuningError,
    },
    /// Obstacle-force curve parameters out of range.
    #[error("obstacle-force curves: {source}")]
    ForceCurve {
        /// Which parameter, and why.
        source: cwa_world::WorldError,
    },
    /// An output file could not be written.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why (names the file).
        source: cwa_scenario::ScenarioError,
    },
    /// `REPORT.md` could not be written.
    #[error("writing the report: {source}")]
    Report {
        /// The report's file.
        path: PathBuf,
        /// Why writing it failed (names the file).
        source: cwa_scenario::ScenarioError,
    },
}

impl CompareError {
    /// The error for comparison `comparison`'s bad guide path, to be used
    /// with `map_err`.
    pub(crate) fn path(comparison: &'static str) -> impl FnOnce(cwa_path::PathError) -> Self {
        move |source| Self::Path { comparison, source }
    }
}

#[cfg(test)]
mod tests {
    use super::CompareError;

    #[test]
    fn messages_name_what_failed() {
        let e = CompareError::NotInGrid {
            comparison: "fig3-28",
            what: "half-period",
        };
        assert_eq!(
            e.to_string(),
            "fig3-28: the chosen half-period is not in the grid"
        );
        let e = CompareError::path("samson")(cwa_path::PathError::TooFewPoints { count: 1 });
        assert_eq!(
            e.to_string(),
            "samson path: a guide path needs at least 2 control points, got 1"
        );
        let e = CompareError::EmptyRun {
            run: "EPC from l₀ = 0.5".into(),
        };
        assert_eq!(e.to_string(), "EPC from l₀ = 0.5: the run has no step");
        let e = CompareError::Preset {
            comparison: "fig4-7",
            source: cwa_control::preset("nope").unwrap_err(),
        };
        assert!(
            e.to_string()
                .starts_with("fig4-7: controller.preset: unknown preset \"nope\""),
            "{e}"
        );
    }

    #[test]
    fn a_report_directory_that_cannot_be_made_is_named() {
        let guard = tempfile::tempdir().unwrap();
        let file = guard.path().join("a-file");
        std::fs::write(&file, b"x").unwrap();
        let dir = file.join("report");
        let e = crate::write_report(&dir, &[]).unwrap_err();
        assert!(
            matches!(&e, CompareError::Io { path, .. } if *path == dir),
            "{e:?}"
        );
        assert!(e.to_string().contains(&dir.display().to_string()), "{e}");
    }
}
