//! One call per control cycle: state and stick in, command out.

use crate::chair::{ChairGeometry, ChairLimits};
use crate::elastic::dead_band;
use crate::epc::{self, EpcGeometry, EpcLaw};
use crate::error::ParamError;
use crate::held_push::HeldPush;
use crate::law::{DesiredPoint, Law};
use crate::mode::Mode;
use crate::params::EpcParams;
use crate::samson::{samson_turn_rate, SamsonOutput};
use crate::singularity::{singular_motion, SingularityGuard};
use crate::state::{Command, InvalidInput, Pose2, Status, StepReport, StickInput};
use cwa_path::{cross, rot90, GuidePath, PathSample, PathTracker, Vec2};
use std::sync::Arc;

/// The CWA controller: Free, Constrained, Elastic and Auto Mode over one
/// guide path.
///
/// It keeps only what a cycle needs from the last: the tracked desired point
/// (thesis note 9), the singular-region flag (hysteresis), the last commanded speed
/// (acceleration limit) and direction of travel. Time enters only as the
/// `dt_s` handed to [`Controller::step`].
#[derive(Debug, Clone)]
pub struct Controller {
    path: Arc<GuidePath>,
    params: EpcParams,
    /// The constants derived from `params`, once per change.
    law: EpcLaw,
    limits: ChairLimits,
    geometry: ChairGeometry,
    mode: Mode,
    /// Supervisor: a speed limit below `v_max` (m/s), set at run time.
    speed_limit_mps: f64,
    /// Supervisor: a soft stop in progress (target speed 0, ramped).
    stopping: bool,
    /// The speed at the start of the cycle (for the wheel limit's ramp).
    v_before: f64,
    /// The cycle's length (for the wheel limit's ramp).
    dt_s: f64,
    tracker: PathTracker,
    singular: SingularityGuard,
    /// A sideways push that chose a case of Fig. 3.22, held in the world
    /// (thesis note 22).
    held_push: Option<HeldPush>,
    v_mps: f64,
    direction: f64,
    /// Integrated desired point: `s_d'` in the travel frame.
    s_d_prime: f64,
    /// Direction along the path (`σ·direction`) at the last step; 0 = unset.
    along: f64,
    steps_since_reset: u64,
}

/// `s_d'` of the perpendicular projection, `cos Δθ / (1 − κ_d l_n)`, in the
/// travel frame (denominator kept ≥ 0.05).
fn s_d_prime_from_geometry(position: Vec2, travel: Vec2, desired: &PathSample, sigma: f64) -> f64 {
    let t_d = desired.tangent_in_world * sigma;
    let l_n = (position - desired.position_in_world).dot(&rot90(t_d));
    travel.dot(&t_d) / (1.0 - desired.curvature_per_m * sigma * l_n).max(0.05)
}

/// For Brent's original planner, `l(0) ⟂ T`: the point where the chair's
/// normal line meets the path, by Newton on `(C(s) − R)·T = 0` from the
/// nearest point (within 2 m of arc); the nearest point if that fails.
fn normal_line_point(path: &GuidePath, position: Vec2, heading: Vec2) -> PathSample {
    let mut p = path.nearest_global(position);
    let start = p;
    for _ in 0..20 {
        let f = (p.position_in_world - position).dot(&heading);
        let df = p.tangent_in_world.dot(&heading);
        if df.abs() < 1e-3 {
            return start;
        }
        let step = (-f / df).clamp(-0.5, 0.5);
        p = path.advance(&p, step);
        if step.abs() < 1e-10 {
            break;
        }
    }
    if (p.s_m - start.s_m).abs() <= 2.0
        && (p.position_in_world - position).dot(&heading).abs() < 1e-6
    {
        p
    } else {
        start
    }
}

/// The largest `|x|`, `|y|` of a pose the controller accepts, metres: a
/// pose beyond it (1000 km) is an odometry fault, and an emergency stop.
pub const MAX_POSE_M: f64 = 1e6;

/// Wraps an angle to `(−π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    let w = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + std::f64::consts::TAU
    } else {
        w
    }
}

