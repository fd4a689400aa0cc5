//! The singular region round `Δθ = ±90°` and its handling (section 3.6.5,
//! Fig. 3.22, note 10).
//!
//! `det M = −cos Δθ` (eq. 3.29) vanishes when the chair is square to the
//! path; Table 3.1 shows `|det M⁻¹|` exploding there. Inside the region
//! `|cos Δθ| ≤ sin(half-width)` (the thesis's `[80°, 100°]` for a half-width
//! of 10°, on both sides) the chair turns on the spot instead of running the
//! path law.

/// Remembers whether the chair is inside the singular region, with
/// hysteresis so it does not chatter on the edge: it enters when its angle
/// from the path axis `α = arccos|cos Δθ|` reaches `90° − half_width`, and
/// leaves when `α < 90° − half_width − hysteresis`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SingularityGuard {
    inside: bool,
}

impl SingularityGuard {
    /// Whether the chair was inside at the last update.
    pub fn inside(&self) -> bool {
        self.inside
    }

    /// Updates with the heading error `Δθ` (radians, any branch) and returns
    /// whether the chair is inside the region now.
    pub fn update(
        &mut self,
        delta_theta_rad: f64,
        half_width_rad: f64,
        hysteresis_rad: f64,
    ) -> bool {
        let alpha = delta_theta_rad.cos().abs().min(1.0).acos(); // angle from the path axis, [0, π/2]
        let enter = std::f64::consts::FRAC_PI_2 - half_width_rad;
        let leave = enter - hysteresis_rad;
        self.inside = if self.inside {
            alpha >= leave
        } else {
            alpha >= enter
        };
        self.inside
    }
}

/// Turn direction inside the singular region (Fig. 3.22): the chair turns
/// on the spot towards the path's forward direction, whichever way the stick
/// pushes, so that it comes out able to follow the push (cases ① and ③ with a
/// forward push, then drives forward; cases ② and ④ with a backward push,
/// then backs along the path with its heading kept forward).
///
/// `delta_theta_rad = θ − θ_d` is the heading relative to the path's forward
/// tangent, wrapped to `(−π, π]`. Returns `−1` (clockwise) for `Δθ > 0`,
/// `+1` (counter-clockwise) for `Δθ < 0`.
pub fn rotation_direction(delta_theta_rad: f64) -> f64 {
    if delta_theta_rad > 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// `|det M⁻¹| = 1/|cos Δθ|` (eq. 3.30), the gain of `U = M⁻¹(u − b)`.
pub fn inverse_determinant_magnitude(delta_theta_rad: f64) -> f64 {
    1.0 / delta_theta_rad.cos().abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_3_1() {
        let table = [
            (87.0, 19.1),
            (88.0, 28.7),
            (89.0, 57.3),
            (89.2, 71.6),
            (89.4, 95.5),
            (89.6, 143.2),
            (89.8, 286.5),
        ];
        for (deg, want) in table {
            let got = inverse_determinant_magnitude(f64::to_radians(deg));
            assert!(
                (got - want).abs() < 0.05 + 1e-3 * want,
                "{deg}°: {got} vs {want}"
            );
        }
        assert!(inverse_determinant_magnitude(std::f64::consts::FRAC_PI_2) > 1e15);
    }

    #[test]
    fn region_with_hysteresis_on_both_sides() {
        let (w, h) = (10f64.to_radians(), 2f64.to_radians());
        let mut g = SingularityGuard::default();
        assert!(!g.update(79f64.to_radians(), w, h));
        assert!(g.update(80.5f64.to_radians(), w, h));
        assert!(
            g.update(79f64.to_radians(), w, h),
            "stays inside within the hysteresis"
        );
        assert!(!g.update(77.5f64.to_radians(), w, h));
        for deg in [90.0, 95.0, -90.0, -85.0, 99.0, -99.0] {
            let mut g = SingularityGuard::default();
            assert!(g.update(f64::to_radians(deg), w, h), "{deg}");
        }
        let mut g = SingularityGuard::default();
        assert!(!g.update(170f64.to_radians(), w, h));
    }

    #[test]
    fn turns_towards_the_path_direction() {
        assert_eq!(rotation_direction(85f64.to_radians()), -1.0);
        assert_eq!(rotation_direction(-95f64.to_radians()), 1.0);
    }
}
