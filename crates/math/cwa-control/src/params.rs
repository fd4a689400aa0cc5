//! Parameters of the Elastic Path Controller, in groups.
//!
//! One struct is the single source of truth: presets build it, files
//! override it by merging their `[controller]` table into the preset's
//! serde form (so every field is a file key, by the same name), and
//! [`EpcParams::validate`] checks it. Angles are radians inside and degrees
//! in files (`*_deg` keys); an optional limit is switched off by writing 0.
//!
//! Units: `s` in metres, so `l''` and `u` are in 1/m, `P` in 1/m², `D` in
//! 1/m; stick values are in the controller's force units (±`fx_max`,
//! ±`fy_max`).

use crate::error::{in_range, non_negative, positive, ParamError};
use crate::law::{BiasForm, DesiredPoint, Law};
use crate::serde_units::{count_or_off, degrees, degrees_or_off, value_or_off};
use serde::{Deserialize, Serialize};

/// The restoring force's gains, `P = p·I`, `D = d·I` (eq. 3.18).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// Proportional gain `p`, 1/m².
    pub p: f64,
    /// Derivative gain `d`, 1/m.
    pub d: f64,
}

/// The stick's full scale and dead band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StickScale {
    /// Full-scale forward stick value `F_xmax`.
    pub fx_max: f64,
    /// Full-scale sideways stick value `F_ymax` (eq. 3.23).
    pub fy_max: f64,
    /// Dead band `c_y` on `F_y` (eq. 3.22), force units, `< fy_max`.
    pub deadband: f64,
}

/// The normal force and the elastic coefficient (eqs. 3.21, 3.23).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Elastic {
    /// Normal-force scale `β` (eq. 3.21), (1/m) per force unit. 0 makes
    /// Elastic Mode behave as Constrained Mode.
    pub beta: f64,
    /// Lower clamp of the elastic coefficient, `λ_min` (eq. 3.23: 0.1).
    pub lambda_min: f64,
    /// Upper clamp of the elastic coefficient, `λ_max` (eq. 3.23: 0.9).
    pub lambda_max: f64,
}

/// The singular region round `Δθ = ±90°` (section 3.6.5, thesis note 10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SingularRegion {
    /// Half-width of the region round ±90°, radians (file key
    /// `half_width_deg`; thesis note 10: 10°, the region `[80°, 100°]`).
    #[serde(rename = "half_width_deg", with = "degrees")]
    pub half_width_rad: f64,
    /// Hysteresis at the region's edge, radians (file key `hysteresis_deg`):
    /// the chair leaves the region only this far inside its edge.
    #[serde(rename = "hysteresis_deg", with = "degrees")]
    pub hysteresis_rad: f64,
    /// Largest turn rate inside the region, rad/s (at a full push; scaled
    /// by the push, never above `ω_max`; see
    /// [`crate::singularity::singular_motion`]).
    pub turn_radps: f64,
    /// The exit guard (thesis note 10): outside the region, the travel direction
    /// is kept within `θ_g = 90° − half_width − hysteresis` of the path, so
    /// the law cannot steer the chair back into the region it has just
    /// left. A barrier on the commanded curvature, exact for both desired
    /// points since `(sin Δθ)' = cos Δθ (κ − κ_d s_d')`:
    /// `−k (sin θ_g + sin Δθ) ≤ cos Δθ (κ − κ_d s_d') ≤ k (sin θ_g − sin Δθ)`
    /// with `k = bounds.approach_gain_per_m` ([`crate::epc::exit_guard_bounds`]).
    /// Inactive near the path. `false` restores the literal law of the
    /// thesis (which chatters on the region's edge) for the comparisons.
    pub guard: bool,
}

/// Physical bounds on the law, beyond the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Largest angle between the travel direction and the path that the
    /// controller may steer towards, radians (file key
    /// `approach_limit_deg`, 0 = none, the thesis). A barrier on the normal
    /// part of `u`, `−k (sin θ_a + sin Δθ) ≤ u_n ≤ k (sin θ_a − sin Δθ)`,
    /// keeps `|Δθ| ≤ θ_a` since `l_n' = sin Δθ`; inactive in steady state.
    #[serde(rename = "approach_limit_deg", with = "degrees_or_off", default)]
    pub approach_limit_rad: Option<f64>,
    /// Gain `k` of that barrier and of the exit guard, 1/m.
    pub approach_gain_per_m: f64,
    /// Largest magnitude of the normal part of `u` (the lateral
    /// "acceleration" `l_n''` per metre travelled), 1/m (0 = none).
    #[serde(with = "value_or_off", default)]
    pub lateral_demand_max_per_m: Option<f64>,
}

