//! The virtual driver's policy: **one function of what the driver
//! perceives and of its own parameters** ([`policy`]); the condition is not
//! among its arguments (it only shapes the [`Percept`], see
//! [`crate::driver::percept`]).
//!
//! Every decision (each percept, [`crate::driver::percept::PERCEPTION_PERIOD_S`]
//! apart, acted on `reaction_time_s` after it was perceived) is a closed
//! loop on perceived quantities, so wobble and overshoot come from the
//! delay and the gains:
//!
//! - **trust** in its own position: `u = 1 / (1 + σ_pos/uncertainty_scale_m)`
//!   for the SD `σ_pos` of its position estimate;
//! - **speed**: `f_x = u · preferred · f_x,max` (slower when unsure where
//!   it is), times `max(0.3, 1 − caution·|α|)`
//!   for the angle `α` to its look-ahead point and `clamp(c/0.3 m, 0.4, 1)`
//!   for the clearance `c` it perceives; that is the wanted speed
//!   `v* = f_x/f_x,max · v_max`, and a speed loop adds the push
//!   `∫ 20 N/m · (v* − v) dt` (within `[0, f_x,max]`) while the felt speed `v`
//!   falls short (against a force on the stick, say);
//! - **steering** towards the route (every intent): pure pursuit at
//!   `lookahead_m`, `ω = 2 v sin α / L` as a sideways stick
//!   `ω (f_y,max − dead band)/ω_max`, plus the lateral correction
//!   `K (e* − ê) − K T_d ė` (`K = lateral_gain_per_m`,
//!   `T_d = lateral_damping_s`) towards the wanted offset `e*` (0 but round
//!   an obstacle), `ê` and `ė` from the perceived pose, the look-ahead
//!   point shifted by `e*`; both scaled by the trust `u`;
//! - **round an obstacle** (pass-obstacle): where the subject places it
//!   (the seen and the remembered places fused, [`Cue::fuse`]), from
//!   `avoid_lead_m` before it until it is behind the chair, the wanted
//!   offset `e* = e_o ∓ (r_o + w/2 + clearance_aim_m + caution_sd·σ_e)` on
//!   the side away from it, pushed with the subject's calibration of the
//!   spring, `calibration · P e*/β + sign(e*) · dead band` (eq. 3.24
//!   inverted; `e*` never crosses the path: 0 when the obstacle is already
//!   clear), besides the correction;
//! - **the force it does not expect** (every intent): the subject keeps a
//!   model `F̂_y = ĝ ê` of the sideways force that comes with its own
//!   offset (recursive least squares with forgetting 0.98 per percept,
//!   from nothing at the start), and pushes `ff_reaction · (F_y − ĝ ê)`
//!   near the obstacle. Without force on the stick the model and the
//!   reaction stay 0 — not because of a rule, because nothing is felt;
//! - **stop short of a wall** (stop-at-line): the gap to the wall from
//!   three cues fused, seen (vision), remembered (the told gap less the
//!   reckoned distance, SD `√(memory² + (odometry·travelled)²)`) and felt
//!   (the distance at which the force–distance curve, section 5.4.1, gives
//!   the felt force, SD `force_weber · F / |dF/dd|`); it slows by
//!   `clamp(ĝ/1.5 m, 0.3, 1)` and lets go for good once
//!   `ĝ − b − caution_sd·σ̂ ≤ stop_gap_m`, with the braking estimate
//!   `b = braking_scale · (v²/(2 a_max) + v·reaction_time_s)`.

use crate::driver::percept::{Cue, ObstacleCue, Percept};
use crate::driver::population::SubjectParams;
use crate::run::protocol::Intent;
use cwa_control::{wrap_angle, ChairLimits, EpcParams};
use cwa_path::{GuidePath, PathSample};
use cwa_world::{Footprint, ForceCurveParams};
use std::sync::Arc;

/// Below this clearance, m, the driver slows: its speed is scaled by
/// `clamp(clearance / CAUTION_CLEARANCE_M, 0.25, 1)`.
pub const CAUTION_CLEARANCE_M: f64 = 0.3;

/// The least fraction of its speed a driver keeps for a small clearance.
pub const CAUTION_FLOOR: f64 = 0.4;

/// Gain of the driver's speed loop, stick units (N) per m of speed
/// deficit: the forward push grows by this times `(v* − v)·Δt` (an
/// integral, between 0 and full stick).
pub const SPEED_INTEGRAL_N_PER_M: f64 = 20.0;

/// Forgetting factor of the subject's model of the spring force, per
/// percept.
pub const SPRING_FORGETTING: f64 = 0.98;

