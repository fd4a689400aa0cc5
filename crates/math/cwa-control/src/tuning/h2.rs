//! The EPC's H2 problem (section 4.2, eqs. 4.1–4.5).

use super::{solve_care, solve_lyapunov, TuningError};
use nalgebra::DMatrix;

/// The H2-optimal EPC gains for one ε, and what they achieve.
#[derive(Debug, Clone, PartialEq)]
pub struct EpcH2 {
    /// The perturbation ε (eq. 4.3).
    pub epsilon: f64,
    /// `P̃`, the stabilising Riccati solution (4 × 4), eq. 4.4.
    pub p_tilde: DMatrix<f64>,
    /// `F̃ = −(D̃₂ᵀD̃₂)⁻¹(D̃₂ᵀC̃₂ + BᵀP̃)` (2 × 4), eq. 4.5; `F̃ = (−P, −D)`.
    pub f_tilde: DMatrix<f64>,
    /// Proportional gain per axis, `P = p·I`, 1/m².
    pub p: f64,
    /// Derivative gain per axis, `D = d·I`, 1/m.
    pub d: f64,
    /// Closed-loop H2 norm from `w` to the position error `z = l` (eq. 4.2).
    pub h2_norm: f64,
    /// Closed-loop H2 norm from `w` to the extended output `z̃` (eq. 4.3),
    /// the quantity the design minimises.
    pub h2_norm_extended: f64,
    /// Damping ratio of the closed loop, `min −Re λ / |λ|`.
    pub damping_ratio: f64,
    /// Relative residual of the Riccati solution.
    pub residual: f64,
}

/// Solves section 4.2's problem for `ε > 0`.
///
/// Plant (4.2): `x = [l; l']`, `x' = Ax + Bu + Ew`, `A = [0 I; 0 0]`,
/// `B = E = [0; I]`, `z = C₂x = l`, `D₂ = 0`. Extended output (4.3):
/// `z̃ = [C₂; εI; 0] x + [0; 0; εI] u`, so `Q = C̃₂ᵀC̃₂ = diag(1+ε², 1+ε², ε², ε²)`,
/// `R = D̃₂ᵀD̃₂ = ε² I`, `S = C̃₂ᵀD̃₂ = 0`. The CARE (4.4) gives `P̃`, eq. 4.5
/// gives `F̃`. The H2 norms come from the observability Gramian `L`,
/// `A_clᵀ L + L A_cl + CᵀC = 0`, `‖T‖₂ = √trace(Eᵀ L E)`.
/// ε = 0.01 gives `P = 100.005`, `D = 14.178` (thesis note 6).
pub fn epc_h2(epsilon: f64) -> Result<EpcH2, TuningError> {
    if !(epsilon.is_finite() && epsilon > 0.0 && epsilon <= 1e3) {
        return Err(TuningError::Parameter {
            name: "epsilon",
            message: format!("must be a finite number in (0, 1000], got {epsilon}"),
        });
    }
    let e2 = epsilon * epsilon;
    let mut a = DMatrix::<f64>::zeros(4, 4);
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    let mut b = DMatrix::<f64>::zeros(4, 2);
    b[(2, 0)] = 1.0;
    b[(3, 1)] = 1.0;
    let mut c2 = DMatrix::<f64>::zeros(2, 4);
    c2[(0, 0)] = 1.0;
    c2[(1, 1)] = 1.0;
    // C̃₂ (8 × 4) and D̃₂ (8 × 2).
    let mut ct = DMatrix::<f64>::zeros(8, 4);
    ct.view_mut((0, 0), (2, 4)).copy_from(&c2);
    ct.view_mut((2, 0), (4, 4))
        .copy_from(&(DMatrix::<f64>::identity(4, 4) * epsilon));
    let mut dt = DMatrix::<f64>::zeros(8, 2);
    dt.view_mut((6, 0), (2, 2))
        .copy_from(&(DMatrix::<f64>::identity(2, 2) * epsilon));
    let q = ct.transpose() * &ct;
    let r = dt.transpose() * &dt;
    let s = ct.transpose() * &dt;
    debug_assert!((r[(0, 0)] - e2).abs() < 1e-15);
    let sol = solve_care(&a, &b, &q, &r, Some(&s))?;
    let f_tilde = -&sol.k;
    let a_cl = &a + &b * &f_tilde;
    let e = b.clone();
    let norm = |c: &DMatrix<f64>| -> Result<f64, TuningError> {
        let l = solve_lyapunov(&a_cl, &(c.transpose() * c))?;
        Ok((e.transpose() * l * &e).trace().max(0.0).sqrt())
    };
    let h2_norm = norm(&c2)?;
    let h2_norm_extended = norm(&(&ct + &dt * &f_tilde))?;
    let damping_ratio = a_cl
        .complex_eigenvalues()
        .iter()
        .map(|z| -z.re / z.norm())
        .fold(f64::INFINITY, f64::min);
    Ok(EpcH2 {
        epsilon,
        p: -f_tilde[(0, 0)],
        d: -f_tilde[(0, 2)],
        p_tilde: sol.x,
        f_tilde,
        h2_norm,
        h2_norm_extended,
        damping_ratio,
        residual: sol.residual,
    })
}

