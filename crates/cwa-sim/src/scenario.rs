//! Scenario files (TOML): path, start, chair, controller, stick script, run.
//!
//! ```toml
//! name = "Follow the path from an off-path start"
//!
//! [path]                       # one of: control_points (metres) or file
//! control_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0], [12.0, 2.0]]
//!
//! [start]
//! x_m = 0.0
//! y_m = 0.8
//! heading_deg = 0.0
//!
//! [chair]                      # limits; defaults from the preset
//! v_max_mps = 1.0
//! omega_max_radps = 1.0
//!
//! [controller]
//! preset = "chair"             # chair | thesis-ch3 | thesis-h2
//! mode = "elastic"             # free | constrained | elastic | auto
//!
//! [input]                      # stick keyframes, each held until the next
//! keyframes = [
//!   { t_s = 0.0,  fx = 10.0, fy = 0.0 },
//!   { t_s = 10.0, fx = 10.0, fy = 5.0 },
//! ]
//!
//! [sim]
//! dt_s = 0.01
//! duration_s = 30.0
//! ```
//!
//! Unknown keys are errors. `[controller]` may override any preset value:
//! `p`, `d`, `beta`, `fx_max`, `fy_max`, `deadband`, `singular_deg`,
//! `singular_hysteresis_deg`, `singular_turn_radps`, `singular_guard`
//! (`false`: the literal law, which chatters on the singular region's
//! edge), `lambda_min`, `lambda_max`, `bias` (`"thesis"` | `"projection"`;
//! it follows `desired_point` unless set too, and a mismatched pair gets a
//! warning, see [`Scenario::warnings`]), `approach_limit_deg`,
//! `approach_gain_per_m`, `lateral_demand_max_per_m` (0 switches a limit
//! off), `auto_speed_mps`, `law` (`"epc"` | `"brent"` | `"nonlinear"` |
//! `"samson"`), the nonlinear EPC's `f_m`, `threshold`, `decay_per_m`,
//! `ts_m`, `desired_point` (`"projection"` | `"integrated"`),
//! `reset_angle_deg`, `reset_every_n` (0 = off). `[chair]` also takes `accel_max_mps2`,
//! `track_width_m`, `wheel_radius_m`, `ref_offset_m`. `[input]` takes
//! `interpolation = "hold" | "linear"`. `[sim]` takes `stop_at_end`
//! (default true: the run ends once the chair has stopped at the path's
//! end). An optional `[expect]` table states what the run must show; the
//! scenario tests check it.

use crate::error::SimError;
use crate::input::{Interpolation, Keyframe, StickScript};
use cwa_control::{
    preset, BiasForm, ChairGeometry, ChairLimits, DesiredPoint, EpcParams, Law, Mode, ParamError,
    Pose2,
};
use cwa_path::{GuidePath, PathFile, PathFormat};
use cwa_world::{
    Footprint, ForceCurveParams, LineSpec, ObstacleSpec, RingParams, World, WorldError,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `[path]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSection {
    /// Control points `[x_m, y_m]` of the cubic B-spline.
    pub control_points: Option<Vec<[f64; 2]>>,
    /// A path file (TOML or JSON), relative to the scenario file.
    pub file: Option<String>,
}

/// `[start]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSection {
    /// x, metres.
    pub x_m: f64,
    /// y, metres.
    pub y_m: f64,
    /// Heading, degrees counter-clockwise from +x.
    #[serde(default)]
    pub heading_deg: f64,
}

/// `[chair]`: overrides of the preset's limits and the geometry.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ChairSection {
    pub v_max_mps: Option<f64>,
    pub omega_max_radps: Option<f64>,
    pub accel_max_mps2: Option<f64>,
    pub track_width_m: Option<f64>,
    pub wheel_radius_m: Option<f64>,
    pub ref_offset_m: Option<f64>,
}

fn default_preset() -> String {
    "chair".into()
}

