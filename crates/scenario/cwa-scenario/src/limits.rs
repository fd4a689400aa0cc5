//! Bounds on every number a scenario holds: a wheelchair's world is a few
//! km across, a run a day at most. Anything outside is refused with the
//! key's name, so no input can overflow the geometry, hang the plot or
//! exhaust memory.
//!
//! | what | bound |
//! |---|---|
//! | coordinates (path, start, obstacles, lines) | `|x|, |y| ≤ 10 000 m` |
//! | path length | `≤ 100 000 m`, at most 1 000 000 control points |
//! | obstacle sizes | `≤ 1 000 m`; at most 10 000 obstacles and lines |
//! | headings | `|heading_deg| ≤ 3 600` |
//! | `sim.dt_s` | `[0.0001, 0.1]` s |
//! | `sim.duration_s` | `(0, 86 400]` s, at most 10 000 000 steps |
//! | keyframes | at most 1 000 000; `0 ≤ t_s ≤ 86 400`; `|fx|, |fy| ≤ 1 000 000` |
//! | sensors | at most 360, at most 1 000 Hz, at most 64 rays a beam |
//! | worst-case world work ([`check_work`]) | at most [`MAX_WORK_TESTS`] obstacle tests a run |
//! | name | at most 200 characters, no control characters |

use crate::error::ScenarioError;
use crate::schema::{DisturbanceSection, Expectations, ScenarioFile, SimSection, WorldSection};
use crate::toml_error::err;
use crate::world_err;
use cwa_path::GuidePath;
use cwa_runtime::script::Keyframe;
use cwa_world::{ObstacleSpec, RingParams, World};

/// Largest `|x|`, `|y|` of any point, m.
pub const MAX_COORDINATE_M: f64 = 10_000.0;
/// Longest guide path, m.
pub const MAX_PATH_LENGTH_M: f64 = 100_000.0;
/// Most control points of a path.
pub const MAX_CONTROL_POINTS: usize = 1_000_000;
/// Largest obstacle dimension, m.
pub const MAX_OBSTACLE_SIZE_M: f64 = 1_000.0;
/// Most obstacles (and most lines).
pub const MAX_OBSTACLES: usize = 10_000;
/// Longest run, s (a day).
pub const MAX_DURATION_S: f64 = 86_400.0;
/// Shortest and longest step, s.
pub const DT_RANGE_S: (f64, f64) = (1e-4, 0.1);
/// Most steps of a run.
pub const MAX_STEPS: f64 = 1e7;
/// Most keyframes.
pub const MAX_KEYFRAMES: usize = 1_000_000;
/// Largest stick value in a keyframe (the controller saturates it).
pub const MAX_STICK: f64 = 1e6;
/// Most sensors, fastest update, most rays a beam.
pub const MAX_SENSORS: (usize, f64, usize) = (360, 1000.0, 64);
/// Most obstacle tests (box tests and shape queries, tens of ns each) a
/// run may need at worst (see [`check_work`]): minutes of work.
pub const MAX_WORK_TESTS: f64 = 1e10;
/// Longest name, characters.
pub const MAX_NAME_CHARS: usize = 200;

fn bounded(f: &str, key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(err(
            f,
            key,
            format!("must be a finite number in [{lo}, {hi}] {unit}, got {v}"),
        ))
    }
}

/// A coordinate, metres.
pub fn check_coordinate(f: &str, key: &str, v: f64) -> Result<(), ScenarioError> {
    bounded(f, key, v, -MAX_COORDINATE_M, MAX_COORDINATE_M, "m")
}

/// A heading, degrees.
pub fn check_angle_deg(f: &str, key: &str, v: f64) -> Result<(), ScenarioError> {
    bounded(f, key, v, -3600.0, 3600.0, "°")
}

/// A name shown on the terminal and in plots.
pub fn check_name(f: &str, name: &str) -> Result<(), ScenarioError> {
    if name.chars().count() > MAX_NAME_CHARS {
        return Err(err(
            f,
            "name",
            format!("at most {MAX_NAME_CHARS} characters"),
        ));
    }
    if let Some(c) = name.chars().find(|c| c.is_control()) {
        return Err(err(
            f,
            "name",
            format!(
                "contains the control character U+{:04X}; use plain text",
                c as u32
            ),
        ));
    }
    Ok(())
}

/// Control points: count and coordinates.
pub fn check_points(f: &str, key: &str, points: &[[f64; 2]]) -> Result<(), ScenarioError> {
    if points.len() > MAX_CONTROL_POINTS {
        return Err(err(f, key, format!("at most {MAX_CONTROL_POINTS} points")));
    }
    for (i, p) in points.iter().enumerate() {
        check_coordinate(f, &format!("{key}[{i}][0]"), p[0])?;
        check_coordinate(f, &format!("{key}[{i}][1]"), p[1])?;
    }
    Ok(())
}

