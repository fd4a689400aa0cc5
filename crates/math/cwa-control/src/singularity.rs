//! The singular region round `Δθ = ±90°` and its handling (section 3.6.5,
//! Fig. 3.22, thesis note 10).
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

    /// Updates with `|cos Δθ|` against precomputed thresholds and returns
    /// whether the chair is inside the region now: it enters when
    /// `|cos Δθ| ≤ cos_enter = sin(half_width)` and leaves when
    /// `|cos Δθ| > cos_leave = sin(half_width + hysteresis)`. The same
    /// decision as [`Self::update`], without trigonometry (the per-cycle
    /// form).
    pub fn update_cos(&mut self, cos_abs: f64, cos_enter: f64, cos_leave: f64) -> bool {
        self.inside = if self.inside {
            cos_abs <= cos_leave
        } else {
            cos_abs <= cos_enter
        };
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

/// The four cases of Fig. 3.22.
///
/// The heading always turns towards the path's forward tangent ("the
/// orientation of the wheelchair always points to the forward direction of
/// the guide paths", section 3.6.5): clockwise when the chair points to the
/// left of the path (`Δθ > 0`), counter-clockwise when it points to the
/// right (`Δθ < 0`). The applied force decides whether the chair only turns
/// or also backs while it turns, so that it can follow the force once it is
/// out of the region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SingularCase {
    /// ① Force forward, chair pointing left of the path: pure clockwise
    /// rotation, then forward along the path.
    ForwardClockwise,
    /// ② Force backward, chair pointing left of the path: backs while
    /// turning clockwise until its heading is along the path (aligned with
    /// `−F`), then backs along the path with the heading kept forward.
    BackwardClockwise,
    /// ③ Force forward, chair pointing right of the path: pure
    /// counter-clockwise rotation, then forward.
    ForwardCounterClockwise,
    /// ④ Force backward, chair pointing right of the path: backs while
    /// turning counter-clockwise, then backs along the path.
    BackwardCounterClockwise,
}

impl SingularCase {
    /// The case's number in Fig. 3.22 (1 to 4).
    pub fn number(&self) -> u8 {
        match self {
            SingularCase::ForwardClockwise => 1,
            SingularCase::BackwardClockwise => 2,
            SingularCase::ForwardCounterClockwise => 3,
            SingularCase::BackwardCounterClockwise => 4,
        }
    }

    /// `−1` for clockwise, `+1` for counter-clockwise.
    pub fn turn_sign(&self) -> f64 {
        match self {
            SingularCase::ForwardClockwise | SingularCase::BackwardClockwise => -1.0,
            _ => 1.0,
        }
    }

    /// Whether the chair backs while it turns (cases ② and ④).
    pub fn backing(&self) -> bool {
        matches!(
            self,
            SingularCase::BackwardClockwise | SingularCase::BackwardCounterClockwise
        )
    }
}

/// Chooses the case of Fig. 3.22 from the heading error and the push.
///
/// * `delta_theta_rad = θ − θ_d`, the heading relative to the path's
///   forward tangent, wrapped to `(−π, π]`; its sign gives the turn
///   direction (`Δθ > 0`: clockwise, cases ① and ②).
/// * `push_forward`, `push_left`: the stick in the chair frame as fractions
///   of full scale, `F_x/F_xmax` and `F_y/F_ymax` (after the dead band; 0
///   for the sideways axis where the mode ignores it), each in `[−1, 1]`.
///
/// The stick's forward axis decides the direction, as everywhere in the
/// guided modes (`v ∝ F_x`): `F_x > 0` gives the forward cases ①/③,
/// `F_x < 0` the backward cases ②/④. **When `F_x = 0`**, the sideways push
/// decides through its component along the path: the chair's left is at
/// `Δθ + 90°` from `T_d`, so the push along the path is
/// `f_t = −F_y sin Δθ`; `f_t > 0` is forward (①/③), `f_t < 0` backward
/// (②/④). With no push at all there is no case (`None`): the chair holds
/// still.
pub fn singular_case(
    delta_theta_rad: f64,
    push_forward: f64,
    push_left: f64,
) -> Option<SingularCase> {
    let forward = if push_forward != 0.0 {
        push_forward > 0.0
    } else {
        let f_t = -push_left * delta_theta_rad.sin();
        if f_t == 0.0 || !f_t.is_finite() {
            return None;
        }
        f_t > 0.0
    };
    Some(match (forward, delta_theta_rad > 0.0) {
        (true, true) => SingularCase::ForwardClockwise,
        (false, true) => SingularCase::BackwardClockwise,
        (true, false) => SingularCase::ForwardCounterClockwise,
        (false, false) => SingularCase::BackwardCounterClockwise,
    })
}

/// What the chair does inside the singular region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularMotion {
    /// The case, or `None` with no push (hold still).
    pub case: Option<SingularCase>,
    /// Turn rate, rad/s.
    pub omega_radps: f64,
    /// Target speed, m/s (0 in cases ① and ③, negative in ② and ④; the
    /// caller ramps it under the acceleration limit).
    pub v_target_mps: f64,
}

