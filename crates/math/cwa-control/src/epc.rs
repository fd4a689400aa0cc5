//! The Elastic Path Controller's law (sections 3.5.2 and 3.6, eqs. 3.10–3.21),
//! referenced to the desired tangent `T_d` (section 3.6.1).
//!
//! Everything is expressed in the *travel frame* (thesis note 7): `T` is the
//! direction the chair's reference point moves in (its heading, or the
//! heading turned by π when backing), `T_d` the path tangent in that direction, and
//! derivatives are taken with respect to the distance travelled, which
//! always grows. Backing along the path is then the same, stable law.

use crate::elastic::elastic_coefficient;
use crate::law::{BiasForm, Law};
use crate::params::EpcParams;
use cwa_path::{cross, rot90, Vec2};
use nalgebra::Matrix2;

/// The geometry the law needs at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpcGeometry {
    /// The chair's reference point `R`, world frame, metres.
    pub position_in_world: Vec2,
    /// Unit travel tangent `T` (eq. 3.27).
    pub travel_tangent_in_world: Vec2,
    /// Unit vector of the chair's own left (`rot90` of its heading): where a
    /// positive sideways stick value points (thesis notes 8 and 11).
    pub chair_left_in_world: Vec2,
    /// Desired point `R_d` (eq. 3.10), metres.
    pub desired_position_in_world: Vec2,
    /// Unit desired tangent `T_d` in the direction of travel.
    pub desired_tangent_in_world: Vec2,
    /// Curvature of the path in the direction of travel, 1/m
    /// (`κ_d N_d = dT_d/ds_d`).
    pub desired_curvature_per_m: f64,
    /// `s_d'` when the desired point is integrated (its state); `None` for
    /// the projected desired point, where it follows from the geometry.
    pub s_d_prime: Option<f64>,
}

/// The nonlinear EPC's restoring force without damping (eqs. 4.11–4.12):
/// `F_γ(l) = ((F_m − T)(1 − e^{−δ‖l‖}) + T) · l / max(‖l‖, ts)`.
///
/// Its magnitude rises from 0 at `l = 0` (linearly, with slope `T/ts`, for
/// `‖l‖ < ts`), is continuous at `‖l‖ = ts`, and tends to `F_m` as
/// `‖l‖ → ∞` (Fig. 4.3), so a normal force above `F_m` can take the chair
/// any distance from the path (section 4.3.1).
pub fn nonlinear_restoring(l: Vec2, f_m: f64, threshold: f64, decay_per_m: f64, ts_m: f64) -> Vec2 {
    let n = l.norm();
    if n == 0.0 {
        return Vec2::zeros(); // eq. 4.10
    }
    let magnitude = (f_m - threshold) * (1.0 - (-decay_per_m * n).exp()) + threshold;
    l * (magnitude / n.max(ts_m))
}

/// What the law computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpcOutput {
    /// Commanded curvature of the chair's travel, `κ = (kN)·N`, 1/m
    /// (`ω = κ |v|`).
    pub curvature_per_m: f64,
    /// `s_d'' = Tᵀ U` (eq. 3.13).
    pub s_d_second_per_m: f64,
    /// `s_d' = ds_d/ds`.
    pub s_d_prime: f64,
    /// Elastic coefficient λ (eq. 3.23); 0 for the nonlinear EPC, which has none.
    pub lambda: f64,
    /// Position error `l = R − R_d` (eq. 3.10), metres.
    pub l_in_world: Vec2,
    /// `l' = T − s_d' T_d` (eq. 3.11).
    pub l_prime_in_world: Vec2,
    /// Signed normal offset `l·N_d`, metres (left of the travel direction).
    pub l_normal_m: f64,
    /// Restoring force `F_γ = P l + D l'` (eq. 3.20), 1/m.
    pub restoring_force: Vec2,
    /// Normal force `F⊥` (eq. 3.21), 1/m.
    pub normal_force: Vec2,
    /// Control `u` (eq. 3.20) after the limits, 1/m.
    pub u: Vec2,
    /// Bias `b` (eq. 3.15).
    pub b: Vec2,
    /// `det M = −cos Δθ` (eq. 3.29).
    pub det_m: f64,
    /// Whether the approach-angle barrier or the lateral-demand bound
    /// changed `u`.
    pub limited: bool,
    /// Whether the exit guard bounded the curvature
    /// ([`crate::SingularRegion::guard`]).
    pub guarded: bool,
}