/// `[controller]`: preset, mode and overrides (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ControllerSection {
    #[serde(default = "default_preset")]
    pub preset: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<Mode>,
    pub p: Option<f64>,
    pub d: Option<f64>,
    pub beta: Option<f64>,
    pub fx_max: Option<f64>,
    pub fy_max: Option<f64>,
    pub deadband: Option<f64>,
    pub lambda_min: Option<f64>,
    pub lambda_max: Option<f64>,
    pub singular_deg: Option<f64>,
    pub singular_hysteresis_deg: Option<f64>,
    pub singular_turn_radps: Option<f64>,
    pub singular_guard: Option<bool>,
    pub bias: Option<BiasForm>,
    pub approach_limit_deg: Option<f64>,
    pub approach_gain_per_m: Option<f64>,
    pub lateral_demand_max_per_m: Option<f64>,
    pub auto_speed_mps: Option<f64>,
    pub law: Option<Law>,
    pub f_m: Option<f64>,
    pub threshold: Option<f64>,
    pub decay_per_m: Option<f64>,
    pub ts_m: Option<f64>,
    pub desired_point: Option<DesiredPoint>,
    pub reset_angle_deg: Option<f64>,
    pub reset_every_n: Option<u32>,
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            preset: default_preset(),
            mode: None,
            p: None,
            d: None,
            beta: None,
            fx_max: None,
            fy_max: None,
            deadband: None,
            lambda_min: None,
            lambda_max: None,
            singular_deg: None,
            singular_hysteresis_deg: None,
            singular_turn_radps: None,
            singular_guard: None,
            bias: None,
            approach_limit_deg: None,
            approach_gain_per_m: None,
            lateral_demand_max_per_m: None,
            auto_speed_mps: None,
            law: None,
            f_m: None,
            threshold: None,
            decay_per_m: None,
            ts_m: None,
            desired_point: None,
            reset_angle_deg: None,
            reset_every_n: None,
        }
    }
}

/// `[input]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputSection {
    /// Keyframes in strictly increasing time.
    #[serde(default)]
    pub keyframes: Vec<Keyframe>,
    /// `hold` (default) or `linear`.
    #[serde(default)]
    pub interpolation: Interpolation,
}

fn default_dt() -> f64 {
    0.01
}
fn default_duration() -> f64 {
    30.0
}
fn default_true() -> bool {
    true
}

/// `[sim]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// Fixed step, seconds, in (0, 0.1].
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// Simulated time, seconds, in (0, 3600].
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// End the run once the chair has stopped at the end of the path.
    #[serde(default = "default_true")]
    pub stop_at_end: bool,
    /// Also write every sensor's range to `sensors.csv`.
    #[serde(default)]
    pub sensors_csv: bool,
}

impl Default for SimSection {
    fn default() -> Self {
        Self {
            dt_s: default_dt(),
            duration_s: default_duration(),
            stop_at_end: true,
            sensors_csv: false,
        }
    }
}

/// `[world]`: obstacles and named lines (see [`cwa_world::ObstacleSpec`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSection {
    /// The obstacles.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Named lines.
    #[serde(default)]
    pub lines: Vec<LineSpec>,
    /// The line whose distance from the footprint's front border is traced
    /// (section 5.5.2).
    #[serde(default)]
    pub target_line: Option<String>,
}

/// `[disturbance]`: the equivalent disturbance `w` of section 4.2 (eq. 4.1,
/// `l'' = u + w`), entering the plant as extra curvature: the chair turns
/// at `ω_cmd + w·|v|`, with `w ~ N(0, σ²)` drawn afresh each step from a
/// seeded ChaCha8 generator (same seed, same run).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSection {
    /// Standard deviation σ of `w`, 1/m (0 = none).
    #[serde(default)]
    pub curvature_sigma_per_m: f64,
    /// Seed of the generator.
    #[serde(default)]
    pub seed: u64,
}

/// `[expect]`: what a run must show (checked by the scenario tests and by
/// `cwa sim --check`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct Expectations {
    pub reached_end: Option<bool>,
    pub final_abs_lateral_error_m_below: Option<f64>,
    pub max_abs_lateral_error_m_below: Option<f64>,
    pub max_abs_lateral_error_m_above: Option<f64>,
    pub singular_steps_at_least: Option<u64>,
    pub singular_steps_at_most: Option<u64>,
    pub singular_entries_at_most: Option<u64>,
    pub danger: Option<bool>,
    pub backward_distance_m_above: Option<f64>,
    pub final_lateral_error_m_between: Option<[f64; 2]>,
    pub collided: Option<bool>,
    pub min_clearance_m_above: Option<f64>,
    pub final_front_to_target_m_below: Option<f64>,
}

