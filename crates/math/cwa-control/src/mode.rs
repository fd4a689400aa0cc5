//! The control modes.

use crate::error::ParamError;
use serde::{Deserialize, Serialize};

/// The control mode (section 3.3, 3.2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Free Mode (3.3.1): `v` from `F_x`, `ω` from `F_y`, no path.
    Free,
    /// Constrained Mode (3.3.2): Elastic Mode with `β = 0`.
    Constrained,
    /// Elastic Mode (3.3.3): the EPC with the normal force.
    Elastic,
    /// Auto Mode (3.2.3): along the path at a constant speed.
    Auto,
}

impl Mode {
    /// The mode's name as written in files and traces.
    pub fn as_str(&self) -> &'static str {
        match self {
            Mode::Free => "free",
            Mode::Constrained => "constrained",
            Mode::Elastic => "elastic",
            Mode::Auto => "auto",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "free" => Ok(Mode::Free),
            "constrained" => Ok(Mode::Constrained),
            "elastic" => Ok(Mode::Elastic),
            "auto" => Ok(Mode::Auto),
            _ => Err(ParamError::new(
                "controller.mode",
                format!("unknown mode {s:?}; use free, constrained, elastic or auto"),
            )),
        }
    }
}
