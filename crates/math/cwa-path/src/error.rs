//! Errors of path construction, fitting and path files.

use thiserror::Error;

/// Everything that can be wrong with a guide path or its file.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PathError {
    /// Fewer than two control points.
    #[error("a guide path needs at least 2 control points, got {count}")]
    TooFewPoints {
        /// How many points were given.
        count: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("control point {index} is not finite: ({x}, {y})")]
    NonFinite {
        /// Index of the point (0-based).
        index: usize,
        /// Its x coordinate in metres.
        x: f64,
        /// Its y coordinate in metres.
        y: f64,
    },
    /// Two consecutive control points coincide.
    #[error("control point {index} repeats point {previous} at ({x}, {y}); remove one of them")]
    Repeated {
        /// Index of the repeated point.
        index: usize,
        /// Index of the point it repeats.
        previous: usize,
        /// x in metres.
        x: f64,
        /// y in metres.
        y: f64,
    },
    /// The curve has zero (or numerically zero) length.
    #[error("the guide path has zero length")]
    ZeroLength,
    /// The curve stops and turns back on itself (a cusp: no tangent there).
    #[error("the guide path has a cusp (zero speed, no tangent) near control point {near_index}; move that point")]
    Cusp {
        /// The control point nearest the cusp.
        near_index: usize,
    },
    /// A fitting request that cannot be met.
    #[error("cannot fit a path: {0}")]
    Fit(String),
    /// A path file that does not parse or validate.
    #[error("path file: {0}")]
    File(String),
}

impl PathError {
    /// The control point at fault, where the error names one (for an
    /// editor to mark it).
    pub fn point_index(&self) -> Option<usize> {
        match self {
            Self::NonFinite { index, .. } | Self::Repeated { index, .. } => Some(*index),
            Self::Cusp { near_index } => Some(*near_index),
            _ => None,
        }
    }
}