/// The exit guard's bounds on the travel curvature (thesis note 10,
/// [`crate::SingularRegion::guard`]): `[κ_lo, κ_hi]` with
/// `κ_hi = κ_d s_d' + k (sin θ_g − sin Δθ)/cos Δθ` and
/// `κ_lo = κ_d s_d' − k (sin θ_g + sin Δθ)/cos Δθ`.
///
/// Since `(sin Δθ)' = cos Δθ (κ − κ_d s_d')` for either desired point (with
/// its own `s_d'`), a curvature inside the bounds gives
/// `(sin Δθ)' ≤ k (sin θ_g − sin Δθ)` and `≥ −k (sin θ_g + sin Δθ)`: `|Δθ|`
/// approaches `θ_g` at most exponentially, never crosses it. `Δθ` is in the
/// travel frame (`cos Δθ ≥ 0`); `sin_guard = sin θ_g`; `None` when
/// `cos Δθ ≤ 1e-9`.
pub fn exit_guard_bounds(
    sin_dt: f64,
    cos_dt: f64,
    kappa_d_s_d_prime: f64,
    sin_guard: f64,
    gain_per_m: f64,
) -> Option<(f64, f64)> {
    if cos_dt.is_nan() || cos_dt <= 1e-9 {
        return None;
    }
    let s_g = sin_guard;
    Some((
        kappa_d_s_d_prime - gain_per_m * (s_g + sin_dt) / cos_dt,
        kappa_d_s_d_prime + gain_per_m * (s_g - sin_dt) / cos_dt,
    ))
}

/// `x` clamped to `[lo, hi]`; bounds that are NaN or crossed leave `x` as
/// it is (the controller's last guard then decides), where `f64::clamp`
/// would panic.
#[inline]
fn clamp_nan_safe(x: f64, lo: f64, hi: f64) -> f64 {
    if lo <= hi {
        x.clamp(lo, hi)
    } else {
        x
    }
}

/// The control matrix `M = I − T Tᵀ − T_d Tᵀ` (eq. 3.15).
pub fn control_matrix(t: Vec2, t_d: Vec2) -> Matrix2<f64> {
    Matrix2::identity() - t * t.transpose() - t_d * t.transpose()
}

/// Evaluates the EPC (or Brent's original planner, or the nonlinear EPC,
/// as `params.law` says) for one control cycle.
///
/// * `f_y`: sideways stick value after the dead band (eq. 3.22), force units;
///   positive pushes to the chair's left.
/// * `beta`: the normal-force scale in effect (0 in Constrained and Auto
///   Mode); `λ` always uses `l_max` from `params.elastic.beta` (eq. 3.24).
///
/// Steps, with `N_d = rot90(T_d)`, `Δθ` the angle from `T_d` to `T`:
/// 1. `l = R − R_d` (3.10); the desired point is the perpendicular
///    projection (thesis note 9), so `s_d' = cos Δθ / (1 − κ_d l·N_d)` (the
///    denominator kept ≥ 0.05 near the path's centre of curvature) and
///    `l' = T − s_d' T_d` (3.11).
/// 2. `F⊥ = β (I − T_d T_dᵀ) R F` (3.21) with `R F = F_y · left` (thesis note 8: a
///    push to the user's left moves the chair left, forward or backward;
///    `‖F⊥‖ = β|F_y|` when aligned).
/// 3. `u = −(1 − λ)(P l + D l') + λ F⊥` (3.20), λ from (3.23); for the
///    nonlinear EPC `u = −F_γ(l) − D l' + F⊥` (4.11–4.12, `+F⊥` per thesis note 2),
///    see [`nonlinear_restoring`]. Brent's original uses `F⊥ = β F_y M_r T`.
/// 4. Limits (beyond the thesis, see [`EpcParams`]): the normal part `u_n`
///    is bounded by the lateral demand and the approach-angle barrier.
/// 5. `b` (3.15, see [`BiasForm`]), `U = M⁻¹ (u − b)` (3.17),
///    `kN = (I − TTᵀ) U` (3.14), `s_d'' = TᵀU` (3.13).
///
/// 6. The exit guard (EPC and nonlinear EPC, when `singular_guard`): the
///    curvature is clamped to [`exit_guard_bounds`], and `s_d''` is taken
///    from the tangential part of eq. 3.15 with that curvature,
///    `s_d'' = κ (N·T_d) − u·T_d`, so the integrated desired point keeps
///    its own law.
///
/// `det M = −cos Δθ`; the caller keeps the chair out of the singular region
/// (section 3.6.5). If `M` is singular anyway the curvature is 0.
pub fn evaluate(params: &EpcParams, g: &EpcGeometry, f_y: f64, beta: f64) -> EpcOutput {
    evaluate_law(&EpcLaw::new(*params), g, f_y, beta)
}

