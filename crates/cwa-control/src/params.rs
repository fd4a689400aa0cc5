//! Parameters of the Elastic Path Controller.

use crate::error::{in_range, non_negative, positive, ParamError};
use serde::{Deserialize, Serialize};

/// Which bias `b` the control matrix equation (3.15) uses.
///
/// Each form is exact for one kind of desired point (note 9), and the
/// presets pair them so: [`DesiredPoint::Integrated`] with
/// [`BiasForm::Thesis`], [`DesiredPoint::Projection`] with
/// [`BiasForm::Projection`] ([`BiasForm::consistent_with`]).
///
/// The other two pairings are reachable only by setting both keys, and
/// [`EpcParams::warnings`] names them. The projected point with the printed
/// bias leaves `l_n'' = u_n + κ_d² s_d'² l_n` on a curve: an anti-stiffness
/// that enlarges the steady offset on arcs. With λ fixed the offset would
/// grow by `(1−λ)P / ((1−λ)P − κ_d² s_d'²)`; since λ (eq. 3.23) falls as
/// `‖l‖` grows, the real growth is smaller. With `x = l/l_max`,
/// `a = F_y/F_ymax`, the steady offset solves
/// `½(1 − a² + x²)·x − ½(1 + a² − x²)·a = (κ_d² s_d'²/P)·x`,
/// `s_d' = 1/(1 − κ_d l)` (measured: 0.5851 m instead of 0.5500 m on a 3 m
/// arc with the `chair` gains, a factor of 1.064). On tight arcs it can
/// drive the chair to the centre of curvature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BiasForm {
    /// `b = −(s_d')² κ_d N_d`, as eq. (3.15) prints it: exact for the
    /// integrated desired point (`s_d'' = TᵀU`, eq. 3.13).
    Thesis,
    /// `b = −s_d' κ_d cos Δθ N_d`: the same bias evaluated for a desired
    /// point held at the perpendicular projection (note 9). The lateral error
    /// then obeys `l_n'' = u_n` exactly on curved paths too, so the steady
    /// offset is `β|F_y|/P` on arcs.
    Projection,
}

impl BiasForm {
    /// The bias that is exact for `desired_point` (note 9).
    pub fn consistent_with(desired_point: DesiredPoint) -> BiasForm {
        match desired_point {
            DesiredPoint::Integrated => BiasForm::Thesis,
            DesiredPoint::Projection => BiasForm::Projection,
        }
    }
}

/// Which control law runs in the guided modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Law {
    /// The new EPC (section 3.6): referenced to the desired tangent `T_d`.
    Epc,
    /// Brent's original path planner (3.5.2, 3.6.1), the "old EPC" of
    /// Fig. 3.28: the same law with the normal force perpendicular to the
    /// chair's own tangent `T` (`F⊥ = β F_y M_r T`) and the desired point
    /// integrated from `s_d''` with `l(0) ⟂ T`.
    Brent,
    /// The nonlinear EPC (4.3.2, eqs. 4.9–4.12): saturating restoring force.
    Nonlinear,
    /// Samson's path controller (3.5.1, eqs. 3.3–3.9).
    Samson,
}

impl BiasForm {
    /// The form's name as written in files.
    pub fn as_str(&self) -> &'static str {
        match self {
            BiasForm::Thesis => "thesis",
            BiasForm::Projection => "projection",
        }
    }
}

impl DesiredPoint {
    /// The desired point's name as written in files.
    pub fn as_str(&self) -> &'static str {
        match self {
            DesiredPoint::Projection => "projection",
            DesiredPoint::Integrated => "integrated",
        }
    }
}

impl Law {
    /// The law's name as written in files.
    pub fn as_str(&self) -> &'static str {
        match self {
            Law::Epc => "epc",
            Law::Brent => "brent",
            Law::Nonlinear => "nonlinear",
            Law::Samson => "samson",
        }
    }
}

/// Where the desired point `R_d` comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DesiredPoint {
    /// The perpendicular projection of the chair on the path, tracked
    /// locally every step (chapter 3's simulations, note 9).
    Projection,
    /// Integrated: `s_d'' = TᵀU` (eq. 3.13) and `s_d'` are integrated over
    /// `ds = |v| dt` (Brent's planner, Fig. 3.9); it can drift from the
    /// projection, which the reset of section 4.3.3 corrects.
    Integrated,
}