/// The whole scenario file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ScenarioFile {
    pub name: String,
    #[serde(default)]
    pub description: Option<String>,
    pub path: PathSection,
    pub start: StartSection,
    #[serde(default)]
    pub chair: ChairSection,
    #[serde(default)]
    pub controller: ControllerSection,
    #[serde(default)]
    pub input: InputSection,
    #[serde(default)]
    pub sim: SimSection,
    #[serde(default)]
    pub disturbance: DisturbanceSection,
    #[serde(default)]
    pub world: WorldSection,
    #[serde(default)]
    pub footprint: Footprint,
    #[serde(default)]
    pub sensors: RingParams,
    #[serde(default)]
    pub obstacle_force: ForceCurveParams,
    #[serde(default)]
    pub expect: Option<Expectations>,
}

/// A validated, ready-to-run scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Its name.
    pub name: String,
    /// The guide path.
    pub path: GuidePath,
    /// Start pose.
    pub start: Pose2,
    /// Chair limits (preset, then `[chair]`).
    pub limits: ChairLimits,
    /// Chair geometry.
    pub geometry: ChairGeometry,
    /// Controller parameters (preset, then `[controller]`).
    pub params: EpcParams,
    /// The preset's name.
    pub preset: String,
    /// Control mode.
    pub mode: Mode,
    /// The stick script.
    pub input: StickScript,
    /// Run settings.
    pub sim: SimSection,
    /// Plant disturbance.
    pub disturbance: DisturbanceSection,
    /// Obstacles and lines.
    pub world: World,
    /// The named target line, if any.
    pub target_line: Option<String>,
    /// The chair's footprint.
    pub footprint: Footprint,
    /// The ultrasonic ring.
    pub sensors: RingParams,
    /// The obstacle-force curve.
    pub obstacle_force: ForceCurveParams,
    /// Expectations, if any.
    pub expect: Option<Expectations>,
}

fn err(file: &str, key: impl Into<String>, message: impl Into<String>) -> SimError {
    SimError::Scenario {
        file: file.to_string(),
        key: key.into(),
        message: message.into(),
    }
}

fn world_err(file: &str, e: WorldError) -> SimError {
    match e {
        WorldError::Parameter { field, message } => err(file, field, message),
        WorldError::Obstacle { .. } => err(file, "world.obstacles", e.to_string()),
        WorldError::Device { .. } => err(file, "(device)", e.to_string()),
    }
}

fn from_param(file: &str, e: ParamError) -> SimError {
    err(file, e.field, e.message)
}

fn finite(file: &str, key: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(err(file, key, format!("must be a finite number, got {v}")))
    }
}

impl Scenario {
    /// Reads and validates a scenario file; a `[path] file` is resolved
    /// relative to it.
    pub fn load(file: &Path) -> Result<Self, SimError> {
        let name = file.display().to_string();
        let text = std::fs::read_to_string(file).map_err(|source| SimError::Io {
            path: name.clone(),
            source,
        })?;
        Self::parse(&text, &name, file.parent())
    }

    /// Parses and validates scenario text. `label` names it in errors;
    /// `base_dir` resolves `[path] file`.
    pub fn parse(text: &str, label: &str, base_dir: Option<&Path>) -> Result<Self, SimError> {
        let raw: ScenarioFile = parse_toml(text, label)?;
        Self::from_file(raw, label, base_dir)
    }