/// ε for a real chair (the `--for-chair` mapping): the H2 problem is not
/// scale-free, and ε = 0.01 gives `P ≈ 100 /m²`, which asks for turning
/// radii of centimetres. Here ε is chosen so that the demand to return from
/// a lateral offset `l_ref` equals the sharpest turn the chair can make:
/// `p · l_ref = κ_max = ω_max / v_max`, with the per-axis H2 gain
/// `p = √(1 + 1/ε²)`, i.e. `ε = 1/√(p² − 1)`. Needs `p > 1`, i.e.
/// `κ_max > 1 / l_ref`.
pub fn chair_epsilon(
    v_max_mps: f64,
    omega_max_radps: f64,
    l_ref_m: f64,
) -> Result<f64, TuningError> {
    for (name, v) in [
        ("v_max_mps", v_max_mps),
        ("omega_max_radps", omega_max_radps),
        ("l_ref_m", l_ref_m),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(TuningError::Parameter {
                name,
                message: format!("must be a finite number > 0, got {v}"),
            });
        }
    }
    let p = omega_max_radps / v_max_mps / l_ref_m;
    if p <= 1.0 + 1e-9 {
        return Err(TuningError::Parameter {
            name: "l_ref_m",
            message: format!("p = κ_max / l_ref = {p:.3} /m² must exceed 1 (H2 gains have p > 1): with κ_max = ω_max/v_max = {:.3} /m, use l_ref < {:.3} m", omega_max_radps / v_max_mps, omega_max_radps / v_max_mps),
        });
    }
    Ok(1.0 / (p * p - 1.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_0_01_gives_the_thesis_gains() {
        let h = epc_h2(0.01).unwrap();
        assert!((h.p - 100.005).abs() < 1e-3, "{}", h.p);
        assert!((h.d - 14.178).abs() < 1e-3, "{}", h.d);
        // P̃ entries as printed (0.142, 0.01, 0.0014) to their precision.
        assert!(
            (h.p_tilde[(0, 0)] - 0.1418).abs() < 5e-5,
            "{}",
            h.p_tilde[(0, 0)]
        );
        assert!((h.p_tilde[(0, 2)] - 0.0100).abs() < 5e-5);
        assert!((h.p_tilde[(2, 2)] - 0.0014).abs() < 5e-5);
        assert!(
            h.p_tilde[(0, 1)].abs() < 1e-12 && h.p_tilde[(0, 3)].abs() < 1e-12,
            "axes decouple"
        );
        assert!((h.f_tilde[(1, 1)] + h.p).abs() < 1e-9 && (h.f_tilde[(1, 3)] + h.d).abs() < 1e-9);
        assert!(h.residual < 1e-9);
        assert!((h.damping_ratio - h.d / (2.0 * h.p.sqrt())).abs() < 1e-9);
    }

    #[test]
    fn h2_norm_matches_the_riccati_cost() {
        // For the LQ problem the extended norm is √trace(Eᵀ P̃ E).
        for eps in [0.5, 0.1, 0.01] {
            let h = epc_h2(eps).unwrap();
            let want = (h.p_tilde[(2, 2)] + h.p_tilde[(3, 3)]).sqrt();
            assert!(
                (h.h2_norm_extended - want).abs() < 1e-8 * want.max(1.0),
                "{} vs {want}",
                h.h2_norm_extended
            );
            assert!(h.h2_norm <= h.h2_norm_extended + 1e-12);
        }
    }

    #[test]
    fn chair_mapping_and_bad_epsilon() {
        let eps = chair_epsilon(1.0, 1.0, 0.8).unwrap();
        assert!((eps - 4.0 / 3.0).abs() < 1e-12);
        let h = epc_h2(eps).unwrap();
        assert!((h.p - 1.25).abs() < 1e-9 && (h.d - 3.5f64.sqrt()).abs() < 1e-9);
        let (p, d) = crate::presets::chair_gains(1.0, 1.0, 0.8);
        assert!(
            (p - 2.0 * h.p).abs() < 1e-9 && (d - 2.0 * h.d).abs() < 1e-9,
            "the chair preset comes from the H2 solution"
        );
        assert!(chair_epsilon(1.0, 1.0, 1.0).is_err());
        assert!(chair_epsilon(0.0, 1.0, 0.8).is_err());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                epc_h2(bad),
                Err(TuningError::Parameter {
                    name: "epsilon",
                    ..
                })
            ));
        }
    }
}