/// Where the desired point `R_d` comes from, its bias, and its reset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesiredPointParams {
    /// Projection or integration (thesis note 9).
    pub source: DesiredPoint,
    /// Form of the bias `b` in eq. (3.15); a file that sets `source` but
    /// not `bias` gets the bias exact for that source.
    pub bias: BiasForm,
    /// Reset the integrated desired point to the nearest path point when
    /// the normal angle `α` between `l` and `T_d` leaves `[θ, 180° − θ]`
    /// (section 4.3.3; the thesis's θ = 80°), radians (file key
    /// `reset_angle_deg`, 0 = never).
    #[serde(rename = "reset_angle_deg", with = "degrees_or_off", default)]
    pub reset_angle_rad: Option<f64>,
    /// Reset every N samples instead (the first remedy of 4.3.3), 0 = never.
    #[serde(with = "count_or_off", default)]
    pub reset_every_n: Option<u32>,
}

/// The nonlinear EPC's restoring force (eqs. 4.9–4.12).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Nonlinear {
    /// Largest restoring force `F_m` (eq. 4.9), 1/m.
    pub f_m: f64,
    /// Threshold `T` (eq. 4.9), `0 < T < F_m`, 1/m.
    pub threshold: f64,
    /// Decay rate `δ` of `e^{−δ‖l‖}` (thesis note 3), 1/m.
    pub decay_per_m: f64,
    /// Small-error threshold `ts` (eqs. 4.11–4.12), metres.
    pub ts_m: f64,
}

/// The parameters of the controller (section 3.6, 4.3) and of the physical
/// bounds added for a real chair, in groups. File keys are the field names
/// (`[controller] gains = { p = 4.0 }`, `[controller.singular]
/// half_width_deg = 10`, …).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpcParams {
    /// The control law of the guided modes.
    pub law: Law,
    /// Speed of Auto Mode along the path, m/s (section 3.2.3).
    pub auto_speed_mps: f64,
    /// `P`, `D`.
    pub gains: Gains,
    /// Stick scale and dead band.
    pub stick: StickScale,
    /// Normal force and elastic coefficient.
    pub elastic: Elastic,
    /// The singular region and its exit guard.
    pub singular: SingularRegion,
    /// Bounds beyond the thesis.
    pub bounds: Bounds,
    /// The desired point.
    pub desired_point: DesiredPointParams,
    /// The nonlinear EPC.
    pub nonlinear: Nonlinear,
}

impl EpcParams {
    /// `l_max = β ‖P⁻¹‖ F_ymax` (eq. 3.24): the steady offset at full push.
    pub fn l_max_m(&self) -> f64 {
        self.elastic.beta * self.stick.fy_max / self.gains.p
    }

    /// The exit guard's angle `θ_g = 90° − half_width − hysteresis`,
    /// radians: the edge at which a chair leaves the singular region.
    pub fn singular_guard_rad(&self) -> f64 {
        std::f64::consts::FRAC_PI_2 - self.singular.half_width_rad - self.singular.hysteresis_rad
    }

