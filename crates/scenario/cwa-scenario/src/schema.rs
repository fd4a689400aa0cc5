//! The scenario file as written: its tables, before validation.

use cwa_control::Mode;
use cwa_runtime::script::{Interpolation, Keyframe};
use cwa_world::{Footprint, ForceCurveParams, LineSpec, ObstacleSpec, RingParams};
use serde::{Deserialize, Serialize};

fn opt_points<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<[f64; 2]>>, D::Error> {
    #[derive(Deserialize)]
    struct W(#[serde(deserialize_with = "cwa_path::serde_points::vec")] Vec<[f64; 2]>);
    Ok(Option::<W>::deserialize(d)?.map(|w| w.0))
}

/// `[path]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSection {
    /// Control points `[x_m, y_m]` of the cubic B-spline (exactly two
    /// numbers each).
    #[serde(default, deserialize_with = "opt_points")]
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

/// `[chair]`: overrides of the preset's limits, and the geometry that
/// turns the command into wheel speeds. (The controller guides the axle
/// midpoint, so the thesis's offset `l₂₂` to a point ahead of it is no key:
/// the velocity ratio `K` is reported from the commanded wheel speeds.)
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChairSection {
    /// Largest speed, m/s.
    pub v_max_mps: Option<f64>,
    /// Largest turn rate, rad/s.
    pub omega_max_radps: Option<f64>,
    /// Largest change of speed, m/s².
    pub accel_max_mps2: Option<f64>,
    /// Largest rim speed of either drive wheel, m/s.
    pub wheel_max_mps: Option<f64>,
    /// Distance between the drive wheels, m.
    pub track_width_m: Option<f64>,
    /// Drive wheel radius, m.
    pub wheel_radius_m: Option<f64>,
}

fn default_preset() -> String {
    "chair".into()
}

/// `[controller]`: the preset (a built-in name or a preset file), the mode,
/// and overrides of any preset value, by the field names of
/// [`cwa_control::EpcParams`] (e.g. `gains = { p = 9.0 }`,
/// `[controller.singular] guard = false`). The overrides are merged into
/// the preset's own serde form, so every parameter is a key and an unknown
/// key is an error naming it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerSection {
    /// `chair`, `chair-nonlinear`, `thesis-ch3`, `thesis-h2`,
    /// `thesis-nonlinear`, or a preset file (`*.toml`).
    #[serde(default = "default_preset")]
    pub preset: String,
    /// The mode (default elastic).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<Mode>,
    /// Everything else: overrides of the preset.
    #[serde(flatten)]
    pub overrides: toml::Table,
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            preset: default_preset(),
            mode: None,
            overrides: toml::Table::new(),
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
    /// A ROS `map_server` map (its YAML file, relative to the scenario):
    /// its occupied cells become obstacles, its `map` frame the world's
    /// frame.
    #[serde(default)]
    pub map: Option<String>,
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
    #[serde(default, deserialize_with = "cwa_path::serde_points::option")]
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
    /// `[ros2]`: the ROS 2 node's settings (`cwa ros2`, validated there;
    /// the simulator does not read them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ros2: Option<toml::Table>,
}
