//! `cwa ros2` beside `cwa ros2-sim`, and beside Cyclone DDS
//! playing the robot, each test inside a network namespace of its own that
//! holds nothing but loopback (`unshare -n`, as root), so no DDS traffic
//! can leave the machine. Without `unshare` (not root) the tests say so and
//! pass, unless `CWA_REQUIRE_ROS2=1` (as `.ci/run` sets): then they fail.
#![cfg(feature = "ros2")]

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::support;

fn cwa() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_cwa"))
}

fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("ros2", name)
}

/// Whether a private network namespace can be made here.
fn namespaces() -> bool {
    let ok = Command::new("unshare")
        .args(["-n", "true"])
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var("CWA_REQUIRE_ROS2").is_err(),
            "CWA_REQUIRE_ROS2 is set but `unshare -n` fails (root is needed)"
        );
        eprintln!("skipped: `unshare -n` is not available (root is needed); DDS is never run outside a private namespace");
    }
    ok
}

/// Runs `script` in a new network namespace with only `lo`, up, with
/// multicast (the DDS discovery), in `dir`.
fn in_netns(dir: &Path, script: &str) -> std::process::Output {
    let setup = "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && \
                 test \"$(ip -o link | wc -l)\" = 1 || { echo 'the namespace holds more than lo' >&2; exit 97; }; ";
    Command::new("timeout")
        .args(["120", "unshare", "-n", "sh", "-c"])
        .arg(format!("{setup}{script}"))
        .current_dir(dir)
        .output()
        .unwrap()
}

struct Row {
    t: f64,
    x: f64,
    y: f64,
    v: f64,
    fx: f64,
    fy: f64,
    lateral: f64,
    /// |F_ob|, N.
    fob: f64,
}

/// The replayed trace of a recorded session (`cwa replay --out`), which
/// must be bit-identical.
fn replayed(dir: &Path, rec: &str) -> Vec<Row> {
    let csv = support::replayed_trace(
        &dir.join(rec).join("session.mcap"),
        &dir.join(format!("{rec}-replayed")),
    );
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (ox, oy) = (col("f_ob_x"), col("f_ob_y"));
    let (t, x, y, v, fx, fy, l) = (
        col("t_s"),
        col("x_m"),
        col("y_m"),
        col("v_mps"),
        col("fx"),
        col("fy"),
        col("lateral_error_m"),
    );
    lines
        .map(|line| {
            let f: Vec<f64> = line
                .split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect();
            Row {
                t: f[t],
                x: f[x],
                y: f[y],
                v: f[v],
                fx: f[fx],
                fy: f[fy],
                lateral: f[l],
                fob: f[ox].hypot(f[oy]),
            }
        })
        .collect()
}

fn sh(p: &Path) -> String {
    format!("'{}'", p.display())
}

/// `cwa ros2-sim` with the Joy script `joy` and `sim_args`, beside `cwa
/// ros2` with `node_args` recording to `dir/rec`, in one namespace; the
/// node's stderr (it must exit 0).
fn sim_and_node(dir: &Path, joy: &str, sim_args: &str, node_args: &str) -> String {
    std::fs::write(dir.join("joy.toml"), joy).unwrap();
    let b = sh(&cwa());
    let o = in_netns(
        dir,
        &format!(
            "{b} ros2-sim --joy-script joy.toml {sim_args} > sim.out 2> sim.err & \
             {b} ros2 {node_args} --record rec --http 127.0.0.1:0 > node.out 2> node.err; s=$?; wait; exit $s"
        ),
    );
    let err = std::fs::read_to_string(dir.join("node.err")).unwrap_or_default();
    assert!(
        o.status.success(),
        "{}\n{err}",
        String::from_utf8_lossy(&o.stderr)
    );
    err
}

