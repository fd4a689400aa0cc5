//! The nearest-point reset (section 4.3.3): angle criterion and every-N
//! variant, logged in the trace.

use cwa_scenario::Scenario;

fn scenario(extra: &str) -> Scenario {
    let text = format!(
        "name = \"r\"\n[path]\ncontrol_points = [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0], [25.0, 5.0], [25.0, 15.0], [25.0, 25.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n[controller]\npreset = \"thesis-nonlinear\"\n{extra}\n[input]\nkeyframes = [{{ t_s = 0.0, fx = 10.0, fy = 0.0 }}, {{ t_s = 2.0, fx = 10.0, fy = -7.0 }}, {{ t_s = 25.0, fx = 10.0, fy = 0.0 }}]\n[sim]\nduration_s = 30.0\n"
    );
    Scenario::parse(&text, "r.toml", None).unwrap()
}

#[test]
fn every_n_samples_resets_on_schedule() {
    let r = cwa_sim::run(&scenario(
        "desired_point = { reset_angle_deg = 0.0, reset_every_n = 100 }",
    ))
    .unwrap();
    let resets: Vec<usize> = r
        .trace
        .rows
        .iter()
        .enumerate()
        .filter(|(_, row)| row.reset)
        .map(|(i, _)| i)
        .collect();
    assert!(resets.len() >= 20, "{}", resets.len());
    assert!(
        resets.windows(2).all(|w| w[1] - w[0] == 100),
        "{:?}",
        &resets[..5]
    );
    assert_eq!(r.summary.resets as usize, resets.len());
    assert!(r
        .trace
        .to_csv()
        .lines()
        .next()
        .unwrap()
        .split(',')
        .any(|c| c == "reset"));
}

#[test]
fn angle_reset_fires_on_the_bend_and_only_then() {
    // The literal law (no exit guard) lets α leave [80°, 100°] on the bend.
    let r = cwa_sim::run(&scenario("singular = { guard = false }")).unwrap();
    assert!(r.summary.resets >= 1, "{}", r.summary.resets);
    // With the guard the integrated point keeps up there, and a tighter
    // threshold still fires.
    let g = cwa_sim::run(&scenario("desired_point = { reset_angle_deg = 88.0 }")).unwrap();
    assert!(g.summary.resets >= 1, "{}", g.summary.resets);
    let off = cwa_sim::run(&scenario("desired_point = { reset_angle_deg = 0.0 }")).unwrap();
    assert_eq!(off.summary.resets, 0);
    // A projected desired point never needs a reset.
    let proj = cwa_sim::run(&scenario("desired_point = { source = \"projection\" }")).unwrap();
    assert_eq!(proj.summary.resets, 0);
}
