//! Scenario files (TOML), the one configuration of every loop: the guide
//! path, the start, the chair, the controller, the world (its map and
//! obstacles), the ring, the stick script and the run. [`Scenario::load`]
//! checks every value of the file first ([`limits::check_file`]) and then
//! builds each part (a pure build: no value is checked twice);
//! [`cycle_for`] builds the control cycle every loop runs. The file
//! helpers every crate above shares ([`files`]: bounded reads, atomic
//! writes; [`map_file`]: a `map_server` map read from its files) are here
//! too, with the one error type, [`ScenarioError`].
//!
//! No simulator, plotting or recording is below this crate: the ROS 2
//! node for a real chair builds on it alone.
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
//! [chair]                      # limits and geometry; defaults from the preset
//! v_max_mps = 1.0
//! omega_max_radps = 1.0
//!
//! [controller]
//! preset = "chair"             # see cwa_control::PRESET_NAMES, or a preset file
//! mode = "elastic"             # free | constrained | elastic | auto
//! gains = { p = 2.5 }          # any field of cwa_control::EpcParams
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
//! Unknown keys are errors. `[controller]` may override any preset value by
//! the field names of [`cwa_control::EpcParams`] ([`controller_table`]):
//! `law`, `auto_speed_mps`, `gains.{p,d}`, `stick.{fx_max,fy_max,deadband}`,
//! `elastic.{beta,lambda_min,lambda_max}`,
//! `singular.{half_width_deg,hysteresis_deg,turn_radps,guard}`,
//! `bounds.{approach_limit_deg,approach_gain_per_m,lateral_demand_max_per_m}`
//! (0 switches a bound off), `desired_point.{source,bias,reset_angle_deg,
//! reset_every_n}` (the bias follows the source unless set too, and a
//! mismatched pair gets a warning, see [`Scenario::warnings`]),
//! `nonlinear.{f_m,threshold,decay_per_m,ts_m}`. Every number is bounded
//! ([`limits`]). An optional `[expect]` table states what the run must
//! show; the scenario tests and `cwa sim --check` check it.
//!
//! A [`Scenario`] can only be made valid: its fields are private, read
//! through accessors, and changed only through `with_*` methods that
//! validate again.

pub mod controller_table;
mod cycle;
mod error;
pub mod files;
pub mod help;
pub mod limits;
pub mod map_file;
mod map_world;
mod path_io;
mod preset_file;
mod schema;
mod toml_error;

pub use cycle::cycle_for;
pub use error::ScenarioError;
pub use map_world::MAX_MAP_RECTANGLES;
pub use path_io::{load_path_file, save_path_file};
pub use preset_file::{load_preset_file, preset_file_text};
pub use schema::{
    ChairSection, ControllerSection, DisturbanceSection, Expectations, InputSection, PathSection,
    ScenarioFile, SimSection, StartSection, WorldSection,
};

use crate::files::read_text;
use crate::map_file::LoadedMap;
use controller_table::apply_overrides;
use cwa_control::{preset, ChairGeometry, ChairLimits, EpcParams, Mode, ParamError, Pose2};
use cwa_path::GuidePath;
pub use cwa_runtime::script::{Interpolation, Keyframe, StickScript};
use cwa_world::{Footprint, ForceCurveParams, RingParams, World, WorldError};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml_error::{err, parse_toml, part};

/// A validated, ready-to-run scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    name: String,
    path: GuidePath,
    start: Pose2,
    limits: ChairLimits,
    geometry: ChairGeometry,
    params: EpcParams,
    preset: String,
    mode: Mode,
    keyframes: Vec<Keyframe>,
    interpolation: Interpolation,
    sim: SimSection,
    disturbance: DisturbanceSection,
    world: World,
    map: Option<Arc<LoadedMap>>,
    target_line: Option<String>,
    footprint: Footprint,
    sensors: RingParams,
    obstacle_force: ForceCurveParams,
    expect: Option<Expectations>,
    ros2: Option<toml::Table>,
}

fn world_err(file: &str, e: WorldError) -> ScenarioError {
    match e {
        WorldError::Parameter { field, message } => err(file, field, message),
        WorldError::Obstacle { .. } => part(file, "world.obstacles", e),
        WorldError::Device { .. } => part(file, "(device)", e),
    }
}