/// The motion inside the singular region (section 3.6.5, Fig. 3.22).
///
/// With `m = min(1, max(|push_forward|, |push_left|))` the strength of the
/// push, the chair turns at `ω = ± m · min(turn_radps, ω_max)` (so
/// `ω_i ≤ ω_max`, as the thesis requires) in the case's direction. In the
/// backward cases it also backs at `v = −m · v_max · |cos Δθ|`: nothing
/// while square to the path (a pure rotation there), more as it turns out,
/// so it leaves the region already moving the way the force asks.
pub fn singular_motion(
    delta_theta_rad: f64,
    push_forward: f64,
    push_left: f64,
    turn_radps: f64,
    omega_max_radps: f64,
    v_max_mps: f64,
) -> SingularMotion {
    let case = singular_case(delta_theta_rad, push_forward, push_left);
    let m = push_forward.abs().max(push_left.abs()).min(1.0);
    match case {
        None => SingularMotion {
            case,
            omega_radps: 0.0,
            v_target_mps: 0.0,
        },
        Some(c) => SingularMotion {
            case,
            omega_radps: c.turn_sign() * m * turn_radps.min(omega_max_radps),
            v_target_mps: if c.backing() {
                -m * v_max_mps * delta_theta_rad.cos().abs()
            } else {
                0.0
            },
        },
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
    fn the_cosine_form_decides_as_the_angle_form() {
        let (w, h) = (10f64.to_radians(), 2f64.to_radians());
        let (ce, cl) = (w.sin(), (w + h).sin());
        let (mut a, mut b) = (SingularityGuard::default(), SingularityGuard::default());
        for i in 0..20_000 {
            let d = (i as f64 * 0.0137).sin() * 3.2;
            assert_eq!(
                a.update(d, w, h),
                b.update_cos(d.cos().abs(), ce, cl),
                "{d}"
            );
        }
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

    const A85: f64 = 85.0 * std::f64::consts::PI / 180.0;

    fn motion(dth: f64, fwd: f64, left: f64) -> SingularMotion {
        singular_motion(dth, fwd, left, 0.6, 1.0, 1.0)
    }

    #[test]
    fn case_1_forward_push_pointing_left_turns_clockwise_on_the_spot() {
        let m = motion(A85, 1.0, 0.0);
        assert_eq!(m.case, Some(SingularCase::ForwardClockwise));
        assert_eq!(m.case.map(|c| c.number()), Some(1));
        assert!((m.omega_radps + 0.6).abs() < 1e-12, "{m:?}");
        assert_eq!(m.v_target_mps, 0.0);
    }

    #[test]
    fn case_2_backward_push_pointing_left_backs_while_turning_clockwise() {
        let m = motion(A85, -0.5, 0.0);
        assert_eq!(m.case, Some(SingularCase::BackwardClockwise));
        assert!((m.omega_radps + 0.3).abs() < 1e-12, "{m:?}");
        assert!((m.v_target_mps + 0.5 * A85.cos()).abs() < 1e-12, "{m:?}");
        // The thesis's own picture: heading up (left of a path along +x),
        // F₂ to the left (backward along the path): a sideways push to the
        // chair's left with F_x = 0.
        let m = motion(A85, 0.0, 1.0);
        assert_eq!(m.case, Some(SingularCase::BackwardClockwise));
        assert!(m.v_target_mps < 0.0 && m.omega_radps < 0.0);
    }

    #[test]
    fn case_3_forward_push_pointing_right_turns_counter_clockwise_on_the_spot() {
        let m = motion(-A85, 1.0, 0.0);
        assert_eq!(m.case, Some(SingularCase::ForwardCounterClockwise));
        assert!((m.omega_radps - 0.6).abs() < 1e-12);
        assert_eq!(m.v_target_mps, 0.0);
        // Pointing right, a push to the chair's left is forward along the path.
        let m = motion(-A85, 0.0, 1.0);
        assert_eq!(m.case, Some(SingularCase::ForwardCounterClockwise));
    }

    #[test]
    fn case_4_backward_push_pointing_right_backs_while_turning_counter_clockwise() {
        let m = motion(-A85, -1.0, 0.0);
        assert_eq!(m.case, Some(SingularCase::BackwardCounterClockwise));
        assert!(m.omega_radps > 0.0 && m.v_target_mps < 0.0);
        let m = motion(-A85, 0.0, -1.0);
        assert_eq!(m.case, Some(SingularCase::BackwardCounterClockwise));
        // Past 90° (heading a little backward) the turn is still towards
        // the forward tangent.
        let m = motion(-95f64.to_radians(), 1.0, 0.0);
        assert_eq!(m.case, Some(SingularCase::ForwardCounterClockwise));
    }

    #[test]
    fn no_push_holds_still_and_the_rate_never_exceeds_omega_max() {
        let m = motion(A85, 0.0, 0.0);
        assert_eq!(m.case, None);
        assert_eq!((m.omega_radps, m.v_target_mps), (0.0, 0.0));
        let m = singular_motion(A85, 3.0, 0.0, 5.0, 0.8, 1.0);
        assert!((m.omega_radps + 0.8).abs() < 1e-12, "{m:?}");
    }
}
