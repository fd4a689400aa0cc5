//! The dead band (eq. 3.22) and the elastic coefficient λ (eq. 3.23).

/// Dead band on the sideways stick value (eq. 3.22):
/// `0` for `|F_y| ≤ c_y`, else `F_y − c_y·sign(F_y)`.
///
/// `c_y ≥ 0` in force units. Non-finite input gives 0.
pub fn dead_band(f_y: f64, c_y: f64) -> f64 {
    if !f_y.is_finite() || f_y.abs() <= c_y {
        0.0
    } else {
        f_y - c_y * f_y.signum()
    }
}

/// The elastic coefficient (eq. 3.23):
/// `λ₁ = ½ [ (F_y/F_ymax)² − (‖l‖/l_max)² + 1 ]`, clamped to
/// `[λ_min, λ_max]` (the thesis's `[0.1, 0.9]`).
///
/// `λ = 0.5` exactly when `‖l‖/l_max = |F_y|/F_ymax`, the steady state of
/// eq. (3.26). `l_max ≤ 0` (no normal force at all) gives `λ_min` unless
/// `l = 0` and `F_y = 0`, where it gives 0.5. Any NaN input gives `λ_min`
/// (the restoring force dominates).
pub fn elastic_coefficient(
    f_y: f64,
    fy_max: f64,
    l_m: f64,
    l_max_m: f64,
    lambda_min: f64,
    lambda_max: f64,
) -> f64 {
    let fy_ratio = f_y / fy_max;
    let l_ratio2 = if l_max_m > 0.0 {
        (l_m / l_max_m).powi(2)
    } else if l_m == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    let lambda1 = 0.5 * (fy_ratio * fy_ratio - l_ratio2 + 1.0);
    if lambda1.is_nan() {
        return lambda_min;
    }
    lambda1.clamp(lambda_min, lambda_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_band_matches_eq_3_22() {
        assert_eq!(dead_band(0.3, 0.5), 0.0);
        assert_eq!(dead_band(-0.5, 0.5), 0.0);
        assert!((dead_band(2.0, 0.5) - 1.5).abs() < 1e-15);
        assert!((dead_band(-2.0, 0.5) + 1.5).abs() < 1e-15);
        assert_eq!(dead_band(f64::NAN, 0.5), 0.0);
        // Continuous at the threshold.
        assert!(dead_band(0.5 + 1e-12, 0.5).abs() < 1e-11);
    }

    #[test]
    fn lambda_over_a_grid_including_both_clamps() {
        let (fy_max, l_max) = (10.0, 12.5);
        for i in 0..=20 {
            for j in 0..=20 {
                let f = -10.0 + i as f64;
                let l = j as f64 * 1.25;
                let raw = 0.5 * ((f / fy_max).powi(2) - (l / l_max).powi(2) + 1.0);
                let got = elastic_coefficient(f, fy_max, l, l_max, 0.1, 0.9);
                let want = raw.clamp(0.1, 0.9);
                assert!((got - want).abs() < 1e-15, "f={f} l={l}");
            }
        }
        // Upper clamp: full push on the path, λ₁ = 1.
        assert_eq!(elastic_coefficient(10.0, 10.0, 0.0, 12.5, 0.1, 0.9), 0.9);
        // Lower clamp: far off the path, no push, λ₁ < 0.
        assert_eq!(elastic_coefficient(0.0, 10.0, 12.5, 12.5, 0.1, 0.9), 0.1);
        // Steady state: l/l_max = F/F_max gives 0.5.
        assert!((elastic_coefficient(4.0, 10.0, 5.0, 12.5, 0.1, 0.9) - 0.5).abs() < 1e-15);
        assert_eq!(
            elastic_coefficient(f64::NAN, 10.0, 1.0, 12.5, 0.1, 0.9),
            0.1
        );
    }
}
