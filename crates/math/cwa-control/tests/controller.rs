//! One-step behaviour of the controller: every mode, bad input, no NaN.

use cwa_control::{preset, Command, Controller, InvalidInput, Mode, Pose2, Status, StickInput};
use cwa_path::builder::{left_turn, straight};
use cwa_path::GuidePath;
use proptest::prelude::*;
use std::sync::Arc;

fn controller(path: GuidePath, preset_name: &str, mode: Mode, start: Pose2) -> Controller {
    let p = preset(preset_name).unwrap();
    Controller::new(Arc::new(path), p.epc, p.limits, mode, start).unwrap()
}

#[test]
fn non_finite_input_gives_a_stop_and_an_error_status() {
    let moving = || {
        let mut c = controller(
            straight(10.0).unwrap(),
            "chair",
            Mode::Elastic,
            Pose2::new(1.0, 0.0, 0.0),
        );
        // Get moving first.
        for _ in 0..100 {
            c.step(Pose2::new(1.0, 0.0, 0.0), StickInput::new(10.0, 0.0), 0.01);
        }
        c
    };
    let ok = Pose2::new(1.0, 0.0, 0.0);
    // A bad pose or step: an emergency stop, named.
    for (pose, dt, why) in [
        (Pose2::new(f64::NAN, 0.0, 0.0), 0.01, InvalidInput::Pose),
        (
            Pose2::new(1.0, 0.0, f64::INFINITY),
            0.01,
            InvalidInput::Pose,
        ),
        (ok, f64::NAN, InvalidInput::Dt),
        (ok, -0.01, InvalidInput::Dt),
    ] {
        let mut c = moving();
        let r = c.step(pose, StickInput::new(10.0, 0.0), dt);
        assert_eq!(r.command, Command::STOP);
        assert_eq!(r.status, Status::EmergencyStop(why));
        // After a stop the speed ramps up again from zero.
        let r = c.step(ok, StickInput::new(10.0, 0.0), 0.01);
        assert!(
            (r.command.v_mps - 0.005).abs() < 1e-12,
            "{}",
            r.command.v_mps
        );
    }
    // A bad stick: read as neutral, the chair slows at the deceleration limit.
    for stick in [
        StickInput::new(f64::NAN, 0.0),
        StickInput::new(10.0, f64::NEG_INFINITY),
    ] {
        let mut c = moving();
        let v0 = c.speed_mps();
        let r = c.step(ok, stick, 0.01);
        assert_eq!(r.status, Status::InvalidStick);
        assert!(
            (v0 - r.command.v_mps - 0.5 * 0.01).abs() < 1e-12,
            "{v0} → {}",
            r.command.v_mps
        );
        assert!(r.command.omega_radps.is_finite());
    }
}

#[test]
fn free_mode_maps_the_stick_to_speed_and_turn_rate() {
    let mut c = controller(
        straight(10.0).unwrap(),
        "thesis-ch3",
        Mode::Free,
        Pose2::default(),
    );
    let r = c.step(Pose2::default(), StickInput::new(5.0, -10.0), 0.01);
    assert!((r.command.v_mps - 0.5).abs() < 1e-12);
    assert!(
        (r.command.omega_radps + 5.0).abs() < 1e-12,
        "full right stick: −ω_max"
    );
    let r = c.step(Pose2::default(), StickInput::new(40.0, 3.0), 0.01);
    assert!((r.command.v_mps - 1.0).abs() < 1e-12, "saturated");
    assert!((r.command.omega_radps - 1.5).abs() < 1e-12);
}

#[test]
fn constrained_mode_ignores_the_sideways_push() {
    let path = left_turn(10.0, 1.0).unwrap();
    let start = Pose2::new(1.0, 0.3, 0.2);
    let mut a = controller(path.clone(), "chair", Mode::Constrained, start);
    let mut b = controller(path, "chair", Mode::Constrained, start);
    for _ in 0..50 {
        let ra = a.step(start, StickInput::new(10.0, 10.0), 0.01);
        let rb = b.step(start, StickInput::new(10.0, 0.0), 0.01);
        assert_eq!(ra.command, rb.command);
    }
}