    /// Validates an already-parsed scenario.
    pub fn from_file(
        raw: ScenarioFile,
        label: &str,
        base_dir: Option<&Path>,
    ) -> Result<Self, SimError> {
        let f = label;
        // Path.
        let path = match (&raw.path.control_points, &raw.path.file) {
            (Some(_), Some(_)) => {
                return Err(err(
                    f,
                    "path",
                    "give either control_points or file, not both",
                ))
            }
            (None, None) => return Err(err(f, "path", "give control_points or file")),
            (Some(points), None) => GuidePath::from_xy(points)
                .map_err(|e| err(f, "path.control_points", e.to_string()))?,
            (None, Some(p)) => {
                let full: PathBuf = base_dir.map_or_else(|| PathBuf::from(p), |d| d.join(p));
                load_path_file(&full).map_err(|e| err(f, "path.file", e.to_string()))?
            }
        };
        // Start.
        finite(f, "start.x_m", raw.start.x_m)?;
        finite(f, "start.y_m", raw.start.y_m)?;
        finite(f, "start.heading_deg", raw.start.heading_deg)?;
        let start = Pose2::new(
            raw.start.x_m,
            raw.start.y_m,
            raw.start.heading_deg.to_radians(),
        );
        // Preset and overrides.
        let (pre, from_file) = if raw.controller.preset.ends_with(".toml") {
            let full: PathBuf = base_dir.map_or_else(
                || PathBuf::from(&raw.controller.preset),
                |d| d.join(&raw.controller.preset),
            );
            let (pre, overrides) =
                load_preset_file(&full).map_err(|e| err(f, "controller.preset", e.to_string()))?;
            (pre, Some(overrides))
        } else {
            (
                preset(&raw.controller.preset).map_err(|e| from_param(f, e))?,
                None,
            )
        };
        let mut limits = pre.limits;
        let c = &raw.chair;
        if let Some(v) = c.v_max_mps {
            limits.v_max_mps = v;
        }
        if let Some(v) = c.omega_max_radps {
            limits.omega_max_radps = v;
        }
        if let Some(v) = c.accel_max_mps2 {
            limits.accel_max_mps2 = v;
        }
        limits.validate().map_err(|e| from_param(f, e))?;
        let mut geometry = ChairGeometry::default();
        if let Some(v) = c.track_width_m {
            geometry.track_width_m = v;
        }
        if let Some(v) = c.wheel_radius_m {
            geometry.wheel_radius_m = v;
        }
        if let Some(v) = c.ref_offset_m {
            geometry.ref_offset_m = v;
        }
        geometry.validate().map_err(|e| from_param(f, e))?;
        let base = from_file
            .as_ref()
            .map_or(pre.epc, |o| apply_overrides(pre.epc, o));
        let params = apply_overrides(base, &raw.controller);
        params.validate().map_err(|e| from_param(f, e))?;
        // Input.
        let mut last_t = f64::NEG_INFINITY;
        for (i, k) in raw.input.keyframes.iter().enumerate() {
            let key = |name: &str| format!("input.keyframes[{i}].{name}");
            finite(f, &key("t_s"), k.t_s)?;
            finite(f, &key("fx"), k.fx)?;
            finite(f, &key("fy"), k.fy)?;
            if k.t_s < 0.0 {
                return Err(err(f, key("t_s"), format!("must be ≥ 0, got {}", k.t_s)));
            }
            if k.t_s <= last_t {
                return Err(err(
                    f,
                    key("t_s"),
                    format!("times must increase strictly; {} follows {last_t}", k.t_s),
                ));
            }
            last_t = k.t_s;
        }
        // Sim.
        let s = raw.sim;
        if !(s.dt_s.is_finite() && s.dt_s > 0.0 && s.dt_s <= 0.1) {
            return Err(err(
                f,
                "sim.dt_s",
                format!("must be in (0, 0.1] s, got {}", s.dt_s),
            ));
        }
        if !(s.duration_s.is_finite() && s.duration_s > 0.0 && s.duration_s <= 3600.0) {
            return Err(err(
                f,
                "sim.duration_s",
                format!("must be in (0, 3600] s, got {}", s.duration_s),
            ));
        }
        // World.
        let world =
            World::new(&raw.world.obstacles, &raw.world.lines).map_err(|e| world_err(f, e))?;
        if let Some(t) = &raw.world.target_line {
            if world.line(t).is_none() {
                return Err(err(
                    f,
                    "world.target_line",
                    format!("no line named {t:?} in world.lines"),
                ));
            }
        }
        raw.footprint.validate().map_err(|e| world_err(f, e))?;
        raw.sensors.validate().map_err(|e| world_err(f, e))?;
        raw.obstacle_force.validate().map_err(|e| world_err(f, e))?;
        let w = raw.disturbance.curvature_sigma_per_m;
        if !(w.is_finite() && (0.0..=100.0).contains(&w)) {
            return Err(err(
                f,
                "disturbance.curvature_sigma_per_m",
                format!("must be in [0, 100] 1/m, got {w}"),
            ));
        }
        if s.duration_s / s.dt_s > 2.0e7 {
            return Err(err(
                f,
                "sim.dt_s",
                "more than 20 million steps; use a larger dt_s or a shorter run",
            ));
        }
        Ok(Self {
            name: raw.name,
            path,
            start,
            limits,
            geometry,
            params,
            preset: raw.controller.preset.clone(),
            mode: raw.controller.mode.unwrap_or(Mode::Elastic),
            input: StickScript::new(raw.input.keyframes, raw.input.interpolation),
            sim: s,
            disturbance: raw.disturbance,
            world,
            target_line: raw.world.target_line.clone(),
            footprint: raw.footprint,
            sensors: raw.sensors,
            obstacle_force: raw.obstacle_force,
            expect: raw.expect,
        })
    }
}

