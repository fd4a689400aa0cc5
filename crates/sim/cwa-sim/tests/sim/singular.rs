//! Singular starts (section 3.6.5, Fig. 3.22, thesis note 10): the chair turns on
//! the spot, leaves the region and reaches the path.

use crate::common::*;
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
                assert!(
                    rows[leave..].iter().all(|r| !r.singular),
                    "{what}: never re-enters (exit guard)"
                );
                assert_eq!(r.summary.singular_entries, 1, "{what}");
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
fn no_push_no_motion_even_in_the_region() {
    let path = PathBuilder::new().straight(10.0).build().unwrap();
    let r = run_const(
        &path,
        pose_on(&path, 2.0, 0.0, 90f64.to_radians()),
        "chair",
        0.0,
        0.0,
        3.0,
    );
    assert!(r
        .trace
        .rows
        .iter()
        .all(|row| row.v_mps == 0.0 && row.omega_radps == 0.0 && row.singular_case == 0));
}

/// The literal law steers straight back into the region
/// it has just left; the exit guard stops that. Counted by
/// `singular_entries`.
#[test]
fn exit_guard_stops_the_chatter_of_the_literal_law() {
    let path = cwa_path::builder::straight(120.0).unwrap();
    let mut literal_entries = Vec::new();
    for (off, deg) in [(3.0, 85.0), (5.0, 60.0), (5.0, 80.0), (-2.0, -85.0)] {
        let start = pose_on(&path, 2.0, off, f64::to_radians(deg));
        let run_with = |guard: bool| {
            let sc = cwa_scenario::Scenario::new(
                "guard",
                path.clone(),
                start,
                "thesis-ch3",
                cwa_control::Mode::Elastic,
            )
            .unwrap();
            let mut sc = sc
                .with_keyframes(
                    vec![cwa_sim::input::Keyframe {
                        t_s: 0.0,
                        fx: 10.0,
                        fy: 0.0,
                    }],
                    cwa_sim::input::Interpolation::Hold,
                )
                .unwrap()
                .with_duration(60.0)
                .unwrap();
            let mut p = sc.params();
            p.singular.guard = guard;
            sc = sc.with_params(p).unwrap();
            cwa_sim::run(&sc).unwrap()
        };
        let guarded = run_with(true);
        let literal = run_with(false);
        let what = format!("offset {off}, Δθ₀ = {deg}°");
        let starts_inside = u64::from(guarded.trace.rows[0].singular);
        assert!(
            guarded.summary.singular_entries <= starts_inside.max(1),
            "{what}: guarded run entered {} times",
            guarded.summary.singular_entries
        );
        assert!(
            guarded.summary.final_lateral_error_m.abs() < 0.01,
            "{what}: reaches the path"
        );
        literal_entries.push(literal.summary.singular_entries);
    }
    // The literal law re-enters many times from the same starts.
    assert!(
        literal_entries.iter().any(|&n| n > 10),
        "literal entries {literal_entries:?}"
    );
}

/// Cases ② and ④ end to end. A backward push with the
/// chair square to the path: it backs while turning towards the path's
/// forward tangent, leaves the region with its heading forward, then backs
/// along the path (Fig. 3.22, thesis note 7).
#[test]
fn backward_cases_back_while_turning_then_back_along_the_path() {
    let path = cwa_path::builder::straight(30.0).unwrap();
    for (deg, case, fx, fy) in [
        (88.0, 2u8, -8.0, 0.0),
        (-88.0, 4, -8.0, 0.0),
        // F_x = 0: a push to the chair's left while it points left of the
        // path is backward along the path (the thesis's case ② picture).
        (88.0, 2, 0.0, 8.0),
    ] {
        let what = format!("Δθ₀ = {deg}°, fx {fx}, fy {fy}");
        let start = pose_on(&path, 15.0, 0.0, f64::to_radians(deg));
        let r = run_keys(&path, start, "chair", &[(0.0, fx, fy)], 20.0);
        let rows = &r.trace.rows;
        let leave = rows
            .iter()
            .position(|r| !r.singular)
            .unwrap_or_else(|| panic!("{what}: never left the region"));
        assert!(leave > 1, "{what}");
        for row in &rows[..leave] {
            assert_eq!(row.singular_case, case, "{what}");
            assert_eq!(row.omega_radps.signum(), -deg.signum(), "{what}: turn sign");
            assert!(row.v_mps <= 0.0, "{what}: never forward while turning");
        }
        assert!(
            rows[..leave].iter().any(|r| r.v_mps < 0.0),
            "{what}: backs while turning"
        );
        let out = rows[leave].delta_theta_rad.to_degrees().abs();
        assert!(
            out < 80.0,
            "{what}: heading towards the forward tangent, {out}°"
        );
        if fx < 0.0 {
            // Then it backs along the path: the desired point moves back.
            let last = rows.last().unwrap();
            assert!(last.s_d_m < 13.0, "{what}: s_d = {}", last.s_d_m);
            assert!(
                last.delta_theta_rad.abs() < 0.2,
                "{what}: heading kept forward"
            );
            assert!(r.summary.backward_distance_m > 2.0, "{what}");
        }
        assert_eq!(r.summary.singular_entries, 1, "{what}");
    }
}