/// A built path: finite length within the bound.
pub fn check_path(f: &str, path: &GuidePath) -> Result<(), ScenarioError> {
    let len = path.length_m();
    if !(len.is_finite() && len > 0.0 && len <= MAX_PATH_LENGTH_M) {
        return Err(err(
            f,
            "path",
            format!("length must be in (0, {MAX_PATH_LENGTH_M}] m, got {len}"),
        ));
    }
    Ok(())
}

/// `[sim]`: step and duration.
pub fn check_sim(f: &str, s: &SimSection) -> Result<(), ScenarioError> {
    bounded(f, "sim.dt_s", s.dt_s, DT_RANGE_S.0, DT_RANGE_S.1, "s")?;
    if !(s.duration_s.is_finite() && s.duration_s > 0.0 && s.duration_s <= MAX_DURATION_S) {
        return Err(err(
            f,
            "sim.duration_s",
            format!("must be in (0, {MAX_DURATION_S}] s, got {}", s.duration_s),
        ));
    }
    if s.duration_s / s.dt_s > MAX_STEPS {
        return Err(err(
            f,
            "sim.dt_s",
            format!("more than {MAX_STEPS} steps; use a larger dt_s or a shorter run"),
        ));
    }
    Ok(())
}

/// The check pass of a scenario file: every value that can be checked on
/// its own, before anything is built or read (the path's control points,
/// the start, `[sim]`, `[world]`'s counts and sizes, the sensors, the
/// footprint, the obstacle force, `[expect]`, the keyframes and the
/// disturbance). What needs a part built (the path's shape, the target
/// line, the run's work) is checked once it is.
pub fn check_file(f: &str, raw: &ScenarioFile) -> Result<(), ScenarioError> {
    check_name(f, &raw.name)?;
    if let Some(points) = &raw.path.control_points {
        check_points(f, "path.control_points", points)?;
    }
    check_coordinate(f, "start.x_m", raw.start.x_m)?;
    check_coordinate(f, "start.y_m", raw.start.y_m)?;
    check_angle_deg(f, "start.heading_deg", raw.start.heading_deg)?;
    check_sim(f, &raw.sim)?;
    check_world(f, &raw.world)?;
    raw.footprint.validate().map_err(|e| world_err(f, e))?;
    raw.sensors.validate().map_err(|e| world_err(f, e))?;
    check_sensors(f, &raw.sensors)?;
    raw.obstacle_force.validate().map_err(|e| world_err(f, e))?;
    if let Some(e) = &raw.expect {
        e.validate(f)?;
    }
    check_keyframes(f, &raw.input.keyframes)?;
    check_disturbance(f, &raw.disturbance)
}

/// `[disturbance]`: the curvature noise in [0, 100] 1/m.
pub fn check_disturbance(f: &str, d: &DisturbanceSection) -> Result<(), ScenarioError> {
    let w = d.curvature_sigma_per_m;
    if !(w.is_finite() && (0.0..=100.0).contains(&w)) {
        return Err(err(
            f,
            "disturbance.curvature_sigma_per_m",
            format!("must be in [0, 100] 1/m, got {w}"),
        ));
    }
    Ok(())
}

/// Keyframes: count, finite bounded values, strictly increasing times.
pub fn check_keyframes(f: &str, keys: &[Keyframe]) -> Result<(), ScenarioError> {
    if keys.len() > MAX_KEYFRAMES {
        return Err(err(
            f,
            "input.keyframes",
            format!("at most {MAX_KEYFRAMES}"),
        ));
    }
    cwa_runtime::script::check_keyframes(keys, MAX_DURATION_S, MAX_STICK).map_err(|e| {
        err(
            f,
            format!("input.keyframes[{}].{}", e.index, e.field),
            e.message,
        )
    })
}

/// `[world]`: counts, coordinates and sizes.
pub fn check_world(f: &str, w: &WorldSection) -> Result<(), ScenarioError> {
    if w.obstacles.len() > MAX_OBSTACLES || w.lines.len() > MAX_OBSTACLES {
        return Err(err(
            f,
            "world",
            format!("at most {MAX_OBSTACLES} obstacles and {MAX_OBSTACLES} lines"),
        ));
    }
    let size = |key: &str, v: f64| bounded(f, key, v, 0.0, MAX_OBSTACLE_SIZE_M, "m");
    for (i, o) in w.obstacles.iter().enumerate() {
        // The key and the obstacle's name (or #index), as World::new says it.
        let label = o.label(i);
        let o = o.clone();
        let key = |name: &str| format!("world.obstacles[{i}].{name} (obstacle {label})");
        match o {
            ObstacleSpec::Circle {
                x_m, y_m, radius_m, ..
            } => {
                check_coordinate(f, &key("x_m"), x_m)?;
                check_coordinate(f, &key("y_m"), y_m)?;
                size(&key("radius_m"), radius_m)?;
            }
            ObstacleSpec::Rectangle {
                x_m,
                y_m,
                length_m,
                width_m,
                angle_deg,
                ..
            } => {
                check_coordinate(f, &key("x_m"), x_m)?;
                check_coordinate(f, &key("y_m"), y_m)?;
                size(&key("length_m"), length_m)?;
                size(&key("width_m"), width_m)?;
                check_angle_deg(f, &key("angle_deg"), angle_deg)?;
            }
            ObstacleSpec::Polygon { points, .. } => {
                if points.len() > 1000 {
                    return Err(err(f, key("points"), "at most 1000 vertices"));
                }
                check_points(f, &key("points"), &points)?;
            }
        }
    }
    for (i, l) in w.lines.iter().enumerate() {
        check_points(f, &format!("world.lines[{i}]"), &[l.from, l.to])?;
    }
    Ok(())
}

