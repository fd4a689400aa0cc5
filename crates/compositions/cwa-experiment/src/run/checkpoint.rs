//! A run's progress kept as it goes, so that a run killed (SIGKILL, a
//! power cut) or interrupted (Ctrl-C) at any moment is completed by
//! `--resume` with files byte-identical to an uninterrupted run.
//!
//! `DIR/.resume/` holds `run.json` (the run's manifest: protocol, seed,
//! subjects, parameters; a resume of other settings is refused) and, for
//! each finished trial `i` of the plan (its index in the run's part), its
//! result `i.json` and, with traces, its encoded row group `i.parquet`,
//! each written atomically once its chunk of trials is done. The traces
//! file is rebuilt from them on resume (every trial's row group is bytes
//! that depend on its seed alone), so nothing of an interrupted
//! `traces.parquet.partial` is trusted. The folder is removed once the
//! run's files are all written.

use crate::error::ExperimentError;
use crate::run::trial::TrialResult;
use bytes::Bytes;
use std::path::{Path, PathBuf};

/// The progress folder's name inside a run's `--out` folder.
pub const RESUME_DIR: &str = ".resume";
const RUN_JSON: &str = "run.json";

/// A run's progress folder (see the module's docs).
#[derive(Debug)]
pub struct Checkpoint {
    dir: PathBuf,
}

fn bad(dir: &Path, message: String) -> ExperimentError {
    ExperimentError::Parameter {
        name: format!("--out {}", dir.display()),
        message,
    }
}

impl Checkpoint {
    /// The progress folder of the run in `out` whose manifest is `run`:
    /// made for a new run; with `resume`, the one an earlier run of the
    /// same settings left (refused when its settings differ). A folder
    /// holding an unfinished run is refused without `resume`, saying how
    /// much of it is done: nothing of it is thrown away.
    pub fn open(
        out: &Path,
        run: &str,
        resume: bool,
        total: usize,
    ) -> Result<Self, ExperimentError> {
        let dir = out.join(RESUME_DIR);
        let kept = std::fs::read_to_string(dir.join(RUN_JSON)).ok();
        match (kept, resume) {
            (Some(_), false) => {
                let done = Self { dir }.done();
                Err(bad(out, format!(
                    "holds an unfinished run ({done} of {total} trials done): add --resume to complete it, or choose another --out"
                )))
            }
            (Some(earlier), true) if earlier != run => Err(bad(
                out,
                "holds an unfinished run of other settings (its .resume/run.json): resume it with the same protocol, seed, subjects and options, or choose another --out".into(),
            )),
            (Some(_), true) => Ok(Self { dir }),
            (None, _) => {
                std::fs::create_dir_all(&dir).map_err(crate::error::io_err(&dir))?;
                cwa_scenario::files::write_atomic(&dir.join(RUN_JSON), run.as_bytes())?;
                Ok(Self { dir })
            }
        }
    }

    /// How many trials are kept.
    pub fn done(&self) -> usize {
        std::fs::read_dir(&self.dir).map_or(0, |d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".json") && !n.starts_with('.') && n != RUN_JSON)
                .count()
        })
    }

    /// Trial `i`'s kept result and row group (`None`: not done, or kept
    /// without the traces that are now wanted).
    pub fn load(
        &self,
        i: usize,
        traces: bool,
    ) -> Result<Option<(TrialResult, Option<Bytes>)>, ExperimentError> {
        let json = self.dir.join(format!("{i}.json"));
        let Ok(text) = std::fs::read_to_string(&json) else {
            return Ok(None);
        };
        let r: TrialResult = serde_json::from_str(&text).map_err(|e| ExperimentError::Data {
            file: json.display().to_string(),
            line: e.line(),
            message: e.to_string(),
        })?;
        if !traces {
            return Ok(Some((r, None)));
        }
        match std::fs::read(self.dir.join(format!("{i}.parquet"))) {
            Ok(b) => Ok(Some((r, Some(Bytes::from(b))))),
            Err(_) => Ok(None),
        }
    }

    /// Keeps trial `i`'s result and row group: the row group first, so a
    /// kept result always has its traces.
    pub fn save(
        &self,
        i: usize,
        r: &TrialResult,
        encoded: Option<&Bytes>,
    ) -> Result<(), ExperimentError> {
        if let Some(b) = encoded {
            cwa_scenario::files::write_atomic(&self.dir.join(format!("{i}.parquet")), b)?;
        }
        let text =
            serde_json::to_string(r).map_err(crate::error::encode_err("a trial's result"))?;
        cwa_scenario::files::write_atomic(&self.dir.join(format!("{i}.json")), text.as_bytes())?;
        Ok(())
    }

    /// The run's files are written: the progress goes.
    pub fn finish(self) -> Result<(), ExperimentError> {
        std::fs::remove_dir_all(&self.dir).map_err(crate::error::io_err(&self.dir))
    }
}
