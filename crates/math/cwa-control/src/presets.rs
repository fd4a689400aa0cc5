//! Named parameter presets (thesis note 14).

use crate::chair::ChairLimits;
use crate::error::ParamError;
use crate::law::{BiasForm, DesiredPoint, Law};
use crate::params::{
    Bounds, DesiredPointParams, Elastic, EpcParams, Gains, Nonlinear, SingularRegion, StickScale,
};

/// A named set of controller parameters and chair limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preset {
    /// The preset's name (`chair`, `thesis-ch3`, `thesis-h2`).
    pub name: &'static str,
    /// Controller parameters.
    pub epc: EpcParams,
    /// Chair limits.
    pub limits: ChairLimits,
}

/// The names [`preset`] knows.
pub const PRESET_NAMES: [&str; 5] = [
    "chair",
    "chair-nonlinear",
    "thesis-ch3",
    "thesis-h2",
    "thesis-nonlinear",
];

/// The H2-optimal per-axis gains of the double integrator for the
/// perturbation `ε` (section 4.2, eqs. 4.2–4.5): with `Q = diag(1 + ε², ε²)`
/// and `R = ε²` the Riccati solution gives `p = √(q₁/r) = √(1 + 1/ε²)` and
/// `d = √(q₂/r + 2p) = √(1 + 2p)`. ε = 0.01 gives `p = 100.005`, `d = 14.178`
/// (thesis note 6).
pub fn h2_gains(epsilon: f64) -> (f64, f64) {
    let p = (1.0 + 1.0 / (epsilon * epsilon)).sqrt();
    (p, (1.0 + 2.0 * p).sqrt())
}

/// The elastic coefficient the `chair` preset is designed at: λ = 0.5 near
/// the path with no push and in every steady state (eq. 3.26), where the
/// closed loop is `l'' + (1 − λ₀)D l' + (1 − λ₀)P l = 0`.
pub const CHAIR_LAMBDA0: f64 = 0.5;

/// The `chair` preset's gains: H2-optimal (section 4.2) for the loop it
/// actually runs near the path, `P = p_h2/(1 − λ₀)`, `D = d_h2/(1 − λ₀)`,
/// with `(p_h2, d_h2) = h2_gains(ε)` and ε picked from the chair's limits so
/// that the demand to return from `l_ref` is what the chair can turn:
/// `p_h2 · l_ref = κ_max = ω_max / v_max`, i.e. `ε = 1/√(p_h2² − 1)`.
/// For `v_max = 1 m/s`, `ω_max = 1 rad/s`, `l_ref = 0.8 m` (80 % of the 1 m
/// full-push offset): `p_h2 = 1.25 /m²`, ε = 4/3, `P = 2.5 /m²`,
/// `D = 2√3.5 = 3.742 /m`.
pub fn chair_gains(v_max_mps: f64, omega_max_radps: f64, l_ref_m: f64) -> (f64, f64) {
    let p_h2 = (omega_max_radps / v_max_mps / l_ref_m).max(1.0 + 1e-9);
    let epsilon = 1.0 / (p_h2 * p_h2 - 1.0).sqrt();
    let (p, d) = h2_gains(epsilon);
    (p / (1.0 - CHAIR_LAMBDA0), d / (1.0 - CHAIR_LAMBDA0))
}

/// Looks a preset up by name.
pub fn preset(name: &str) -> Result<Preset, ParamError> {
    match name {
        "chair" => Ok(chair()),
        "thesis-ch3" => Ok(thesis_ch3()),
        "thesis-h2" => Ok(thesis_h2()),
        "chair-nonlinear" => Ok(chair_nonlinear()),
        "thesis-nonlinear" => Ok(thesis_nonlinear()),
        _ => Err(ParamError::new(
            "controller.preset",
            format!(
                "unknown preset {name:?}; use one of {}",
                PRESET_NAMES.join(", ")
            ),
        )),
    }
}