/// Applies `[controller]` overrides to a preset (0 switches the optional
/// limits off).
fn apply_overrides(mut p: EpcParams, c: &ControllerSection) -> EpcParams {
    let set = |dst: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *dst = v;
        }
    };
    set(&mut p.p, c.p);
    set(&mut p.d, c.d);
    set(&mut p.beta, c.beta);
    set(&mut p.fx_max, c.fx_max);
    set(&mut p.fy_max, c.fy_max);
    set(&mut p.deadband, c.deadband);
    set(&mut p.lambda_min, c.lambda_min);
    set(&mut p.lambda_max, c.lambda_max);
    set(&mut p.singular_deg, c.singular_deg);
    set(&mut p.singular_hysteresis_deg, c.singular_hysteresis_deg);
    set(&mut p.singular_turn_radps, c.singular_turn_radps);
    set(&mut p.approach_gain_per_m, c.approach_gain_per_m);
    set(&mut p.auto_speed_mps, c.auto_speed_mps);
    if let Some(g) = c.singular_guard {
        p.singular_guard = g;
    }
    if let Some(a) = c.approach_limit_deg {
        p.approach_limit_deg = (a != 0.0).then_some(a);
    }
    if let Some(m) = c.lateral_demand_max_per_m {
        p.lateral_demand_max_per_m = (m != 0.0).then_some(m);
    }
    set(&mut p.f_m, c.f_m);
    set(&mut p.threshold, c.threshold);
    set(&mut p.decay_per_m, c.decay_per_m);
    set(&mut p.ts_m, c.ts_m);
    if let Some(l) = c.law {
        p.law = l;
    }
    if let Some(d) = c.desired_point {
        // The bias follows the desired point (note 9) unless set as well.
        p.desired_point = d;
        p.bias = BiasForm::consistent_with(d);
    }
    if let Some(b) = c.bias {
        p.bias = b;
    }
    if let Some(a) = c.reset_angle_deg {
        p.reset_angle_deg = (a != 0.0).then_some(a);
    }
    if let Some(n) = c.reset_every_n {
        p.reset_every_n = (n != 0).then_some(n);
    }
    p
}

/// Parses TOML text into `T`; an error names `label`, the key (located by
/// the parser's span) and the parser's message.
fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, label: &str) -> Result<T, SimError> {
    toml::from_str(text).map_err(|e| {
        let key = e
            .span()
            .map(|s| key_at(text, s.start))
            .unwrap_or_else(|| "(file)".into());
        err(label, key, e.message().to_string())
    })
}

/// The dotted key of the TOML entry at byte `offset` (best effort: the
/// nearest `[table]` header above and the key on that line).
fn key_at(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let line_no = before.matches('\n').count() + 1;
    let table = before
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    let key = line.split('=').next().unwrap_or("").trim();
    let key = if key.is_empty() || key.starts_with('[') || key.starts_with('{') {
        None
    } else {
        Some(key)
    };
    match (table, key) {
        (Some(t), Some(k)) => format!("{t}.{k} (line {line_no})"),
        (None, Some(k)) => format!("{k} (line {line_no})"),
        (Some(t), None) => format!("{t} (line {line_no})"),
        (None, None) => format!("line {line_no}"),
    }
}

