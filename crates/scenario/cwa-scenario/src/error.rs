//! Errors of the scenario layer: a file that is not a valid scenario, a
//! file that cannot be read or written.

use thiserror::Error;

/// A scenario (or a path, preset or map it names) that is not valid, or a
/// file that cannot be read or written.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// A scenario file that does not parse or validate: names the file, the
    /// key and what is wrong.
    #[error("{file}: {key}: {message}")]
    Invalid {
        /// The scenario file (or `<inline>`).
        file: String,
        /// The offending key, e.g. `controller.p` or `input.keyframes[2].t_s`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A part the scenario names (its path, its preset file, its map, its
    /// world, its controller) that the part's own crate refused: the
    /// file, the key that names the part, and the refusal kept as the
    /// cause.
    #[error("{file}: {key}: {source}")]
    Part {
        /// The scenario file (or the path or preset file).
        file: String,
        /// The key that names the part, e.g. `path.file`.
        key: String,
        /// The part's own error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A folder or a file in it refused (a link, a second name) or not
    /// written; the message names both.
    #[error(transparent)]
    Folder(#[from] cwa_folder::FolderError),
}

impl ScenarioError {
    /// [`ScenarioError::Part`]: the part of `file` under `key` that its own
    /// crate refused, `source` kept as the cause.
    pub fn part(
        file: &str,
        key: impl Into<String>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Self::Part {
            file: file.to_string(),
            key: key.into(),
            source: Box::new(source),
        }
    }
}