/// `chair`: SI units for a real indoor chair (1.0 m/s, 1.0 rad/s,
/// 0.5 m/s²). Gains from [`chair_gains`] (`P = 2.5 /m²`, `D = 3.742 /m`);
/// `β` such that a full sideways push gives `l_max = 1 m` (eq. 3.24); dead
/// band 0.5; approach angle ≤ 45° and lateral demand ≤ 0.8 /m so the
/// curvature asked for stays within `ω_max / v_max`; the projection bias.
pub fn chair() -> Preset {
    let limits = ChairLimits::default();
    let (p, d) = chair_gains(limits.v_max_mps, limits.omega_max_radps, 0.8);
    let fy_max = 10.0;
    let l_max_m = 1.0;
    Preset {
        name: "chair",
        epc: EpcParams {
            law: Law::Epc,
            auto_speed_mps: 0.5,
            gains: Gains { p, d },
            stick: StickScale {
                fx_max: 10.0,
                fy_max,
                deadband: 0.5,
            },
            elastic: Elastic {
                beta: p * l_max_m / fy_max,
                lambda_min: 0.1,
                lambda_max: 0.9,
            },
            singular: SingularRegion {
                half_width_rad: 10f64.to_radians(),
                hysteresis_rad: 2f64.to_radians(),
                turn_radps: 0.6,
                guard: true,
            },
            bounds: Bounds {
                approach_limit_rad: Some(45f64.to_radians()),
                approach_gain_per_m: 3.0,
                lateral_demand_max_per_m: Some(0.8),
            },
            desired_point: DesiredPointParams {
                source: DesiredPoint::Projection,
                bias: BiasForm::Projection,
                reset_angle_rad: Some(80f64.to_radians()),
                reset_every_n: None,
            },
            // Nonlinear EPC in SI: at most the lateral demand bound, small-
            // error stiffness T/ts equal to P.
            nonlinear: Nonlinear {
                f_m: 0.8,
                threshold: 0.1,
                decay_per_m: 1.0,
                ts_m: 0.1 / p,
            },
        },
        limits,
    }
}

/// Chair limits of the thesis presets: the thesis's simulations have none,
/// so the turn rate is capped well above what a chair can do (5 rad/s at
/// 1 unit/s, curvature radius 0.2) and the speed changes at once. The cap
/// keeps the heading change per 10 ms step below 3°: with a larger one the
/// literal law can turn the chair across the whole 20° singular region in a
/// single step.
fn thesis_limits() -> ChairLimits {
    ChairLimits {
        v_max_mps: 1.0,
        omega_max_radps: 5.0,
        accel_max_mps2: 100.0,
        wheel_max_mps: 100.0,
    }
}

/// `thesis-ch3`: section 3.6.3 as written, in the thesis's own units.
/// `P = 4I`, `β = 5`, `F_ymax = 10` (so `l_max = 12.5`, eq. 3.24),
/// `D = 2√P = 4I` (critically damped restoring force, eq. 3.19; the text
/// gives no D), no dead band, no approach limit. The thesis's own
/// formulation (thesis note 9): the desired point integrated from `s_d'' = TᵀU`
/// (eq. 3.13) with the printed bias (eq. 3.15) that is exact for it, and
/// the nearest-point reset of section 4.3.3 at α outside [80°, 100°]. The
/// exit guard is on (`singular_guard = false` gives the literal law).
pub fn thesis_ch3() -> Preset {
    Preset {
        name: "thesis-ch3",
        epc: EpcParams {
            law: Law::Epc,
            auto_speed_mps: 0.5,
            gains: Gains { p: 4.0, d: 4.0 },
            stick: StickScale {
                fx_max: 10.0,
                fy_max: 10.0,
                deadband: 0.0,
            },
            elastic: Elastic {
                beta: 5.0,
                lambda_min: 0.1,
                lambda_max: 0.9,
            },
            singular: SingularRegion {
                half_width_rad: 10f64.to_radians(),
                hysteresis_rad: 2f64.to_radians(),
                turn_radps: 1.0,
                guard: true,
            },
            bounds: Bounds {
                approach_limit_rad: None,
                approach_gain_per_m: 3.0,
                lateral_demand_max_per_m: None,
            },
            desired_point: DesiredPointParams {
                source: DesiredPoint::Integrated,
                bias: BiasForm::Thesis,
                reset_angle_rad: Some(80f64.to_radians()),
                reset_every_n: None,
            },
            // Section 4.3.4: F_m = 8, T = 1; δ = 1 (thesis note 3); ts = T/P = 0.25
            // so the small-error stiffness equals the linear P = 4.
            nonlinear: Nonlinear {
                f_m: 8.0,
                threshold: 1.0,
                decay_per_m: 1.0,
                ts_m: 0.25,
            },
        },
        limits: thesis_limits(),
    }
}

