//! Laws of the controller on random paths and random sticks (proptest).

use crate::common::*;
use cwa_control::{preset, ChairLimits, Controller, EpcParams, Mode, Pose2, StickInput};
use cwa_path::{GuidePath, Vec2};
use cwa_sim::unicycle::integrate;
use proptest::prelude::*;
use std::sync::Arc;

/// Random smooth paths: a random walk of 2 m segments turning at most
/// 0.2 rad each, kept when the curvature radius is ≥ 2 m everywhere and
/// the path is at least `min_len_m` long.
fn smooth_path(min_len_m: f64) -> impl Strategy<Value = GuidePath> {
    prop::collection::vec(-0.2f64..0.2, 16..24).prop_filter_map("radius ≥ 2 m", move |turns| {
        let mut pts = vec![Vec2::zeros()];
        let mut h: f64 = 0.0;
        for t in turns {
            h += t;
            let last = pts[pts.len() - 1];
            pts.push(last + Vec2::new(h.cos(), h.sin()) * 2.0);
        }
        let path = GuidePath::new(&pts).ok()?;
        let n = 400;
        let ok =
            (0..=n).all(|i| path.curvature(path.length_m() * i as f64 / n as f64).abs() <= 0.5);
        (ok && path.length_m() >= min_len_m).then_some(path)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// From starts within 1 m and |Δθ| ≤ 60°, no push: below 1 cm after 10 m
    /// of travel, and never NaN.
    #[test]
    fn converges_within_10m_from_any_nearby_start(
        path in smooth_path(30.0),
        s0 in 1.0f64..8.0,
        off in -1.0f64..1.0,
        dth in -60.0f64..60.0,
    ) {
        let start = pose_on(&path, s0, off, dth.to_radians());
        let r = run_const(&path, start, "chair", 10.0, 0.0, 20.0);
        let mut travelled = 0.0;
        let mut checked = false;
        for row in &r.trace.rows {
            prop_assert!(row.v_mps.is_finite() && row.omega_radps.is_finite() && row.lateral_error_m.is_finite());
            if travelled >= 10.0 {
                prop_assert!(row.lateral_error_m.abs() < 0.01, "error {} after {travelled} m", row.lateral_error_m);
                checked = true;
            }
            travelled += row.v_mps.abs() * 0.01;
        }
        prop_assert!(checked, "travelled only {travelled} m");
        prop_assert_eq!(r.summary.singular_steps, 0);
    }

    /// Chair starting on the path, random piecewise-constant sticks (full
    /// sideways pushes, switching as often as every second, forward and
    /// backward): never a singular step, |ω| ≤ ω_max, progress along the
    /// path in the direction driven.
    #[test]
    fn random_sticks_never_make_the_controller_singular(
        path in smooth_path(40.0),
        sticks in prop::collection::vec((-10.0f64..10.0, -10.0f64..10.0, 1.0f64..4.0), 4..12),
    ) {
        let pre = preset("chair").unwrap();
        random_sticks(&path, pre.epc, pre.limits, &sticks)?;
    }

    /// The same with gains four times stiffer (P = 10): without the
    /// approach-angle barrier this chair swings into the singular region;
    /// with it, never.
    #[test]
    fn the_approach_barrier_keeps_stiff_gains_out_of_the_singular_region(
        path in smooth_path(40.0),
        sticks in prop::collection::vec((-10.0f64..10.0, -10.0f64..10.0, 1.0f64..4.0), 4..12),
    ) {
        let pre = preset("chair").unwrap();
        let mut stiff = pre.epc;
        stiff.gains = cwa_control::Gains { p: 10.0, d: 4.0 };
        stiff.elastic.beta = 1.0;
        random_sticks(&path, stiff, pre.limits, &sticks)?;
    }
}

fn random_sticks(
    path: &GuidePath,
    epc: EpcParams,
    limits: ChairLimits,
    sticks: &[(f64, f64, f64)],
) -> Result<(), TestCaseError> {
    let start = pose_on(path, 15.0, 0.0, 0.0);
    let mut c = Controller::new(Arc::new(path.clone()), epc, limits, Mode::Elastic, start).unwrap();
    let mut pose: Pose2 = start;
    let dt = 0.01;
    for &(fx, fy, hold_s) in sticks {
        let s_before = c.s_d_m();
        let mut signed = 0.0;
        let steps = (hold_s / dt) as usize;
        for _ in 0..steps {
            let rep = c.step(pose, StickInput::new(fx, fy), dt);
            prop_assert!(!rep.singular, "singular step at s = {}", rep.s_d_m);
            prop_assert!(rep.command.omega_radps.abs() <= limits.omega_max_radps + 1e-12);
            prop_assert!(rep.command.v_mps.is_finite());
            let tangent = path.sample(rep.s_d_m).tangent_in_world;
            let along = pose.heading_in_world().dot(&tangent);
            signed += rep.command.v_mps * dt * along.signum();
            pose = integrate(pose, rep.command, dt);
        }
        let moved = c.s_d_m() - s_before;
        // Progress: the desired point moves the way the chair drives.
        if signed.abs() > 0.5 {
            prop_assert!(
                moved * signed > 0.0,
                "drove {signed} m along, desired point moved {moved} m"
            );
        }
    }
    Ok(())
}

/// A stick value: mostly in range, sometimes beyond full scale, now and
/// then not a number at all.
fn stick_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -12.0f64..12.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// For every law and every preset, from random starts near a
    /// random path, with random sticks (bad values included) in every mode:
    /// every command is finite, `|v| ≤ v_max`, `|ω| ≤ ω_max`, no wheel
    /// exceeds `wheel_max`, and the speed changes by at most `a_max · dt`
    /// a cycle unless the cycle is a named emergency stop.
    #[test]
    fn every_law_and_preset_keeps_the_limits(
        path in smooth_path(30.0),
        preset_i in 0usize..5,
        law_i in 0usize..4,
        mode_i in 0usize..4,
        wheel_max in prop_oneof![Just(None), (0.4f64..1.3).prop_map(Some)],
        s0 in 2.0f64..20.0,
        off in -2.0f64..2.0,
        dth in -180.0f64..180.0,
        sticks in prop::collection::vec((stick_value(), stick_value(), 0.2f64..3.0), 2..8),
    ) {
        let name = cwa_control::PRESET_NAMES[preset_i];
        let pre = preset(name).unwrap();
        let mut epc = pre.epc;
        epc.law = [cwa_control::Law::Epc, cwa_control::Law::Brent, cwa_control::Law::Nonlinear, cwa_control::Law::Samson][law_i];
        let mode = [Mode::Free, Mode::Constrained, Mode::Elastic, Mode::Auto][mode_i];
        let mut lim = pre.limits;
        if let Some(w) = wheel_max {
            lim.wheel_max_mps = w;
        }
        let start = pose_on(&path, s0, off, dth.to_radians());
        let mut c = Controller::new(Arc::new(path.clone()), epc, lim, mode, start).unwrap();
        let geometry = *c.geometry();
        let dt = 0.01;
        let mut pose = start;
        let mut last_v = 0.0f64;
        for &(fx, fy, hold_s) in &sticks {
            for _ in 0..(hold_s / dt) as usize {
                let rep = c.step(pose, StickInput::new(fx, fy), dt);
                let cmd = rep.command;
                prop_assert!(cmd.v_mps.is_finite() && cmd.omega_radps.is_finite(), "{name} {:?}: {cmd:?}", epc.law);
                prop_assert!(cmd.v_mps.abs() <= lim.v_max_mps + 1e-12);
                prop_assert!(cmd.omega_radps.abs() <= lim.omega_max_radps + 1e-12);
                let w = geometry.wheel_speeds(cmd.v_mps, cmd.omega_radps);
                prop_assert!(w.left_mps.abs().max(w.right_mps.abs()) <= lim.wheel_max_mps + 1e-9);
                if !rep.status.is_emergency_stop() {
                    prop_assert!(
                        (cmd.v_mps - last_v).abs() <= lim.accel_max_mps2 * dt + 1e-12,
                        "{name} {:?} {mode:?}: v {last_v} → {} ({:?}, singular {})",
                        epc.law, cmd.v_mps, rep.status, rep.singular
                    );
                }
                prop_assert!(rep.lateral_error_m.is_finite() && rep.lambda.is_finite());
                last_v = cmd.v_mps;
                pose = integrate(pose, cmd, dt);
            }
        }
    }
}
