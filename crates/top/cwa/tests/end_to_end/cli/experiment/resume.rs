//! `cwa experiment run` killed (SIGKILL) or stopped (SIGINT) at several
//! points and completed by `--resume`: the files are the bytes of an
//! uninterrupted run.

use crate::cli::temp_dir;
use crate::support::{cwa, repo, Run};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The run: case 2, 3 subjects (60 trials), one thread (chunks of 4).
fn run(out: &Path, resume: bool) -> Command {
    let mut c = cwa();
    c.args(["experiment", "run"])
        .arg(repo().join("examples/protocols/case2-obstacle.toml"))
        .args(["--subjects", "3", "--seed", "5", "--jobs", "1", "--out"])
        .arg(out);
    if resume {
        c.arg("--resume");
    }
    c
}

/// Trials kept in `out/.resume` so far.
fn kept(out: &Path) -> usize {
    std::fs::read_dir(out.join(".resume")).map_or(0, |d| {
        d.flatten()
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.ends_with(".json") && !n.starts_with('.') && n != "run.json"
            })
            .count()
    })
}

/// `child` once at least `n` trials are kept (it must not end first).
fn when_kept(child: &mut Child, out: &Path, n: usize) {
    let t = Instant::now();
    while kept(out) < n {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before {n} trials were kept"
        );
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "{n} trials not kept within 60 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn same_files(a: &Path, b: &Path) {
    for f in [
        "trials.csv",
        "manifest.json",
        "scene.json",
        "traces.parquet",
    ] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{f} differs from the uninterrupted run's"
        );
    }
    let left: Vec<String> = std::fs::read_dir(b)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.') || n.ends_with(".partial"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// Killed twice with SIGKILL (after 8 trials, and again after 28 in the
/// first resume) and stopped once with SIGINT (after 44, in the second):
/// the third resume completes the run to the uninterrupted run's bytes.
/// SIGINT says what it kept and leaves no `.partial`; a run into the
/// unfinished folder without `--resume` is refused, saying how far it got.
#[test]
fn a_killed_or_interrupted_run_resumes_to_the_same_bytes() {
    let dir = temp_dir("resume");
    let (whole, out) = (dir.join("whole"), dir.join("out"));
    run(&whole, false).ok();
    let mut child = run(&out, false)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    when_kept(&mut child, &out, 8);
    child.kill().unwrap();
    child.wait().unwrap();
    let refused = run(&out, false).fails();
    assert!(
        refused.contains("unfinished run")
            && refused.contains("of 60 trials done")
            && refused.contains("--resume"),
        "{refused}"
    );
    let mut child = run(&out, true)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    when_kept(&mut child, &out, 28);
    child.kill().unwrap();
    child.wait().unwrap();
    let mut child = run(&out, true)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    when_kept(&mut child, &out, 44);
    let pid = child.id().to_string();
    Command::new("kill").args(["-INT", &pid]).status().unwrap();
    let said = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&said.stderr);
    assert!(!said.status.success(), "{err}");
    assert!(
        err.contains("interrupted")
            && err.contains("of 60 trials done")
            && err.contains("--resume"),
        "{err}"
    );
    assert!(
        !out.join("traces.parquet.partial").exists(),
        "a .partial left by Ctrl-C"
    );
    let done = run(&out, true).ok();
    assert!(done.contains("60 trials of 3 subjects"), "{done}");
    same_files(&whole, &out);
}

/// A sweep (two values of β) killed with SIGKILL part-way through its
/// first value is completed by `--resume` to the uninterrupted sweep's
/// `sweep.csv`, and its progress is gone.
#[test]
fn a_killed_sweep_resumes_to_the_same_points() {
    let dir = temp_dir("sweep-resume");
    let sweep = |out: &Path, resume: bool| {
        let mut c = cwa();
        c.args(["experiment", "sweep"])
            .arg(repo().join("examples/protocols/case2-obstacle.toml"))
            .args([
                "--param",
                "beta",
                "--values",
                "0.2,0.6",
                "--subjects",
                "2",
                "--seed",
                "3",
                "--jobs",
                "1",
                "--out",
            ])
            .arg(out);
        if resume {
            c.arg("--resume");
        }
        c
    };
    let (whole, out) = (dir.join("whole"), dir.join("out"));
    sweep(&whole, false).ok();
    let first = out.join(".resume-sweep/value-0");
    let mut child = sweep(&out, false)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    when_kept(&mut child, &first, 12);
    child.kill().unwrap();
    child.wait().unwrap();
    sweep(&out, true).ok();
    assert_eq!(
        std::fs::read_to_string(whole.join("sweep.csv")).unwrap(),
        std::fs::read_to_string(out.join("sweep.csv")).unwrap()
    );
    assert!(!out.join(".resume-sweep").exists(), "the progress is gone");
}