/// The `[path]`: its control points or its file (relative to `base_dir`).
fn path_of(f: &str, p: &PathSection, base_dir: Option<&Path>) -> Result<GuidePath, ScenarioError> {
    match (&p.control_points, &p.file) {
        (Some(_), Some(_)) => Err(err(
            f,
            "path",
            "give either control_points or file, not both",
        )),
        (None, None) => Err(err(f, "path", "give control_points or file")),
        (Some(points), None) => {
            GuidePath::from_xy(points).map_err(|e| part(f, "path.control_points", e))
        }
        (None, Some(file)) => {
            let full: PathBuf = base_dir.map_or_else(|| PathBuf::from(file), |d| d.join(file));
            load_path_file(&full).map_err(|e| part(f, "path.file", e))
        }
    }
}

/// The `[world]` (its values checked): its map's occupied cells (if any)
/// and its obstacles, built, and its target line found.
fn world_of(
    f: &str,
    w: &WorldSection,
    base_dir: Option<&Path>,
) -> Result<(Option<Arc<LoadedMap>>, World), ScenarioError> {
    let (map, world) = match &w.map {
        None => (
            None,
            World::new(&w.obstacles, &w.lines).map_err(|e| world_err(f, e))?,
        ),
        Some(file) => {
            let (map, mut cells) = map_world::map_obstacles(f, base_dir, file)?;
            cells.extend(w.obstacles.iter().cloned());
            let built = World::new(&cells, &w.lines).map_err(|e| world_err(f, e))?;
            (Some(map), built)
        }
    };
    if let Some(t) = &w.target_line {
        if world.line(t).is_none() {
            return Err(err(
                f,
                "world.target_line",
                format!("no line named {t:?} in world.lines"),
            ));
        }
    }
    Ok((map, world))
}

/// The `[controller]` (its preset, named or a file relative to `base_dir`,
/// with the overrides) and the `[chair]`: the parameters, the limits and
/// the geometry, each validated.
fn controller_of(
    f: &str,
    raw: &ScenarioFile,
    base_dir: Option<&Path>,
) -> Result<(EpcParams, ChairLimits, ChairGeometry), ScenarioError> {
    let pre = if raw.controller.preset.ends_with(".toml") {
        let full: PathBuf = base_dir.map_or_else(
            || PathBuf::from(&raw.controller.preset),
            |d| d.join(&raw.controller.preset),
        );
        load_preset_file(&full)
            .map_err(|e| part(f, "controller.preset", e))?
            .0
    } else {
        preset(&raw.controller.preset).map_err(|e| from_param(f, e))?
    };
    let params = apply_overrides(&pre.epc, &raw.controller.overrides, f)?;
    let (limits, geometry) = chair(f, pre.limits, &raw.chair)?;
    Ok((params, limits, geometry))
}

fn from_param(file: &str, e: ParamError) -> ScenarioError {
    err(file, e.field, e.message)
}

impl Scenario {
    /// Reads and validates a scenario file (at most
    /// [`crate::files::MAX_INPUT_BYTES`]); a `[path] file` is resolved
    /// relative to it.
    pub fn load(file: &Path) -> Result<Self, ScenarioError> {
        let name = file.display().to_string();
        let text = read_text(file)?;
        Self::parse(&text, &name, file.parent())
    }

    /// Parses and validates scenario text. `label` names it in errors;
    /// `base_dir` resolves `[path] file`.
    pub fn parse(text: &str, label: &str, base_dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let raw: ScenarioFile = parse_toml(text, label)?;
        Self::from_file(raw, label, base_dir)
    }