/// `[sensors]`: count, rate and rays.
pub fn check_sensors(f: &str, s: &RingParams) -> Result<(), ScenarioError> {
    let (n, hz, rays) = MAX_SENSORS;
    if s.count > n {
        return Err(err(f, "sensors.count", format!("at most {n}")));
    }
    if s.update_hz > hz {
        return Err(err(f, "sensors.update_hz", format!("at most {hz} Hz")));
    }
    if s.rays_per_beam > rays {
        return Err(err(f, "sensors.rays_per_beam", format!("at most {rays}")));
    }
    Ok(())
}

impl Expectations {
    /// Rejects thresholds that are not finite: a NaN threshold would pass
    /// or fail every comparison vacuously.
    pub fn validate(&self, f: &str) -> Result<(), ScenarioError> {
        let fields = [
            (
                "final_abs_lateral_error_m_below",
                self.final_abs_lateral_error_m_below,
            ),
            (
                "max_abs_lateral_error_m_below",
                self.max_abs_lateral_error_m_below,
            ),
            (
                "max_abs_lateral_error_m_above",
                self.max_abs_lateral_error_m_above,
            ),
            ("backward_distance_m_above", self.backward_distance_m_above),
            ("min_clearance_m_above", self.min_clearance_m_above),
            (
                "final_front_to_target_m_below",
                self.final_front_to_target_m_below,
            ),
        ];
        for (name, v) in fields {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(err(
                        f,
                        format!("expect.{name}"),
                        format!("must be a finite number, got {v}"),
                    ));
                }
            }
        }
        if let Some([lo, hi]) = self.final_lateral_error_m_between {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(err(
                    f,
                    "expect.final_lateral_error_m_between",
                    format!("need finite lo ≤ hi, got [{lo}, {hi}]"),
                ));
            }
        }
        Ok(())
    }
}

/// The worst-case work of a run, in obstacle tests, with `k` the most
/// obstacles any disc of the ring's reach (`mount_radius_m + max_range_m`)
/// can meet ([`World::most_obstacles_within`], all of them at most): each
/// of the `N = round(duration_s / dt_s)` steps asks clearance and contact
/// (`2·(1 + k)`), and each of the `U = min(N, ⌊duration_s · update_hz⌋ + 1)`
/// ring updates, for each of the `count` beams, filters the `k` gathered
/// obstacles and casts `rays_per_beam` rays against at most `k` of them
/// (a ray's own cost counted as one more test; no rays with nothing in
/// reach):
///
/// `W = 2·N·(1 + k) + U · count · (1 + k + 2 · rays_per_beam · k)`.
///
/// A bound, not a forecast (the broad phase usually asks far fewer).
pub fn work_tests(s: &SimSection, ring: &RingParams, world: &World) -> f64 {
    let k = world.most_obstacles_within(reach_m(ring)) as f64;
    let steps = (s.duration_s / s.dt_s).round();
    let updates = steps.min((s.duration_s * ring.update_hz).floor() + 1.0);
    2.0 * steps * (1.0 + k)
        + updates * ring.count as f64 * (1.0 + k + 2.0 * ring.rays_per_beam as f64 * k)
}

/// The half side of the square about the VCP the ring gathers obstacles
/// in (its reach, widened for rounding as the ring widens it), m.
fn reach_m(ring: &RingParams) -> f64 {
    (ring.mount_radius_m + ring.max_range_m) * (1.0 + 1e-9) + 1e-6
}

/// Refuses a run whose worst-case work ([`work_tests`]) exceeds
/// [`MAX_WORK_TESTS`], naming the keys that bring it down.
pub fn check_work(
    f: &str,
    s: &SimSection,
    ring: &RingParams,
    world: &World,
) -> Result<(), ScenarioError> {
    let w = work_tests(s, ring, world);
    if w <= MAX_WORK_TESTS {
        return Ok(());
    }
    Err(err(
        f,
        "sim.duration_s",
        format!(
            "the run may need {w:.2e} obstacle tests at worst, more than {MAX_WORK_TESTS:.0e} \
             ({} obstacles within the sensors' reach of {} m, {} sensors × {} rays at {} Hz \
             for {} s); lower sim.duration_s, sensors.update_hz, sensors.rays_per_beam or \
             sensors.count, or thin the obstacles",
            world.most_obstacles_within(reach_m(ring)),
            ring.mount_radius_m + ring.max_range_m,
            ring.count,
            ring.rays_per_beam,
            ring.update_hz,
            s.duration_s,
        ),
    ))
}