/// Cases ① and ③ turn on the spot towards the forward
/// tangent, then drive forward.
#[test]
fn forward_cases_turn_on_the_spot_then_drive_forward() {
    let path = cwa_path::builder::straight(30.0).unwrap();
    for (deg, case) in [(88.0, 1u8), (-88.0, 3)] {
        let start = pose_on(&path, 5.0, 0.0, f64::to_radians(deg));
        let r = run_keys(&path, start, "chair", &[(0.0, 8.0, 0.0)], 15.0);
        let rows = &r.trace.rows;
        let leave = rows.iter().position(|r| !r.singular).unwrap();
        assert!(rows[..leave]
            .iter()
            .all(|r| r.singular_case == case && r.v_mps == 0.0));
        assert!(rows.last().unwrap().s_d_m > 10.0, "drives forward");
        assert_eq!(r.summary.backward_distance_m, 0.0);
    }
}

/// Case ② as Fig. 3.22 draws it, and its mirror ④: the chair stands across
/// the path and the only push is sideways (`F_x = 0`), held. The push at the
/// start, `F` to the chair's left (right for ④), is backward along the
/// path; the chair backs while it turns until its heading is `−F`, the
/// start heading turned a quarter turn towards the path's forward tangent
/// (`θ₀ − 90°` for a push to the left, `θ₀ + 90°` to the right), then backs
/// on along the path.
#[test]
fn a_held_sideways_push_turns_the_chair_to_minus_f_then_backs_it_along_the_path() {
    let path = cwa_path::builder::straight(30.0).unwrap(); // along +x
    for (deg, fy, case) in [(88.0f64, 8.0f64, 2u8), (-88.0, -8.0, 4), (90.0, 8.0, 2)] {
        let what = format!("Δθ₀ = {deg}°, fy {fy}");
        let start = pose_on(&path, 15.0, 0.0, deg.to_radians());
        let r = run_keys(&path, start, "chair", &[(0.0, 0.0, fy)], 15.0);
        let rows = &r.trace.rows;
        // −F from the geometry: a quarter turn from the start heading,
        // clockwise for a push to the left.
        let want = (deg - fy.signum() * 90.0).to_radians();
        let err = |row: &cwa_sim::TraceRow| {
            let e = row.heading_rad - want;
            e.sin().atan2(e.cos()).abs()
        };
        let aligned = rows
            .iter()
            .position(|row| err(row) < 0.5f64.to_radians())
            .unwrap_or_else(|| panic!("{what}: never aligned to −F"));
        for row in &rows[..aligned] {
            assert_eq!(row.singular_case, case, "{what} at {} s", row.t_s);
            assert!(row.v_mps <= 0.0, "{what}: never forward while turning");
        }
        let t_aligned = rows[aligned].t_s;
        assert!(t_aligned < 5.0, "{what}: aligned at {t_aligned} s");
        // Then it moves on: backward along the path (−x), at least 2 m in
        // the 4 s after the alignment, and the usual law brings it back onto
        // the path it left while backing round, heading forward (within the
        // small steady offset of the push's normal part, `−F` being 2° off
        // the tangent for a start at 88°).
        let later = rows.iter().find(|row| row.t_s >= t_aligned + 4.0).unwrap();
        let moved = rows[aligned].x_m - later.x_m;
        assert!(moved > 2.0, "{what}: moved {moved} m back along the path");
        let last = rows.last().unwrap();
        assert!(
            last.lateral_error_m.abs() < 0.05 && last.heading_rad.abs() < 2f64.to_radians(),
            "{what}: ends on the path, l = {} m, heading {}°",
            last.lateral_error_m,
            last.heading_rad.to_degrees()
        );
        assert_eq!(r.summary.singular_entries, 1, "{what}");
    }
}

/// Case ③ with `F_x = 0`: pointing right of the path, a push to the chair's
/// left is forward along the path (`f_t = −F_y sin Δθ > 0`). Held in the
/// world, it drives the chair forward once it has turned out of the region.
#[test]
fn a_held_sideways_push_forward_along_the_path_drives_the_chair_forward() {
    let path = cwa_path::builder::straight(30.0).unwrap();
    let start = pose_on(&path, 5.0, 0.0, f64::to_radians(-88.0));
    let r = run_keys(&path, start, "chair", &[(0.0, 0.0, 8.0)], 15.0);
    let rows = &r.trace.rows;
    let leave = rows.iter().position(|r| !r.singular).unwrap();
    assert!(rows[..leave]
        .iter()
        .all(|r| r.singular_case == 3 && r.v_mps == 0.0));
    let last = rows.last().unwrap();
    assert!(last.x_m > 10.0, "drives forward, x = {} m", last.x_m);
    assert_eq!(r.summary.backward_distance_m, 0.0);
    assert_eq!(r.summary.singular_entries, 1);
}