#[test]
fn two_processes_follow_deviate_return_and_stop() {
    if !namespaces() {
        return;
    }
    let dir = temp_dir("follow");
    // Forward from 1 s, pushed right 5–8 s, let go, and the Joy stops at 14 s.
    sim_and_node(
        &dir,
        "rate_hz = 50\nduration_s = 14.0\nat_end = \"silent\"\nkeyframes = [\n  { t_s = 0.0, fx = 0.0, fy = 0.0 },\n  { t_s = 1.0, fx = 6.0, fy = 0.0 },\n  { t_s = 5.0, fx = 6.0, fy = -8.0 },\n  { t_s = 8.0, fx = 6.0, fy = 0.0 },\n]\n",
        "--duration-s 19",
        "--duration-s 18",
    );
    let sim = std::fs::read_to_string(dir.join("sim.out")).unwrap();
    assert!(sim.contains("0 refused"), "{sim}");
    let rows = replayed(&dir, "rec");
    assert!(rows.len() > 1500, "{} cycles", rows.len());
    // It follows the path while pushed straight forward.
    let straight: Vec<&Row> = rows
        .iter()
        .filter(|r| r.fx > 0.0 && r.fy == 0.0 && r.v > 0.3)
        .collect();
    assert!(!straight.is_empty());
    let first_push = rows
        .iter()
        .position(|r| r.fy < 0.0)
        .expect("the sideways push arrived");
    assert!(
        rows[..first_push].iter().all(|r| r.lateral.abs() < 0.02),
        "on the path before the push"
    );
    // It deviates on the sideways stick (right: negative)...
    let push_end = first_push + rows[first_push..].iter().position(|r| r.fy == 0.0).unwrap();
    let deepest = rows[first_push..push_end]
        .iter()
        .map(|r| r.lateral)
        .fold(0.0, f64::min);
    assert!(deepest < -0.5, "deviated {deepest} m");
    // ...and returns when let go.
    let returned = rows[push_end..]
        .iter()
        .find(|r| r.lateral.abs() < 0.05)
        .expect("returned");
    assert!(returned.t - rows[push_end].t < 8.0);
    assert!(returned.x > rows[push_end].x);
    // The Joy stops: stale after 250 ms, then the ramp at 0.5 m/s² from
    // 0.6 m/s (1.2 s): at rest within 1.95 s of the last stick.
    let last = rows.iter().rposition(|r| r.fx != 0.0).unwrap();
    let t_last = rows[last].t;
    let rest = rows[last..]
        .iter()
        .find(|r| r.v == 0.0)
        .expect("it stopped");
    assert!(
        rest.t - t_last <= 0.25 + 1.2 + 0.5,
        "at rest {:.2} s after the last stick",
        rest.t - t_last
    );
    assert!(rows.last().unwrap().v == 0.0 && rows.last().unwrap().y.is_finite());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_path_replaces_the_guide_path_and_a_bad_one_is_refused() {
    if !namespaces() {
        return;
    }
    let dir = temp_dir("path");
    // Forward 1–4 s, at rest 4–7 s (the new path applies), forward again.
    let err = sim_and_node(
        &dir,
        "rate_hz = 50\nduration_s = 30.0\nat_end = \"neutral\"\nkeyframes = [\n  { t_s = 0.0, fx = 0.0, fy = 0.0 },\n  { t_s = 1.0, fx = 6.0, fy = 0.0 },\n  { t_s = 4.0, fx = 0.0, fy = 0.0 },\n  { t_s = 7.0, fx = 6.0, fy = 0.0 },\n]\n",
        "--duration-s 14 --publish-path '2=5,5' --publish-path '3=0,0;nan,1;4,0' --publish-path '4.5=0,0;3,0;6,1.5;9,1.5'",
        "--duration-s 13",
    );
    assert!(
        err.contains("set_guide_path: message ignored (poses: needs 2–10000 poses, got 1)"),
        "{err}"
    );
    assert!(
        err.contains(
            "set_guide_path: message ignored (poses[1].pose.position.x: NaN is not finite)"
        ),
        "{err}"
    );
    assert!(err.contains("a new guide path (4 poses"), "{err}");
    // The recording holds the restart: the replay is bit-identical, and
    // the chair ends on the new path (y → 1.5 m), not the old one (y = 0).
    let rows = replayed(&dir, "rec");
    let end = rows.last().unwrap();
    assert!(end.y > 0.5 && end.x > 3.0, "({}, {})", end.x, end.y);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn cyclone_dds_plays_the_robot() {
    if !namespaces() {
        return;
    }
    let has = Command::new("python3")
        .args(["-c", "import cyclonedds.domain"])
        .status()
        .is_ok_and(|s| s.success());
    if !has {
        assert!(
            std::env::var("CWA_REQUIRE_ROS2").is_err(),
            "CWA_REQUIRE_ROS2 is set but Python's cyclonedds is missing (pip install cyclonedds)"
        );
        eprintln!("skipped: Python's cyclonedds is not installed");
        return;
    }
    let dir = temp_dir("cyclone");
    std::fs::write(
        dir.join("cyclone.xml"),
        "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\" multicast=\"true\"/></Interfaces></General></Domain></CycloneDDS>\n",
    )
    .unwrap();
    let robot = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../adapters/cwa-ros2/tests/cyclone_robot.py");
    // /state needs the run's token: a token file the test writes, 0600.
    let token = "ros2-test-token-0123456789abcdef0123";
    {
        use std::io::Write;
        use std::os::unix::fs::OpenOptionsExt;
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(dir.join("token"))
            .unwrap();
        writeln!(f, "{token}").unwrap();
    }
    let b = sh(&cwa());
    let o = in_netns(
        &dir,
        &format!(
            "CYCLONEDDS_URI=file://{}/cyclone.xml python3 {} 10 7 > robot.json 2> robot.err & \
             (sleep 5; python3 -c 'import urllib.request as u; print(u.urlopen(u.Request(\"http://127.0.0.1:8080/state\", headers={{\"Authorization\": \"Bearer {token}\"}})).read().decode())' > state.json) & \
             {b} ros2 --duration-s 10 --set 'ros2.sonar=\"none\"' --set 'ros2.frames.path=\"odom\"' --record rec --http 127.0.0.1:8080 --token-file token > node.out 2> node.err; s=$?; wait; exit $s",
            dir.display(),
            sh(&robot)
        ),
    );
    let err = std::fs::read_to_string(dir.join("robot.err")).unwrap_or_default();
    assert!(
        o.status.success(),
        "{}\n{err}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json = std::fs::read_to_string(dir.join("robot.json")).unwrap();
    let v: Vec<f64> = [
        "\"cmd_vel\": ",
        "\"max_v\": ",
        "\"x\": ",
        "\"last_v\": ",
        "\"zero_after_stop_s\": ",
    ]
    .iter()
    .map(|k| {
        let i = json.find(k).unwrap() + k.len();
        json[i..]
            .split([',', '}'])
            .next()
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    })
    .collect();
    // Cyclone read cwa's Twist and drove with it: the Joy's forward 0.5 is
    // half of v_max = 1 m/s.
    assert!(v[0] > 100.0, "{json}");
    assert!((v[1] - 0.5).abs() < 1e-9, "{json}");
    assert!(v[2] > 2.0, "{json}");
    // The odometry stopped at 7 s: stale after 200 ms, then the ramp from
    // 0.5 m/s at 0.5 m/s² (1 s): cmd_vel at zero within 1.7 s, and held.
    assert_eq!(v[3], 0.0, "{json}");
    assert!(v[4] <= 0.2 + 1.0 + 0.5, "{json}");
    // The NaN odometry and NaN joy of 3 s were ignored and reported.
    let node = std::fs::read_to_string(dir.join("node.err")).unwrap();
    assert!(
        node.contains(
            "ros2: odom: message ignored (pose.pose.position.x: NaN is not finite); 1 so far"
        ),
        "{node}"
    );
    assert!(
        node.contains("ros2: joy: message ignored (axes[0]: NaN is not finite); 1 so far"),
        "{node}"
    );
    // /state (the namespace is private: a fixed port is safe) shows the
    // chair driven by the joy topic; the GUI can watch, not drive.
    let state = std::fs::read_to_string(dir.join("state.json")).unwrap();
    assert!(state.contains("\"client\":\"0.0.0.0:0\""), "{state}");
    assert!(state.contains("\"safety\":\"ok\""), "{state}");
    // cwa's side: the same session replays bit for bit from its recording.
    let rows = replayed(&dir, "rec");
    assert!(rows.iter().any(|r| (r.v - 0.5).abs() < 1e-9));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_switch_on_inhibit_applies_to_joy_with_twist_stamped_and_a_scan() {
    if !namespaces() {
        return;
    }
    let dir = temp_dir("inhibit");
    // The stick is pushed from the first Joy: the chair must not move until
    // it has been at neutral (3–4 s). Both ends use TwistStamped and the
    // sonar as one LaserScan.
    let sets = "--set ros2.twist_stamped=true --set 'ros2.sonar=\"scan\"'";
    sim_and_node(
        &dir,
        "rate_hz = 50\nduration_s = 9.0\nat_end = \"neutral\"\nkeyframes = [\n  { t_s = 0.0, fx = 6.0, fy = 0.0 },\n  { t_s = 3.0, fx = 0.0, fy = 0.0 },\n  { t_s = 4.0, fx = 6.0, fy = 0.0 },\n]\n",
        &format!("{sets} --duration-s 10"),
        &format!("{sets} --duration-s 9"),
    );
    let sim = std::fs::read_to_string(dir.join("sim.out")).unwrap();
    assert!(
        !sim.contains(" 0 cmd_vel followed"),
        "TwistStamped reached the sim: {sim}"
    );
    let rows = replayed(&dir, "rec");
    let neutral = rows
        .iter()
        .position(|r| r.fx == 0.0 && r.t > 0.5)
        .unwrap_or(rows.len());
    assert!(
        rows[..neutral].iter().all(|r| r.v == 0.0),
        "the chair moved before the stick was at neutral"
    );
    assert!(
        rows[neutral..].iter().any(|r| r.v > 0.3),
        "it drives after the neutral"
    );
    // The bin of the lab scenario (1.5 m ahead at x ≈ 2.5 m) is seen
    // through the scan: an obstacle force on the way to it, none at the
    // start.
    assert_eq!(rows[0].fob, 0.0);
    assert!(
        rows.iter().any(|r| r.fob > 0.1),
        "no obstacle force from the scan"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// A figure of `ros2-sim`'s summary: the number after `key`.
fn figure(out: &str, key: &str) -> f64 {
    let i = out.find(key).unwrap_or_else(|| panic!("{key:?} in {out}")) + key.len();
    out[i..]
        .trim_start()
        .split([' ', ','])
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|e| panic!("{key:?} in {out}: {e}"))
}

#[test]
fn a_map_path_is_followed_while_the_odometry_drifts() {
    if !namespaces() {
        return;
    }
    let dir = temp_dir("drift");
    // Forward from 1 s to 16 s (about 9 m), no sonar (the bin would push
    // the chair off the path); the sim's odometry drifts 0.01 rad/m and
    // 2 % long, and its map → odom on /tf corrects it.
    let none = "--set 'ros2.sonar=\"none\"'";
    sim_and_node(
        &dir,
        "rate_hz = 50\nduration_s = 16.0\nat_end = \"neutral\"\nkeyframes = [\n  { t_s = 0.0, fx = 0.0, fy = 0.0 },\n  { t_s = 1.0, fx = 6.0, fy = 0.0 },\n]\n",
        &format!("{none} --localiser --duration-s 19"),
        &format!("{none} --duration-s 18"),
    );
    let sim = std::fs::read_to_string(dir.join("sim.out")).unwrap();
    eprintln!("{sim}");
    let drift = figure(&sim, "drift max");
    let off = figure(&sim, "off the scenario's path max");
    assert!(drift >= 0.3, "the odometry drifted only {drift} m: {sim}");
    // The TRUE pose (the simulator's, in map) stays on the path.
    assert!(off < 0.03, "the true pose was {off} m off the path: {sim}");
    let true_x = figure(&sim, "final pose (");
    let odom_x = figure(&sim, "odometry (");
    // The node's belief (recorded) is the true pose, not the odometry.
    let rows = replayed(&dir, "rec");
    let end = rows.last().unwrap();
    assert!(end.x > 7.0, "drove {} m", end.x);
    assert!(
        (end.x - true_x).abs() < 0.05,
        "node {} m, true {true_x} m",
        end.x
    );
    assert!(
        (odom_x - true_x).abs() > 0.1,
        "odometry {odom_x} m, true {true_x} m"
    );
    assert!(
        rows.iter().all(|r| r.lateral.abs() < 0.03),
        "the node's lateral error stayed small"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_stale_map_to_odom_brings_the_chair_to_rest_and_is_named() {
    if !namespaces() {
        return;
    }
    let dir = temp_dir("stale-tf");
    // The stick stays forward; the localiser dies at 6 s.
    let none = "--set 'ros2.sonar=\"none\"'";
    let err = sim_and_node(
        &dir,
        "rate_hz = 50\nduration_s = 12.0\nat_end = \"hold\"\nkeyframes = [\n  { t_s = 0.0, fx = 0.0, fy = 0.0 },\n  { t_s = 1.0, fx = 6.0, fy = 0.0 },\n]\n",
        &format!("{none} --localiser --localiser-stop-s 6 --duration-s 12"),
        &format!("{none} --duration-s 11"),
    );
    assert!(
        err.contains("ros2: tf: map → odom is stale: ")
            && err.contains("(limit 500 ms): the chair is brought to rest"),
        "{err}"
    );
    let rows = replayed(&dir, "rec");
    let moving = rows.iter().position(|r| r.v > 0.5).expect("it drove");
    let slowing = moving
        + rows[moving..]
            .windows(2)
            .position(|w| w[1].v < w[0].v - 1e-9)
            .expect("it slowed");
    let rest = slowing
        + rows[slowing..]
            .iter()
            .position(|r| r.v == 0.0)
            .expect("it stopped");
    // The ramp at 0.5 m/s² from 0.6 m/s: 1.2 s.
    assert!(
        rows[rest].t - rows[slowing].t <= 1.2 + 0.1,
        "at rest {:.2} s after it began to slow",
        rows[rest].t - rows[slowing].t
    );
    assert!(rows[rest..].iter().all(|r| r.v == 0.0), "held at rest");
    eprintln!(
        "at rest {:.2} s after it began to slow, t = {:.2} s",
        rows[rest].t - rows[slowing].t,
        rows[rest].t
    );
    assert!(rows.last().unwrap().t - rows[rest].t > 1.0);
    let _ = std::fs::remove_dir_all(dir);
}

/// Whether Python's `cyclonedds` is here (required under
/// `CWA_REQUIRE_ROS2`).
fn cyclone_python() -> bool {
    let has = Command::new("python3")
        .args(["-c", "import cyclonedds.domain"])
        .status()
        .is_ok_and(|s| s.success());
    if !has {
        assert!(
            std::env::var("CWA_REQUIRE_ROS2").is_err(),
            "CWA_REQUIRE_ROS2 is set but Python's cyclonedds is missing (pip install cyclonedds)"
        );
        eprintln!("skipped: Python's cyclonedds is not installed");
    }
    has
}

/// The two numbers after `key` in `out`: `key` then `X, Y`.
fn pair(out: &str, key: &str) -> (f64, f64) {
    let i = out.find(key).unwrap_or_else(|| panic!("{key:?} in {out}")) + key.len();
    let mut it = out[i..].split([',', ')']).map(|s| s.trim().parse::<f64>());
    match (it.next(), it.next()) {
        (Some(Ok(x)), Some(Ok(y))) => (x, y),
        _ => panic!("{key:?} in {out}"),
    }
}

#[test]
fn a_goal_from_cyclone_is_planned_on_its_map_and_reached_while_the_odometry_drifts() {
    if !namespaces() || !cyclone_python() {
        return;
    }
    let dir = temp_dir("goal");
    std::fs::write(
        dir.join("cyclone.xml"),
        "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\" multicast=\"true\"/></Interfaces></General></Domain></CycloneDDS>\n",
    )
    .unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../..");
    let script = root.join("crates/adapters/cwa-ros2/tests/cyclone_map_goal.py");
    // The node's own guide path runs along the corridor only: the chair
    // reaches the bed only on a path planned on the map Cyclone sends.
    std::fs::write(
        dir.join("node.toml"),
        "name = \"corridor\"\n[path]\ncontrol_points = [[1.5, 1.0], [2.0, 1.0], [2.5, 1.0], [3.0, 1.0]]\n\
         [start]\nx_m = 1.5\ny_m = 1.0\nheading_deg = 0.0\n[controller]\npreset = \"chair\"\nmode = \"elastic\"\n",
    )
    .unwrap();
    // At rest (neutral) while the goals are sent (3–8 s) and the path is
    // planned, then the stick held forward.
    std::fs::write(
        dir.join("joy.toml"),
        "rate_hz = 50\nduration_s = 12.0\nat_end = \"hold\"\nkeyframes = [\n  { t_s = 0.0, fx = 0.0, fy = 0.0 },\n  { t_s = 11.0, fx = 0.0, fy = 0.0 },\n  { t_s = 11.5, fx = 6.0, fy = 0.0 },\n]\n",
    )
    .unwrap();
    let b = sh(&cwa());
    let o = in_netns(
        &dir,
        &format!(
            "CYCLONEDDS_URI=file://{d}/cyclone.xml python3 {py} {map} 30 9.5 4.4 0 > cyclone.json 2> cyclone.err & \
             {b} ros2-sim {ward} --joy-script joy.toml --localiser --contact-stop --duration-s 52 > sim.out 2> sim.err & \
             {b} ros2 node.toml --duration-s 51 --http 127.0.0.1:0 > node.out 2> node.err; s=$?; wait; exit $s",
            d = dir.display(),
            py = sh(&script),
            map = sh(&root.join("examples/maps/ward.yaml")),
            ward = sh(&root.join("examples/scenarios/10_ward_map.toml")),
        ),
    );
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_default();
    let (node, sim, cyc) = (read("node.err"), read("sim.out"), read("cyclone.json"));
    assert!(
        o.status.success(),
        "{}\n{node}\n{}\n{}",
        String::from_utf8_lossy(&o.stderr),
        read("sim.err"),
        read("cyclone.err")
    );
    eprintln!("{sim}");
    // The refusals, each with its reason, and the guide path kept.
    for says in [
        "ros2: goal_pose: refused the goal (9.50, 4.40, 0°): no map yet",
        "ros2: map: message ignored (header.frame_id: frame 'odom', expected the path's frame 'map'; there is still no map)",
        "ros2: map: 240 × 160 cells of 0.050 m in 'map' taken for planning",
        "ros2: map: message ignored (header.frame_id: frame 'odom', expected the path's frame 'map'; the old map is kept)",
        "ros2: goal_pose: refused the goal (3.00, 2.55, 0°): the goal (3.00, 2.55) is occupied",
        "ros2: goal_pose: planned the goal (9.50, 4.40, 0°) from (1.50, 1.00, 0°): length ",
    ] {
        assert!(node.contains(says), "{says:?} in\n{node}");
    }
    assert_eq!(
        node.matches("the guide path is replaced from").count(),
        1,
        "{node}"
    );
    assert!(node.contains("the guide path is replaced from goal_pose (planned)"));
    // The plan's figures, as printed.
    let line = node
        .lines()
        .find(|l| l.contains("planned the goal"))
        .unwrap();
    let length = figure(line, "length");
    let clearance = figure(line, "min clearance");
    let ms = figure(line, "expansions,");
    eprintln!("plan: {line}");
    assert!(length > 9.0 && clearance >= 0.05, "{line}");
    // ...and as diagnosed, read back by Cyclone.
    for says in [
        "\"plan\": \"planned the goal (9.50, 4.40, 0°)",
        "\"goals_planned\": \"1\"",
        "\"goals_refused\": \"2\"",
        "\"maps_taken\": \"1\"",
        "\"maps_refused\": \"2\"",
        "\"paths_applied\": \"1\"",
        "refused the goal (9.50, 4.40, 0°): no map yet",
        "refused the goal (3.00, 2.55, 0°): the goal (3.00, 2.55) is occupied",
    ] {
        assert!(cyc.contains(says), "{says:?} in\n{cyc}");
    }
    // The TRUE pose (the simulator's, in map) at the goal; the odometry
    // drifted; no contact with the ward.
    let (x, y) = pair(&sim, "final pose (");
    let (ox, oy) = pair(&sim, "odometry (");
    let error_m = (x - 9.5).hypot(y - 4.4);
    let drift_m = (ox - x).hypot(oy - y);
    eprintln!("goal error {error_m:.3} m, odometry off by {drift_m:.3} m at the end, plan {ms} ms");
    assert!(error_m <= 0.10, "{error_m} m from the goal: {sim}");
    assert!(
        drift_m >= 0.3,
        "the odometry drifted only {drift_m} m: {sim}"
    );
    assert!(sim.contains("collided false, contact steps 0"), "{sim}");
    let _ = std::fs::remove_dir_all(dir);
}