/// Reads a controller preset file: a `[controller]` table of its own (no
/// `mode`) whose `preset` names a built-in preset, with overrides, e.g. as
/// written by `cwa tune h2 --write`:
///
/// ```toml
/// preset = "thesis-h2"
/// p = 100.005
/// d = 14.178
/// ```
pub fn load_preset_file(file: &Path) -> Result<(cwa_control::Preset, ControllerSection), SimError> {
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|source| SimError::Io {
        path: name.clone(),
        source,
    })?;
    let c: ControllerSection = parse_toml(&text, &name)?;
    if c.mode.is_some() {
        return Err(err(
            &name,
            "mode",
            "a preset file does not set the mode; the scenario does",
        ));
    }
    let pre = preset(&c.preset).map_err(|e| err(&name, "preset", e.message))?;
    apply_overrides(pre.epc, &c)
        .validate()
        .map_err(|e| err(&name, e.field, e.message))?;
    Ok((pre, c))
}

/// The text of a preset file: `preset = base` and the given overrides.
pub fn preset_file_text(comment: &str, overrides: &ControllerSection) -> Result<String, SimError> {
    let body = toml::to_string(overrides).map_err(|e| err("(preset)", "(file)", e.to_string()))?;
    let header: String = comment.lines().map(|l| format!("# {l}\n")).collect();
    Ok(format!("{header}{body}"))
}

/// The path-file format named by `file`'s extension.
fn path_format(file: &Path) -> Result<PathFormat, SimError> {
    file.extension()
        .and_then(|e| e.to_str())
        .and_then(PathFormat::from_extension)
        .ok_or_else(|| {
            err(
                &file.display().to_string(),
                "(file name)",
                "path files end in .toml or .json",
            )
        })
}

/// Loads and validates a path file (`.toml` or `.json`).
pub fn load_path_file(file: &Path) -> Result<GuidePath, SimError> {
    let name = file.display().to_string();
    let format = path_format(file)?;
    let text = std::fs::read_to_string(file).map_err(|source| SimError::Io {
        path: name.clone(),
        source,
    })?;
    let pf =
        PathFile::parse(&text, format).map_err(|e| err(&name, "control_points", e.to_string()))?;
    pf.to_guide_path()
        .map_err(|e| err(&name, "control_points", e.to_string()))
}

/// Writes a path file atomically (`.toml` or `.json` by extension).
pub fn save_path_file(file: &Path, path: &GuidePath, name: Option<String>) -> Result<(), SimError> {
    let label = file.display().to_string();
    let format = path_format(file)?;
    let text = PathFile::from_path(path, name)
        .to_text(format)
        .map_err(|e| err(&label, "control_points", e.to_string()))?;
    crate::files::write_atomic(file, text.as_bytes())
}

impl Scenario {
    /// Warnings about valid but questionable settings, for the caller to
    /// show (the `cwa` binary prints them on stderr), each naming the file.
    pub fn warnings(&self) -> Vec<String> {
        self.params
            .warnings()
            .into_iter()
            .map(|w| format!("{}: warning: {w}", self.name))
            .collect()
    }

    /// A scenario built in code: `preset` and `mode` as in a file, no stick
    /// input (add it with [`Scenario::with_keyframes`]), 30 s at 10 ms.
    pub fn new(
        name: &str,
        path: GuidePath,
        start: Pose2,
        preset_name: &str,
        mode: Mode,
    ) -> Result<Self, SimError> {
        let pre = preset(preset_name).map_err(|e| from_param(name, e))?;
        Ok(Self {
            name: name.to_string(),
            path,
            start,
            limits: pre.limits,
            geometry: ChairGeometry::default(),
            params: pre.epc,
            preset: preset_name.to_string(),
            mode,
            input: StickScript::new(Vec::new(), Interpolation::Hold),
            sim: SimSection::default(),
            disturbance: DisturbanceSection::default(),
            world: World::default(),
            target_line: None,
            footprint: Footprint::default(),
            sensors: RingParams::default(),
            obstacle_force: ForceCurveParams::default(),
            expect: None,
        })
    }

    /// Replaces the stick script (keyframes must have increasing `t_s`).
    pub fn with_keyframes(
        mut self,
        keyframes: Vec<Keyframe>,
        interpolation: Interpolation,
    ) -> Self {
        self.input = StickScript::new(keyframes, interpolation);
        self
    }

