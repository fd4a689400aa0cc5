//! Errors of the control layer.

use thiserror::Error;

/// A parameter that is out of its valid range; `field` names it as it is
/// spelt in a scenario or preset file.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{field}: {message}")]
pub struct ParamError {
    /// The field, e.g. `controller.p` or `chair.v_max_mps`.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl ParamError {
    /// Makes an error for `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Checks `value` is finite and `> 0`.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must be a finite number > 0, got {value}"),
        ))
    }
}

/// Checks `value` is finite and `≥ 0`.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must be a finite number ≥ 0, got {value}"),
        ))
    }
}

/// Checks `lo ≤ value ≤ hi` and finite.
pub(crate) fn in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!("must be between {lo} and {hi}, got {value}"),
        ))
    }
}