    /// Validates an already-parsed scenario, in two passes: first every
    /// value of the file on its own ([`limits::check_file`]), then each
    /// part built from it (the path, the controller and the chair, the
    /// world with its map), checked once built (the path's shape, the
    /// target line, the run's work), and the scenario assembled.
    pub fn from_file(
        raw: ScenarioFile,
        label: &str,
        base_dir: Option<&Path>,
    ) -> Result<Self, ScenarioError> {
        let f = label;
        limits::check_file(f, &raw)?;
        let path = path_of(f, &raw.path, base_dir)?;
        limits::check_path(f, &path)?;
        let (params, limits, geometry) = controller_of(f, &raw, base_dir)?;
        let (map, world) = world_of(f, &raw.world, base_dir)?;
        limits::check_work(f, &raw.sim, &raw.sensors, &world)?;
        let start = Pose2::new(
            raw.start.x_m,
            raw.start.y_m,
            cwa_control::wrap_angle(raw.start.heading_deg.to_radians()),
        );
        Ok(Self {
            name: raw.name,
            path,
            start,
            limits,
            geometry,
            params,
            preset: raw.controller.preset.clone(),
            mode: raw.controller.mode.unwrap_or(Mode::Elastic),
            keyframes: raw.input.keyframes,
            interpolation: raw.input.interpolation,
            sim: raw.sim,
            disturbance: raw.disturbance,
            world,
            map,
            target_line: raw.world.target_line.clone(),
            footprint: raw.footprint,
            sensors: raw.sensors,
            obstacle_force: raw.obstacle_force,
            expect: raw.expect,
            ros2: raw.ros2,
        })
    }

    /// A scenario built in code: `preset` and `mode` as in a file, no stick
    /// input (add it with [`Scenario::with_keyframes`]), 30 s at 10 ms, no
    /// world.
    pub fn new(
        name: &str,
        path: GuidePath,
        start: Pose2,
        preset_name: &str,
        mode: Mode,
    ) -> Result<Self, ScenarioError> {
        limits::check_name(name, name)?;
        limits::check_path(name, &path)?;
        limits::check_coordinate(name, "start.x_m", start.x_m)?;
        limits::check_coordinate(name, "start.y_m", start.y_m)?;
        limits::check_angle_deg(name, "start.heading_deg", start.heading_rad.to_degrees())?;
        let pre = preset(preset_name).map_err(|e| from_param(name, e))?;
        Ok(Self {
            name: name.to_string(),
            path,
            start: Pose2::new(
                start.x_m,
                start.y_m,
                cwa_control::wrap_angle(start.heading_rad),
            ),
            limits: pre.limits,
            geometry: ChairGeometry::default(),
            params: pre.epc,
            preset: preset_name.to_string(),
            mode,
            keyframes: Vec::new(),
            interpolation: Interpolation::Hold,
            sim: SimSection::default(),
            disturbance: DisturbanceSection::default(),
            world: World::default(),
            map: None,
            target_line: None,
            footprint: Footprint::default(),
            sensors: RingParams::default(),
            obstacle_force: ForceCurveParams::default(),
            expect: None,
            ros2: None,
        })
    }

    /// Replaces the stick script; the keyframes are validated (finite,
    /// bounded, strictly increasing `t_s ≥ 0`).
    pub fn with_keyframes(
        self,
        keyframes: Vec<Keyframe>,
        interpolation: Interpolation,
    ) -> Result<Self, ScenarioError> {
        let label = self.name.clone();
        self.with_keyframes_labelled(keyframes, interpolation, &label)
    }

    fn with_keyframes_labelled(
        mut self,
        keyframes: Vec<Keyframe>,
        interpolation: Interpolation,
        f: &str,
    ) -> Result<Self, ScenarioError> {
        limits::check_keyframes(f, &keyframes)?;
        self.keyframes = keyframes;
        self.interpolation = interpolation;
        Ok(self)
    }

    /// Sets the run's duration, seconds (see [`limits`]).
    pub fn with_duration(mut self, duration_s: f64) -> Result<Self, ScenarioError> {
        self.sim.duration_s = duration_s;
        let label = self.name.clone();
        sim_ok(&label, &self.sim)?;
        limits::check_work(&label, &self.sim, &self.sensors, &self.world)?;
        Ok(self)
    }

    /// The `[ros2]` table as written (`cwa ros2` validates it).
    pub fn ros2_table(&self) -> Option<&toml::Table> {
        self.ros2.as_ref()
    }

    /// Sets the control mode.
    pub fn with_mode(mut self, mode: Mode) -> Self {
        self.mode = mode;
        self
    }

    /// Whether the run ends once the chair has stopped at the path's end.
    pub fn with_stop_at_end(mut self, stop: bool) -> Self {
        self.sim.stop_at_end = stop;
        self
    }

