//! Small guide paths for tests, demos and scenario files.
//!
//! The builder walks a nominal centre line (straights and circular arcs) and
//! drops a control point every `spacing_m` (default 0.5 m). The B-spline
//! through them follows the centre line closely but not exactly: on an arc of
//! radius `R` it runs about `spacing²/(6R)` inside (4 mm for R = 10 m).
//!
//! ```
//! use cwa_path::builder::PathBuilder;
//! let path = PathBuilder::new().straight(2.0).left_turn(3.0, std::f64::consts::FRAC_PI_2).build().unwrap();
//! assert!((path.length_m() - (2.0 + 3.0 * std::f64::consts::FRAC_PI_2)).abs() < 0.05);
//! ```

use crate::{GuidePath, PathError, Vec2};

/// Builds a path from straights and arcs.
#[derive(Debug, Clone, PartialEq)]
pub struct PathBuilder {
    points: Vec<Vec2>,
    heading_rad: f64,
    spacing_m: f64,
}

impl Default for PathBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl PathBuilder {
    /// Starts at the origin heading along +x.
    pub fn new() -> Self {
        Self::start(0.0, 0.0, 0.0)
    }

    /// Starts at `(x_m, y_m)` with heading `heading_rad`.
    pub fn start(x_m: f64, y_m: f64, heading_rad: f64) -> Self {
        Self {
            points: vec![Vec2::new(x_m, y_m)],
            heading_rad,
            spacing_m: 0.5,
        }
    }

    /// Sets the control-point spacing (metres, > 0) for what follows.
    pub fn spacing(mut self, spacing_m: f64) -> Self {
        if spacing_m.is_finite() && spacing_m > 0.0 {
            self.spacing_m = spacing_m;
        }
        self
    }

    fn last(&self) -> Vec2 {
        self.points[self.points.len() - 1]
    }

    /// A straight of `length_m` along the current heading.
    pub fn straight(mut self, length_m: f64) -> Self {
        let n = (length_m.abs() / self.spacing_m).ceil().max(1.0) as usize;
        let start = self.last();
        let dir = Vec2::new(self.heading_rad.cos(), self.heading_rad.sin());
        for k in 1..=n {
            self.points
                .push(start + dir * (length_m * k as f64 / n as f64));
        }
        self
    }

    /// An arc of `radius_m` turning through `angle_rad` (> 0 turns left,
    /// < 0 turns right).
    pub fn arc(mut self, radius_m: f64, angle_rad: f64) -> Self {
        let r = radius_m.abs();
        let n = (r * angle_rad.abs() / self.spacing_m).ceil().max(1.0) as usize;
        let start = self.last();
        let side = angle_rad.signum();
        let h0 = self.heading_rad;
        let centre = start + Vec2::new(-h0.sin(), h0.cos()) * (side * r);
        for k in 1..=n {
            let h = h0 + angle_rad * k as f64 / n as f64;
            self.points
                .push(centre + Vec2::new(h.sin(), -h.cos()) * (side * r));
        }
        self.heading_rad = h0 + angle_rad;
        self
    }

    /// A left (counter-clockwise) turn.
    pub fn left_turn(self, radius_m: f64, angle_rad: f64) -> Self {
        self.arc(radius_m, angle_rad.abs())
    }

    /// A right (clockwise) turn.
    pub fn right_turn(self, radius_m: f64, angle_rad: f64) -> Self {
        self.arc(radius_m, -angle_rad.abs())
    }

    /// The control points so far.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// Builds the guide path.
    pub fn build(self) -> Result<GuidePath, PathError> {
        GuidePath::new(&self.points)
    }
}

/// A straight path of `length_m` along +x from the origin.
pub fn straight(length_m: f64) -> Result<GuidePath, PathError> {
    PathBuilder::new().straight(length_m).build()
}

/// A left arc of `radius_m` through `angle_rad` from the origin, heading +x.
pub fn left_turn(radius_m: f64, angle_rad: f64) -> Result<GuidePath, PathError> {
    PathBuilder::new().left_turn(radius_m, angle_rad).build()
}

/// A right arc of `radius_m` through `angle_rad` from the origin, heading +x.
pub fn right_turn(radius_m: f64, angle_rad: f64) -> Result<GuidePath, PathError> {
    PathBuilder::new().right_turn(radius_m, angle_rad).build()
}

/// A straight, a U-turn of `radius_m` to the left, and a straight back:
/// the two legs run `2·radius_m` apart (thesis note 9's hard case for tracking).
pub fn u_turn(leg_m: f64, radius_m: f64) -> Result<GuidePath, PathError> {
    PathBuilder::new()
        .straight(leg_m)
        .left_turn(radius_m, std::f64::consts::PI)
        .straight(leg_m)
        .build()
}
