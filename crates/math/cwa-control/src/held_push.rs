//! A sideways push that chose a case of Fig. 3.22, held in the world
//! (section 3.6.5, thesis note 22).
//!
//! Fig. 3.22 draws the applied force `F_i` in the world: in case ② the chair
//! stands across the path, `F₂` points to its left (backward along the
//! path), and the chair "will move backwards and rotate clockwise … until
//! the wheelchair is aligned to `−F₂`". The stick is fixed to the chair, so
//! a sideways stick held while the chair turns would turn with it and
//! never come to lie along the chair. When a sideways push (`F_x = 0`)
//! chose the case, the controller therefore takes that push as the
//! thesis's `F_i`: fixed in the world at the moment it chose the case, and
//! kept while the stick is held the same way. In the backward cases the
//! chair turns until its heading is `−F_i`; in every case the usual law then
//! drives it with `F_i` read in the chair's frame (backing along the path
//! in ② and ④).

use crate::singularity::SingularCase;
use cwa_path::{cross, rot90, Vec2};

/// The push that chose a case of Fig. 3.22, fixed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldPush {
    /// The case it chose.
    pub case: SingularCase,
    /// Unit direction of the push in the world, `sign(F_y) · rot90(h)` with
    /// `h` the chair's heading when it chose the case.
    pub direction_in_world: Vec2,
    /// The sign of `F_y` that made it (`±1`).
    pub fy_sign: f64,
    /// Whether the chair has turned to `−F_i` (backward cases), or needs no
    /// turn (forward cases: the usual law follows `F_i` at once).
    pub aligned: bool,
}

impl HeldPush {
    /// The push `F_y` (any non-zero value, its sign is what counts) to the
    /// left of a chair heading along the unit vector `heading_in_world`, in
    /// `case`. `None` for `F_y = 0` or a non-finite `F_y`.
    pub fn latch(case: SingularCase, heading_in_world: Vec2, fy: f64) -> Option<Self> {
        if fy == 0.0 || !fy.is_finite() {
            return None;
        }
        let fy_sign = fy.signum();
        Some(Self {
            case,
            direction_in_world: rot90(heading_in_world) * fy_sign,
            fy_sign,
            aligned: !case.backing(),
        })
    }

    /// Whether the stick still holds this push: `F_x = 0` and `F_y` (after
    /// the dead band) non-zero with the sign that made it. Any other stick
    /// releases it, and the stick is read as written again.
    pub fn holds(&self, fx: f64, fy: f64) -> bool {
        fx == 0.0 && fy != 0.0 && fy.signum() == self.fy_sign
    }

    /// The signed angle from `heading_in_world` to `−F_i`, radians in
    /// `(−π, π]`, positive counter-clockwise: `atan2(h × g, h · g)` with
    /// `g = −direction_in_world`.
    pub fn angle_to_alignment_rad(&self, heading_in_world: Vec2) -> f64 {
        let g = -self.direction_in_world;
        cross(heading_in_world, g).atan2(heading_in_world.dot(&g))
    }

    /// The turn rate that carries the backward case's rotation on until
    /// the heading is `−F_i`, rad/s: `ω = s · min(rate, |e| / dt)` with `s`
    /// the case's turn sign and `e` [`Self::angle_to_alignment_rad`], so the
    /// last step lands on the alignment instead of passing it. `None` once
    /// aligned (`s · e ≤ 10⁻⁹`: reached or passed). `rate_radps > 0`,
    /// `dt_s > 0`.
    pub fn alignment_turn_radps(
        &self,
        heading_in_world: Vec2,
        rate_radps: f64,
        dt_s: f64,
    ) -> Option<f64> {
        let s = self.case.turn_sign();
        let e = self.angle_to_alignment_rad(heading_in_world);
        if s * e <= 1e-9 {
            None
        } else {
            Some(s * rate_radps.min(e.abs() / dt_s))
        }
    }

    /// The push read in the chair's frame, as fractions of full scale:
    /// `(m F̂·h, m F̂·rot90(h))` (forward, left) with `m ∈ [0, 1]` the push's
    /// strength and `F̂` its world direction.
    pub fn in_chair_frame(&self, strength: f64, heading_in_world: Vec2) -> (f64, f64) {
        let f = self.direction_in_world * strength;
        (f.dot(&heading_in_world), f.dot(&rot90(heading_in_world)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(deg: f64) -> Vec2 {
        let a = deg.to_radians();
        Vec2::new(a.cos(), a.sin())
    }

    #[test]
    fn case_2_push_to_the_left_of_a_chair_heading_up_points_backward_along_x() {
        let h = HeldPush::latch(SingularCase::BackwardClockwise, unit(90.0), 4.0).unwrap();
        assert!((h.direction_in_world - Vec2::new(-1.0, 0.0)).norm() < 1e-12);
        assert!(!h.aligned);
        // −F₂ is +x: a quarter turn clockwise from heading up.
        let e = h.angle_to_alignment_rad(unit(90.0));
        assert!((e + std::f64::consts::FRAC_PI_2).abs() < 1e-12, "{e}");
        // Once aligned, the push is straight backward in the chair's frame.
        let (fwd, left) = h.in_chair_frame(0.5, unit(0.0));
        assert!((fwd + 0.5).abs() < 1e-12 && left.abs() < 1e-12);
    }

    #[test]
    fn the_alignment_turn_lands_on_minus_f_and_stops_there() {
        let h = HeldPush::latch(SingularCase::BackwardClockwise, unit(88.0), 1.0).unwrap();
        let w = h.alignment_turn_radps(unit(10.0), 0.6, 0.01).unwrap();
        assert_eq!(w, -0.6);
        // 0.002 rad short of −F = −2°: the last step turns exactly that far.
        let w = h.alignment_turn_radps(unit(-2.0 + 0.002f64.to_degrees()), 0.6, 0.01);
        assert!((w.unwrap() + 0.2).abs() < 1e-9, "{w:?}");
        assert_eq!(h.alignment_turn_radps(unit(-2.0), 0.6, 0.01), None);
        assert_eq!(h.alignment_turn_radps(unit(-5.0), 0.6, 0.01), None);
    }

    #[test]
    fn case_4_turns_counter_clockwise_to_the_left_of_where_it_started() {
        let h = HeldPush::latch(SingularCase::BackwardCounterClockwise, unit(-90.0), -3.0).unwrap();
        assert!((h.direction_in_world - Vec2::new(-1.0, 0.0)).norm() < 1e-12);
        assert_eq!(h.alignment_turn_radps(unit(-90.0), 0.6, 0.01), Some(0.6));
    }

    #[test]
    fn a_forward_case_needs_no_turn_and_any_other_stick_releases_the_push() {
        let h = HeldPush::latch(SingularCase::ForwardCounterClockwise, unit(-90.0), 2.0).unwrap();
        assert!(h.aligned);
        assert!(h.holds(0.0, 1.0));
        assert!(!h.holds(0.0, -1.0) && !h.holds(0.0, 0.0) && !h.holds(-1.0, 1.0));
        assert_eq!(
            HeldPush::latch(SingularCase::ForwardClockwise, unit(0.0), 0.0),
            None
        );
    }
}