#[test]
fn elastic_mode_pushes_to_the_users_left() {
    let mut c = controller(
        straight(10.0).unwrap(),
        "chair",
        Mode::Elastic,
        Pose2::new(1.0, 0.0, 0.0),
    );
    let mut last = c.step(Pose2::new(1.0, 0.0, 0.0), StickInput::new(10.0, 8.0), 0.01);
    for _ in 0..20 {
        last = c.step(Pose2::new(1.0, 0.0, 0.0), StickInput::new(10.0, 8.0), 0.01);
    }
    assert!(last.command.omega_radps > 0.0 && last.curvature_per_m > 0.0);
    // Backing with the heading kept: to go left the travel direction turns right.
    let mut c = controller(
        straight(10.0).unwrap(),
        "chair",
        Mode::Elastic,
        Pose2::new(5.0, 0.0, 0.0),
    );
    for _ in 0..20 {
        last = c.step(Pose2::new(5.0, 0.0, 0.0), StickInput::new(-10.0, 8.0), 0.01);
    }
    assert!(
        last.command.v_mps < 0.0 && last.command.omega_radps < 0.0,
        "{:?}",
        last.command
    );
}

#[test]
fn auto_mode_runs_at_its_speed_whatever_the_stick() {
    let mut c = controller(
        straight(30.0).unwrap(),
        "chair",
        Mode::Auto,
        Pose2::new(1.0, 0.0, 0.0),
    );
    let mut r = c.step(Pose2::new(1.0, 0.0, 0.0), StickInput::new(0.0, 10.0), 0.01);
    for _ in 0..300 {
        r = c.step(Pose2::new(1.0, 0.0, 0.0), StickInput::new(-3.0, 10.0), 0.01);
    }
    assert!((r.command.v_mps - 0.5).abs() < 1e-12);
    assert!(
        r.command.omega_radps.abs() < 1e-12,
        "no normal force in Auto Mode"
    );
}

#[test]
fn guided_chair_stops_at_the_end_of_the_path() {
    let mut c = controller(
        straight(5.0).unwrap(),
        "chair",
        Mode::Elastic,
        Pose2::new(5.0, 0.0, 0.0),
    );
    let r = c.step(Pose2::new(5.0, 0.0, 0.0), StickInput::new(10.0, 0.0), 0.01);
    assert_eq!(r.command.v_mps, 0.0);
    assert_eq!(r.status, Status::EndOfPath);
    // Backing away from the end is allowed.
    let r = c.step(Pose2::new(5.0, 0.0, 0.0), StickInput::new(-10.0, 0.0), 0.01);
    assert!(r.command.v_mps < 0.0);
}

proptest! {
    /// For any finite input the command is finite and within the limits.
    #[test]
    fn no_nan_and_within_limits_for_any_finite_input(
        preset_name in prop::sample::select(vec!["chair", "thesis-ch3", "thesis-h2"]),
        mode in prop::sample::select(vec![Mode::Free, Mode::Constrained, Mode::Elastic, Mode::Auto]),
        x in -1e6f64..1e6, y in -1e6f64..1e6, h in -1e3f64..1e3,
        fx in -1e9f64..1e9, fy in -1e9f64..1e9, dt in 1e-6f64..1.0,
        near in any::<bool>(),
    ) {
        let path = left_turn(5.0, 2.0).unwrap();
        let pose = if near { Pose2::new(x * 1e-6, y * 1e-6, h) } else { Pose2::new(x, y, h) };
        let mut c = controller(path, preset_name, mode, pose);
        let lim = *c.limits();
        for _ in 0..3 {
            let r = c.step(pose, StickInput::new(fx, fy), dt);
            prop_assert!(r.command.v_mps.is_finite() && r.command.omega_radps.is_finite());
            prop_assert!(r.command.v_mps.abs() <= lim.v_max_mps + 1e-12);
            prop_assert!(r.command.omega_radps.abs() <= lim.omega_max_radps + 1e-12);
            prop_assert!(r.lambda.is_finite() && r.s_d_m.is_finite() && r.lateral_error_m.is_finite());
        }
    }
}
