//! Filing a person's trials (`cwa experiment serve`): the trials already
//! in a study's folder, the table written back in a fixed order, and the
//! folder's manifest; and the instructions read to the subject.

use crate::files::run_files::{MANIFEST_JSON, TRIALS_CSV};
use crate::files::trials_table::{parse_trials, trials_csv_of, TrialRow};
use crate::run::protocol::{Protocol, ProtocolFile, Target};
use crate::ExperimentError;
use serde::Serialize;
use std::path::Path;

/// `manifest.json` of a study driven by people: what was run and by whom.
/// (A virtual study's manifest is [`crate::run::runner::manifest_json`].)
#[derive(Debug, Clone, Serialize)]
pub struct PeopleManifest<'a> {
    /// `cwa` and its version.
    pub program: String,
    /// The protocol file as given.
    pub protocol_file: String,
    /// The protocol, as validated.
    pub protocol: &'a ProtocolFile,
    /// Who drove.
    pub drivers: &'static str,
    /// How many subjects have trials filed.
    pub subjects: usize,
    /// Their numbers, ascending.
    pub subject_numbers: Vec<u32>,
    /// No seed: people drove (0, as the virtual studies' field).
    pub seed: u64,
    /// The recordings of interrupted sessions (the process killed, the
    /// disk full), each a finished copy made by `cwa recording recover`
    /// (`sessions/…/session.recovered-N.mcap`); each of those trials was
    /// run again, and its filed row is the run that ended.
    pub recovered_sessions: Vec<String>,
}

/// The recovered recordings under `dir/sessions/`, as paths relative to
/// `dir`, sorted.
fn recovered_sessions(dir: &Path) -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(dir.join("sessions"))
        .into_iter()
        .flatten()
        .flatten()
        .flat_map(|trial| {
            let name = trial.file_name().to_string_lossy().into_owned();
            std::fs::read_dir(trial.path())
                .into_iter()
                .flatten()
                .flatten()
                .map(|f| f.file_name().to_string_lossy().into_owned())
                .filter(|f| f.starts_with("session.recovered-") && f.ends_with(".mcap"))
                .map(move |f| format!("sessions/{name}/{f}"))
                .collect::<Vec<_>>()
        })
        .collect();
    out.sort();
    out
}

/// The trials already filed in `dir/trials.csv` (other subjects, earlier
/// sessions); none when the file does not exist yet.
pub fn filed(dir: &Path) -> Result<Vec<TrialRow>, ExperimentError> {
    let f = dir.join(TRIALS_CSV);
    if !f.exists() {
        return Ok(Vec::new());
    }
    let text = cwa_scenario::files::read_text(&f)?;
    parse_trials(&text, &f.display().to_string())
}

/// Writes `rows` to `dir/trials.csv`, sorted by subject, the protocol's
/// order of conditions and trial, and `dir/manifest.json`, each
/// atomically.
pub fn write_filed(
    dir: &Path,
    protocol: &Protocol,
    rows: &mut [TrialRow],
) -> Result<(), ExperimentError> {
    let order: Vec<&str> = protocol
        .conditions()
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    let rank = |c: &str| order.iter().position(|o| *o == c).unwrap_or(usize::MAX);
    rows.sort_by(|a, b| {
        (a.subject, rank(&a.condition), a.trial).cmp(&(b.subject, rank(&b.condition), b.trial))
    });
    cwa_scenario::files::write_atomic(&dir.join(TRIALS_CSV), trials_csv_of(rows).as_bytes())?;
    let mut subjects: Vec<u32> = rows.iter().map(|r| r.subject).collect();
    subjects.sort_unstable();
    subjects.dedup();
    let manifest = PeopleManifest {
        program: format!("cwa {}", env!("CARGO_PKG_VERSION")),
        protocol_file: protocol.source.display().to_string(),
        protocol: &protocol.file,
        drivers: "people (cwa experiment serve)",
        subjects: subjects.len(),
        subject_numbers: subjects,
        seed: 0,
        recovered_sessions: recovered_sessions(dir),
    };
    let text = serde_json::to_string_pretty(&manifest)
        .map_err(crate::error::encode_err("manifest.json"))?;
    cwa_scenario::files::write_atomic(&dir.join(MANIFEST_JSON), text.as_bytes())?;
    Ok(())
}

/// What the subject is told before a trial of `condition`: the
/// condition, whether to look, the force feedback and the target.
pub fn instructions(p: &Protocol, condition: usize) -> String {
    let Some(c) = p.conditions().get(condition) else {
        return String::new();
    };
    let eyes = if c.vision {
        "you may look at the room and the GUI"
    } else {
        "close your eyes before the chair moves (no vision)"
    };
    let force = if c.force_feedback {
        "force feedback ON"
    } else {
        "force feedback OFF"
    };
    let target = match &p.target {
        Target::CrossLine(l) => {
            format!("get the front across the line '{l}' without touching anything")
        }
        Target::PassLine(l) => {
            format!("pass through '{l}' without touching anything, to the end of the path")
        }
        Target::Reach(r) => format!(
            "reach ({:.1}, {:.1}) m without touching anything",
            r.x_m, r.y_m
        ),
    };
    format!("{}: {}; {eyes}; {force}; {target}", c.name, c.description)
}
