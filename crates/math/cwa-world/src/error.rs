//! Errors of the world layer.

use thiserror::Error;

/// A world definition, parameter set or device value that cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum WorldError {
    /// An obstacle that makes no shape; names it.
    #[error("obstacle {name}: {message}")]
    Obstacle {
        /// The obstacle's name (or `#index`).
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A parameter out of range; names the field.
    #[error("{field}: {message}")]
    Parameter {
        /// The field, e.g. `obstacle_force.h_max_m`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A device reading out of its range.
    #[error("joystick {axis} = {value} is outside ±{max} (or not finite)")]
    Device {
        /// `X` or `Y`.
        axis: &'static str,
        /// The value.
        value: f64,
        /// The range.
        max: f64,
    },
}

pub(crate) fn param(field: &str, message: impl Into<String>) -> WorldError {
    WorldError::Parameter {
        field: field.into(),
        message: message.into(),
    }
}
