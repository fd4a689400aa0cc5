//! Errors of the map layer.

use thiserror::Error;

/// A map that cannot be used; says what and where.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MapError {
    /// A file that cannot be read.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A field of the map's YAML out of range or missing.
    #[error("{source_name}: {field}: {message}")]
    Field {
        /// The YAML file (or `"map"` for a grid built in memory).
        source_name: String,
        /// The field, e.g. `resolution`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// An image that cannot be decoded into cells.
    #[error("{path}: {message}")]
    Image {
        /// The image file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

pub(crate) fn field(source_name: &str, field: &str, message: impl Into<String>) -> MapError {
    MapError::Field {
        source_name: source_name.into(),
        field: field.into(),
        message: message.into(),
    }
}
