//! The 2-D vector type used throughout CWA, and two small helpers.

/// A 2-D vector in metres (or unitless for directions), REP 103 axes.
pub type Vec2 = nalgebra::Vector2<f64>;

/// Rotates `v` by +90° (counter-clockwise): `(x, y) ↦ (−y, x)`.
///
/// This is the matrix `M_r = [[0, −1], [1, 0]]` of section 3.6.2.
#[inline]
pub fn rot90(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// The scalar 2-D cross product `a × b = a_x b_y − a_y b_x`.
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}
