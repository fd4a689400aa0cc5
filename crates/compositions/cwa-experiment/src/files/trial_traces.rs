//! Where a run's traces are, for the figures: `traces.parquet` when the
//! run folder has one (`cwa experiment run`), else one CSV per trial in
//! `trials/` (a person's trials filed by `cwa experiment serve`).

use crate::error::ExperimentError;
use crate::files::run_files::{trace_name, TRACES_DIR, TRACES_PARQUET};
use crate::files::traces_file::TracesReader;
use cwa_sim::trace_reader::TracePoses;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A run folder's traces.
pub enum TrialTraces {
    /// `traces.parquet` and its row group of each `(subject, condition,
    /// trial)`.
    Parquet {
        /// The file.
        reader: TracesReader,
        /// Row group by trial.
        index: HashMap<(u32, String, u32), usize>,
    },
    /// The folder of per-trial CSVs.
    Csv(PathBuf),
}

impl TrialTraces {
    /// The traces of run folder `dir`: its `traces.parquet` if present
    /// (every row group's key read), else its `trials/` folder.
    pub fn open(dir: &Path) -> Result<Self, ExperimentError> {
        let file = dir.join(TRACES_PARQUET);
        if !file.exists() {
            return Ok(Self::Csv(dir.join(TRACES_DIR)));
        }
        let reader = TracesReader::open(&file)?;
        let mut index = HashMap::new();
        for i in 0..reader.row_groups() {
            let k = reader.key(i)?;
            index.insert((k.subject, k.condition, k.trial), i);
        }
        Ok(Self::Parquet { reader, index })
    }

    /// The poses of one trial, `None` when its trace is not there (a run
    /// made with `--no-traces`).
    pub fn poses(
        &self,
        subject: u32,
        condition: &str,
        trial: u32,
    ) -> Result<Option<TracePoses>, ExperimentError> {
        match self {
            Self::Parquet { reader, index } => {
                match index.get(&(subject, condition.to_string(), trial)) {
                    Some(&i) => Ok(Some(reader.poses(i)?.1)),
                    None => Ok(None),
                }
            }
            Self::Csv(dir) => {
                let file = dir.join(trace_name(subject, condition, trial));
                if !file.exists() {
                    return Ok(None);
                }
                Ok(Some(cwa_sim::trace_reader::read_trace(&file)?))
            }
        }
    }
}
