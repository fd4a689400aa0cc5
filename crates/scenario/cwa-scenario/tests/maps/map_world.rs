//! `[world] map`: a ROS map as the world, seen by the clearance and the sonar.

use cwa_scenario::Scenario;
use cwa_world::{Echo, UltrasonicRing};
use std::path::Path;

fn ward_scenario(extra: &str) -> Result<Scenario, cwa_scenario::ScenarioError> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/scenarios");
    let text = format!(
        "name = \"map\"\n[path]\ncontrol_points = [[1.5, 1.2], [5.0, 1.2]]\n[start]\nx_m = 1.5\ny_m = 1.2\nheading_deg = 0.0\n[world]\n{extra}\n"
    );
    Scenario::parse(&text, "map.toml", Some(&dir))
}

#[test]
fn the_sonar_sees_the_maps_walls_where_the_yaml_puts_them() {
    let sc = ward_scenario("map = \"../maps/ward.yaml\"").unwrap();
    let mut ring = UltrasonicRing::new(sc.sensors()).unwrap();
    let (x, y) = (3.0, 1.2);
    let echoes: Vec<Echo> = ring
        .scan(sc.world(), cwa_path::Vec2::new(x, y), 0.0)
        .to_vec();
    let r = sc.sensors().mount_radius_m;
    // The sensors straight left and straight right: the corridor's walls
    // (the ward's description: the room's wall from y = 2.5 m, the outer
    // wall up to y = 0.1 m), less the mount radius; a cell is 5 cm.
    for (want_angle, wall_distance_m) in [(90f64, 2.5 - y), (-90f64, y - 0.1)] {
        let i = (0..echoes.len())
            .find(|&i| {
                let a = ring.sensor_angle_rad(i).to_degrees();
                ((a - want_angle + 540.0) % 360.0 - 180.0).abs() < 1e-6
            })
            .unwrap();
        let got = echoes[i].range_m().unwrap();
        assert!(
            (got - (wall_distance_m - r)).abs() < 0.01,
            "sensor at {want_angle}°: {got} m, the wall at {wall_distance_m} m"
        );
    }
    // The clearance of the chair to the map: the footprint (0.65 m wide)
    // between the walls 2.4 m apart.
    let c = sc
        .world()
        .clearance(&sc.footprint(), cwa_path::Vec2::new(x, y), 0.0);
    let want = (y - 0.1 - 0.325).min(2.5 - y - 0.325);
    assert!((c.min_m - want).abs() < 1e-9, "{} vs {want}", c.min_m);
    assert!(sc.map().is_some());
}

#[test]
fn a_map_that_cannot_be_read_is_named_under_world_map() {
    for (extra, says) in [
        ("map = \"../maps/none.yaml\"", "none.yaml"),
        ("map = \"10_ward_map.toml\"", "10_ward_map.toml"),
    ] {
        let e = ward_scenario(extra).unwrap_err().to_string();
        assert!(e.contains("world.map") && e.contains(says), "{e}");
    }
}
