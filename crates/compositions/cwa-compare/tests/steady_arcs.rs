//! The steady offset on a tight arc tells the two bias
//! forms apart (eq. 3.26, thesis note 9). The reference for the mismatched pairing
//! is the closed form [`cwa_compare::anti_stiffness_offset`], solved apart
//! from the controller.

use cwa_compare::anti_stiffness_offset;
use cwa_control::{preset, Mode, Pose2};
use cwa_path::builder::left_turn;
use cwa_path::GuidePath;
use cwa_scenario::Scenario;
use cwa_sim::input::{Interpolation, Keyframe};
use cwa_sim::run;

fn pose_on(path: &GuidePath, s: f64) -> Pose2 {
    let p = path.sample(s);
    Pose2::new(
        p.position_in_world.x,
        p.position_in_world.y,
        p.tangent_in_world.y.atan2(p.tangent_in_world.x),
    )
}

/// The lateral error where the desired point passes `s_m` (the arc is not
/// long enough to wait for the end of the run).
fn offset_at(path: &GuidePath, preset_name: &str, fy: f64, bias: Option<&str>, s_m: f64) -> f64 {
    let mut sc = Scenario::new(
        "arc",
        path.clone(),
        pose_on(path, 0.0),
        preset_name,
        Mode::Elastic,
    )
    .unwrap()
    .with_keyframes(
        vec![Keyframe {
            t_s: 0.0,
            fx: 10.0,
            fy,
        }],
        Interpolation::Hold,
    )
    .unwrap()
    .with_duration(40.0)
    .unwrap();
    if bias == Some("thesis") {
        let mut p = sc.params();
        p.desired_point.bias = cwa_control::BiasForm::Thesis;
        sc = sc.with_params(p).unwrap();
    }
    let r = run(&sc).unwrap();
    let row = r
        .trace
        .rows
        .iter()
        .find(|row| row.s_d_m >= s_m)
        .expect("the chair passes s_m");
    row.lateral_error_m
}

/// On a 3 m arc, at 0.1 %, the projection bias gives
/// exactly β|F_y|/P and the printed bias with the projected point gives the
/// anti-stiffness offset of the closed form (0.58510 against 0.55000).
#[test]
fn steady_offset_on_a_3m_arc_tells_the_bias_forms_apart() {
    let r = 3.0;
    let path = left_turn(r, 1.5 * std::f64::consts::PI).unwrap(); // 14.1 m
    let p = preset("chair").unwrap().epc;
    for fy in [6.0, -6.0] {
        let f = cwa_control::dead_band(fy, p.stick.deadband);
        let want = p.elastic.beta * f / p.gains.p;
        let got = offset_at(&path, "chair", fy, None, 12.5);
        assert!(
            ((got - want) / want).abs() < 1e-3,
            "projection bias, fy = {fy}: {got} vs β|F|/P = {want}"
        );
        let anti =
            anti_stiffness_offset(p.gains.p, p.elastic.beta, f, p.stick.fy_max, 1.0 / r).unwrap();
        let got = offset_at(&path, "chair", fy, Some("thesis"), 12.5);
        assert!(
            ((got - anti) / anti).abs() < 1e-3,
            "printed bias with the projection, fy = {fy}: {got} vs closed form {anti}"
        );
        assert!(((anti - want) / want).abs() > 0.02, "the forms differ here");
    }
    // The numbers quoted in the docs.
    let f = cwa_control::dead_band(6.0, p.stick.deadband);
    let anti =
        anti_stiffness_offset(p.gains.p, p.elastic.beta, f, p.stick.fy_max, 1.0 / r).unwrap();
    assert!((anti - 0.5851).abs() < 5e-4, "{anti}");
    assert!((anti / 0.55 - 1.064).abs() < 1e-3, "{}", anti / 0.55);
}
