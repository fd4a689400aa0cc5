//! The cycle: controller step, obstacle force, security region, feedback
//! force.

use crate::error::RuntimeError;
use crate::report::CycleReport;
use cwa_control::{ChairGeometry, Controller, EpcParams, Mode, Pose2, StickInput};
use cwa_world::feedback::{feedback_force, path_error_force_in_chair, F_MAX};
use cwa_world::{
    in_danger, nearest_echo, obstacle_force_in_chair, Echo, ForceCurveParams, RingParams,
};

/// What one cycle takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleInput<'a> {
    /// The chair's pose (odometry), world frame.
    pub pose: Pose2,
    /// The stick in the controller's units (see
    /// [`cwa_world::feedback::stick_from_device`]).
    pub stick: StickInput,
    /// The cycle's length, s, in (0, 1].
    pub dt_s: f64,
    /// The ring's latest readings, one per sensor (`None`: no sonar).
    pub echoes: Option<&'a [Echo]>,
}

/// The one control cycle (see the crate docs). Holds the controller and
/// the parameters of the forces; allocates nothing per step.
#[derive(Debug, Clone)]
pub struct Cycle {
    controller: Controller,
    ring: RingParams,
    obstacle_force: ForceCurveParams,
}

impl Cycle {
    /// Makes a cycle round `controller`, for a ring laid out by `ring` and
    /// the obstacle-force curve `obstacle_force` (both validated).
    pub fn new(
        controller: Controller,
        ring: RingParams,
        obstacle_force: ForceCurveParams,
    ) -> Result<Self, RuntimeError> {
        ring.validate()?;
        obstacle_force.validate()?;
        Ok(Self {
            controller,
            ring,
            obstacle_force,
        })
    }

    /// One cycle:
    /// 1. [`Controller::step`]: the command and wheel speeds;
    /// 2. the nearest echo from the VCP ([`nearest_echo`]), the obstacle
    ///    force on its curve (section 5.4.1) and the danger state (`d < r_s`,
    ///    Fig. 5.10);
    /// 3. the path-error force `F_pe = −p·l` in the chair frame and
    ///    `F_FB = F_pe + F_ob`, saturated at `F_max = 2.5` (thesis note 13).
    ///
    /// Every number in the report is finite.
    pub fn step(&mut self, input: &CycleInput<'_>) -> CycleReport {
        let step = self.controller.step(input.pose, input.stick, input.dt_s);
        let nearest = input.echoes.and_then(|e| nearest_echo(e, &self.ring));
        let f_ob = obstacle_force_in_chair(nearest, &self.obstacle_force);
        let danger = in_danger(nearest.map(|n| n.0), self.obstacle_force.r_s_m);
        let (l, heading) = if input.pose.is_finite() {
            (
                input.pose.position_in_world() - step.desired_position_in_world,
                input.pose.heading_rad,
            )
        } else {
            (cwa_path::Vec2::zeros(), 0.0)
        };
        let f_pe = path_error_force_in_chair(l, heading, self.controller.params().gains.p);
        let f_fb = feedback_force(f_pe, f_ob, F_MAX);
        let finite2 = |v: cwa_path::Vec2| {
            if v.x.is_finite() && v.y.is_finite() {
                [v.x, v.y]
            } else {
                [0.0, 0.0]
            }
        };
        CycleReport {
            step,
            nearest_echo_m: nearest.map(|n| n.0),
            danger,
            f_ob_in_chair: finite2(f_ob),
            f_pe_in_chair: finite2(f_pe),
            f_fb_in_chair: finite2(f_fb),
        }
    }

    /// Supervisor: start again from `pose` on `path` (or the same path):
    /// a new controller with the same parameters, limits, geometry and
    /// mode (the old one stays on error). Only between two cycles, with
    /// the chair at rest (the live loop checks).
    pub fn restart(
        &mut self,
        path: Option<std::sync::Arc<cwa_path::GuidePath>>,
        pose: cwa_control::Pose2,
    ) -> Result<(), RuntimeError> {
        self.controller = self.controller.restarted(path, pose)?;
        Ok(())
    }

    /// The controller (read only).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The chair's geometry.
    pub fn geometry(&self) -> &ChairGeometry {
        self.controller.geometry()
    }

    /// Supervisor: the mode from the next cycle on.
    pub fn set_mode(&mut self, mode: Mode) {
        self.controller.set_mode(mode);
    }

    /// Supervisor: new controller parameters from the next cycle on
    /// (validated; the old ones stay on error).
    pub fn set_params(&mut self, params: EpcParams) -> Result<(), RuntimeError> {
        Ok(self.controller.set_params(params)?)
    }

