//! `cwa experiment run`, `analyze` and `sweep`, and their refusals.

use crate::cli::temp_dir;
use crate::support::{cwa, repo, Run};
use std::path::Path;

#[test]
fn experiment_run_analyze_and_sweep() {
    let dir = temp_dir("experiment");
    let protocol = repo().join("examples/protocols/case2-obstacle.toml");
    let run = |out: &Path, jobs: &str| {
        cwa()
            .args(["experiment", "run"])
            .arg(&protocol)
            .args(["--subjects", "1", "--seed", "9", "--jobs", jobs, "--out"])
            .arg(out)
            .ok()
    };
    let text = run(&dir.join("a"), "1");
    assert!(
        text.contains("case2-obstacle: 20 trials of 1 subjects"),
        "{text}"
    );
    run(&dir.join("b"), "2");
    for f in [
        "trials.csv",
        "manifest.json",
        "scene.json",
        "traces.parquet",
    ] {
        assert_eq!(
            std::fs::read(dir.join("a").join(f)).unwrap(),
            std::fs::read(dir.join("b").join(f)).unwrap(),
            "{f} differs with --jobs"
        );
    }
    let trials = std::fs::read_to_string(dir.join("a/trials.csv")).unwrap();
    assert!(trials.starts_with("protocol,condition,subject,trial,seed,travel_time_s,parallel_move,normal_move,min_distance_m,collided,contact,target_unreached,oscillations,danger_time_s,outcome,cycles\n"));
    assert_eq!(trials.lines().count(), 21);
    let text = cwa()
        .args(["experiment", "analyze"])
        .arg(dir.join("a"))
        .ok();
    assert!(text.contains("report.md"), "{text}");
    for f in [
        "stats.csv",
        "ttests.csv",
        "report.md",
        "trajectories-Ty1.png",
        "normplot-min_distance_m.png",
        "joystick-move.png",
    ] {
        assert!(dir.join("a").join(f).is_file(), "{f}");
    }
    let text = cwa()
        .args(["experiment", "sweep"])
        .arg(&protocol)
        .args([
            "--param",
            "beta",
            "--values",
            "0,0.25",
            "--subjects",
            "1",
            "--out",
        ])
        .arg(dir.join("sweep"))
        .ok();
    assert!(text.contains("| 0 | Ty1 |"), "{text}");
    let csv = std::fs::read_to_string(dir.join("sweep/sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 4);
    assert!(dir.join("sweep/sweep.png").is_file());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn experiment_analyze_against_thesis_writes_the_findings_table() {
    let dir = temp_dir("against-thesis");
    cwa()
        .args(["experiment", "run"])
        .arg(repo().join("examples/protocols/case1-wall.toml"))
        .args(["--subjects", "2", "--no-traces", "--out"])
        .arg(&dir)
        .ok();
    let text = cwa()
        .args(["experiment", "analyze"])
        .arg(&dir)
        .arg("--against-thesis")
        .ok();
    assert!(text.contains("findings hold)"), "{text}");
    let md = std::fs::read_to_string(dir.join("thesis.md")).unwrap();
    assert!(
        md.contains("| verdict |") && md.contains("| case1-sd-ty2-ty1 |"),
        "{md}"
    );
    let rows = md.lines().filter(|l| l.starts_with("| case1-")).count();
    let judged = md
        .lines()
        .filter(|l| l.ends_with("| **holds** |") || l.ends_with("| **does not hold** |"))
        .count();
    assert!(rows == 6 && judged == rows, "{md}");
    assert!(md.contains(" of 6 findings hold."), "{md}");
    let csv = std::fs::read_to_string(dir.join("thesis.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6, "{csv}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn experiment_errors_name_what_and_where() {
    let dir = temp_dir("experiment-errors");
    let protocol = repo().join("examples/protocols/case1-wall.toml");
    let fails = |args: &[&str], needle: &str| {
        let e = cwa().args(args).fails();
        assert!(e.contains(needle), "{args:?}: {e}");
    };
    let p = protocol.display().to_string();
    let out = dir.display().to_string();
    fails(
        &["experiment", "run", &p, "--subjects", "0", "--out", &out],
        "--subjects",
    );
    fails(
        &["experiment", "run", "no-such.toml", "--out", &out],
        "no-such.toml",
    );
    fails(
        &["experiment", "run", &p, "--jobs", "0", "--out", &out],
        "--jobs",
    );
    fails(
        &[
            "experiment",
            "sweep",
            &p,
            "--param",
            "gamma",
            "--values",
            "1",
        ],
        "gamma",
    );
    fails(&["experiment", "analyze", &out], "trials.csv");
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        std::fs::read_to_string(&protocol)
            .unwrap()
            .replace(
                "../scenarios/",
                &format!("{}/examples/scenarios/", repo().display()),
            )
            .replace("obstacle = \"wall\"", "obstacle = \"sofa\""),
    )
    .unwrap();
    fails(
        &[
            "experiment",
            "run",
            &bad.display().to_string(),
            "--out",
            &out,
        ],
        "measure.obstacle",
    );
    let help = cwa().args(["experiment", "--help"]).ok();
    for needle in [
        "lab-task.toml",
        "[[conditions]]",
        "not a claim about people",
        "trials.csv",
    ] {
        assert!(help.contains(needle), "help lacks {needle}");
    }
    let _ = std::fs::remove_dir_all(dir);
}