/// What the subject knows before the trial: the route, the task, the
/// chair, the obstacle as told, and its own models' errors for this trial.
#[derive(Debug, Clone)]
pub struct Knowledge {
    /// The guide path (the route).
    pub path: Arc<GuidePath>,
    /// The task.
    pub intent: Intent,
    /// The controller's parameters (stick scale, β, P).
    pub params: EpcParams,
    /// The chair's limits (braking, ω_max).
    pub limits: ChairLimits,
    /// The chair's footprint.
    pub footprint: Footprint,
    /// The force–distance curve as learnt in practice.
    pub force_curve: ForceCurveParams,
    /// The obstacle as told (SD `memory_sd_m`).
    pub obstacle_told: Option<ObstacleCue>,
    /// The gap from the front border to the obstacle at the start, as told.
    pub gap_told: Cue,
    /// The subject's braking estimate over the true one, this trial.
    pub braking_scale: f64,
    /// The subject's calibration of the spring, this trial.
    pub calibration_scale: f64,
}

/// What the policy remembers between decisions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyState {
    s_est_m: f64,
    last_e: Option<(f64, f64)>,
    e_rate_mps: f64,
    spring_ss: f64,
    spring_sf: f64,
    speed_push: f64,
    last_t_s: Option<f64>,
    stopped: bool,
}

impl PolicyState {
    /// Before the first decision, the chair at arc length `s0_m`.
    pub fn new(s0_m: f64) -> Self {
        Self {
            s_est_m: s0_m,
            last_e: None,
            e_rate_mps: 0.0,
            spring_ss: 0.0,
            spring_sf: 0.0,
            speed_push: 0.0,
            last_t_s: None,
            stopped: false,
        }
    }

    /// Whether the subject has let go for good (stop-at-line).
    pub fn stopped(&self) -> bool {
        self.stopped
    }
}