impl Controller {
    /// Makes a controller; validates the parameters and starts the desired
    /// point at the path point nearest `start` (global search). The chair's
    /// geometry is the default one until [`Controller::with_geometry`].
    pub fn new(
        path: Arc<GuidePath>,
        params: EpcParams,
        limits: ChairLimits,
        mode: Mode,
        start: Pose2,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        limits.validate()?;
        if !start.is_finite() {
            return Err(ParamError::new("start", "pose must be finite"));
        }
        let tracker = if params.law == Law::Brent
            && params.desired_point.source == DesiredPoint::Integrated
        {
            PathTracker::new(normal_line_point(
                &path,
                start.position_in_world(),
                start.heading_in_world(),
            ))
        } else {
            PathTracker::at_nearest(&path, start.position_in_world())
        };
        Ok(Self {
            path,
            params,
            law: EpcLaw::new(params),
            limits,
            geometry: ChairGeometry::default(),
            mode,
            speed_limit_mps: limits.v_max_mps,
            stopping: false,
            v_before: 0.0,
            dt_s: 0.01,
            tracker,
            singular: SingularityGuard::default(),
            held_push: None,
            v_mps: 0.0,
            direction: 1.0,
            s_d_prime: 1.0,
            along: 0.0,
            steps_since_reset: 0,
        })
    }

    /// The same controller for a chair of `geometry` (wheel speeds, the
    /// per-wheel limit, the velocity ratio K); validated.
    pub fn with_geometry(mut self, geometry: ChairGeometry) -> Result<Self, ParamError> {
        geometry.validate()?;
        self.geometry = geometry;
        Ok(self)
    }

    /// A new controller like this one (parameters, limits, geometry,
    /// mode) on `path` (or this one's), starting from `start` as
    /// [`Controller::new`] does: the GUI's reset and path choice.
    pub fn restarted(
        &self,
        path: Option<Arc<GuidePath>>,
        start: Pose2,
    ) -> Result<Self, ParamError> {
        Controller::new(
            path.unwrap_or_else(|| self.path.clone()),
            self.params,
            self.limits,
            self.mode,
            start,
        )?
        .with_geometry(self.geometry)
    }

    /// The guide path.
    pub fn path(&self) -> &GuidePath {
        &self.path
    }

    /// The parameters.
    pub fn params(&self) -> &EpcParams {
        &self.params
    }

    /// The chair limits.
    pub fn limits(&self) -> &ChairLimits {
        &self.limits
    }

