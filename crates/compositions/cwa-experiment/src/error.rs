//! Errors of the experiment layer: each names the file, key or trial.

use thiserror::Error;

/// What went wrong, and where.
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// A protocol file that does not parse or validate.
    #[error("{file}: {key}: {message}")]
    Protocol {
        /// The protocol file.
        file: String,
        /// The offending key, e.g. `conditions[2].mode`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A part a protocol or population file names (its scenario, a
    /// subject's parameters), refused by its own parser or crate: the
    /// file, the key and the refusal kept as the cause.
    #[error("{file}: {key}: {source}")]
    Part {
        /// The protocol or population file.
        file: String,
        /// The key that names the part, e.g. `scenario`.
        key: String,
        /// The part's own error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
    /// A file this layer writes (`manifest.json`, `scene.json`, a fitted
    /// population) that could not be encoded: the machine's fault, not
    /// the input's.
    #[error("encoding {what}: {source}")]
    Encode {
        /// What was being encoded.
        what: String,
        /// The encoder's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
    /// A run stopped (SIGINT, SIGTERM) between two chunks of trials: what
    /// was done is kept, and `--resume` completes it.
    #[error("interrupted: {done} of {total} trials done and kept; rerun with --resume to complete the run")]
    Interrupted {
        /// Trials done.
        done: usize,
        /// Trials in the run (its part).
        total: usize,
    },
    /// A parameter of a command (subjects, seed, sweep values) out of range.
    #[error("{name}: {message}")]
    Parameter {
        /// The parameter, e.g. `--subjects`.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A result file (trials.csv, a trace) that does not parse.
    #[error("{file}:{line}: {message}")]
    Data {
        /// The file.
        file: String,
        /// Its 1-based line (0: the file as a whole).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A scenario, or a file read or written (the scenario layer's
    /// helpers), that failed.
    #[error(transparent)]
    Scenario(#[from] cwa_scenario::ScenarioError),
    /// The simulation layer failed (a run, a recording, a plot).
    #[error(transparent)]
    Sim(#[from] cwa_sim::SimError),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

pub(crate) fn protocol_err(
    file: &str,
    key: impl Into<String>,
    message: impl Into<String>,
) -> ExperimentError {
    ExperimentError::Protocol {
        file: file.to_string(),
        key: key.into(),
        message: message.into(),
    }
}

/// [`ExperimentError::Part`]: the part of `file` under `key`, `source`
/// kept as the cause.
pub(crate) fn part_err(
    file: &str,
    key: impl Into<String>,
    source: impl std::error::Error + Send + Sync + 'static,
) -> ExperimentError {
    ExperimentError::Part {
        file: file.to_string(),
        key: key.into(),
        source: Box::new(source),
    }
}

/// [`ExperimentError::Encode`] of `what`.
pub(crate) fn encode_err<E: std::error::Error + Send + Sync + 'static>(
    what: &str,
) -> impl FnOnce(E) -> ExperimentError + '_ {
    move |source| ExperimentError::Encode {
        what: what.to_string(),
        source: Box::new(source),
    }
}

pub(crate) fn io_err(path: &std::path::Path) -> impl Fn(std::io::Error) -> ExperimentError + '_ {
    move |source| ExperimentError::Io {
        path: path.display().to_string(),
        source,
    }
}