/// The gap, m, at which `curve` gives the felt force `f` (its inverse by
/// bisection on `[0, r_s]`, the curve being non-increasing), as a cue of SD
/// `weber · f / |dF/dd|`; no cue below 0.05 N (nothing felt) or where the
/// curve is flat (saturated).
fn gap_from_force(curve: &ForceCurveParams, f: f64, weber: f64) -> Cue {
    if !(f.is_finite() && f > 0.05) {
        return Cue::NONE;
    }
    let m = |d: f64| curve.magnitude(curve.curve, d);
    let (mut lo, mut hi) = (0.0, curve.r_s_m);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if m(mid) > f {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let d = 0.5 * (lo + hi);
    let h = 0.01;
    let slope = (m((d - h).max(0.0)) - m(d + h)) / (2.0 * h);
    if slope <= 1e-6 {
        return Cue::NONE;
    }
    Cue {
        value: d - curve.lw_m,
        sd: (weber * f / slope).max(0.01),
    }
}

/// The decided stick `[f_x, f_y]` (controller units, N, within full
/// stick; `[0, 0]` lets go) from the percept `p` of a subject with
/// parameters `s` who knows `k`, updating its memory `m` (see the module
/// docs for the rules). Finite for any input.
pub fn policy(k: &Knowledge, s: &SubjectParams, p: &Percept, m: &mut PolicyState) -> [f64; 2] {
    let stick = k.params.stick;
    let (full_x, full_y) = (stick.fx_max, stick.fy_max);
    if m.stopped {
        return [0.0, 0.0];
    }
    let pos = p.pose_est.position_in_world();
    let near = k.path.nearest_in_window(pos, m.s_est_m, 3.0);
    let e = near.lateral_offset_m(pos);
    m.track(near.s_m, e, p.t_s);
    let unexpected_y = m.learn_spring(e, p.force_in_hand[1]);
    let avoid = avoidance(k, s, p, near.s_m, unexpected_y);
    // Speed: the preferred one, slower when unsure, turning or close.
    let trust = 1.0 / (1.0 + p.pose_sd_m / s.uncertainty_scale_m);
    let (mut forward, steer) = pursuit(k, s, p, &near, avoid.e_aim, trust);
    if k.intent == Intent::StopAtLine {
        let Some(slow) = stopping(k, s, p) else {
            m.stopped = true;
            return [0.0, 0.0];
        };
        forward *= slow;
    }
    forward += m.push_on(k, p, forward);
    let correction =
        s.lateral_gain_per_m * ((avoid.e_aim - e) - s.lateral_damping_s * m.e_rate_mps);
    let side = trust * (steer + correction) + avoid.push + avoid.reaction;
    let clean = |v: f64, max: f64| {
        if v.is_finite() {
            v.clamp(-max, max)
        } else {
            0.0
        }
    };
    [clean(forward, full_x), clean(side, full_y)]
}

impl PolicyState {
    /// Remembers the arc length `s_m` of the nearest point and the
    /// perceived offset `e` at time `t_s`, and the offset's rate since the
    /// last decision.
    fn track(&mut self, s_m: f64, e: f64, t_s: f64) {
        self.s_est_m = s_m;
        if let Some((t0, e0)) = self.last_e {
            let dt = t_s - t0;
            if dt > 1e-9 {
                self.e_rate_mps = (e - e0) / dt;
            }
        }
        self.last_e = Some((t_s, e));
    }

    /// Learns the sideways force `fy` that comes with one's own offset `e`
    /// (recursive least squares, [`SPRING_FORGETTING`]) and returns the
    /// part of `fy` the model does not expect.
    fn learn_spring(&mut self, e: f64, fy: f64) -> f64 {
        self.spring_ss = SPRING_FORGETTING * self.spring_ss + e * e;
        self.spring_sf = SPRING_FORGETTING * self.spring_sf + e * fy;
        let g = if self.spring_ss > 1e-6 {
            self.spring_sf / self.spring_ss
        } else {
            0.0
        };
        fy - g * e
    }

    /// The speed loop: the push, N, added to the wanted `forward` while
    /// the felt speed is slower than wanted (an integral within full
    /// stick).
    fn push_on(&mut self, k: &Knowledge, p: &Percept, forward: f64) -> f64 {
        let full_x = k.params.stick.fx_max;
        let dt = self.last_t_s.map_or(0.0, |t0| (p.t_s - t0).clamp(0.0, 1.0));
        self.last_t_s = Some(p.t_s);
        let v_wanted = forward / full_x * k.limits.v_max_mps;
        self.speed_push = (self.speed_push
            + SPEED_INTEGRAL_N_PER_M * (v_wanted - p.speed_mps) * dt)
            .clamp(0.0, full_x);
        if !self.speed_push.is_finite() {
            self.speed_push = 0.0;
        }
        self.speed_push
    }
}

/// What the obstacle asks of the stick: the wanted offset, the push that
/// holds it against the spring and the reaction to the force not expected.
struct Avoidance {
    /// The wanted offset `e*`, m (0 but round an obstacle).
    e_aim: f64,
    /// The sideways push that holds `e*` (the spring's calibration).
    push: f64,
    /// The reaction to the unexpected sideways force.
    reaction: f64,
}

/// Round the obstacle the subject believes in (pass-obstacle), with the
/// chair at arc length `s_m` and the sideways force `unexpected_y` not
/// expected; nothing without an obstacle or away from it.
fn avoidance(
    k: &Knowledge,
    s: &SubjectParams,
    p: &Percept,
    s_m: f64,
    unexpected_y: f64,
) -> Avoidance {
    let stick = k.params.stick;
    let half_l = 0.5 * k.footprint.length_m;
    let mut out = Avoidance {
        e_aim: 0.0,
        push: 0.0,
        reaction: 0.0,
    };
    let Some(o) = believed_obstacle(k, p) else {
        return out;
    };
    let ahead = s_m >= o.s.value - s.avoid_lead_m;
    let passing = ahead && s_m <= o.s.value + o.r_m + half_l + 0.2;
    if ahead && s_m <= o.s.value + o.r_m + half_l + 1.0 {
        out.reaction = s.ff_reaction * unexpected_y;
    }
    if passing && k.intent == Intent::PassObstacle {
        let margin = o.r_m + 0.5 * k.footprint.width_m + s.clearance_aim_m + s.caution_sd * o.e.sd;
        out.e_aim = if o.e.value >= 0.0 {
            (o.e.value - margin).min(0.0)
        } else {
            (o.e.value + margin).max(0.0)
        };
        let beta = k.params.elastic.beta;
        if out.e_aim != 0.0 {
            out.push = if beta > 1e-9 {
                k.calibration_scale * k.params.gains.p * out.e_aim / beta
                    + out.e_aim.signum() * stick.deadband
            } else {
                out.e_aim.signum() * stick.fy_max
            };
        }
    }
    out
}

/// Pure pursuit of the look-ahead point (the route shifted by `e_aim`)
/// from the perceived pose near `near`: the wanted forward stick (the
/// preferred speed times the trust `trust`, slower turning or close) and
/// the sideways stick that steers there.
fn pursuit(
    k: &Knowledge,
    s: &SubjectParams,
    p: &Percept,
    near: &PathSample,
    e_aim: f64,
    trust: f64,
) -> (f64, f64) {
    let stick = k.params.stick;
    let pos = p.pose_est.position_in_world();
    let mut forward = s.preferred_speed * stick.fx_max * trust;
    let lookahead =
        (s.lookahead_m * (p.clearance_m / CAUTION_CLEARANCE_M).clamp(CAUTION_FLOOR, 1.0)).max(0.4);
    let look = k
        .path
        .position((near.s_m + lookahead).min(k.path.length_m()))
        + near.normal_in_world() * e_aim;
    let to = look - pos;
    let alpha = wrap_angle(to.y.atan2(to.x) - p.pose_est.heading_rad);
    let l = to.norm().max(0.3);
    forward *= (1.0 - s.caution_per_rad * alpha.abs()).max(0.3);
    forward *= (p.clearance_m / CAUTION_CLEARANCE_M).clamp(CAUTION_FLOOR, 1.0);
    let v_ref = p.speed_mps.max(0.2);
    let omega = 2.0 * v_ref * alpha.sin() / l;
    let steer = omega / k.limits.omega_max_radps.max(1e-6) * (stick.fy_max - stick.deadband);
    (forward, steer)
}

/// Stop-at-line: `None` once the subject lets go for good (the fused gap,
/// less the braking estimate and the caution, within `stop_gap_m`), else
/// the factor its forward stick is slowed by (1 with no gap perceived).
fn stopping(k: &Knowledge, s: &SubjectParams, p: &Percept) -> Option<f64> {
    let gap = stopping_gap(k, s, p);
    if !gap.value.is_finite() {
        return Some(1.0);
    }
    let a = k.limits.accel_max_mps2.max(1e-3);
    let v = p.speed_mps.abs();
    let braking = k.braking_scale * (v * v / (2.0 * a) + v * s.reaction_time_s);
    let sd = if gap.sd.is_finite() { gap.sd } else { 0.0 };
    if gap.value - braking - s.caution_sd * sd <= s.stop_gap_m {
        return None;
    }
    Some((gap.value / 1.5).clamp(0.3, 1.0))
}

/// The obstacle where the subject places it: the seen and the told places
/// fused.
fn believed_obstacle(k: &Knowledge, p: &Percept) -> Option<ObstacleCue> {
    match (p.obstacle_seen, k.obstacle_told) {
        (Some(a), Some(b)) => Some(ObstacleCue {
            s: Cue::fuse(&[a.s, b.s]),
            e: Cue::fuse(&[a.e, b.e]),
            r_m: a.r_m,
        }),
        (a, b) => a.or(b),
    }
}

/// The gap to the wall from the seen, remembered and felt cues, fused.
fn stopping_gap(k: &Knowledge, s: &SubjectParams, p: &Percept) -> Cue {
    let remembered = Cue {
        value: k.gap_told.value - p.odometer_m,
        sd: k.gap_told.sd.hypot(s.odometry_sd * p.odometer_m),
    };
    let f = p.force_in_hand[0].hypot(p.force_in_hand[1]);
    let felt = gap_from_force(&k.force_curve, f, s.force_weber);
    Cue::fuse(&[p.gap_seen, remembered, felt])
}

#[cfg(test)]
mod tests {
    use super::*;
    use cwa_world::ForceCurveParams;

    #[test]
    fn fusing_cues_weights_them_by_precision() {
        // 1 ± 0.1 and 2 ± 0.2: weights 100 and 25, mean (100 + 50)/125.
        let f = Cue::fuse(&[
            Cue {
                value: 1.0,
                sd: 0.1,
            },
            Cue {
                value: 2.0,
                sd: 0.2,
            },
            Cue::NONE,
        ]);
        assert!((f.value - 1.2).abs() < 1e-12, "{f:?}");
        assert!((f.sd - (1.0f64 / 125.0).sqrt()).abs() < 1e-12);
        assert_eq!(Cue::fuse(&[Cue::NONE]).sd, f64::INFINITY);
    }

    #[test]
    fn the_felt_force_is_read_back_as_the_distance_that_gives_it() {
        let c = ForceCurveParams::default();
        for d in [0.9, 1.1, 1.3] {
            let f = c.magnitude(c.curve, d);
            let cue = gap_from_force(&c, f, 0.1);
            assert!((cue.value - (d - c.lw_m)).abs() < 1e-6, "{d}: {cue:?}");
            // The SD: weber · F / |dF/dd| with a central difference here.
            let slope = (c.magnitude(c.curve, d - 1e-4) - c.magnitude(c.curve, d + 1e-4)) / 2e-4;
            assert!((cue.sd - 0.1 * f / slope).abs() < 0.05 * cue.sd, "{cue:?}");
        }
        assert_eq!(gap_from_force(&c, 0.0, 0.1).sd, f64::INFINITY);
        assert_eq!(gap_from_force(&c, f64::NAN, 0.1).sd, f64::INFINITY);
    }
}
