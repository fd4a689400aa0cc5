//! Errors of the tuning layer.

use thiserror::Error;

/// Why a Riccati, Lyapunov or H2 problem could not be solved.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TuningError {
    /// A matrix has the wrong shape.
    #[error("{matrix} must be {expected}, got {rows}×{cols}")]
    Shape {
        /// Which matrix.
        matrix: &'static str,
        /// What was expected.
        expected: String,
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
    },
    /// A matrix holds NaN or infinity.
    #[error("{matrix} has a non-finite entry")]
    NonFinite {
        /// Which matrix.
        matrix: &'static str,
    },
    /// `R` (here `D̃₂ᵀD̃₂`) is not symmetric positive definite.
    #[error(
        "R (D̃₂ᵀD̃₂) is singular or not positive definite: the control weight must be invertible"
    )]
    SingularR,
    /// `(A, B)` is not stabilisable: an unstable mode cannot be reached.
    #[error("(A, B) is not stabilisable: the mode with eigenvalue {re:+.4}{im:+.4}i cannot be moved by the input")]
    NotStabilisable {
        /// Real part of the eigenvalue.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
    /// No stabilising solution (e.g. an undetectable mode on the imaginary axis).
    #[error("no stabilising solution: {0}")]
    NoStabilisingSolution(String),
    /// A parameter is out of range.
    #[error("{name}: {message}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
}
