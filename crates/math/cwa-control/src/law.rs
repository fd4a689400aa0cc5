//! Which law runs, where its desired point comes from, and which bias of
//! eq. (3.15) goes with it.

use serde::{Deserialize, Serialize};

/// Which bias `b` the control matrix equation (3.15) uses.
///
/// Each form is exact for one kind of desired point (thesis note 9), and the
/// presets pair them so: [`DesiredPoint::Integrated`] with
/// [`BiasForm::Thesis`], [`DesiredPoint::Projection`] with
/// [`BiasForm::Projection`] ([`BiasForm::consistent_with`]).
///
/// The other two pairings are reachable only by setting both keys, and
/// [`crate::EpcParams::warnings`] names them. The projected point with the printed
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
    /// point held at the perpendicular projection (thesis note 9). The lateral error
    /// then obeys `l_n'' = u_n` exactly on curved paths too, so the steady
    /// offset is `β|F_y|/P` on arcs.
    Projection,
}

impl BiasForm {
    /// The bias that is exact for `desired_point` (thesis note 9).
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
    /// locally every step (chapter 3's simulations, thesis note 9).
    Projection,
    /// Integrated: `s_d'' = TᵀU` (eq. 3.13) and `s_d'` are integrated over
    /// `ds = |v| dt` (Brent's planner, Fig. 3.9); it can drift from the
    /// projection, which the reset of section 4.3.3 corrects.
    Integrated,
}
