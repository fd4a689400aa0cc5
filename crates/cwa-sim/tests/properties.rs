//! Laws of the controller on random paths and random sticks (proptest).

mod common;
use common::*;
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
