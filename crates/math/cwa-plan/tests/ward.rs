//! The example ward: from the corridor through the 0.8 m door to beside
//! the bed, checked independently every centimetre against the map's cells.

mod independent;

use cwa_plan::{plan, PlanParams, PlanPose};
use cwa_world::Footprint;

/// The example ward, its files compiled in (the maths floor reads none).
fn ward() -> cwa_map::OccupancyGrid {
    cwa_map::Map::from_yaml_and_image(
        include_str!("../../../../examples/maps/ward.yaml"),
        "ward.yaml",
        include_bytes!("../../../../examples/maps/ward.pgm"),
        "ward.pgm",
    )
    .unwrap()
    .grid
}

#[test]
#[allow(
    clippy::disallowed_methods,
    reason = "the test prints how long the plan took; the plan itself reads no clock"
)]
fn the_ward_path_passes_the_door_within_its_bounds() {
    let grid = ward();
    let fp = Footprint::default();
    let params = PlanParams::default();
    let t = std::time::Instant::now();
    let planned = plan(
        &grid,
        &fp,
        &PlanPose::from_deg(1.5, 1.2, 0.0),
        &PlanPose::from_deg(9.5, 4.4, 0.0),
        &params,
    )
    .unwrap();
    eprintln!(
        "{:?}: {} expansions, {} fits, {:?}",
        t.elapsed(),
        planned.expansions,
        planned.fits,
        planned.check
    );
    let path = &planned.path;
    // Through the door: somewhere on the path y crosses the wall's
    // middle with x within the door.
    let n = (path.length_m() / 0.01) as usize;
    let crossing = (0..n)
        .map(|k| path.position(k as f64 * 0.01))
        .find(|p| (p.y - 2.575).abs() < 0.01)
        .expect("the path crosses the wall's line");
    assert!((5.6..6.4).contains(&crossing.x), "crosses at {crossing:?}");
    let found = independent::check(&grid, path, fp.length_m, fp.width_m, fp.offset_m);
    eprintln!("independent: {found:?}");
    assert!(found.min_clearance_m >= params.margin_m - 1e-9, "{found:?}");
    assert!(
        found.max_kappa_per_m <= params.kappa_max_per_m + 0.01,
        "{found:?}"
    );
    // The ends are the poses asked, headings included.
    let (a, b) = (path.sample(0.0), path.sample(path.length_m()));
    assert!(
        (a.position_in_world.x - 1.5).abs() < 1e-9 && (b.position_in_world.y - 4.4).abs() < 1e-9
    );
    assert!(a.tangent_in_world.y.abs() < 1e-6 && b.tangent_in_world.y.abs() < 1e-6);
    // The planner's own figures agree with the independent ones.
    assert!((planned.check.min_clearance_m - found.min_clearance_m).abs() < 1e-3);
}

#[test]
fn requests_with_nothing_to_plan_are_refused_at_once_with_their_reason() {
    let grid = ward();
    let fp = Footprint::default();
    let params = PlanParams::default();
    let here = PlanPose::from_deg(1.5, 1.2, 0.0);
    let cases = [
        (here, PlanPose::from_deg(1.5, 1.2, 0.0), "from the start"),
        (here, PlanPose::from_deg(1.51, 1.2, 0.0), "from the start"),
        (
            PlanPose::from_deg(1e18, 1.2, 0.0),
            here,
            "start (1000000000000000000.00, 1.20) is outside the map",
        ),
        (
            here,
            PlanPose::from_deg(-3.0, 1.2, 0.0),
            "goal (-3.00, 1.20) is outside the map",
        ),
    ];
    for (from, to, says) in cases {
        // These reasons are given before any search is run.
        let e = plan(&grid, &fp, &from, &to, &params)
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{says}: {e}");
    }
    // A map larger than the planner takes is refused before its fields
    // are allocated.
    let side = 4097;
    let origin = cwa_map::MapOrigin {
        x_m: 0.0,
        y_m: 0.0,
        yaw_rad: 0.0,
    };
    let big = cwa_map::OccupancyGrid::new(side, side, 0.05, origin, vec![0; side * side]).unwrap();
    let e = plan(
        &big,
        &fp,
        &here,
        &PlanPose::from_deg(9.0, 1.2, 0.0),
        &params,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("crop the map"), "{e}");
}
