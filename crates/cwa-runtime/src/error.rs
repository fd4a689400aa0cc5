//! Errors of the runtime layer.

use thiserror::Error;

/// A cycle that cannot be set up, or a supervisor request refused.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RuntimeError {
    /// A parameter out of range (names the field).
    #[error(transparent)]
    Param(#[from] cwa_control::ParamError),
    /// A world parameter out of range (names the field).
    #[error("{0}")]
    World(String),
}

impl From<cwa_world::WorldError> for RuntimeError {
    fn from(e: cwa_world::WorldError) -> Self {
        RuntimeError::World(e.to_string())
    }
}