    /// Warnings about valid but questionable combinations, for the caller
    /// to show (stderr in the `cwa` binary). Today: a bias that does not
    /// match the desired point (see [`BiasForm`]).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        let dp = &self.desired_point;
        let uses_bias = !matches!(self.law, Law::Samson);
        if uses_bias && dp.bias != BiasForm::consistent_with(dp.source) {
            let what = match dp.source {
                DesiredPoint::Projection => "the projected desired point with the printed bias (eq. 3.15) adds an anti-stiffness κ_d² s_d'² l_n on curves: the steady offset on arcs exceeds β|F_y|/P (eq. 3.26), and on tight arcs a small push can drive the chair to the centre of curvature",
                DesiredPoint::Integrated => "the integrated desired point with the projection bias is not the thesis's law: l'' = u no longer holds on curves",
            };
            w.push(format!(
                "controller.desired_point.bias = {:?} with controller.desired_point.source = {:?}: {what}; thesis note 9 pairs {:?} with {:?}",
                dp.bias.as_str(),
                dp.source.as_str(),
                BiasForm::consistent_with(dp.source).as_str(),
                dp.source.as_str()
            ));
        }
        w
    }

    /// Rejects values that make no controller, naming the field as it is
    /// written in a file (`controller.gains.p`, …).
    pub fn validate(&self) -> Result<(), ParamError> {
        in_range("controller.auto_speed_mps", self.auto_speed_mps, 0.0, 10.0)?;
        let g = &self.gains;
        in_range("controller.gains.p", g.p, 1e-6, 1e6)?;
        in_range("controller.gains.d", g.d, 1e-6, 1e6)?;
        let s = &self.stick;
        in_range("controller.stick.fx_max", s.fx_max, 1e-6, 1e6)?;
        in_range("controller.stick.fy_max", s.fy_max, 1e-6, 1e6)?;
        non_negative("controller.stick.deadband", s.deadband)?;
        if s.deadband >= s.fy_max {
            return Err(ParamError::new(
                "controller.stick.deadband",
                format!(
                    "must be smaller than fy_max = {}, got {}",
                    s.fy_max, s.deadband
                ),
            ));
        }
        let e = &self.elastic;
        in_range("controller.elastic.beta", e.beta, 0.0, 1e6)?;
        in_range("controller.elastic.lambda_min", e.lambda_min, 0.0, 1.0)?;
        in_range("controller.elastic.lambda_max", e.lambda_max, 0.0, 1.0)?;
        if !(e.lambda_min > 0.0 && e.lambda_max < 1.0 && e.lambda_min < e.lambda_max) {
            return Err(ParamError::new(
                "controller.elastic.lambda_min",
                format!(
                    "need 0 < lambda_min < lambda_max < 1 (section 3.6.3), got {} and {}",
                    e.lambda_min, e.lambda_max
                ),
            ));
        }
        let r = &self.singular;
        in_range(
            "controller.singular.half_width_deg",
            r.half_width_rad.to_degrees(),
            0.5,
            45.0,
        )?;
        in_range(
            "controller.singular.hysteresis_deg",
            r.hysteresis_rad.to_degrees(),
            0.0,
            20.0,
        )?;
        if (r.half_width_rad + r.hysteresis_rad).to_degrees() >= 89.0 {
            return Err(ParamError::new(
                "controller.singular.hysteresis_deg",
                "region plus hysteresis must stay below 89°",
            ));
        }
        in_range("controller.singular.turn_radps", r.turn_radps, 1e-6, 100.0)?;
        let b = &self.bounds;
        if let Some(a) = b.approach_limit_rad {
            in_range(
                "controller.bounds.approach_limit_deg",
                a.to_degrees(),
                5.0,
                90.0 - r.half_width_rad.to_degrees(),
            )?;
        }
        in_range(
            "controller.bounds.approach_gain_per_m",
            b.approach_gain_per_m,
            1e-6,
            1e6,
        )?;
        if let Some(m) = b.lateral_demand_max_per_m {
            in_range("controller.bounds.lateral_demand_max_per_m", m, 1e-6, 1e6)?;
        }
        let n = &self.nonlinear;
        in_range("controller.nonlinear.f_m", n.f_m, 1e-9, 1e6)?;
        positive("controller.nonlinear.threshold", n.threshold)?;
        if n.threshold >= n.f_m {
            return Err(ParamError::new(
                "controller.nonlinear.threshold",
                format!(
                    "must be below f_m = {} (eq. 4.9), got {}",
                    n.f_m, n.threshold
                ),
            ));
        }
        in_range("controller.nonlinear.decay_per_m", n.decay_per_m, 1e-9, 1e6)?;
        in_range("controller.nonlinear.ts_m", n.ts_m, 1e-9, 1e6)?;
        if let Some(a) = self.desired_point.reset_angle_rad {
            in_range(
                "controller.desired_point.reset_angle_deg",
                a.to_degrees(),
                1.0,
                89.9,
            )?;
        }
        Ok(())
    }
}