/// The parameters with the constants the law derives from them, computed
/// once (at start-up and on a parameter change) instead of every cycle:
/// `sin θ_a` of the approach barrier, `sin θ_g` of the exit guard, the
/// singular region's thresholds on `|cos Δθ|`, and `l_max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpcLaw {
    /// The parameters.
    pub params: EpcParams,
    /// `sin θ_a` of the approach barrier, if any.
    pub sin_approach: Option<f64>,
    /// `sin θ_g = cos(half_width + hysteresis)` of the exit guard.
    pub sin_guard: f64,
    /// The chair enters the singular region when `|cos Δθ| ≤ sin(half_width)`.
    pub cos_enter: f64,
    /// It leaves when `|cos Δθ| > sin(half_width + hysteresis)`.
    pub cos_leave: f64,
    /// `l_max` (eq. 3.24).
    pub l_max_m: f64,
}

impl EpcLaw {
    /// Derives the constants of `params`.
    pub fn new(params: EpcParams) -> Self {
        let r = params.singular;
        Self {
            params,
            sin_approach: params.bounds.approach_limit_rad.map(f64::sin),
            sin_guard: params.singular_guard_rad().sin(),
            cos_enter: r.half_width_rad.sin(),
            cos_leave: (r.half_width_rad + r.hysteresis_rad).sin(),
            l_max_m: params.l_max_m(),
        }
    }
}

/// [`evaluate`] with the derived constants at hand (the controller's
/// per-cycle call). Allocates nothing; the steps are [`evaluate`]'s, each
/// in a helper of its own. Inlined, so that the geometry the controller
/// has just built stays in registers.
#[inline]
pub fn evaluate_law(law: &EpcLaw, g: &EpcGeometry, f_y: f64, beta: f64) -> EpcOutput {
    let params = &law.params;
    let fr = TravelFrame::new(g.travel_tangent_in_world, g.desired_tangent_in_world);
    let kappa_d = g.desired_curvature_per_m;

    // Step 1: the error and its derivative (eqs. 3.10–3.11).
    let l = g.position_in_world - g.desired_position_in_world;
    let l_n = l.dot(&fr.n_d);
    let s_d_prime = g
        .s_d_prime
        .unwrap_or_else(|| fr.cos_dt / (1.0 - kappa_d * l_n).max(0.05));
    let l_prime = fr.t - fr.t_d * s_d_prime;

    // Steps 2–4: the normal force, the control and its limits.
    let normal_force = normal_force(params.law, &fr, g.chair_left_in_world, f_y, beta);
    let (lambda, restoring_force, u_raw) = unlimited_control(law, l, l_prime, f_y, normal_force);
    let (u, limited) = limit_normal_control(law, &fr, u_raw);

    // Step 5: the bias and the curvature.
    let b = bias(params.desired_point.bias, &fr, s_d_prime, kappa_d);
    let (det_m, curvature, s_dd) = solve_control(&fr, u, b);

    // Step 6: the exit guard.
    let (curvature, s_dd, guarded) = exit_guard(law, &fr, kappa_d * s_d_prime, u, curvature, s_dd);
    EpcOutput {
        curvature_per_m: curvature,
        s_d_second_per_m: s_dd,
        s_d_prime,
        lambda,
        l_in_world: l,
        l_prime_in_world: l_prime,
        l_normal_m: l_n,
        restoring_force,
        normal_force,
        u,
        b,
        det_m,
        limited,
        guarded,
    }
}

