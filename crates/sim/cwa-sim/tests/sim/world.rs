//! The world in the simulator: clearance, sensors, obstacle and feedback
//! force in the trace; determinism; the feedback force never moves the chair.

use cwa_scenario::Scenario;
use cwa_sim::run;
use std::path::Path;

fn example(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../examples/scenarios")
            .join(name),
    )
    .unwrap()
}

#[test]
fn the_wall_approach_raises_the_obstacle_force_as_the_chair_closes_in() {
    let sc = Scenario::parse(&example("07_wall_approach.toml"), "07", None).unwrap();
    let r = run(&sc).unwrap();
    let rows = &r.trace.rows;
    // Far from the wall: no force; at the end, the force pushes back (−x).
    assert_eq!(rows[0].f_ob_in_chair, [0.0, 0.0]);
    let last = rows.last().unwrap();
    assert!(
        last.f_ob_in_chair[0] < -0.5 && last.f_ob_in_chair[1].abs() < 1e-9,
        "{:?}",
        last.f_ob_in_chair
    );
    // Constrained Mode on the path: no path-error force, so F_FB = F_ob.
    assert!((last.f_fb_in_chair[0] - last.f_ob_in_chair[0]).abs() < 1e-12);
    assert!(rows
        .iter()
        .all(|r| (r.f_fb_in_chair[0].powi(2) + r.f_fb_in_chair[1].powi(2)).sqrt() <= 2.5 + 1e-12));
    // Clearance falls monotonically while driving at the wall.
    assert!(rows
        .windows(2)
        .all(|w| w[1].min_clearance_m <= w[0].min_clearance_m + 1e-12));
    let s = &r.summary;
    assert!(!s.collided && s.first_collision_t_s.is_none());
    assert!((s.min_clearance_m.unwrap() - 0.15).abs() < 0.01);
    assert!(s.final_front_to_target_m.unwrap() < 0.0);
    let sensors = r.sensors.expect("sensors_csv = true");
    assert!(sensors.rows.len() >= 150, "10 Hz for 16 s");
    assert!(sensors.to_csv().starts_with("t_s,s00_m,s01_m"));
}

#[test]
fn driving_into_the_wall_is_detected_with_its_time() {
    let text = example("07_wall_approach.toml").replace("{ t_s = 12.0, fx = 0.0, fy = 0.0 },", "");
    let r = run(&Scenario::parse(&text, "07-crash", None).unwrap()).unwrap();
    assert!(r.summary.collided);
    let t = r.summary.first_collision_t_s.unwrap();
    assert!(t > 12.0 && t < 14.5, "{t}");
    // The chair stops against the wall (it does not drive through it).
    assert!(r.summary.min_clearance_m.unwrap() <= 1e-6);
    let last = r.trace.rows.last().unwrap();
    assert!(
        (0.0..=1e-6).contains(&last.min_clearance_m),
        "{}",
        last.min_clearance_m
    );
}

#[test]
fn the_feedback_force_never_moves_the_chair() {
    let with = example("08_obstacle_before_doorway.toml");
    let i = with.find("[world]").unwrap();
    let j = with.find("[sim]").unwrap();
    let without = format!("{}{}", &with[..i], &with[j..]);
    let a = run(&Scenario::parse(&with, "with", None).unwrap()).unwrap();
    let b = run(&Scenario::parse(&without, "without", None).unwrap()).unwrap();
    assert_eq!(a.trace.rows.len(), b.trace.rows.len());
    for (x, y) in a.trace.rows.iter().zip(&b.trace.rows) {
        assert_eq!(
            (x.x_m, x.y_m, x.heading_rad, x.v_mps, x.omega_radps),
            (y.x_m, y.y_m, y.heading_rad, y.v_mps, y.omega_radps)
        );
    }
    assert!(
        a.trace.rows.iter().any(|r| r.f_ob_in_chair != [0.0, 0.0]),
        "the bin was felt"
    );
}

#[test]
fn same_scenario_and_seed_same_trace_with_noisy_sensors() {
    let text = format!(
        "{}\n[sensors]\nnoise_sigma_m = 0.03\ndropout_probability = 0.2\nseed = 9\n",
        example("08_obstacle_before_doorway.toml")
    );
    let a = run(&Scenario::parse(&text, "a", None).unwrap())
        .unwrap()
        .trace
        .to_csv();
    let b = run(&Scenario::parse(&text, "b", None).unwrap())
        .unwrap()
        .trace
        .to_csv();
    assert_eq!(a, b);
    let c = run(&Scenario::parse(&text.replace("seed = 9", "seed = 10"), "c", None).unwrap())
        .unwrap()
        .trace
        .to_csv();
    assert_ne!(a, c, "the seed matters");
}

