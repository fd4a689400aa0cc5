//! Samson's path controller (section 3.5.1, eqs. 3.3–3.9), for comparison.
//!
//! In the Frenet frame of the projected point (curvature `c_c`, its
//! derivative `g_c`, signed lateral offset `l`, heading error `Δθ`), the
//! feedback-linearised law `l'' = u = −P_l l − D_l l'` (3.7–3.8) gives the
//! turn rate of eq. (3.9):
//!
//! `ω = v cos Δθ/(1 − c_c l) · [ l cos Δθ/(1 − c_c l) · (g_c sin Δθ − P_l cos Δθ)
//!      + sin Δθ (c_c sin Δθ − D_l cos Δθ · sign(v cos Δθ/(1 − c_c l))) + c_c ]`.
//!
//! It has no normal force: the stick's sideways axis is ignored.

/// What Samson's law asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SamsonOutput {
    /// The turn rate of eq. (3.9), rad/s.
    TurnRate(f64),
    /// The chair is at (or within `band` of) the path's centre of curvature,
    /// `|1 − c_c l| < band`: the law divides by zero there (section 3.2.1:
    /// Samson's controller "cannot handle the singularity when the wheelchair
    /// is at the center of rotation of the guide path"). The answer taken
    /// here is to stop: the caller commands `v = 0, ω = 0` and reports it.
    CentreOfCurvature,
}

/// Eq. (3.9). `v_mps` signed speed, `l_m` signed lateral offset (left
/// positive), `delta_theta_rad = θ − θ_d`, `c_c` curvature (1/m), `g_c`
/// `dc_c/ds` (1/m²), gains `p_l` (1/m²), `d_l` (1/m); `band` > 0 the width
/// of the stop band round `1 − c_c l = 0`.
#[allow(clippy::too_many_arguments)]
pub fn samson_turn_rate(
    v_mps: f64,
    l_m: f64,
    delta_theta_rad: f64,
    c_c: f64,
    g_c: f64,
    p_l: f64,
    d_l: f64,
    band: f64,
) -> SamsonOutput {
    let q = 1.0 - c_c * l_m;
    if q.abs() < band {
        return SamsonOutput::CentreOfCurvature;
    }
    let (sin, cos) = delta_theta_rad.sin_cos();
    let s_dot_sign = (v_mps * cos / q).signum();
    let bracket =
        l_m * cos / q * (g_c * sin - p_l * cos) + sin * (c_c * sin - d_l * cos * s_dot_sign) + c_c;
    SamsonOutput::TurnRate(v_mps * cos / q * bracket)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On a straight line (c_c = g_c = 0) eq. 3.9 reduces to
    /// `ω = v cos Δθ (−P_l l cos² Δθ − D_l sin Δθ cos Δθ · sign(v cos Δθ))`,
    /// which makes `l'' = −P_l l − D_l l'` with `l' = tan Δθ · sign(v cos Δθ)`.
    #[test]
    fn straight_line_closed_form() {
        let (p, d) = (4.0, 4.0);
        for &(v, l, dth) in &[
            (1.0, 0.5, 0.2),
            (0.7, -0.3, -0.4),
            (-0.8, 0.4, 0.1),
            (1.0, 0.0, 0.5),
        ] {
            let (s, c) = f64::sin_cos(dth);
            let sign = (v * c).signum();
            let want = v * c * (-p * l * c * c - d * s * c * sign);
            match samson_turn_rate(v, l, dth, 0.0, 0.0, p, d, 0.05) {
                SamsonOutput::TurnRate(w) => assert!((w - want).abs() < 1e-12, "{w} vs {want}"),
                o => panic!("{o:?}"),
            }
            // Check l'' = u numerically: l' = tan Δθ sign, (Δθ)' = ω/|v| |1/cos| (3.4).
            if let SamsonOutput::TurnRate(w) = samson_turn_rate(v, l, dth, 0.0, 0.0, p, d, 0.05) {
                let l1 = dth.tan() * sign;
                let dth_prime = w / v.abs() * (1.0 / c).abs();
                let l2 = sign * dth_prime / (c * c);
                assert!((l2 - (-p * l - d * l1)).abs() < 1e-9, "l'' = {l2}");
            }
        }
    }

    #[test]
    fn stops_at_the_centre_of_curvature() {
        // Path curvature 0.5 (radius 2 m), chair 2 m to the left: 1 − c_c l = 0.
        assert_eq!(
            samson_turn_rate(1.0, 2.0, 0.0, 0.5, 0.0, 4.0, 4.0, 0.05),
            SamsonOutput::CentreOfCurvature
        );
        // Just outside the band (|1 − c_c l| = 0.1) the law still answers, with a large turn rate.
        match samson_turn_rate(1.0, 1.8, 0.0, 0.5, 0.0, 4.0, 4.0, 0.05) {
            SamsonOutput::TurnRate(w) => assert!(w.is_finite() && w.abs() > 100.0, "{w}"),
            o => panic!("{o:?}"),
        }
        // Inside it (0.025 < 0.05) the answer is to stop.
        assert!(matches!(
            samson_turn_rate(1.0, 1.95, 0.0, 0.5, 0.0, 4.0, 4.0, 0.05),
            SamsonOutput::CentreOfCurvature
        ));
    }
}