    /// Supervisor: a speed limit in `[0, v_max]` m/s from the next cycle on.
    pub fn set_speed_limit(&mut self, limit_mps: f64) -> Result<(), RuntimeError> {
        Ok(self.controller.set_speed_limit(limit_mps)?)
    }

    /// Supervisor: a soft stop (the chair slows at the deceleration limit
    /// and is held at rest) or its release.
    pub fn set_soft_stop(&mut self, stop: bool) {
        self.controller.set_soft_stop(stop);
    }

    /// Supervisor: move the desired point to the nearest path point (a
    /// whole-path search, on request).
    pub fn reset_desired_point(&mut self, pose: Pose2) {
        self.controller.reset_desired_point(pose);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cwa_control::preset;
    use std::sync::Arc;

    fn cycle(name: &str) -> Cycle {
        let pre = preset(name).unwrap();
        let path = Arc::new(cwa_path::builder::straight(50.0).unwrap());
        let c = Controller::new(
            path,
            pre.epc,
            pre.limits,
            Mode::Elastic,
            Pose2::new(0.0, 0.5, 0.0),
        )
        .unwrap();
        Cycle::new(c, RingParams::default(), ForceCurveParams::default()).unwrap()
    }

    #[test]
    fn the_feedback_force_pulls_back_to_the_path_and_pushes_from_obstacles() {
        let mut c = cycle("chair");
        let r = c.step(&CycleInput {
            pose: Pose2::new(0.0, 0.5, 0.0),
            stick: StickInput::new(5.0, 0.0),
            dt_s: 0.01,
            echoes: None,
        });
        // 0.5 m left of the path: F_pe = −p·l points to the chair's right.
        let p = c.controller().params().gains.p;
        assert!(
            (r.f_pe_in_chair[1] + p * 0.5).abs() < 1e-9,
            "{:?}",
            r.f_pe_in_chair
        );
        assert!(!r.danger && r.nearest_echo_m.is_none());
        // An echo dead ahead, 0.5 m from its sensor: inside r_s, pushing back.
        let mut echoes = vec![Echo::NoEcho; 24];
        echoes[0] = Echo::Range(0.5);
        let r = c.step(&CycleInput {
            pose: Pose2::new(0.0, 0.0, 0.0),
            stick: StickInput::new(5.0, 0.0),
            dt_s: 0.01,
            echoes: Some(&echoes),
        });
        assert!(r.danger);
        assert!(
            (r.nearest_echo_m.unwrap() - 0.85).abs() < 1e-12,
            "mount radius added"
        );
        assert!(r.f_ob_in_chair[0] < 0.0 && r.f_ob_in_chair[1].abs() < 1e-12);
        let n = (r.f_fb_in_chair[0].powi(2) + r.f_fb_in_chair[1].powi(2)).sqrt();
        assert!(n <= F_MAX + 1e-12);
    }

    #[test]
    fn reports_serialise_for_the_link_and_recording() {
        let mut c = cycle("thesis-ch3");
        let r = c.step(&CycleInput {
            pose: Pose2::new(0.0, 0.5, 0.0),
            stick: StickInput::new(5.0, 1.0),
            dt_s: 0.01,
            echoes: None,
        });
        let text = serde_json::to_string(&r).unwrap();
        let back: CycleReport = serde_json::from_str(&text).unwrap();
        assert_eq!(back, r);
        assert!(text.contains("\"status\":\"ok\""), "{text}");
    }

    #[test]
    fn supervisor_hooks_act_between_cycles() {
        let mut c = cycle("chair");
        let input = CycleInput {
            pose: Pose2::new(0.0, 0.0, 0.0),
            stick: StickInput::new(10.0, 0.0),
            dt_s: 0.01,
            echoes: None,
        };
        for _ in 0..400 {
            c.step(&input);
        }
        assert!((c.controller().speed_mps() - 1.0).abs() < 1e-9);
        c.set_speed_limit(0.4).unwrap();
        assert!(c.set_speed_limit(f64::NAN).is_err() && c.set_speed_limit(2.0).is_err());
        let mut last = c.controller().speed_mps();
        for _ in 0..400 {
            let v = c.step(&input).step.command.v_mps;
            assert!(
                last - v <= 0.5 * 0.01 + 1e-12,
                "ramps down at the deceleration limit"
            );
            last = v;
        }
        assert!((last - 0.4).abs() < 1e-9);
        c.set_soft_stop(true);
        for _ in 0..200 {
            c.step(&input);
        }
        assert_eq!(c.controller().speed_mps(), 0.0, "held at rest");
        c.set_soft_stop(false);
        c.set_mode(Mode::Free);
        let r = c.step(&input);
        assert_eq!(r.step.mode, Mode::Free);
        let mut p = *c.controller().params();
        p.gains.p = -1.0;
        assert!(c.set_params(p).is_err(), "bad parameters refused");
    }
}