/// `thesis-h2`: section 4.2's H2 gains `P = 100I`, `D = 14.2I` with the
/// chapter-3 normal force (`β = 5`, `F_ymax = 10`, so `l_max = 0.5`).
pub fn thesis_h2() -> Preset {
    let mut p = thesis_ch3();
    p.name = "thesis-h2";
    p.epc.gains = Gains { p: 100.0, d: 14.2 };
    p
}

/// `chair-nonlinear`: the `chair` preset with the nonlinear EPC
/// (`F_m = 0.8 /m`, `T = 0.1 /m`, `δ = 1 /m`, `ts = T/P = 0.04 m`) and
/// `β = 0.1`, so a full push (`F⊥ = 1.0 /m`) exceeds `F_m` and the chair can
/// leave the path as far as the user wants (section 4.3.1); the desired
/// point is integrated and reset at α < 80° (4.3.3), with the printed
/// bias that is exact for it (thesis note 9).
pub fn chair_nonlinear() -> Preset {
    let mut p = chair();
    p.name = "chair-nonlinear";
    p.epc.law = Law::Nonlinear;
    p.epc.elastic.beta = 0.1;
    p.epc.desired_point.source = DesiredPoint::Integrated;
    p.epc.desired_point.bias = BiasForm::consistent_with(DesiredPoint::Integrated);
    p
}

/// `thesis-nonlinear`: section 4.3.4 as written. `F_m = 8`, `T = 1`, a
/// normal force of at most 10 (`β = 1`), `δ = 1`, `ts = 0.25`, `D = 4`,
/// desired point integrated and reset when α < 80°.
pub fn thesis_nonlinear() -> Preset {
    let mut p = thesis_ch3();
    p.name = "thesis-nonlinear";
    p.epc.law = Law::Nonlinear;
    p.epc.elastic.beta = 1.0;
    p.epc.desired_point.source = DesiredPoint::Integrated;
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_have_their_l_max() {
        for name in PRESET_NAMES {
            let p = preset(name).unwrap();
            p.epc.validate().unwrap();
            p.limits.validate().unwrap();
        }
        assert!((thesis_ch3().epc.l_max_m() - 12.5).abs() < 1e-12);
        assert!((chair().epc.l_max_m() - 1.0).abs() < 1e-12);
        assert!((thesis_h2().epc.l_max_m() - 0.5).abs() < 1e-12);
        assert!(preset("fast")
            .unwrap_err()
            .to_string()
            .contains("controller.preset"));
    }

    #[test]
    fn every_preset_pairs_its_desired_point_with_the_bias_exact_for_it() {
        for name in PRESET_NAMES {
            let p = preset(name).unwrap().epc;
            let dp = p.desired_point;
            assert_eq!(dp.bias, BiasForm::consistent_with(dp.source), "{name}");
            assert!(p.warnings().is_empty(), "{name}: {:?}", p.warnings());
            assert!(p.singular.guard, "{name}: the exit guard is on by default");
        }
        for name in ["thesis-ch3", "thesis-h2", "thesis-nonlinear"] {
            let dp = preset(name).unwrap().epc.desired_point;
            assert_eq!(dp.source, DesiredPoint::Integrated, "{name}");
            assert_eq!(dp.bias, BiasForm::Thesis, "{name}");
            assert!(
                (dp.reset_angle_rad.unwrap().to_degrees() - 80.0).abs() < 1e-12,
                "{name}"
            );
        }
        let mut p = chair().epc;
        p.desired_point.bias = BiasForm::Thesis;
        let w = p.warnings();
        assert!(w.len() == 1 && w[0].contains("anti-stiffness"), "{w:?}");
        p.law = Law::Samson;
        assert!(p.warnings().is_empty(), "Samson's law has no bias");
    }

    #[test]
    fn h2_gains_match_note_6() {
        let (p, d) = h2_gains(0.01);
        assert!((p - 100.005).abs() < 1e-3, "{p}");
        assert!((d - 14.178).abs() < 1e-3, "{d}");
        let (p, d) = chair_gains(1.0, 1.0, 0.8);
        assert!((p - 2.5).abs() < 1e-9, "{p}");
        assert!((d - 2.0 * 3.5f64.sqrt()).abs() < 1e-9, "{d}");
    }
}