/// The parameters of the linear EPC (section 3.6) and of the physical limits
/// added for a real chair.
///
/// Units: `s` in metres, so `l''` and `u` are in 1/m, `P` in 1/m², `D` in 1/m;
/// stick values are in the controller's force units (±`fx_max`, ±`fy_max`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpcParams {
    /// Proportional gain, `P = p·I` (eq. 3.18), 1/m².
    pub p: f64,
    /// Derivative gain, `D = d·I` (eq. 3.18), 1/m.
    pub d: f64,
    /// Normal-force scale `β` (eq. 3.21), (1/m) per force unit. 0 makes
    /// Elastic Mode behave as Constrained Mode.
    pub beta: f64,
    /// Full-scale forward stick value `F_xmax`.
    pub fx_max: f64,
    /// Full-scale sideways stick value `F_ymax` (eq. 3.23).
    pub fy_max: f64,
    /// Dead band `c_y` on `F_y` (eq. 3.22), force units, `< fy_max`.
    pub deadband: f64,
    /// Lower clamp of the elastic coefficient, `λ_min` (eq. 3.23: 0.1).
    pub lambda_min: f64,
    /// Upper clamp of the elastic coefficient, `λ_max` (eq. 3.23: 0.9).
    pub lambda_max: f64,
    /// Half-width of the singular region round ±90°, degrees (note 10: 10,
    /// the region `[80°, 100°]`).
    pub singular_deg: f64,
    /// Hysteresis at the singular region's edge, degrees: the chair leaves
    /// the region only `singular_hysteresis_deg` inside its edge.
    pub singular_hysteresis_deg: f64,
    /// Largest turn rate of the pure rotation in the singular region, rad/s
    /// (at a full push; scaled by the push, never above `ω_max`; see
    /// [`crate::singularity::singular_motion`]).
    pub singular_turn_radps: f64,
    /// The exit guard (note 10): outside the singular region, the travel
    /// direction is kept within `θ_g = 90° − singular_deg −
    /// singular_hysteresis_deg` of the path, so the law cannot steer the
    /// chair back into the region it has just left. A barrier on the
    /// commanded curvature, exact for both desired points since
    /// `(sin Δθ)' = cos Δθ (κ − κ_d s_d')`:
    /// `−k (sin θ_g + sin Δθ) ≤ cos Δθ (κ − κ_d s_d') ≤ k (sin θ_g − sin Δθ)`
    /// with `k = approach_gain_per_m`. Inactive near the path. `false`
    /// restores the literal law of the thesis (which chatters on the
    /// region's edge) for the comparisons.
    pub singular_guard: bool,
    /// Form of the bias `b` in eq. (3.15).
    pub bias: BiasForm,
    /// Largest angle between the travel direction and the path that the
    /// controller may steer towards, degrees, or `None` for no limit (the
    /// thesis). A barrier on the normal part of `u`,
    /// `−k (sin θ_a + sin Δθ) ≤ u_n ≤ k (sin θ_a − sin Δθ)`, keeps
    /// `|Δθ| ≤ θ_a` since `l_n' = sin Δθ`; it is inactive in steady state.
    pub approach_limit_deg: Option<f64>,
    /// Gain `k` of that barrier, 1/m.
    pub approach_gain_per_m: f64,
    /// Largest magnitude of the normal part of `u` (the lateral
    /// "acceleration" `l_n''` per metre travelled), 1/m, or `None`.
    pub lateral_demand_max_per_m: Option<f64>,
    /// Speed of Auto Mode along the path, m/s (section 3.2.3).
    pub auto_speed_mps: f64,
    /// The control law of the guided modes.
    pub law: Law,
    /// Nonlinear EPC: largest restoring force `F_m` (eq. 4.9), 1/m.
    pub f_m: f64,
    /// Nonlinear EPC: threshold `T` (eq. 4.9), `0 < T < F_m`, 1/m.
    pub threshold: f64,
    /// Nonlinear EPC: decay rate `δ` of `e^{−δ‖l‖}` (note 3), 1/m.
    pub decay_per_m: f64,
    /// Nonlinear EPC: small-error threshold `ts` (eqs. 4.11–4.12), metres.
    pub ts_m: f64,
    /// Where the desired point comes from.
    pub desired_point: DesiredPoint,
    /// Reset the desired point to the nearest path point when the normal
    /// angle `α` between `l` and `T_d` leaves `[θ, 180° − θ]` (section 4.3.3;
    /// the thesis's θ = 80°), degrees, or `None`.
    pub reset_angle_deg: Option<f64>,
    /// Reset every N samples instead (the first remedy of 4.3.3), or `None`.
    pub reset_every_n: Option<u32>,
}

impl EpcParams {
    /// `l_max = β ‖P⁻¹‖ F_ymax` (eq. 3.24): the steady offset at full push.
    pub fn l_max_m(&self) -> f64 {
        self.beta * self.fy_max / self.p
    }

    /// The exit guard's angle `θ_g = 90° − singular_deg −
    /// singular_hysteresis_deg`, radians: the edge at which a chair leaves
    /// the singular region.
    pub fn singular_guard_rad(&self) -> f64 {
        (90.0 - self.singular_deg - self.singular_hysteresis_deg).to_radians()
    }

