//! `cwa experiment analyze DIR`: reads a run's `trials.csv`, `scene.json`
//! and `manifest.json` and writes its statistics (`stats.csv`,
//! `ttests.csv`: [`crate::analysis::stats`]), its figures ([`crate::analysis::figures`]) and
//! `report.md` ([`crate::analysis::report`]); with the thesis beside it,
//! `thesis.md` and `thesis.csv` ([`crate::analysis::against_thesis`]).
//!
//! This module is at the top of the analysis: it uses the others and none
//! of them uses it. The items of `trials.csv` ([`crate::files::trials_table`])
//! and of the statistics are re-exported here under their usual paths.

use crate::analysis::against_thesis::{write_against_thesis, ThesisSummary};
use crate::error::{io_err, ExperimentError};
use crate::files::run_files::{
    MANIFEST_JSON, REPORT_MD, SCENE_JSON, STATS_CSV, THESIS_CSV, THESIS_MD, TRIALS_CSV, TTESTS_CSV,
};
use crate::files::scene_file::SceneFile;
use cwa_scenario::files::{read_text, write_atomic};
use std::path::Path;

pub use crate::analysis::stats::{analyse, stats_csv, ttests_csv, Analysis, StatLine, TTestLine};
pub use crate::files::trials_table::{parse_trials, trials_csv_of, TrialRow, METRICS};

/// What `analyze` wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The analysis.
    pub analysis: Analysis,
    /// The figure files (names inside the directory).
    pub figures: Vec<String>,
    /// The findings that hold, when the run was set beside the thesis.
    pub thesis: Option<ThesisSummary>,
}

impl Written {
    /// Every file written, as (what with a colon, name inside the
    /// directory, a note), in the order written; `thesis.md`'s note is the
    /// findings' summary, e.g. ` (case1-wall: 4 of 6 findings hold)`, the
    /// others' empty.
    pub fn files(&self) -> Vec<(String, String, String)> {
        let file = |what: &str, name: &str| (format!("{what}:"), name.to_string(), String::new());
        let mut out = vec![file("stats", STATS_CSV), file("t-tests", TTESTS_CSV)];
        out.extend(self.figures.iter().map(|f| file("figure", f)));
        out.push(file("report", REPORT_MD));
        if let Some(t) = &self.thesis {
            let note = format!(" ({}: {t})", t.protocol);
            out.push(("thesis:".into(), THESIS_MD.into(), note));
            out.push(file("thesis", THESIS_CSV));
        }
        out
    }
}

/// Reads `scene.json`; a malformed file is refused with its line.
fn read_scene(file: &Path) -> Result<SceneFile, ExperimentError> {
    let text = read_text(file)?;
    serde_json::from_str(&text).map_err(|e| ExperimentError::Data {
        file: file.display().to_string(),
        line: e.line(),
        message: e.to_string(),
    })
}

/// Reads `dir/trials.csv` (and `dir/scene.json`, `dir/trials/` for the
/// figures) and writes `stats.csv`, `ttests.csv`, the figures and
/// `report.md` into `dir`, each atomically.
pub fn analyze_dir(dir: &Path) -> Result<Written, ExperimentError> {
    analyze_dir_with(dir, false)
}

/// [`analyze_dir`], and with `against_thesis` also `thesis.md` and
/// `thesis.csv` ([`crate::analysis::against_thesis::write_against_thesis`]).
pub fn analyze_dir_with(dir: &Path, against_thesis: bool) -> Result<Written, ExperimentError> {
    let trials_path = dir.join(TRIALS_CSV);
    let text = read_text(&trials_path)?;
    let trials = parse_trials(&text, &trials_path.display().to_string())?;
    let scene = read_scene(&dir.join(SCENE_JSON))?;
    let analysis = analyse(trials, &scene.conditions);
    write_atomic(&dir.join(STATS_CSV), stats_csv(&analysis).as_bytes())?;
    write_atomic(&dir.join(TTESTS_CSV), ttests_csv(&analysis).as_bytes())?;
    let figures = crate::analysis::figures::draw_all(dir, &analysis, &scene)?;
    let manifest_path = dir.join(MANIFEST_JSON);
    let manifest = std::fs::read_to_string(&manifest_path).map_err(io_err(&manifest_path))?;
    let report = crate::analysis::report::report_md(&analysis, &figures, &manifest);
    write_atomic(&dir.join(REPORT_MD), report.as_bytes())?;
    let thesis = if against_thesis {
        Some(write_against_thesis(dir, &analysis.trials)?)
    } else {
        None
    };
    Ok(Written {
        analysis,
        figures,
        thesis,
    })
}
