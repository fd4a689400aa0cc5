//! Errors of the runtime layer.

use crate::ports::BaseError;
use thiserror::Error;

/// A cycle that cannot be set up, or a change the loop refused.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RuntimeError {
    /// A parameter out of range (names the field).
    #[error(transparent)]
    Param(#[from] cwa_control::ParamError),
    /// A world parameter out of range (names the field).
    #[error(transparent)]
    World(#[from] cwa_world::WorldError),
    /// A restart asked while the chair moves.
    #[error("the chair is moving: a restart is taken only at rest")]
    Moving,
    /// A loop setting out of range (names the flag).
    #[error("{flag} {message}")]
    Loop {
        /// The flag, e.g. `--rate-hz`.
        flag: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The base refused the restart's pose.
    #[error("the base refused the new pose: {0}")]
    Base(#[from] BaseError),
}
