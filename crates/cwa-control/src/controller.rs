//! One call per control cycle: state and stick in, command out.

use crate::chair::ChairLimits;
use crate::elastic::dead_band;
use crate::epc::{self, EpcGeometry};
use crate::error::ParamError;
use crate::params::{DesiredPoint, EpcParams, Law, Mode};
use crate::samson::{samson_turn_rate, SamsonOutput};
use crate::singularity::{singular_motion, SingularityGuard};
use crate::state::{Command, Pose2, Status, StepReport, StickInput};
use cwa_path::{cross, rot90, GuidePath, PathSample, PathTracker, Vec2};
use std::sync::Arc;

/// The CWA controller: Free, Constrained, Elastic and Auto Mode over one
/// guide path.
///
/// It keeps only what a cycle needs from the last: the tracked desired point
/// (note 9), the singular-region flag (hysteresis), the last commanded speed
/// (acceleration limit) and direction of travel. Time enters only as the
/// `dt_s` handed to [`Controller::step`].
#[derive(Debug, Clone)]
pub struct Controller {
    path: Arc<GuidePath>,
    params: EpcParams,
    limits: ChairLimits,
    mode: Mode,
    tracker: PathTracker,
    singular: SingularityGuard,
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
    /// point at the path point nearest `start` (global search).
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
        let tracker =
            if params.law == Law::Brent && params.desired_point == DesiredPoint::Integrated {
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
            limits,
            mode,
            tracker,
            singular: SingularityGuard::default(),
            v_mps: 0.0,
            direction: 1.0,
            s_d_prime: 1.0,
            along: 0.0,
            steps_since_reset: 0,
        })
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

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Switches mode (takes effect at the next cycle; speed is kept and
    /// ramps under the acceleration limit).
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    /// The tracked desired point's arc length, metres.
    pub fn s_d_m(&self) -> f64 {
        self.tracker.current().s_m
    }

    /// Moves the desired point to the path point nearest `pose` (a reset,
    /// section 4.3.3).
    pub fn reset_desired_point(&mut self, pose: Pose2) {
        if pose.is_finite() {
            self.tracker
                .reset(self.path.nearest_global(pose.position_in_world()));
        }
    }

    fn stop_report(&mut self, why: String) -> StepReport {
        self.v_mps = 0.0;
        let s = *self.tracker.current();
        StepReport {
            command: Command::STOP,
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
            status: Status::InvalidInput(why),
        }
    }

    fn ramp(&self, v_target: f64, dt_s: f64) -> f64 {
        let dv = self.limits.accel_max_mps2 * dt_s;
        self.v_mps + (v_target - self.v_mps).clamp(-dv, dv)
    }

    /// One control cycle of `dt_s` seconds (finite, > 0, ≤ 1 s).
    ///
    /// * Free Mode (3.3.1): `v = v_max · F_x/F_xmax`, `ω = ω_max · F_y'/(F_ymax − c_y)`
    ///   with `F_y'` after the dead band; both saturated.
    /// * Elastic Mode: [`epc::evaluate`] with `β`; Constrained Mode (3.3.2):
    ///   the same with `β = 0`; Auto Mode (3.2.3): the same with `β = 0` and
    ///   `v` the configured `auto_speed_mps` forward along the path.
    ///   `ω = κ |v|` (travel curvature times speed, note 7).
    /// * Singular region (3.6.5): the four cases of Fig. 3.22, see
    ///   [`crate::singularity::singular_motion`]: a turn towards the path's
    ///   forward tangent (≤ `ω_max`), on the spot for a forward push,
    ///   backing for a backward one. Outside it the exit guard
    ///   ([`EpcParams::singular_guard`]) keeps the law from steering back in.
    /// * Speed ramps at most `accel_max · dt` per cycle; in the guided modes
    ///   it is also capped by `√(2 a · remaining)` so the chair stops at the
    ///   path's end; `|ω| ≤ ω_max` always (saturation is reported).
    ///
    /// A non-finite pose, stick or `dt_s` gives the stop command and
    /// [`Status::InvalidInput`]; the command is finite for every input.
    pub fn step(&mut self, pose: Pose2, stick: StickInput, dt_s: f64) -> StepReport {
        if !pose.is_finite() {
            return self.stop_report(format!("pose is not finite: {pose:?}"));
        }
        if !(stick.fx.is_finite() && stick.fy.is_finite()) {
            return self.stop_report(format!(
                "stick reading is not finite: fx = {}, fy = {}",
                stick.fx, stick.fy
            ));
        }
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= 1.0) {
            return self.stop_report(format!("dt_s must be in (0, 1] s, got {dt_s}"));
        }
        let p = self.params;
        let lim = self.limits;
        let fx = stick.fx.clamp(-p.fx_max, p.fx_max);
        let fy = dead_band(stick.fy.clamp(-p.fy_max, p.fy_max), p.deadband);

        let position = pose.position_in_world();
        let heading = pose.heading_in_world();
        let reset = self.maybe_reset(position);
        let desired = if self.integrated() {
            *self.tracker.current()
        } else {
            let window_m = 0.5 + 2.0 * self.v_mps.abs() * dt_s;
            self.tracker.track(&self.path, position, 0.0, window_m)
        };
        let t = desired.tangent_in_world;
        let delta_heading = wrap_angle(cross(t, heading).atan2(t.dot(&heading)));
        let lateral = desired.lateral_offset_m(position);

        let mut report = StepReport {
            command: Command::STOP,
            mode: self.mode,
            s_d_m: desired.s_m,
            desired_position_in_world: desired.position_in_world,
            lateral_error_m: lateral,
            delta_theta_rad: delta_heading,
            lambda: 0.0,
            curvature_per_m: 0.0,
            singular: false,
            singular_case: None,
            saturated: false,
            limited: false,
            fy_effective: fy,
            reset,
            status: Status::Ok,
        };

        if self.mode == Mode::Free {
            let v = self.ramp(lim.v_max_mps * fx / p.fx_max, dt_s);
            let omega = lim.omega_max_radps * fy / (p.fy_max - p.deadband);
            self.v_mps = v;
            report.command = Command {
                v_mps: v,
                omega_radps: omega,
            };
            return self.finish(report);
        }

        // Guided modes.
        let (v_target, beta, fy_used) = match self.mode {
            Mode::Auto => (
                p.auto_speed_mps.min(lim.v_max_mps) * heading.dot(&t).signum(),
                0.0,
                0.0,
            ),
            Mode::Constrained => (lim.v_max_mps * fx / p.fx_max, 0.0, 0.0),
            _ => (lim.v_max_mps * fx / p.fx_max, p.beta, fy),
        };
        // The singular region (3.6.5) belongs to the new EPC and its
        // nonlinear form; Brent's original and Samson's law run without it.
        let handles_singularity = matches!(p.law, Law::Epc | Law::Nonlinear);
        let inside = handles_singularity
            && self.singular.update(
                delta_heading,
                p.singular_deg.to_radians(),
                p.singular_hysteresis_deg.to_radians(),
            );
        if inside {
            // Fig. 3.22: turn towards the path's forward tangent; back while
            // turning when the push is backward (cases ② and ④).
            report.singular = true;
            self.along = 0.0;
            let push_left = if p.fy_max > p.deadband {
                fy_used / (p.fy_max - p.deadband)
            } else {
                0.0
            };
            let m = singular_motion(
                delta_heading,
                (v_target / lim.v_max_mps).clamp(-1.0, 1.0),
                push_left,
                p.singular_turn_radps,
                lim.omega_max_radps,
                lim.v_max_mps,
            );
            report.singular_case = m.case;
            let v = if m.v_target_mps < 0.0 {
                self.ramp(m.v_target_mps, dt_s)
            } else {
                0.0
            };
            self.v_mps = v;
            if v != 0.0 {
                self.direction = v.signum();
            }
            report.command = Command {
                v_mps: v,
                omega_radps: m.omega_radps,
            };
            return self.finish(report);
        }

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
        let v_cap = (2.0 * lim.accel_max_mps2 * remaining.max(0.0)).sqrt();
        if v.abs() > v_cap {
            v = v.signum() * v_cap;
        }
        if remaining <= 1e-3 && v_target != 0.0 {
            report.status = Status::EndOfPath;
        }
        let ds = v.abs() * dt_s;

        let curvature = if p.law == Law::Samson {
            match samson_turn_rate(
                v,
                lateral,
                delta_heading,
                desired.curvature_per_m,
                desired.dcurvature_per_m2,
                p.p,
                p.d,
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
                    report.singular = true;
                    v = 0.0;
                    0.0
                }
            }
        } else {
            // The integrated desired point keeps its own s_d'; it is set from
            // the geometry whenever the direction along the path changes.
            let integrated = self.integrated();
            if integrated && sigma * direction != self.along {
                self.s_d_prime = s_d_prime_from_geometry(position, travel, &desired, sigma);
            }
            self.along = sigma * direction;
            let g = EpcGeometry {
                position_in_world: position,
                travel_tangent_in_world: travel,
                chair_left_in_world: rot90(heading),
                desired_position_in_world: desired.position_in_world,
                desired_tangent_in_world: t * sigma,
                desired_curvature_per_m: desired.curvature_per_m * sigma,
                s_d_prime: integrated.then_some(self.s_d_prime),
            };
            let out = epc::evaluate(&p, &g, fy_used, beta);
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

    fn integrated(&self) -> bool {
        self.params.desired_point == DesiredPoint::Integrated
            && matches!(self.params.law, Law::Epc | Law::Brent | Law::Nonlinear)
    }

    /// Section 4.3.3: reset the integrated desired point to the nearest path
    /// point when the normal angle α between `l` and `T_d` leaves
    /// `[θ, 180° − θ]` (only while `‖l‖ ≥ ts`, below which α is noise), or
    /// every N samples. Returns whether it reset.
    fn maybe_reset(&mut self, position: Vec2) -> bool {
        if !self.integrated() {
            return false;
        }
        self.steps_since_reset += 1;
        let d = *self.tracker.current();
        let l = position - d.position_in_world;
        let angle_fires = self.params.reset_angle_deg.is_some_and(|th| {
            let n = l.norm();
            n >= self.params.ts_m && {
                let alpha = (l.dot(&d.tangent_in_world) / n)
                    .clamp(-1.0, 1.0)
                    .acos()
                    .to_degrees();
                alpha < th || alpha > 180.0 - th
            }
        });
        let count_fires = self
            .params
            .reset_every_n
            .is_some_and(|n| self.steps_since_reset >= n as u64);
        if angle_fires || count_fires {
            self.tracker.reset(self.path.nearest_global(position));
            self.steps_since_reset = 0;
            self.along = 0.0; // s_d' is set from the geometry at the next use
            true
        } else {
            false
        }
    }

    /// The last guard: a non-finite command never leaves the controller.
    fn finish(&mut self, report: StepReport) -> StepReport {
        let c = report.command;
        if c.v_mps.is_finite() && c.omega_radps.is_finite() && report.lambda.is_finite() {
            report
        } else {
            self.stop_report(format!("internal: non-finite command {c:?} (stopped)"))
        }
    }
}
