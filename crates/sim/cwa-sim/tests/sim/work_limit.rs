//! Worlds as large as a map: a run whose worst-case work is bounded is
//! accepted and completes; one that could run for days is refused with a
//! message naming the keys to change.

use cwa_scenario::Scenario;
use cwa_sim::run;

/// 10 000 circles of 5 cm on a 0.4 m grid over 40 m × 40 m, a ring of 360
/// beams × 64 rays at 1 kHz, 1 ms steps for `duration_s`.
fn crowded(duration_s: f64) -> String {
    let mut t = format!(
        "name = \"crowded\"\n\
         [path]\ncontrol_points = [[0.2, 0.2], [4.2, 0.2], [8.2, 0.2]]\n\
         [start]\nx_m = 0.2\ny_m = 0.2\n\
         [sim]\ndt_s = 0.001\nduration_s = {duration_s}\n\
         [sensors]\ncount = 360\nspacing_deg = 1.0\nrays_per_beam = 64\nupdate_hz = 1000.0\n\
         [world]\n"
    );
    for i in 0..100 {
        for j in 0..100 {
            t.push_str(&format!(
                "[[world.obstacles]]\nshape = \"circle\"\nx_m = {}\ny_m = {}\nradius_m = 0.05\n",
                -20.0 + 0.4 * i as f64,
                -20.0 + 0.4 * j as f64
            ));
        }
    }
    t
}

#[test]
fn ten_thousand_circles_and_a_dense_ring_for_ten_steps_is_accepted_and_completes() {
    let sc = Scenario::parse(&crowded(0.01), "crowded.toml", None).unwrap();
    assert_eq!(sc.world().obstacles().len(), 10_000);
    let r = run(&sc).unwrap();
    assert_eq!(r.trace.rows.len(), 10);
    // The chair sits among the circles: its clearance is that of the grid
    // (the nearest circle centre 0.2 m beyond the footprint's side).
    assert!(r.trace.rows[0].min_clearance_m.is_finite());
}

#[test]
fn the_same_world_and_ring_for_a_day_is_refused_naming_the_keys_to_change() {
    let e = Scenario::parse(&crowded(10_000.0), "crowded.toml", None)
        .unwrap_err()
        .to_string();
    for key in [
        "sim.duration_s",
        "sensors.update_hz",
        "sensors.rays_per_beam",
        "sensors.count",
    ] {
        assert!(e.contains(key), "{key} in: {e}");
    }
    assert!(e.contains("obstacle tests"), "{e}");
}

#[test]
fn a_long_run_with_the_default_ring_among_ten_thousand_circles_is_accepted() {
    // An hour at 10 ms, 24 sensors × 5 rays at 10 Hz: bounded.
    let text = crowded(3600.0)
        .replace("dt_s = 0.001", "dt_s = 0.01")
        .replace(
            "count = 360\nspacing_deg = 1.0\nrays_per_beam = 64\nupdate_hz = 1000.0\n",
            "",
        );
    Scenario::parse(&text, "crowded.toml", None).unwrap();
}
