//! Errors of the simulation layer.

use thiserror::Error;

/// A scenario that cannot be run, or an output that cannot be written.
#[derive(Debug, Error)]
pub enum SimError {
    /// A scenario file that does not parse or validate: names the file, the
    /// key and what is wrong.
    #[error("{file}: {key}: {message}")]
    Scenario {
        /// The scenario file (or `<inline>`).
        file: String,
        /// The offending key, e.g. `controller.p` or `input.keyframes[2].t_s`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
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