    /// The chair geometry.
    pub fn geometry(&self) -> &ChairGeometry {
        &self.geometry
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The speed commanded at the last cycle, m/s.
    pub fn speed_mps(&self) -> f64 {
        self.v_mps
    }

    /// Supervisor hook: switches mode between two cycles (speed is kept and
    /// ramps under the acceleration limit).
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    /// Supervisor hook: replaces the parameters between two cycles
    /// (validated; the old ones stay on error). The desired point, speed
    /// and singular-region state carry over.
    pub fn set_params(&mut self, params: EpcParams) -> Result<(), ParamError> {
        params.validate()?;
        self.params = params;
        self.law = EpcLaw::new(params);
        Ok(())
    }

    /// Supervisor hook: a speed limit below `v_max`, m/s, in `[0, v_max]`
    /// (a larger or non-finite value is an error). The speed ramps down to
    /// it at the deceleration limit.
    pub fn set_speed_limit(&mut self, limit_mps: f64) -> Result<(), ParamError> {
        if !(limit_mps.is_finite() && (0.0..=self.limits.v_max_mps).contains(&limit_mps)) {
            return Err(ParamError::new(
                "speed_limit_mps",
                format!(
                    "must be in [0, {}] m/s, got {limit_mps}",
                    self.limits.v_max_mps
                ),
            ));
        }
        self.speed_limit_mps = limit_mps;
        Ok(())
    }

    /// The speed limit in force, m/s.
    pub fn speed_limit_mps(&self) -> f64 {
        self.speed_limit_mps
    }

    /// Supervisor hook: a soft stop (`true`): the target speed is 0 and the
    /// chair slows at the deceleration limit, steering as usual, until it is
    /// released (`false`).
    pub fn set_soft_stop(&mut self, stop: bool) {
        self.stopping = stop;
    }

    /// Whether a soft stop is in force.
    pub fn soft_stop(&self) -> bool {
        self.stopping
    }

    /// The tracked desired point's arc length, metres.
    pub fn s_d_m(&self) -> f64 {
        self.tracker.current().s_m
    }

    /// Moves the desired point to the path point nearest `pose`, searching
    /// the whole path (an explicit request; automatic resets search a
    /// window, see `maybe_reset`).
    pub fn reset_desired_point(&mut self, pose: Pose2) {
        if pose.is_finite() {
            self.tracker
                .reset(self.path.nearest_global(pose.position_in_world()));
        }
    }

    fn blank_report(&self, status: Status) -> StepReport {
        let s = *self.tracker.current();
        StepReport {
            command: Command::STOP,
            wheels: self.geometry.wheel_speeds(0.0, 0.0),
            velocity_ratio: None,
            wheel_limited: false,
            mode: self.mode,
            s_d_m: s.s_m,
            desired_position_in_world: s.position_in_world,
            lateral_error_m: 0.0,
            delta_theta_rad: 0.0,
            lambda: 0.0,
            curvature_per_m: 0.0,
            singular: self.singular.inside(),
            singular_case: None,
            saturated: false,
            limited: false,
            fy_effective: 0.0,
            reset: false,
            status,
        }
    }

    /// An emergency stop: zero command at once, named in the status.
    fn emergency_stop(&mut self, why: InvalidInput) -> StepReport {
        self.v_mps = 0.0;
        self.blank_report(Status::EmergencyStop(why))
    }

    /// The speed after one cycle towards `v_target`, at most
    /// `accel_max · dt` away from the last.
    fn ramp(&self, v_target: f64, dt_s: f64) -> f64 {
        let dv = self.limits.accel_max_mps2 * dt_s;
        self.v_mps + (v_target - self.v_mps).clamp(-dv, dv)
    }

    /// One control cycle of `dt_s` seconds (finite, > 0, ≤ 1 s).
    ///
    /// Stages: the inputs checked, the stick's scale and dead band,
    /// the desired point (tracked or integrated, with the reset of 4.3.3),
    /// then one of Free Mode, the singular region, or the guided law, and
    /// the finish (turn-rate saturation, the per-wheel limit, the
    /// finiteness guard).
    ///
    /// * Free Mode (3.3.1): `v = v_max · F_x/F_xmax`, `ω = ω_max · F_y'/(F_ymax − c_y)`
    ///   with `F_y'` after the dead band; both saturated.
    /// * Elastic Mode: [`epc::evaluate`] with `β`; Constrained Mode (3.3.2):
    ///   the same with `β = 0`; Auto Mode (3.2.3): the same with `β = 0` and
    ///   `v` the configured `auto_speed_mps` forward along the path.
    ///   `ω = κ |v|` (travel curvature times speed, thesis note 7).
    /// * Singular region (3.6.5): the four cases of Fig. 3.22, see
    ///   [`crate::singularity::singular_motion`]: a turn towards the path's
    ///   forward tangent (≤ `ω_max`), on the spot for a forward push,
    ///   backing for a backward one; a chair that enters moving first slows
    ///   at the deceleration limit. Outside it the exit guard
    ///   ([`crate::SingularRegion::guard`]) keeps the law from steering back in.
    ///   A sideways push (`F_x = 0`) that chose the case is held in the world
    ///   while the stick holds it ([`HeldPush`], thesis note 22): in ② and ④
    ///   the turn and the backing go on past the region's edge until the
    ///   heading is `−F_i`; then the law runs with `F_i` in the chair's frame.
    /// * Speed ramps at most `accel_max · dt` per cycle, towards a target
    ///   capped by the supervisor's speed limit (0 during a soft stop); in
    ///   the guided modes it is also capped by `√(2 a · remaining)` so the
    ///   chair stops at the path's end; `|ω| ≤ ω_max` always (saturation is
    ///   reported); no wheel exceeds `wheel_max_mps`.
    ///
    /// A non-finite stick is read as neutral (a controlled stop,
    /// [`Status::InvalidStick`]); a non-finite pose, one beyond
    /// [`MAX_POSE_M`], or a bad `dt_s` gives an emergency stop
    /// ([`Status::EmergencyStop`]). The command is finite for
    /// every input, and only an emergency stop changes the speed faster
    /// than the acceleration limit.
    pub fn step(&mut self, pose: Pose2, stick: StickInput, dt_s: f64) -> StepReport {
        self.v_before = self.v_mps;
        let (stick, stick_ok) = match self.check_inputs(pose, stick, dt_s) {
            Ok(v) => v,
            Err(why) => return self.emergency_stop(why),
        };
        self.dt_s = dt_s;
        let p = self.params;
        let fx = stick.fx.clamp(-p.stick.fx_max, p.stick.fx_max);
        let fy = dead_band(
            stick.fy.clamp(-p.stick.fy_max, p.stick.fy_max),
            p.stick.deadband,
        );

        let position = pose.position_in_world();
        let heading = pose.heading_in_world();
        let reset = self.maybe_reset(position);
        let desired = self.desired_point(position, dt_s);
        let t = desired.tangent_in_world;
        let cos_heading = t.dot(&heading);
        let delta_heading = match cross(t, heading).atan2(cos_heading) {
            d if d == -std::f64::consts::PI => std::f64::consts::PI, // (−π, π]
            d => d,
        };

        let mut report = self.blank_report(if stick_ok {
            Status::Ok
        } else {
            Status::InvalidStick
        });
        report.s_d_m = desired.s_m;
        report.desired_position_in_world = desired.position_in_world;
        report.lateral_error_m = desired.lateral_offset_m(position);
        report.delta_theta_rad = delta_heading;
        report.fy_effective = fy;
        report.reset = reset;
        report.singular = false;

        if self.mode == Mode::Free {
            self.held_push = None;
            return self.free_mode(report, fx, fy, dt_s);
        }
        let (mut v_target, mut beta, mut fy_used) = self.guided_target(fx, fy, heading, t);
        self.held_push = self.held_push.filter(|h| h.holds(fx, fy_used));
        // The singular region (3.6.5) belongs to the new EPC and its
        // nonlinear form; Brent's original and Samson's law run without it.
        let handles_singularity = matches!(p.law, Law::Epc | Law::Nonlinear);
        if handles_singularity
            && self
                .singular
                .update_cos(cos_heading.abs(), self.law.cos_enter, self.law.cos_leave)
        {
            let r = self.singular_region(report, delta_heading, v_target, fy_used, dt_s);
            if fx == 0.0 && self.held_push.is_none() {
                self.held_push = r
                    .singular_case
                    .and_then(|c| HeldPush::latch(c, heading, fy_used));
            }
            return r;
        }
        if let Some(held) = self.held_push.filter(|_| handles_singularity) {
            let strength = (fy_used.abs() / (p.stick.fy_max - p.stick.deadband)).min(1.0);
            if !held.aligned {
                let rate = strength * p.singular.turn_radps.min(self.limits.omega_max_radps);
                match held.alignment_turn_radps(heading, rate, dt_s) {
                    Some(omega) => {
                        return self.turn_to_held_push(report, held, strength, omega, dt_s)
                    }
                    None => {
                        self.held_push = Some(HeldPush {
                            aligned: true,
                            ..held
                        })
                    }
                }
            }
            let (fwd, left) = held.in_chair_frame(strength, heading);
            (v_target, beta, fy_used) = self.guided_target(
                fwd * p.stick.fx_max,
                left * (p.stick.fy_max - p.stick.deadband),
                heading,
                t,
            );
        }
        self.guided(
            report, position, heading, desired, v_target, beta, fy_used, dt_s,
        )
    }

    /// Stage 1: a non-finite pose or a bad `dt_s` is refused (emergency
    /// stop); a non-finite stick is replaced by neutral (`false`).
    fn check_inputs(
        &self,
        pose: Pose2,
        stick: StickInput,
        dt_s: f64,
    ) -> Result<(StickInput, bool), InvalidInput> {
        if !pose.is_finite()
            || pose.x_m.abs() > MAX_POSE_M
            || pose.y_m.abs() > MAX_POSE_M
            || pose.heading_rad.abs() > 1e6
        {
            return Err(InvalidInput::Pose);
        }
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= 1.0) {
            return Err(InvalidInput::Dt);
        }
        if stick.fx.is_finite() && stick.fy.is_finite() {
            Ok((stick, true))
        } else {
            Ok((StickInput::default(), false))
        }
    }

