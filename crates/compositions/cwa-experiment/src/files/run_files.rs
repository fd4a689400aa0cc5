//! The names of the files in a run's folder, shared by the run
//! ([`crate::run::runner`]), the filing of a person's trials ([`crate::files::filing`])
//! and the analysis ([`crate::analysis::analyze`]).

/// The table of every trial ([`crate::files::trials_table`]).
pub const TRIALS_CSV: &str = "trials.csv";

/// What was run ([`crate::run::runner::manifest_json`],
/// [`crate::files::filing::PeopleManifest`]).
pub const MANIFEST_JSON: &str = "manifest.json";

/// What the figures draw ([`crate::files::scene_file::SceneFile`]).
pub const SCENE_JSON: &str = "scene.json";

/// The statistics per metric and condition ([`crate::analysis::stats::stats_csv`]).
pub const STATS_CSV: &str = "stats.csv";

/// The t-tests ([`crate::analysis::stats::ttests_csv`]).
pub const TTESTS_CSV: &str = "ttests.csv";

/// The report ([`crate::analysis::report::report_md`]).
pub const REPORT_MD: &str = "report.md";

/// The run beside the thesis's findings
/// ([`crate::analysis::against_thesis::thesis_md`]).
pub const THESIS_MD: &str = "thesis.md";

/// The same, one row a finding ([`crate::analysis::against_thesis::thesis_csv`]).
pub const THESIS_CSV: &str = "thesis.csv";

/// Every trial's trace of a virtual run ([`crate::files::traces_file`]).
pub const TRACES_PARQUET: &str = "traces.parquet";

/// The folder of the per-trial trace CSVs of a person's trials
/// ([`crate::files::filing`]; read by the analysis when a run has no
/// [`TRACES_PARQUET`]).
pub const TRACES_DIR: &str = "trials";

/// The file name of a trial's trace inside [`TRACES_DIR`]: subject, the
/// condition's name and the trial's number within its condition.
pub fn trace_name(subject: u32, condition: &str, trial: u32) -> String {
    format!("s{subject:03}-{condition}-t{trial:02}.csv")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_names_are_padded() {
        assert_eq!(trace_name(7, "Ty1", 3), "s007-Ty1-t03.csv");
        assert_eq!(trace_name(1234, "A", 100), "s1234-A-t100.csv");
    }
}
