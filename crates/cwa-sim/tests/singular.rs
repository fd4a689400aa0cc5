//! Singular starts (section 3.6.5, Fig. 3.22, note 10): the chair turns on
//! the spot, leaves the region and reaches the path.

mod common;
use common::*;
use cwa_path::builder::PathBuilder;

#[test]
fn singular_starts_turn_on_the_spot_leave_the_region_and_reach_the_path() {
    let path = PathBuilder::new()
        .straight(6.0)
        .left_turn(8.0, 0.6)
        .straight(12.0)
        .build()
        .unwrap();
    for preset in ["chair", "thesis-ch3"] {
        for deg in [85.0f64, 90.0, 95.0, -90.0] {
            for push in [0.0, 5.0, -5.0] {
                let what = format!("{preset}, Δθ = {deg}°, push {push}");
                let start = pose_on(&path, 2.0, 0.3, deg.to_radians());
                // Push sideways for the first 4 s, then let go.
                let r = run_keys(
                    &path,
                    start,
                    preset,
                    &[(0.0, 8.0, push), (4.0, 8.0, 0.0)],
                    40.0,
                );
                let rows = &r.trace.rows;
                assert!(rows[0].singular, "{what}: starts in the region");
                let leave = rows
                    .iter()
                    .position(|r| !r.singular)
                    .unwrap_or_else(|| panic!("{what}: never left the region"));
                // Pure rotation inside, towards the path direction, within ω_max.
                for row in &rows[..leave] {
                    assert_eq!(row.v_mps, 0.0, "{what}: pure rotation");
                    assert!(row.omega_radps != 0.0);
                    assert_eq!(
                        row.omega_radps.signum(),
                        -deg.signum(),
                        "{what}: turns towards the path direction"
                    );
                    assert!(row.omega_radps.abs() <= r_omega_max(preset) + 1e-12);
                }
                let out = rows[leave].delta_theta_rad.to_degrees().abs();
                assert!(
                    out < 80.0 && out > 70.0,
                    "{what}: leaves just inside the edge, |Δθ| = {out}"
                );
                if preset == "chair" {
                    assert!(
                        rows[leave..].iter().all(|r| !r.singular),
                        "{what}: never re-enters"
                    );
                }
                let last = rows.last().unwrap();
                assert!(
                    last.lateral_error_m.abs() < 0.01,
                    "{what}: reaches the path, error {}",
                    last.lateral_error_m
                );
            }
        }
    }
}

fn r_omega_max(preset: &str) -> f64 {
    cwa_control::preset(preset).unwrap().limits.omega_max_radps
}

#[test]
fn no_stick_no_motion_even_in_the_region() {
    let path = PathBuilder::new().straight(10.0).build().unwrap();
    let r = run_const(
        &path,
        pose_on(&path, 2.0, 0.0, 90f64.to_radians()),
        "chair",
        0.0,
        5.0,
        3.0,
    );
    assert!(r
        .trace
        .rows
        .iter()
        .all(|row| row.v_mps == 0.0 && row.omega_radps == 0.0));
}