    /// Stage 2: the desired point of this cycle: the integrated one as it
    /// stands, or the local projection tracked from the last.
    fn desired_point(&mut self, position: Vec2, dt_s: f64) -> PathSample {
        if self.integrated() {
            *self.tracker.current()
        } else {
            let window_m = 0.5 + 2.0 * self.v_mps.abs() * dt_s;
            self.tracker.track(&self.path, position, 0.0, window_m)
        }
    }

    /// The speed target with the supervisor's limit and soft stop applied.
    fn supervised(&self, v_target: f64) -> f64 {
        if self.stopping {
            0.0
        } else {
            v_target.clamp(-self.speed_limit_mps, self.speed_limit_mps)
        }
    }

    /// Free Mode (3.3.1).
    fn free_mode(&mut self, mut report: StepReport, fx: f64, fy: f64, dt_s: f64) -> StepReport {
        let (p, lim) = (self.params, self.limits);
        let v = self.ramp(self.supervised(lim.v_max_mps * fx / p.stick.fx_max), dt_s);
        let omega = lim.omega_max_radps * fy / (p.stick.fy_max - p.stick.deadband);
        self.v_mps = v;
        report.command = Command {
            v_mps: v,
            omega_radps: omega,
        };
        self.finish(report)
    }

    /// The guided modes' speed target, normal-force scale and sideways push.
    fn guided_target(&self, fx: f64, fy: f64, heading: Vec2, t: Vec2) -> (f64, f64, f64) {
        let (p, lim) = (self.params, self.limits);
        let (v, beta, fy_used) = match self.mode {
            Mode::Auto => (
                p.auto_speed_mps.min(lim.v_max_mps) * heading.dot(&t).signum(),
                0.0,
                0.0,
            ),
            Mode::Constrained => (lim.v_max_mps * fx / p.stick.fx_max, 0.0, 0.0),
            _ => (lim.v_max_mps * fx / p.stick.fx_max, p.elastic.beta, fy),
        };
        (self.supervised(v), beta, fy_used)
    }

