//! Steady state of a sideways push: l_ss = β|F_y|/P, λ = 0.5 (eqs. 3.25–3.26,
//! Fig. 3.19, thesis note 8), on the side the user pushed, forward and backward.

use crate::common::*;
use cwa_control::preset;
use cwa_control::Mode;
use cwa_path::builder::{left_turn, straight};
use cwa_path::GuidePath;
use cwa_scenario::Scenario;
use cwa_sim::input::{Interpolation, Keyframe};
use cwa_sim::run;

/// Runs a steady push and returns (lateral error, λ) at the end, where the
/// chair is `settle_m` along.
fn steady(
    path: &GuidePath,
    preset_name: &str,
    fx: f64,
    fy: f64,
    start_s: f64,
    duration_s: f64,
) -> (f64, f64) {
    let heading_back = 0.0;
    let r = run_const(
        path,
        pose_on(path, start_s, 0.0, heading_back),
        preset_name,
        fx,
        fy,
        duration_s,
    );
    let last = r.trace.rows.last().unwrap();
    assert!(
        r.summary.singular_steps == 0 || preset_name != "chair",
        "no singular step with the chair preset"
    );
    (last.lateral_error_m, last.lambda)
}

fn expected(preset_name: &str, fy: f64) -> f64 {
    let p = preset(preset_name).unwrap().epc;
    let f = cwa_control::dead_band(fy, p.stick.deadband);
    p.elastic.beta * f / p.gains.p
}

fn check(got: (f64, f64), want: f64, what: &str) {
    let (l, lambda) = got;
    assert!(want != 0.0);
    assert_eq!(l.signum(), want.signum(), "{what}: on the side pushed");
    assert!(
        ((l - want) / want).abs() < 0.01,
        "{what}: l_ss = {l} vs {want}"
    );
    assert!((lambda - 0.5).abs() < 0.01, "{what}: λ = {lambda}");
}

#[test]
fn chair_preset_on_a_straight_line_forward_and_backward() {
    let path = straight(60.0).unwrap();
    for fy in [3.0, 6.0, -8.0, 10.0] {
        let want = expected("chair", fy);
        check(
            steady(&path, "chair", 10.0, fy, 0.0, 45.0),
            want,
            &format!("forward fy={fy}"),
        );
        // Backing from the far end with the heading kept: a push to the
        // user's left still moves the chair to the path's left.
        check(
            steady(&path, "chair", -10.0, fy, 60.0, 45.0),
            want,
            &format!("backward fy={fy}"),
        );
    }
}

#[test]
fn chair_preset_on_an_arc_of_radius_10m_towards_and_away_from_the_centre() {
    let path = left_turn(10.0, 1.5 * std::f64::consts::PI).unwrap(); // 47 m
    for fy in [6.0, -6.0, 10.0, -10.0] {
        // fy > 0 pushes towards the centre (the arc turns left).
        let want = expected("chair", fy);
        check(
            steady(&path, "chair", 10.0, fy, 0.0, 40.0),
            want,
            &format!("forward fy={fy}"),
        );
        check(
            steady(&path, "chair", -10.0, fy, path.length_m(), 40.0),
            want,
            &format!("backward fy={fy}"),
        );
    }
}

#[test]
fn thesis_ch3_on_a_straight_line_forward_and_backward() {
    let path = straight(200.0).unwrap();
    for fy in [2.0, -4.0] {
        let want = expected("thesis-ch3", fy);
        check(
            steady(&path, "thesis-ch3", 10.0, fy, 0.0, 150.0),
            want,
            &format!("forward fy={fy}"),
        );
        check(
            steady(&path, "thesis-ch3", -10.0, fy, 200.0, 150.0),
            want,
            &format!("backward fy={fy}"),
        );
    }
}

#[test]
fn thesis_ch3_reaches_l_max_12_5_under_a_full_push_applied_gradually() {
    assert!((preset("thesis-ch3").unwrap().epc.l_max_m() - 12.5).abs() < 1e-12);
    // A step to full push swings the literal law into the singular region
    // (the reason for the chair preset's limits); ramped over 40 s it settles
    // at l_max (Fig. 3.19's end point).
    let path = straight(200.0).unwrap();
    for (fx, start_s) in [(10.0, 0.0), (-10.0, 200.0)] {
        let frames = vec![
            Keyframe {
                t_s: 0.0,
                fx,
                fy: 0.0,
            },
            Keyframe {
                t_s: 40.0,
                fx,
                fy: 10.0,
            },
        ];
        let sc = Scenario::new(
            "ramp",
            path.clone(),
            pose_on(&path, start_s, 0.0, 0.0),
            "thesis-ch3",
            Mode::Elastic,
        )
        .unwrap()
        .with_keyframes(frames, Interpolation::Linear)
        .unwrap()
        .with_duration(150.0)
        .unwrap();
        let r = run(&sc).unwrap();
        let last = r.trace.rows.last().unwrap();
        check(
            (last.lateral_error_m, last.lambda),
            12.5,
            &format!("ramped full push, fx={fx}"),
        );
    }
}