/// The travel frame at one instant: `T`, `T_d`, `N_d = rot90(T_d)` and the
/// angle `Δθ` from `T_d` to `T` by its cosine and sine.
#[derive(Debug, Clone, Copy)]
struct TravelFrame {
    /// Unit travel tangent `T`.
    t: Vec2,
    /// Unit desired tangent `T_d`.
    t_d: Vec2,
    /// Desired normal `N_d = rot90(T_d)`.
    n_d: Vec2,
    /// `cos Δθ = T·T_d`.
    cos_dt: f64,
    /// `sin Δθ = T_d × T = T·N_d = l_n'`.
    sin_dt: f64,
}

impl TravelFrame {
    /// The frame of travel tangent `t` and desired tangent `t_d`.
    #[inline]
    fn new(t: Vec2, t_d: Vec2) -> Self {
        Self {
            t,
            t_d,
            n_d: rot90(t_d),
            cos_dt: t.dot(&t_d),
            sin_dt: cross(t_d, t), // = T·N_d = l_n'
        }
    }
}

/// Step 2: the normal force `F⊥`. Eq. 3.21: `F⊥ = β (I − T_d T_dᵀ) R F`,
/// the stick force in the world (`R F = F_y · left`, thesis note 8) projected
/// normal to `T_d`; Brent's original: always perpendicular to the chair,
/// `F⊥ = β F_y M_r T`.
#[inline]
fn normal_force(law: Law, fr: &TravelFrame, chair_left: Vec2, f_y: f64, beta: f64) -> Vec2 {
    match law {
        // Brent's original: always perpendicular to the chair (F⊥ = β F_y M_r T).
        Law::Brent => rot90(fr.t) * (beta * f_y),
        // Eq. 3.21: the stick force in the world, projected normal to T_d.
        _ => {
            let force = chair_left * f_y;
            (force - fr.t_d * fr.t_d.dot(&force)) * beta
        }
    }
}

/// Step 3: `(λ, F_γ, u)` before the limits. The EPC and Brent's original:
/// `F_γ = P l + D l'`, `u = −(1 − λ) F_γ + λ F⊥` (eq. 3.20) with λ from
/// eq. 3.23; the nonlinear EPC: `F_γ = F_γ(l) + D l'` (eqs. 4.11–4.12, see
/// [`nonlinear_restoring`]), `u = F⊥ − F_γ` (thesis note 2), and no λ (0).
#[inline]
fn unlimited_control(
    law: &EpcLaw,
    l: Vec2,
    l_prime: Vec2,
    f_y: f64,
    normal_force: Vec2,
) -> (f64, Vec2, Vec2) {
    let params = &law.params;
    match params.law {
        Law::Nonlinear => {
            // Eqs. 4.11–4.12: no elastic coefficient.
            let f = nonlinear_restoring(
                l,
                params.nonlinear.f_m,
                params.nonlinear.threshold,
                params.nonlinear.decay_per_m,
                params.nonlinear.ts_m,
            ) + l_prime * params.gains.d;
            (0.0, f, normal_force - f)
        }
        _ => {
            let lambda = elastic_coefficient(
                f_y,
                params.stick.fy_max,
                l.norm(),
                law.l_max_m,
                params.elastic.lambda_min,
                params.elastic.lambda_max,
            );
            let f = l * params.gains.p + l_prime * params.gains.d;
            (lambda, f, -f * (1.0 - lambda) + normal_force * lambda)
        }
    }
}

/// Step 4: physical limits on the normal part `u_n = u·N_d` of `u`, the
/// tangential part `u_t = u·T_d` kept: the lateral-demand bound
/// `|u_n| ≤ m`, then the approach-angle barrier
/// `−k (sin θ_a + sin Δθ) ≤ u_n ≤ k (sin θ_a − sin Δθ)`. Returns
/// `u = u_t T_d + u_n N_d` and whether a limit changed `u_n`.
#[inline]
fn limit_normal_control(law: &EpcLaw, fr: &TravelFrame, u_raw: Vec2) -> (Vec2, bool) {
    let params = &law.params;
    let u_t = u_raw.dot(&fr.t_d);
    let u_n_raw = u_raw.dot(&fr.n_d);
    let mut u_n = u_n_raw;
    if let Some(m) = params.bounds.lateral_demand_max_per_m {
        u_n = clamp_nan_safe(u_n, -m, m);
    }
    if let Some(s) = law.sin_approach {
        let k = params.bounds.approach_gain_per_m;
        u_n = clamp_nan_safe(u_n, -k * (s + fr.sin_dt), k * (s - fr.sin_dt));
    }
    let limited = u_n != u_n_raw;
    (fr.t_d * u_t + fr.n_d * u_n, limited)
}