    /// Inside the singular region: Fig. 3.22, turning towards the path's
    /// forward tangent; backing while turning when the push is backward
    /// (cases ② and ④). A chair that comes in moving forward first slows at
    /// the deceleration limit.
    fn singular_region(
        &mut self,
        mut report: StepReport,
        delta_heading: f64,
        v_target: f64,
        fy_used: f64,
        dt_s: f64,
    ) -> StepReport {
        let (p, lim) = (self.params, self.limits);
        report.singular = true;
        self.along = 0.0;
        let push_left = fy_used / (p.stick.fy_max - p.stick.deadband);
        let m = singular_motion(
            delta_heading,
            (v_target / lim.v_max_mps).clamp(-1.0, 1.0),
            push_left,
            p.singular.turn_radps,
            lim.omega_max_radps,
            lim.v_max_mps,
        );
        report.singular_case = m.case;
        let v = self.ramp(self.supervised(m.v_target_mps), dt_s);
        self.v_mps = v;
        if v != 0.0 {
            self.direction = v.signum();
        }
        report.command = Command {
            v_mps: v,
            omega_radps: m.omega_radps,
        };
        self.finish(report)
    }

    /// Out of the singular region in case ② or ④ chosen by a held sideways
    /// push (thesis note 22): the region's motion carried on until the
    /// heading is `−F_i`: turning at `omega_radps` (from
    /// [`HeldPush::alignment_turn_radps`]) while backing at
    /// `v = −m · v_max · |cos Δθ|`, as inside the region.
    fn turn_to_held_push(
        &mut self,
        mut report: StepReport,
        held: HeldPush,
        strength: f64,
        omega_radps: f64,
        dt_s: f64,
    ) -> StepReport {
        report.singular_case = Some(held.case);
        self.along = 0.0;
        let v_target = -strength * self.limits.v_max_mps * report.delta_theta_rad.cos().abs();
        let v = self.ramp(self.supervised(v_target), dt_s);
        self.v_mps = v;
        if v != 0.0 {
            self.direction = v.signum();
        }
        report.command = Command {
            v_mps: v,
            omega_radps,
        };
        self.finish(report)
    }