    /// Sets the run's duration, seconds.
    pub fn with_duration(mut self, duration_s: f64) -> Self {
        self.sim.duration_s = duration_s;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
name = "t"
[path]
control_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0]]
[start]
x_m = 0.0
y_m = 0.5
"#;

    fn parse(text: &str) -> Result<Scenario, SimError> {
        Scenario::parse(text, "s.toml", None)
    }

    #[test]
    fn defaults_and_overrides() {
        let s = parse(GOOD).unwrap();
        assert_eq!(s.preset, "chair");
        assert_eq!(s.mode, Mode::Elastic);
        assert_eq!(s.sim.dt_s, 0.01);
        let t = format!("{GOOD}[controller]\npreset = \"thesis-ch3\"\np = 9.0\napproach_limit_deg = 40.0\n[chair]\nv_max_mps = 0.7\n");
        let s = parse(&t).unwrap();
        assert_eq!(s.params.p, 9.0);
        assert_eq!(s.params.approach_limit_deg, Some(40.0));
        assert_eq!(s.limits.v_max_mps, 0.7);
        let off = format!("{GOOD}[controller]\napproach_limit_deg = 0.0\n");
        assert_eq!(parse(&off).unwrap().params.approach_limit_deg, None);
        let g = format!("{GOOD}[controller]\nsingular_guard = false\n");
        assert!(!parse(&g).unwrap().params.singular_guard);
    }

    #[test]
    fn issue_8_the_bias_follows_the_desired_point_and_a_mismatch_warns() {
        let s = parse(GOOD).unwrap();
        assert!(s.warnings().is_empty());
        let t = format!("{GOOD}[controller]\ndesired_point = \"integrated\"\n");
        let s = parse(&t).unwrap();
        assert_eq!(s.params.bias, BiasForm::Thesis);
        assert!(s.warnings().is_empty());
        let t = format!(
            "{GOOD}[controller]\npreset = \"thesis-ch3\"\ndesired_point = \"projection\"\n"
        );
        let s = parse(&t).unwrap();
        assert_eq!(s.params.bias, BiasForm::Projection);
        assert!(s.warnings().is_empty());
        // Asked for explicitly: reachable, with a warning naming both keys.
        let t = format!("{GOOD}[controller]\npreset = \"thesis-ch3\"\ndesired_point = \"projection\"\nbias = \"thesis\"\n");
        let s = parse(&t).unwrap();
        assert_eq!(
            (s.params.desired_point, s.params.bias),
            (DesiredPoint::Projection, BiasForm::Thesis)
        );
        let w = s.warnings();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("controller.bias")
                && w[0].contains("controller.desired_point")
                && w[0].contains("anti-stiffness"),
            "{w:?}"
        );
    }

    fn error_of(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    #[test]
    fn errors_name_the_file_the_key_and_the_problem() {
        let e = error_of(&format!("{GOOD}[controller]\np = -1.0\n"));
        assert!(e.starts_with("s.toml: controller.p: "), "{e}");
        let e = error_of(&format!("{GOOD}[controller]\ncolour = 3\n"));
        assert!(
            e.contains("s.toml") && e.contains("controller.colour") && e.contains("unknown field"),
            "{e}"
        );
        let e = error_of(&GOOD.replace("[8.0, 2.0]", "[4.0, 0.0]"));
        assert!(
            e.contains("path.control_points") && e.contains("control point 2"),
            "{e}"
        );
        let e = error_of(&format!("{GOOD}[input]\nkeyframes = [{{ t_s = 1.0, fx = 1.0, fy = 0.0 }}, {{ t_s = 0.5, fx = 1.0, fy = 0.0 }}]\n"));
        assert!(e.contains("input.keyframes[1].t_s"), "{e}");
        let e = error_of(&format!("{GOOD}[sim]\ndt_s = 0.0\n"));
        assert!(e.contains("sim.dt_s"), "{e}");
        let e = error_of(&format!("{GOOD}[controller]\nmode = \"turbo\"\n"));
        assert!(e.contains("controller.mode"), "{e}");
        let e = error_of(&format!("{GOOD}[controller]\npreset = \"fast\"\n"));
        assert!(e.contains("controller.preset"), "{e}");
        let e = error_of(&format!("{GOOD}[chair]\nomega_max_radps = nan\n"));
        assert!(e.contains("chair.omega_max_radps"), "{e}");
        let e = error_of(&GOOD.replace("y_m = 0.5", "y_m = inf"));
        assert!(e.contains("start.y_m"), "{e}");
        let e =
            error_of(&GOOD.replace("control_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0]]", ""));
        assert!(e.contains("path"), "{e}");
    }
}