    /// Warnings about valid but questionable combinations, for the caller
    /// to show (stderr in the `cwa` binary). Today: a bias that does not
    /// match the desired point (see [`BiasForm`]).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        let uses_bias = !matches!(self.law, Law::Samson);
        if uses_bias && self.bias != BiasForm::consistent_with(self.desired_point) {
            let what = match self.desired_point {
                DesiredPoint::Projection => "the projected desired point with the printed bias (eq. 3.15) adds an anti-stiffness κ_d² s_d'² l_n on curves: the steady offset on arcs exceeds β|F_y|/P (eq. 3.26), and on tight arcs a small push can drive the chair to the centre of curvature",
                DesiredPoint::Integrated => "the integrated desired point with the projection bias is not the thesis's law: l'' = u no longer holds on curves",
            };
            w.push(format!(
                "controller.bias = {:?} with controller.desired_point = {:?}: {what}; note 9 pairs {:?} with {:?}",
                self.bias.as_str(),
                self.desired_point.as_str(),
                BiasForm::consistent_with(self.desired_point).as_str(),
                self.desired_point.as_str()
            ));
        }
        w
    }

    /// Rejects values that make no controller, naming the field
    /// (`controller.<name>`).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("controller.p", self.p)?;
        positive("controller.d", self.d)?;
        non_negative("controller.beta", self.beta)?;
        positive("controller.fx_max", self.fx_max)?;
        positive("controller.fy_max", self.fy_max)?;
        non_negative("controller.deadband", self.deadband)?;
        if self.deadband >= self.fy_max {
            return Err(ParamError::new(
                "controller.deadband",
                format!(
                    "must be smaller than fy_max = {}, got {}",
                    self.fy_max, self.deadband
                ),
            ));
        }
        in_range("controller.lambda_min", self.lambda_min, 0.0, 1.0)?;
        in_range("controller.lambda_max", self.lambda_max, 0.0, 1.0)?;
        if !(self.lambda_min > 0.0 && self.lambda_max < 1.0 && self.lambda_min < self.lambda_max) {
            return Err(ParamError::new(
                "controller.lambda_min",
                format!(
                    "need 0 < lambda_min < lambda_max < 1 (section 3.6.3), got {} and {}",
                    self.lambda_min, self.lambda_max
                ),
            ));
        }
        in_range("controller.singular_deg", self.singular_deg, 0.5, 45.0)?;
        in_range(
            "controller.singular_hysteresis_deg",
            self.singular_hysteresis_deg,
            0.0,
            20.0,
        )?;
        if self.singular_deg + self.singular_hysteresis_deg >= 89.0 {
            return Err(ParamError::new(
                "controller.singular_hysteresis_deg",
                "region plus hysteresis must stay below 89°",
            ));
        }
        positive("controller.singular_turn_radps", self.singular_turn_radps)?;
        if let Some(a) = self.approach_limit_deg {
            in_range(
                "controller.approach_limit_deg",
                a,
                5.0,
                90.0 - self.singular_deg,
            )?;
        }
        positive("controller.approach_gain_per_m", self.approach_gain_per_m)?;
        if let Some(m) = self.lateral_demand_max_per_m {
            positive("controller.lateral_demand_max_per_m", m)?;
        }
        non_negative("controller.auto_speed_mps", self.auto_speed_mps)?;
        positive("controller.f_m", self.f_m)?;
        positive("controller.threshold", self.threshold)?;
        if self.threshold >= self.f_m {
            return Err(ParamError::new(
                "controller.threshold",
                format!(
                    "must be below f_m = {} (eq. 4.9), got {}",
                    self.f_m, self.threshold
                ),
            ));
        }
        positive("controller.decay_per_m", self.decay_per_m)?;
        positive("controller.ts_m", self.ts_m)?;
        if let Some(a) = self.reset_angle_deg {
            in_range("controller.reset_angle_deg", a, 1.0, 89.9)?;
        }
        if let Some(n) = self.reset_every_n {
            if n == 0 {
                return Err(ParamError::new("controller.reset_every_n", "must be ≥ 1"));
            }
        }
        Ok(())
    }
}

/// The control mode (section 3.3, 3.2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Free Mode (3.3.1): `v` from `F_x`, `ω` from `F_y`, no path.
    Free,
    /// Constrained Mode (3.3.2): Elastic Mode with `β = 0`.
    Constrained,
    /// Elastic Mode (3.3.3): the EPC with the normal force.
    Elastic,
    /// Auto Mode (3.2.3): along the path at a constant speed.
    Auto,
}

impl Mode {
    /// The mode's name as written in files and traces.
    pub fn as_str(&self) -> &'static str {
        match self {
            Mode::Free => "free",
            Mode::Constrained => "constrained",
            Mode::Elastic => "elastic",
            Mode::Auto => "auto",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "free" => Ok(Mode::Free),
            "constrained" => Ok(Mode::Constrained),
            "elastic" => Ok(Mode::Elastic),
            "auto" => Ok(Mode::Auto),
            _ => Err(ParamError::new(
                "controller.mode",
                format!("unknown mode {s:?}; use free, constrained, elastic or auto"),
            )),
        }
    }
}
