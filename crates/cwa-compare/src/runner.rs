//! Building and running the comparison scenarios.

use crate::report::Setting;
use cwa_control::{DesiredPoint, Law, Mode, Pose2};
use cwa_path::GuidePath;
use cwa_sim::input::{Interpolation, Keyframe};
use cwa_sim::{run, RunResult, Scenario, Trace};

/// The linear preset of a setting.
pub fn linear_preset(setting: Setting) -> &'static str {
    match setting {
        Setting::Thesis => "thesis-ch3",
        Setting::Chair => "chair",
    }
}

/// The nonlinear preset of a setting.
pub fn nonlinear_preset(setting: Setting) -> &'static str {
    match setting {
        Setting::Thesis => "thesis-nonlinear",
        Setting::Chair => "chair-nonlinear",
    }
}

/// One simulation run of a comparison.
pub struct Run<'a> {
    /// Path.
    pub path: &'a GuidePath,
    /// Start.
    pub start: Pose2,
    /// Preset name.
    pub preset: &'a str,
    /// Law override.
    pub law: Option<Law>,
    /// Desired-point override.
    pub desired_point: Option<DesiredPoint>,
    /// Reset angle override (`Some(None)` switches it off).
    pub reset_angle_deg: Option<Option<f64>>,
    /// Stick keyframes `(t_s, fx, fy)`.
    pub keys: Vec<(f64, f64, f64)>,
    /// Linear interpolation of the keys.
    pub linear: bool,
    /// Duration, s.
    pub duration_s: f64,
    /// Stop when the chair stops at a path end.
    pub stop_at_end: bool,
}

impl<'a> Run<'a> {
    /// A run with a constant stick and nothing overridden.
    pub fn new(
        path: &'a GuidePath,
        start: Pose2,
        preset: &'a str,
        fx: f64,
        fy: f64,
        duration_s: f64,
    ) -> Self {
        Self {
            path,
            start,
            preset,
            law: None,
            desired_point: None,
            reset_angle_deg: None,
            keys: vec![(0.0, fx, fy)],
            linear: false,
            duration_s,
            stop_at_end: true,
        }
    }

    /// Runs it.
    pub fn go(&self) -> RunResult {
        let mut sc = match Scenario::new(
            "comparison",
            self.path.clone(),
            self.start,
            self.preset,
            Mode::Elastic,
        ) {
            Ok(s) => s,
            Err(_) => {
                return RunResult {
                    trace: Trace::default(),
                    summary: cwa_sim::Summary::of("invalid", &Trace::default(), 0.01, 0.0),
                    sensors: None,
                }
            }
        };
        if let Some(l) = self.law {
            sc.params.law = l;
        }
        if let Some(d) = self.desired_point {
            sc.params.desired_point = d;
        }
        if let Some(r) = self.reset_angle_deg {
            sc.params.reset_angle_deg = r;
        }
        sc.sim.stop_at_end = self.stop_at_end;
        let frames = self
            .keys
            .iter()
            .map(|&(t_s, fx, fy)| Keyframe { t_s, fx, fy })
            .collect();
        let interp = if self.linear {
            Interpolation::Linear
        } else {
            Interpolation::Hold
        };
        run(&sc
            .with_keyframes(frames, interp)
            .with_duration(self.duration_s))
    }
}

/// The start pose on `path` at arc length `s`, `off` to the left, heading
/// `dtheta_rad` from the tangent.
pub fn pose_on(path: &GuidePath, s: f64, off: f64, dtheta_rad: f64) -> Pose2 {
    let p = path.sample(s);
    let q = p.position_in_world + p.normal_in_world() * off;
    Pose2::new(
        q.x,
        q.y,
        p.tangent_in_world.y.atan2(p.tangent_in_world.x) + dtheta_rad,
    )
}

/// Formats a number for the report.
pub fn f(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "—".into()
    }
}