#[test]
fn bad_world_definitions_name_the_obstacle_and_key() {
    let base = example("08_obstacle_before_doorway.toml");
    let cases = [
        (
            base.replace("radius_m = 0.3", "radius_m = -0.3"),
            "obstacle bin",
        ),
        (
            base.replace("x_m = 4.0, y_m = 0.45", "x_m = nan, y_m = 0.45"),
            "obstacle bin",
        ),
        (
            base.replace(
                "length_m = 0.15, width_m = 0.3 },\n  { name = \"right",
                "length_m = 0.0, width_m = 0.3 },\n  { name = \"right",
            ),
            "obstacle left door post",
        ),
        (
            base.replace("[sim]", "[obstacle_force]\nk_per_m = 3.0\n[sim]"),
            "obstacle_force.k_per_m",
        ),
        (
            base.replace("[sim]", "[sensors]\ncount = 0\n[sim]"),
            "sensors.count",
        ),
        (
            base.replace("[sim]", "[footprint]\nwidth_m = -1.0\n[sim]"),
            "footprint.width_m",
        ),
        (
            base.replace("shape = \"circle\"", "shape = \"blob\""),
            "world",
        ),
        (base.replace("[sim]", "[world.extra]\n[sim]"), "world"),
    ];
    for (text, want) in cases {
        let e = Scenario::parse(&text, "case2.toml", None)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("case2.toml") && e.contains(want),
            "{want}: {e}"
        );
    }
    let e = Scenario::parse(
        &example("07_wall_approach.toml")
            .replace("target_line = \"target\"", "target_line = \"finish\""),
        "w.toml",
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("world.target_line") && e.contains("finish"),
        "{e}"
    );
}

/// The security region (Fig. 5.10). A round obstacle
/// dead ahead on a straight path: the chair is first in danger when its
/// VCP comes within r_s of the obstacle's surface, which a closed form
/// gives (`x_c − ρ − r_s` at 1 m/s), to within one 10 Hz sensor update.
#[test]
fn danger_starts_when_an_echo_enters_the_security_region() {
    let text = r#"
name = "danger"
[path]
control_points = [[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]]
[start]
x_m = 0.0
y_m = 0.0
[controller]
mode = "constrained"
[chair]
accel_max_mps2 = 100.0
[input]
keyframes = [{ t_s = 0.0, fx = 10.0, fy = 0.0 }]
[sim]
duration_s = 4.0
[world]
obstacles = [{ name = "post", shape = "circle", x_m = 5.0, y_m = 0.0, radius_m = 0.2 }]
"#;
    let sc = Scenario::parse(text, "danger", None).unwrap();
    let r_s = sc.obstacle_force().r_s_m;
    let r = run(&sc).unwrap();
    let t = r.summary.first_danger_t_s.expect("in danger at some time");
    // The VCP is at x = t (1 m/s, the speed reached at once).
    let closed = 5.0 - 0.2 - r_s;
    assert!(
        t >= closed - 0.011 && t <= closed + 0.1 + 0.011,
        "{t} vs {closed}"
    );
    let rows = &r.trace.rows;
    assert!(rows
        .iter()
        .take_while(|x| x.t_s < closed - 0.011)
        .all(|x| !x.danger));
    assert!(rows
        .iter()
        .filter(|x| x.t_s > closed + 0.2)
        .all(|x| x.danger));
    assert_eq!(
        r.summary.danger_steps,
        rows.iter().filter(|x| x.danger).count() as u64
    );
    assert!(r
        .trace
        .to_csv()
        .lines()
        .next()
        .unwrap()
        .contains(",singular_case,danger,"));
    // No obstacle, never in danger.
    let calm = text.replace(
        r#"obstacles = [{ name = "post", shape = "circle", x_m = 5.0, y_m = 0.0, radius_m = 0.2 }]"#,
        "",
    );
    let r = run(&Scenario::parse(&calm, "calm", None).unwrap()).unwrap();
    assert_eq!(
        (r.summary.danger_steps, r.summary.first_danger_t_s),
        (0, None)
    );
}

/// One mapping from the device's units to the stick, so
/// full deflection of the force-feedback joystick is full speed.
#[test]
fn full_device_deflection_gives_full_speed() {
    use cwa_control::{preset, Controller, Mode, Pose2, StickInput};
    use cwa_world::feedback::stick_from_device;
    use std::sync::Arc;
    let path = Arc::new(cwa_path::builder::straight(50.0).unwrap());
    for name in cwa_control::PRESET_NAMES {
        let pre = preset(name).unwrap();
        // Handle fully forward: Y = −1000 (thesis note 12: Y down).
        let f =
            stick_from_device(0.0, -1000.0, pre.epc.stick.fx_max, pre.epc.stick.fy_max).unwrap();
        for mode in [Mode::Free, Mode::Constrained, Mode::Elastic] {
            let mut c = Controller::new(
                path.clone(),
                pre.epc,
                pre.limits,
                mode,
                Pose2::new(1.0, 0.0, 0.0),
            )
            .unwrap();
            let mut v: f64 = 0.0;
            for _ in 0..1000 {
                v = c
                    .step(Pose2::new(1.0, 0.0, 0.0), StickInput::new(f.x, f.y), 0.01)
                    .command
                    .v_mps;
            }
            assert!(
                (v - pre.limits.v_max_mps).abs() < 1e-9,
                "{name} {mode:?}: v = {v}"
            );
        }
        // Fully left: X = −1000 gives the full sideways stick.
        let f =
            stick_from_device(-1000.0, 0.0, pre.epc.stick.fx_max, pre.epc.stick.fy_max).unwrap();
        assert_eq!((f.x, f.y), (0.0, pre.epc.stick.fy_max), "{name}");
    }
}
