//! `cwa sim` and `cwa demo`: the outputs of a run, and the refusals of
//! a bad scenario.

use super::temp_dir;
use crate::support::{cwa, repo, Run};

#[test]
fn sim_writes_trace_summary_and_plot() {
    let out = temp_dir("sim");
    let scenario = repo().join("examples/scenarios/03_obstacle_deviation.toml");
    let stdout = cwa()
        .arg("sim")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .arg("--check")
        .ok();
    assert!(
        stdout.contains("trace.csv") && stdout.contains("expectations: all hold"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t_s,x_m,y_m,heading_rad,v_mps,omega_radps,s_d_m,lateral_error_m,lambda,fx,fy,mode,singular,saturated"));
    let cols = header.split(',').count();
    assert!(csv.lines().skip(1).all(|l| l.split(',').count() == cols));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "duration_s",
        "distance_m",
        "final_lateral_error_m",
        "max_abs_lateral_error_m",
        "singular_steps",
        "reached_end",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(summary["reached_end"], serde_json::Value::Bool(true));
    let png = std::fs::read(out.join("trajectory.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 10_000);
    // No temporary files left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn bad_scenario_exits_non_zero_naming_file_and_key() {
    let dir = temp_dir("bad");
    let f = dir.join("bad.toml");
    std::fs::write(&f, "name = \"x\"\n[path]\ncontrol_points = [[0.0, 0.0], [3.0, 0.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n[controller]\nelastic = { beta = -2.0 }\n").unwrap();
    let err = cwa()
        .arg("sim")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("o"))
        .fails();
    assert!(
        err.contains("bad.toml") && err.contains("controller.elastic.beta") && err.contains("-2"),
        "{err}"
    );
    assert!(
        !dir.join("o").exists(),
        "nothing written for a bad scenario"
    );

    std::fs::write(&f, "name = \"x\"\n[path]\ncontrol_points = [[0.0, 0.0], [3.0, 0.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n[sim]\nspeed = 3\n").unwrap();
    let err = cwa().arg("sim").arg(&f).fails();
    assert!(
        err.contains("sim.speed") && err.contains("unknown field"),
        "{err}"
    );

    let err = cwa().arg("sim").arg(dir.join("missing.toml")).fails();
    assert!(err.contains("missing.toml"), "{err}");
}

#[test]
fn failed_expectations_exit_non_zero() {
    let dir = temp_dir("expect");
    let f = dir.join("e.toml");
    std::fs::write(
        &f,
        "name = \"x\"\n[path]\ncontrol_points = [[0.0, 0.0], [3.0, 0.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n[input]\nkeyframes = [{ t_s = 0.0, fx = 10.0, fy = 0.0 }]\n[sim]\nduration_s = 2.0\n[expect]\nreached_end = true\n",
    )
    .unwrap();
    let err = cwa()
        .arg("sim")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("o"))
        .arg("--check")
        .fails();
    assert!(err.contains("reached_end"), "{err}");
}

#[test]
fn demo_writes_its_outputs_and_says_where() {
    let dir = temp_dir("demo");
    let stdout = cwa().arg("demo").current_dir(&dir).ok();
    assert!(stdout.contains("out/demo/trajectory.png"), "{stdout}");
    assert!(dir.join("out/demo/trace.csv").exists());
}

#[test]
fn sim_with_obstacles_writes_world_columns_summary_and_sensor_csv() {
    let out = temp_dir("world");
    cwa()
        .arg("sim")
        .arg(repo().join("examples/scenarios/07_wall_approach.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--check")
        .ok();
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "min_clearance_m",
        "collided",
        "f_ob_x",
        "f_ob_y",
        "f_fb_x",
        "f_fb_y",
    ] {
        assert!(header.split(',').any(|c| c == col), "trace lacks {col}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in ["min_clearance_m", "collided", "first_collision_t_s"] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert!(out.join("sensors.csv").exists());
}

/// A scenario that asks for the mismatched pairing runs,
/// with a warning on stderr naming both keys.
#[test]
fn a_mismatched_bias_gets_a_warning_on_stderr() {
    let dir = temp_dir("mismatch");
    let f = dir.join("m.toml");
    std::fs::write(
        &f,
        "name = \"m\"\n[path]\ncontrol_points = [[0.0, 0.0], [4.0, 0.0], [8.0, 2.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n[controller]\ndesired_point = { bias = \"thesis\" }\n[sim]\nduration_s = 1.0\n",
    )
    .unwrap();
    let o = cwa()
        .args(["sim"])
        .arg(&f)
        .arg("--out")
        .arg(dir.join("out"))
        .outcome();
    assert!(o.status.success(), "{o:?}");
    let err = o.stderr;
    assert!(
        err.contains("warning")
            && err.contains("controller.desired_point.bias")
            && err.contains("controller.desired_point.source"),
        "{err}"
    );
}

/// A closed stdout (`cwa sim … | head -1`) ends the printing
/// quietly; the run still completes and writes its files.
#[test]
fn a_closed_pipe_is_no_panic() {
    let dir = temp_dir("pipe");
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../examples/scenarios/01_follow_from_offset.toml"
    );
    let err = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "'{}' sim '{}' --out '{}' | head -c 1 > /dev/null",
            env!("CARGO_BIN_EXE_cwa"),
            scenario,
            dir.join("o").display()
        ))
        .outcome()
        .stderr;
    assert!(!err.contains("panicked"), "{err}");
    assert!(dir.join("o").join("summary.json").exists());
}
