//! Guide paths for the Collaborative Wheelchair Assistant (CWA).
//!
//! A guide path is a clamped B-spline through user control points (thesis
//! section 3.4, reading thesis note 15), re-parameterised by arc length `s ∈ [0, L]`
//! in metres. Everything here is pure geometry: no I/O, no clock.
//!
//! * [`BSpline`]: the clamped B-spline of degree `min(3, n − 1)` with uniform
//!   interior knots, evaluated with de Boor's algorithm and its hodographs.
//! * [`GuidePath`]: arc-length queries (position, unit tangent `T_d`, signed
//!   curvature `κ_d`, `dκ_d/ds`), global nearest point and a
//!   [`PathTracker`] for the per-step local projection whose cost does not grow
//!   with the number of control points (thesis note 9).
//! * [`fit`]: least-squares fit of a B-spline to a recorded polyline
//!   (walk-through programming, section 3.4).
//! * [`PathFile`]: the TOML/JSON path file format, parsed and validated.
//! * [`builder`]: small paths for tests and demos (`straight(2.0)`, …).
//!
//! Frames follow ROS REP 103: x forward, y left, angles counter-clockwise in
//! radians; curvature is positive when the path turns left.
// The maths floor: no unsafe code, and no I/O, clock or thread
// (`clippy.toml`'s disallowed methods; ARCHITECTURE.md).
#![forbid(unsafe_code)]

mod arc_length;
mod bspline;
pub mod builder;
mod error;
mod file;
pub mod fit;
mod guide_path;
mod nearest;
pub mod serde_points;
mod vec2;
pub mod walkthrough;

pub use bspline::BSpline;
pub use error::PathError;
pub use file::{PathFile, PathFormat};
pub use guide_path::{GuidePath, PathSample};
pub use nearest::PathTracker;
pub use vec2::{cross, rot90, Vec2};
