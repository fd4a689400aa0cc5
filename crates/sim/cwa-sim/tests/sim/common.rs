//! Helpers shared by the simulator's integration tests.

use cwa_control::{Mode, Pose2};
use cwa_path::GuidePath;
use cwa_scenario::Scenario;
use cwa_sim::input::{Interpolation, Keyframe};
use cwa_sim::{run, RunResult};

/// Runs `path` from `start` with a constant stick.
pub fn run_const(
    path: &GuidePath,
    start: Pose2,
    preset: &str,
    fx: f64,
    fy: f64,
    duration_s: f64,
) -> RunResult {
    let sc = Scenario::new("test", path.clone(), start, preset, Mode::Elastic)
        .unwrap()
        .with_keyframes(vec![Keyframe { t_s: 0.0, fx, fy }], Interpolation::Hold)
        .unwrap()
        .with_duration(duration_s)
        .unwrap();
    run(&sc).unwrap()
}

/// Runs with keyframes.
pub fn run_keys(
    path: &GuidePath,
    start: Pose2,
    preset: &str,
    keys: &[(f64, f64, f64)],
    duration_s: f64,
) -> RunResult {
    let frames = keys
        .iter()
        .map(|&(t_s, fx, fy)| Keyframe { t_s, fx, fy })
        .collect();
    let sc = Scenario::new("test", path.clone(), start, preset, Mode::Elastic)
        .unwrap()
        .with_keyframes(frames, Interpolation::Hold)
        .unwrap()
        .with_duration(duration_s)
        .unwrap();
    run(&sc).unwrap()
}

/// The start pose on the path at arc length `s`, offset `off` to the left,
/// heading `dtheta` from the tangent.
pub fn pose_on(path: &GuidePath, s: f64, off: f64, dtheta: f64) -> Pose2 {
    let p = path.sample(s);
    let pos = p.position_in_world + p.normal_in_world() * off;
    let h = p.tangent_in_world.y.atan2(p.tangent_in_world.x) + dtheta;
    Pose2::new(pos.x, pos.y, h)
}
