//! Building and running the comparison scenarios.

use crate::comparison::{Claim, Setting};
use crate::error::CompareError;
use cwa_control::{BiasForm, DesiredPoint, Law, Mode, Pose2, Preset};
use cwa_path::GuidePath;
use cwa_scenario::Scenario;
use cwa_sim::input::{Interpolation, Keyframe};
use cwa_sim::{run, RunResult};

pub use crate::comparison::RunAudit;

/// Reversals of the push in a keyframe list `(t_s, fx, fy)`: sign changes
/// of `fx` and of `fy` (a release to 0 in between still counts as one).
pub fn push_reversals(keys: &[(f64, f64, f64)]) -> u64 {
    let flips = |axis: &dyn Fn(&(f64, f64, f64)) -> f64| {
        let mut last = 0.0f64;
        let mut n = 0;
        for k in keys {
            let v = axis(k);
            if v != 0.0 {
                if last != 0.0 && v.signum() != last.signum() {
                    n += 1;
                }
                last = v;
            }
        }
        n
    };
    flips(&|k| k.1) + flips(&|k| k.2)
}

/// The claim every simulating comparison makes: with the
/// exit guard, no run enters the singular region more than once per start
/// or per push reversal. Lists the literal (guard off) runs beside it.
pub fn guard_claim(audit: &[RunAudit]) -> Claim {
    let guarded: Vec<&RunAudit> = audit.iter().filter(|a| a.guard).collect();
    let literal: Vec<&RunAudit> = audit.iter().filter(|a| !a.guard).collect();
    let worst = guarded
        .iter()
        .filter(|a| a.entries > a.allowed)
        .map(|a| format!("{}: {} entries, {} allowed", a.label, a.entries, a.allowed))
        .collect::<Vec<_>>();
    let max_entries = guarded.iter().map(|a| a.entries).max().unwrap_or(0);
    let lit_max = literal.iter().map(|a| a.entries).max();
    Claim {
        text: "With the exit guard no run enters the singular region more than once per start or push reversal".into(),
        holds: !guarded.is_empty() && worst.is_empty(),
        evidence: format!(
            "{} guarded runs, at most {max_entries} entries in one{}{}",
            guarded.len(),
            if worst.is_empty() { String::new() } else { format!("; over: {}", worst.join("; ")) },
            match lit_max {
                Some(m) => format!("; {} literal runs (guard off): up to {m} entries", literal.len()),
                None => String::new(),
            }
        ),
    }
}

/// Preset `name`, for comparison `comparison` (named in the error).
pub fn load_preset(comparison: &'static str, name: &str) -> Result<Preset, CompareError> {
    cwa_control::preset(name).map_err(|source| CompareError::Preset { comparison, source })
}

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
    /// Bias override, applied after the desired point's (which brings its
    /// own consistent bias).
    pub bias: Option<BiasForm>,
    /// Exit-guard override (`Some(false)`: the literal law).
    pub singular_guard: Option<bool>,
    /// Gains override `(p, d)`.
    pub gains: Option<(f64, f64)>,
    /// Plant disturbance `(σ per metre, seed)` (section 4.2).
    pub disturbance: Option<(f64, u64)>,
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
            bias: None,
            singular_guard: None,
            gains: None,
            disturbance: None,
            keys: vec![(0.0, fx, fy)],
            linear: false,
            duration_s,
            stop_at_end: true,
        }
    }

    /// Runs it, and records its singular-region entries in `audit` under
    /// `label`. A desired-point override brings the bias that is exact for
    /// it (thesis note 9).
    pub fn go(&self, label: &str, audit: &mut Vec<RunAudit>) -> Result<RunResult, CompareError> {
        let refused = |source| CompareError::Scenario {
            run: label.to_string(),
            source,
        };
        let sc = Scenario::new(
            "comparison",
            self.path.clone(),
            self.start,
            self.preset,
            Mode::Elastic,
        )
        .map_err(refused)?;
        let mut params = sc.params();
        if let Some(l) = self.law {
            params.law = l;
        }
        if let Some(d) = self.desired_point {
            params.desired_point.source = d;
            params.desired_point.bias = BiasForm::consistent_with(d);
        }
        if let Some(b) = self.bias {
            params.desired_point.bias = b;
        }
        if let Some(r) = self.reset_angle_deg {
            params.desired_point.reset_angle_rad = r.map(f64::to_radians);
        }
        if let Some(g) = self.singular_guard {
            params.singular.guard = g;
        }
        if let Some((p, d)) = self.gains {
            params.gains.p = p;
            params.gains.d = d;
        }
        let mut disturbance = sc.disturbance();
        if let Some((sigma, seed)) = self.disturbance {
            disturbance.curvature_sigma_per_m = sigma;
            disturbance.seed = seed;
        }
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
        let sc = sc
            .with_params(params)
            .and_then(|s| s.with_disturbance(disturbance))
            .and_then(|s| s.with_keyframes(frames, interp))
            .and_then(|s| s.with_duration(self.duration_s))
            .map_err(refused)?
            .with_stop_at_end(self.stop_at_end);
        let guard = params.singular.guard && matches!(params.law, Law::Epc | Law::Nonlinear);
        let result = run(&sc).map_err(|source| CompareError::Simulation {
            run: label.to_string(),
            source,
        })?;
        if result.trace.rows.is_empty() {
            return Err(CompareError::EmptyRun {
                run: label.to_string(),
            });
        }
        if matches!(self.law.unwrap_or(Law::Epc), Law::Epc | Law::Nonlinear) {
            audit.push(RunAudit {
                label: label.to_string(),
                guard,
                entries: result.summary.singular_entries,
                singular_steps: result.summary.singular_steps,
                allowed: 1 + push_reversals(&self.keys),
            });
        }
        Ok(result)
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