    /// The guided law: speed (ramped, capped at the path's end), then the
    /// curvature of the EPC, Brent's planner, the nonlinear EPC or Samson's
    /// law.
    #[allow(clippy::too_many_arguments)]
    fn guided(
        &mut self,
        mut report: StepReport,
        position: Vec2,
        heading: Vec2,
        desired: PathSample,
        v_target: f64,
        beta: f64,
        fy_used: f64,
        dt_s: f64,
    ) -> StepReport {
        let (p, lim) = (self.params, self.limits);
        let t = desired.tangent_in_world;
        let mut v = self.ramp(v_target, dt_s);
        let direction = if v != 0.0 {
            v.signum()
        } else if v_target != 0.0 {
            v_target.signum()
        } else {
            self.direction
        };
        self.direction = direction;
        let travel = heading * direction;
        let sigma = if travel.dot(&t) >= 0.0 { 1.0 } else { -1.0 };
        // Stop at the end of the path in the direction of travel.
        let remaining = if sigma > 0.0 {
            self.path.length_m() - desired.s_m
        } else {
            desired.s_m
        };
        // The cap may not drop faster than the deceleration limit (in
        // discrete time √(2a·remaining) can, by a hair, near the end).
        let v_cap = (2.0 * lim.accel_max_mps2 * remaining.max(0.0))
            .sqrt()
            .max(self.v_mps.abs() - lim.accel_max_mps2 * dt_s);
        if v.abs() > v_cap {
            v = v.signum() * v_cap;
        }
        if remaining <= 1e-3 && v_target != 0.0 {
            report.status = Status::EndOfPath;
        }
        let curvature = if p.law == Law::Samson {
            match samson_turn_rate(
                v,
                report.lateral_error_m,
                report.delta_theta_rad,
                desired.curvature_per_m,
                desired.dcurvature_per_m2,
                p.gains.p,
                p.gains.d,
                0.05,
            ) {
                SamsonOutput::TurnRate(w) => {
                    if v == 0.0 {
                        0.0
                    } else {
                        w / v.abs()
                    }
                }
                SamsonOutput::CentreOfCurvature => {
                    // The law is undefined here: stop, at the deceleration
                    // limit, without turning.
                    report.singular = true;
                    v = self.ramp(0.0, dt_s);
                    0.0
                }
            }
        } else {
            self.epc_curvature(
                &mut report,
                position,
                heading,
                travel,
                desired,
                sigma,
                v,
                beta,
                fy_used,
                dt_s,
            )
        };
        let mut omega = curvature * v.abs();
        if omega.abs() > lim.omega_max_radps {
            omega = omega.signum() * lim.omega_max_radps;
            report.saturated = true;
        }
        self.v_mps = v;
        report.curvature_per_m = curvature;
        report.command = Command {
            v_mps: v,
            omega_radps: omega,
        };
        self.finish(report)
    }

    /// The EPC (or Brent's planner, or the nonlinear EPC) for this cycle,
    /// with the integrated desired point advanced by `s_d'' = TᵀU`.
    #[allow(clippy::too_many_arguments)]
    fn epc_curvature(
        &mut self,
        report: &mut StepReport,
        position: Vec2,
        heading: Vec2,
        travel: Vec2,
        desired: PathSample,
        sigma: f64,
        v: f64,
        beta: f64,
        fy_used: f64,
        dt_s: f64,
    ) -> f64 {
        let t = desired.tangent_in_world;
        let ds = v.abs() * dt_s;
        // The integrated desired point keeps its own s_d'; it is set from
        // the geometry whenever the direction along the path changes.
        let integrated = self.integrated();
        if integrated && sigma * self.direction != self.along {
            self.s_d_prime = s_d_prime_from_geometry(position, travel, &desired, sigma);
        }
        self.along = sigma * self.direction;
        let g = EpcGeometry {
            position_in_world: position,
            travel_tangent_in_world: travel,
            chair_left_in_world: rot90(heading),
            desired_position_in_world: desired.position_in_world,
            desired_tangent_in_world: t * sigma,
            desired_curvature_per_m: desired.curvature_per_m * sigma,
            s_d_prime: integrated.then_some(self.s_d_prime),
        };
        let out = epc::evaluate_law(&self.law, &g, fy_used, beta);
        report.lambda = out.lambda;
        report.limited = out.limited || out.guarded;
        if integrated && ds > 0.0 {
            // Integrate s_d'' = TᵀU (eq. 3.13) over ds (Fig. 3.9).
            let advance = self.s_d_prime * ds + 0.5 * out.s_d_second_per_m * ds * ds;
            self.s_d_prime += out.s_d_second_per_m * ds;
            let next = self.path.advance(&desired, sigma * advance);
            self.tracker.reset(next);
        }
        out.curvature_per_m
    }