    /// Replaces the controller parameters (validated).
    pub fn with_params(mut self, params: EpcParams) -> Result<Self, ScenarioError> {
        params.validate().map_err(|e| from_param(&self.name, e))?;
        self.params = params;
        Ok(self)
    }

    /// Replaces the plant disturbance (validated).
    pub fn with_disturbance(self, d: DisturbanceSection) -> Result<Self, ScenarioError> {
        let label = self.name.clone();
        self.with_disturbance_labelled(d, &label)
    }

    fn with_disturbance_labelled(
        mut self,
        d: DisturbanceSection,
        f: &str,
    ) -> Result<Self, ScenarioError> {
        limits::check_disturbance(f, &d)?;
        self.disturbance = d;
        Ok(self)
    }

    /// Warnings about valid but questionable settings, for the caller to
    /// show (the `cwa` binary prints them on stderr), each naming the file.
    pub fn warnings(&self) -> Vec<String> {
        self.params
            .warnings()
            .into_iter()
            .map(|w| format!("{}: warning: {w}", self.name))
            .collect()
    }

    /// Its name (control characters removed, at most 200 characters).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The guide path.
    pub fn path(&self) -> &GuidePath {
        &self.path
    }
    /// Start pose.
    pub fn start(&self) -> Pose2 {
        self.start
    }
    /// Chair limits (preset, then `[chair]`).
    pub fn limits(&self) -> ChairLimits {
        self.limits
    }
    /// Chair geometry (`[chair]`).
    pub fn geometry(&self) -> ChairGeometry {
        self.geometry
    }
    /// Controller parameters (preset, then `[controller]`).
    pub fn params(&self) -> EpcParams {
        self.params
    }
    /// The preset's name (or preset file).
    pub fn preset(&self) -> &str {
        &self.preset
    }
    /// Control mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// The stick script.
    pub fn input(&self) -> StickScript {
        StickScript::new(self.keyframes.clone(), self.interpolation)
    }
    /// The keyframes of the stick script.
    pub fn keyframes(&self) -> &[Keyframe] {
        &self.keyframes
    }
    /// Run settings.
    pub fn sim(&self) -> SimSection {
        self.sim
    }
    /// Plant disturbance.
    pub fn disturbance(&self) -> DisturbanceSection {
        self.disturbance
    }
    /// Obstacles and lines.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// The map the world was made from (`[world] map`), if any.
    pub fn map(&self) -> Option<&Arc<LoadedMap>> {
        self.map.as_ref()
    }
    /// The named target line, if any.
    pub fn target_line(&self) -> Option<&str> {
        self.target_line.as_deref()
    }
    /// The chair's footprint.
    pub fn footprint(&self) -> Footprint {
        self.footprint
    }
    /// The ultrasonic ring.
    pub fn sensors(&self) -> RingParams {
        self.sensors
    }
    /// The obstacle-force curve.
    pub fn obstacle_force(&self) -> ForceCurveParams {
        self.obstacle_force
    }
    /// Expectations, if any.
    pub fn expect(&self) -> Option<&Expectations> {
        self.expect.as_ref()
    }
    /// The number of steps the run takes at most.
    pub fn steps(&self) -> u64 {
        (self.sim.duration_s / self.sim.dt_s).round() as u64
    }
}

/// The preset's limits with `[chair]` applied, and the geometry.
fn chair(
    f: &str,
    base: ChairLimits,
    c: &ChairSection,
) -> Result<(ChairLimits, ChairGeometry), ScenarioError> {
    let mut limits = base;
    let set = |dst: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *dst = v;
        }
    };
    set(&mut limits.v_max_mps, c.v_max_mps);
    set(&mut limits.omega_max_radps, c.omega_max_radps);
    set(&mut limits.accel_max_mps2, c.accel_max_mps2);
    set(&mut limits.wheel_max_mps, c.wheel_max_mps);
    limits.validate().map_err(|e| from_param(f, e))?;
    let mut geometry = ChairGeometry::default();
    set(&mut geometry.track_width_m, c.track_width_m);
    set(&mut geometry.wheel_radius_m, c.wheel_radius_m);
    geometry.validate().map_err(|e| from_param(f, e))?;
    Ok((limits, geometry))
}

fn sim_ok(f: &str, s: &SimSection) -> Result<(), ScenarioError> {
    limits::check_sim(f, s)
}

#[cfg(test)]
mod tests;
