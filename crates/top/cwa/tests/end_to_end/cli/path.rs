//! `cwa path`: a path from a driven trail, and one planned on a map.

use super::temp_dir;
use crate::support::{cwa, repo, Run};

/// `cwa path from-trace` makes a path file of a driven trail,
/// from a `cwa sim` trace (thinned or fitted), that `cwa sim` accepts; the
/// path follows the trail (checked against the trace's own points); a bad
/// row is named by its line.
#[test]
fn path_from_trace_makes_a_path_cwa_sim_accepts() {
    let dir = temp_dir("from-trace");
    cwa()
        .arg("sim")
        .arg(repo().join("examples/scenarios/03_obstacle_deviation.toml"))
        .arg("--out")
        .arg(dir.join("run"))
        .ok();
    let trace = dir.join("run/trace.csv");
    for (args, name) in [
        (vec!["--every-m", "1.0"], "thinned.toml"),
        (vec!["--fit", "12", "--smooth", "0.1"], "fitted.json"),
    ] {
        let out = dir.join(name);
        let stdout = cwa()
            .args(["path", "from-trace"])
            .arg(&trace)
            .args(&args)
            .arg("--out")
            .arg(&out)
            .ok();
        assert!(stdout.contains("control points from"), "{stdout}");
        let sc = dir.join(format!("{name}.scenario.toml"));
        std::fs::write(
            &sc,
            format!(
                "name = \"taught\"\n[path]\nfile = \"{}\"\n[start]\nx_m = 0.0\ny_m = 0.0\nheading_deg = 0.0\n[controller]\npreset = \"chair\"\nmode = \"elastic\"\n[input]\nkeyframes = [{{ t_s = 0.0, fx = 5.0, fy = 0.0 }}]\n[sim]\ndt_s = 0.01\nduration_s = 3.0\n",
                out.display()
            ),
        )
        .unwrap();
        cwa()
            .arg("sim")
            .arg(&sc)
            .arg("--out")
            .arg(dir.join("rerun"))
            .ok();
    }
    // The thinned path's control points are trace points, in order, about
    // a metre apart (read back from the file, compared with the trace).
    let text = std::fs::read_to_string(dir.join("thinned.toml")).unwrap();
    let file: toml::Value = toml::from_str(&text).unwrap();
    let cps: Vec<(f64, f64)> = file["control_points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_float().unwrap(), p[1].as_float().unwrap()))
        .collect();
    let rows: Vec<(f64, f64)> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[1].parse().unwrap(), f[2].parse().unwrap())
        })
        .collect();
    for w in cps.windows(2).take(cps.len().saturating_sub(2)) {
        let d = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
        assert!((0.99..1.2).contains(&d), "spacing {d}");
    }
    for p in &cps {
        assert!(rows.iter().any(|r| r == p), "{p:?} is a trace point");
    }
    // A damaged row is named by its line.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t_s,x_m,y_m\n0,0,0\n0.1,zero,0\n").unwrap();
    let err = cwa()
        .args(["path", "from-trace"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("x.toml"))
        .fails();
    assert!(err.contains("bad.csv:3") && err.contains("x_m"), "{err}");
    assert!(!dir.join("x.toml").exists());
}

#[test]
fn path_plan_writes_a_path_through_the_ward_door_and_a_refusal_writes_nothing() {
    let dir = temp_dir("path-plan");
    let map = repo().join("examples/maps/ward.yaml");
    let out = dir.join("ward.toml");
    let stdout = cwa()
        .args(["path", "plan", "--map"])
        .arg(&map)
        .args(["--from", "1.5,1.2,0", "--to", "9.5,4.4,0", "--out"])
        .arg(&out)
        .ok();
    for want in ["length", "min clearance", "max curvature"] {
        assert!(stdout.contains(want), "{want}: {stdout}");
    }
    let text = std::fs::read_to_string(&out).unwrap();
    let file = cwa_path::PathFile::parse(&text, cwa_path::PathFormat::Toml).unwrap();
    let path = file.to_guide_path().unwrap();
    let end = path.position(path.length_m());
    assert!((end.x - 9.5).abs() < 1e-9 && (end.y - 4.4).abs() < 1e-9);

    // A margin the 0.8 m door cannot keep, and a goal in the wall: exit 1,
    // the reason on stderr, no file.
    for (args, reason) in [
        (
            vec!["--to", "9.5,4.4,0", "--margin-m", "0.1"],
            "no way found",
        ),
        (
            vec!["--to", "6.0,2.575,0"],
            "the goal (6.00, 2.58) is occupied",
        ),
    ] {
        let bad = dir.join("refused.toml");
        let stderr = cwa()
            .args(["path", "plan", "--map"])
            .arg(&map)
            .args(["--from", "1.5,1.2,0"])
            .args(&args)
            .arg("--out")
            .arg(&bad)
            .exits(1)
            .stderr;
        assert!(stderr.contains(reason), "{reason}: {stderr}");
        assert!(!bad.exists(), "a refusal wrote {}", bad.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