    fn integrated(&self) -> bool {
        self.params.desired_point.source == DesiredPoint::Integrated
            && matches!(self.params.law, Law::Epc | Law::Brent | Law::Nonlinear)
    }

    /// Section 4.3.3: reset the integrated desired point to the nearest path
    /// point when the normal angle α between `l` and `T_d` leaves
    /// `[θ, 180° − θ]` (only while `‖l‖ ≥ ts`, below which α is noise), or
    /// every N samples. Returns whether it reset.
    ///
    /// The search is [`GuidePath::nearest_in_window`] round the current
    /// desired point, `2‖l‖ + 2 m` either side, at most 20 m: bounded and
    /// allocation-free whatever the path's size.
    fn maybe_reset(&mut self, position: Vec2) -> bool {
        if !self.integrated() {
            return false;
        }
        self.steps_since_reset += 1;
        let d = *self.tracker.current();
        let l = position - d.position_in_world;
        let angle_fires = self.params.desired_point.reset_angle_rad.is_some_and(|th| {
            let n = l.norm();
            n >= self.params.nonlinear.ts_m && {
                let alpha = (l.dot(&d.tangent_in_world) / n).clamp(-1.0, 1.0).acos();
                alpha < th || alpha > std::f64::consts::PI - th
            }
        });
        let count_fires = self
            .params
            .desired_point
            .reset_every_n
            .is_some_and(|n| self.steps_since_reset >= n as u64);
        if angle_fires || count_fires {
            let window_m = (2.0 * l.norm() + 2.0).min(20.0);
            self.tracker
                .reset(self.path.nearest_in_window(position, d.s_m, window_m));
            self.steps_since_reset = 0;
            self.along = 0.0; // s_d' is set from the geometry at the next use
            true
        } else {
            false
        }
    }

    /// The last stage: wheel speeds and the per-wheel limit, the velocity
    /// ratio, and the guard that no non-finite command leaves the
    /// controller.
    ///
    /// The per-wheel limit scales `v` and `ω` down together (curvature
    /// kept), but never slows the chair faster than the deceleration limit:
    /// where that would, `v` slows at the limit and `|ω|` is cut instead,
    /// so that both wheels fit (`|v| + |ω| w/2 ≤ wheel_max`). Inlined: a
    /// call would copy the report once more.
    #[inline(always)]
    fn finish(&mut self, mut report: StepReport) -> StepReport {
        let c = report.command;
        if !(c.v_mps.is_finite() && c.omega_radps.is_finite() && report.lambda.is_finite()) {
            return self.emergency_stop(InvalidInput::NonFiniteCommand);
        }
        let mut wheels = self.geometry.wheel_speeds(c.v_mps, c.omega_radps);
        let fastest = wheels.left_mps.abs().max(wheels.right_mps.abs());
        let w_max = self.limits.wheel_max_mps;
        if fastest > w_max {
            let k = w_max / fastest;
            let slowest = (self.v_before.abs() - self.limits.accel_max_mps2 * self.dt_s).max(0.0);
            let speed = (c.v_mps.abs() * k)
                .max(slowest.min(c.v_mps.abs()))
                .min(w_max);
            let v = c.v_mps.signum() * speed;
            let half = 0.5 * self.geometry.track_width_m;
            let omega_cap = ((w_max - speed) / half).max(0.0);
            let omega = c.omega_radps.clamp(-omega_cap, omega_cap);
            report.command = Command {
                v_mps: v,
                omega_radps: omega,
            };
            self.v_mps = v;
            wheels = self.geometry.wheel_speeds(v, omega);
            report.wheel_limited = true;
        }
        report.wheels = wheels;
        report.velocity_ratio =
            (wheels.left_mps != 0.0).then(|| wheels.right_mps / wheels.left_mps);
        report
    }
}
