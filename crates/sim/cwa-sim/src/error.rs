//! Errors of the simulation layer.

use thiserror::Error;

/// A scenario that cannot be run, or an output that cannot be written.
#[derive(Debug, Error)]
pub enum SimError {
    /// A scenario that is not valid for this run, or a file it names, or a
    /// shared file helper's failure ([`cwa_scenario::ScenarioError`]).
    #[error(transparent)]
    Scenario(#[from] cwa_scenario::ScenarioError),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A recording (MCAP) that could not be written or read.
    #[error("{path}: {source}")]
    Mcap {
        /// The recording.
        path: String,
        /// The MCAP library's error.
        #[source]
        source: mcap::McapError,
    },
    /// A data file (a trace) that does not parse: the file, its 1-based
    /// line and what is wrong.
    #[error("{file}:{line}: {message}")]
    Data {
        /// The file.
        file: String,
        /// The line, from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The live loop refused its settings (its rate, its staleness bound).
    #[error("the live loop: {0}")]
    Loop(#[source] cwa_runtime::RuntimeError),
    /// A run too long to keep in memory: stream it instead.
    #[error("{scenario}: sim.duration_s: {steps} steps are more than the {max} kept in memory; stream the run (cwa sim does)")]
    TooLongForMemory {
        /// The scenario's name.
        scenario: String,
        /// The run's steps.
        steps: u64,
        /// The most kept in memory.
        max: u64,
    },
    /// Drawing a plot failed.
    #[error("plot {path}: {message}")]
    Plot {
        /// The image file.
        path: String,
        /// The cause.
        message: String,
    },
    /// A folder or a file in it refused (a link, a second name) or not
    /// written; the message names both.
    #[error(transparent)]
    Folder(#[from] cwa_folder::FolderError),
}