/// Step 5a: the bias `b` (eq. 3.15, see [`BiasForm`]): the thesis's
/// `b = −s_d'² κ_d N_d`, or the projection's `b = −s_d' κ_d cos Δθ N_d`.
#[inline]
fn bias(form: BiasForm, fr: &TravelFrame, s_d_prime: f64, kappa_d: f64) -> Vec2 {
    match form {
        BiasForm::Thesis => -fr.n_d * (s_d_prime * s_d_prime * kappa_d),
        BiasForm::Projection => -fr.n_d * (s_d_prime * kappa_d * fr.cos_dt),
    }
}

/// Step 5b: `(det M, κ, s_d'')` with `M` from [`control_matrix`] (eq. 3.15),
/// `U = M⁻¹ (u − b)` (3.17), `kN = (I − TTᵀ) U` (3.14), `κ = kN·N` and
/// `s_d'' = TᵀU` (3.13); a singular `M` gives `κ = s_d'' = 0`.
#[inline]
fn solve_control(fr: &TravelFrame, u: Vec2, b: Vec2) -> (f64, f64, f64) {
    let t = fr.t;
    let m = control_matrix(t, fr.t_d);
    let det_m = m.determinant();
    let (curvature, s_dd) = match m.try_inverse() {
        Some(m_inv) => {
            let big_u = m_inv * (u - b);
            let k_n = big_u - t * t.dot(&big_u); // (I − TTᵀ)U, eq. 3.14
            (k_n.dot(&rot90(t)), t.dot(&big_u))
        }
        None => (0.0, 0.0),
    };
    (det_m, curvature, s_dd)
}

/// Step 6: the exit guard (EPC and nonlinear EPC, when `singular_guard`).
/// The curvature is clamped to [`exit_guard_bounds`]; when that changes
/// it, `s_d''` is taken from the tangential part of eq. 3.15 with the
/// bounded curvature, `s_d'' = κ (N·T_d) − u·T_d`. Returns `(κ, s_d'',
/// guarded)`; `kappa_d_s_d_prime` is `κ_d s_d'`.
#[inline]
fn exit_guard(
    law: &EpcLaw,
    fr: &TravelFrame,
    kappa_d_s_d_prime: f64,
    u: Vec2,
    curvature: f64,
    s_dd: f64,
) -> (f64, f64, bool) {
    let params = &law.params;
    let (mut curvature, mut s_dd) = (curvature, s_dd);
    let mut guarded = false;
    if params.singular.guard && matches!(params.law, Law::Epc | Law::Nonlinear) {
        if let Some((lo, hi)) = exit_guard_bounds(
            fr.sin_dt,
            fr.cos_dt,
            kappa_d_s_d_prime,
            law.sin_guard,
            params.bounds.approach_gain_per_m,
        ) {
            let c = clamp_nan_safe(curvature, lo, hi);
            guarded = c != curvature;
            if guarded {
                // Keep the desired point's law: the tangential part of
                // M U + b = u (eq. 3.15) with the bounded curvature,
                // kN·T_d − s_d'' = u·T_d, so l·T_d still obeys u_t.
                s_dd = c * rot90(fr.t).dot(&fr.t_d) - u.dot(&fr.t_d);
            }
            curvature = c;
        }
    }
    (curvature, s_dd, guarded)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::thesis_ch3;

    fn unit(a: f64) -> Vec2 {
        Vec2::new(a.cos(), a.sin())
    }

    #[test]
    fn det_m_is_minus_cos_delta_theta() {
        for i in 0..36 {
            for j in 0..36 {
                let (th, thd) = (i as f64 * 0.17, j as f64 * 0.31);
                let m = control_matrix(unit(th), unit(thd));
                assert!((m.determinant() + (th - thd).cos()).abs() < 1e-12);
                // Eq. 3.28 entry by entry.
                let (s, c, sd, cd) = (th.sin(), th.cos(), thd.sin(), thd.cos());
                assert!((m[(0, 0)] - (s * s - c * cd)).abs() < 1e-12);
                assert!((m[(0, 1)] + s * (c + cd)).abs() < 1e-12);
                assert!((m[(1, 0)] + c * (s + sd)).abs() < 1e-12);
                assert!((m[(1, 1)] - (c * c - s * sd)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn feedback_linearisation_gives_l_second_equal_u() {
        // On a straight path (b = 0) the commanded kN and s_d'' satisfy
        // M U + b = u, i.e. kN − s_d'' T_d = u (eq. 3.15 with b = 0). The
        // exit guard is off: it bounds the curvature after this identity.
        let mut params = thesis_ch3().epc;
        params.singular.guard = false;
        let g = EpcGeometry {
            position_in_world: Vec2::new(1.0, 0.7),
            travel_tangent_in_world: unit(0.4),
            chair_left_in_world: unit(0.4 + std::f64::consts::FRAC_PI_2),
            desired_position_in_world: Vec2::new(1.0, 0.0),
            desired_tangent_in_world: Vec2::new(1.0, 0.0),
            desired_curvature_per_m: 0.0,
            s_d_prime: None,
        };
        let out = evaluate(&params, &g, 3.0, params.elastic.beta);
        let kn = rot90(g.travel_tangent_in_world) * out.curvature_per_m;
        let lhs = kn - g.desired_tangent_in_world * out.s_d_second_per_m;
        assert!((lhs - out.u).norm() < 1e-12, "{lhs:?} vs {:?}", out.u);
        assert!((out.det_m + 0.4f64.cos()).abs() < 1e-12);
    }

    #[test]
    fn normal_force_points_to_the_users_left_forward_and_backward() {
        let params = thesis_ch3().epc;
        let base = EpcGeometry {
            position_in_world: Vec2::zeros(),
            travel_tangent_in_world: Vec2::new(1.0, 0.0),
            chair_left_in_world: Vec2::new(0.0, 1.0),
            desired_position_in_world: Vec2::zeros(),
            desired_tangent_in_world: Vec2::new(1.0, 0.0),
            desired_curvature_per_m: 0.0,
            s_d_prime: None,
        };
        let fwd = evaluate(&params, &base, 4.0, 5.0);
        assert!((fwd.normal_force - Vec2::new(0.0, 20.0)).norm() < 1e-12);
        assert!(fwd.curvature_per_m > 0.0, "turns left");
        // Backing: travel along −x, heading still +x (left is still +y).
        let back = EpcGeometry {
            travel_tangent_in_world: Vec2::new(-1.0, 0.0),
            desired_tangent_in_world: Vec2::new(-1.0, 0.0),
            ..base
        };
        let b = evaluate(&params, &back, 4.0, 5.0);
        assert!((b.normal_force - Vec2::new(0.0, 20.0)).norm() < 1e-12);
        // Travelling along −x, moving to +y is a right turn of the travel direction.
        assert!(b.curvature_per_m < 0.0);
    }

    #[test]
    fn nonlinear_restoring_force_eqs_4_9_to_4_12() {
        let (fm, t, delta, ts) = (8.0, 1.0, 1.0, 0.25);
        let dir = Vec2::new(0.6, 0.8);
        let mag = |r: f64| nonlinear_restoring(dir * r, fm, t, delta, ts).norm();
        assert_eq!(mag(0.0), 0.0, "eq. 4.10 at l = 0");
        // Continuous at ‖l‖ = ts (both sides within rounding of the step).
        let (below, above) = (mag(ts - 1e-9), mag(ts + 1e-9));
        assert!((below - above).abs() < 1e-7, "{below} vs {above}");
        // Eq. 4.11 value at ts: ((F_m − T)(1 − e^{−δ ts}) + T).
        assert!((mag(ts) - ((fm - t) * (1.0 - (-delta * ts).exp()) + t)).abs() < 1e-12);
        // Linear near 0 with slope → T/ts, continuous at 0.
        assert!((mag(1e-6) / 1e-6 - t / ts).abs() < 1e-4);
        // Monotonic and tends to F_m (Fig. 4.3).
        let mut last = 0.0;
        for i in 1..2000 {
            let m = mag(i as f64 * 0.01);
            assert!(m >= last);
            assert!(m < fm);
            last = m;
        }
        assert!((mag(50.0) - fm).abs() < 1e-9);
        // Always opposite to l in u = −F_γ.
        let f = nonlinear_restoring(dir * 3.0, fm, t, delta, ts);
        assert!((f.normalize() - dir).norm() < 1e-12);
    }
}
