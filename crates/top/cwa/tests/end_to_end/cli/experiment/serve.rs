//! `cwa experiment serve`: a person's trials, filed.

use crate::cli::temp_dir;
use crate::support;
use crate::support::{cwa, repo, Run};
use std::path::{Path, PathBuf};

#[test]
fn experiment_serve_files_a_persons_trials() {
    use std::io::{BufRead, BufReader};
    let dir = temp_dir("experiment-serve");
    let protocol = case1_one_trial_each(&dir);
    let (link, http) = (
        format!("127.0.0.1:{}", free_port()),
        format!("127.0.0.1:{}", free_port()),
    );
    let out = dir.join("study");
    // An earlier session of the first trial was killed: its recording,
    // unfinished, is in the trial's folder.
    let interrupted = out.join("sessions/s004-Ty1-t01");
    std::fs::create_dir_all(&interrupted).unwrap();
    std::fs::copy(killed_recording(&dir), interrupted.join("session.mcap")).unwrap();
    let mut serve = cwa()
        .args(["experiment", "serve"])
        .arg(&protocol)
        .args([
            "--subject",
            "4",
            "--trials",
            "2",
            "--pause-s",
            "0.2",
            "--link",
            &link,
            "--http",
            &http,
            "--out",
        ])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(serve.stdout.take().unwrap()).lines();
    let mut said = Vec::new();
    let mut token = None;
    for l in lines.by_ref() {
        let l = l.unwrap();
        token = l.split_once("/?token=").map(|(_, t)| t.to_string());
        said.push(l);
        if token.is_some() {
            break;
        }
    }
    let token = token.expect("the open line with the token");
    assert!(
        said.iter().any(|l| l.contains("close your eyes")),
        "{said:?}"
    );
    // The person: forward from 0.5 s, let go at 9.5 s (the chair stops
    // short of the wall, across the line), again for the second trial.
    let script = support::script(&dir, "stick.toml", "rate_hz = 50\nduration_s = 40\nat_end = \"neutral\"\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.5, fx = 8, fy = 0 }, { t_s = 9.5, fx = 0, fy = 0 }]\n");
    let mut js = support::joystick(&link, &token, &script)
        .arg("--reconnect")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    for l in lines {
        said.push(l.unwrap());
    }
    let status = serve.wait().unwrap();
    let _ = std::process::Command::new("kill")
        .args(["-INT", &js.id().to_string()])
        .status();
    let _ = js.wait();
    assert!(status.success(), "{said:#?}");
    assert!(
        said.iter().any(|l| l.starts_with("all 2 trials filed")),
        "{said:#?}"
    );
    subject_4s_two_trials_are_filed(&out);
    // The interrupted session: said, kept as it was, a finished copy
    // made, and the copy noted in the manifest.
    assert!(
        said.iter()
            .any(|l| l.starts_with("trial 1: an earlier session of it was interrupted")),
        "{said:#?}"
    );
    assert!(interrupted.join("session.earlier-1.mcap").is_file());
    let copy = interrupted.join("session.recovered-1.mcap");
    let replayed = cwa().arg("replay").arg(&copy).ok();
    assert!(
        replayed.contains("bit-identical") && !replayed.contains("unfinished"),
        "{replayed}"
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(
        manifest["recovered_sessions"],
        serde_json::json!(["sessions/s004-Ty1-t01/session.recovered-1.mcap"])
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// The recording of a `cwa serve` killed with SIGKILL two seconds in
/// (unfinished): its path.
fn killed_recording(dir: &Path) -> PathBuf {
    let killed = dir.join("killed");
    let mut served = support::serve_for(&killed, 30.0);
    served.wait_state(10.0, "two seconds of cycles", |s| {
        s["t_s"].as_f64().unwrap_or(0.0) >= 2.0
    });
    served.proc.0.kill().unwrap();
    served.proc.0.wait().unwrap();
    killed.join("rec/session.mcap")
}

/// Case 1 (the wall) with one trial a condition, its scenarios named from
/// the repository, written to `dir/p.toml`.
fn case1_one_trial_each(dir: &Path) -> PathBuf {
    let protocol = dir.join("p.toml");
    std::fs::write(
        &protocol,
        std::fs::read_to_string(repo().join("examples/protocols/case1-wall.toml"))
            .unwrap()
            .replace(
                "../scenarios/",
                &format!("{}/examples/scenarios/", repo().display()),
            )
            .replace("trials_per_condition = 5", "trials_per_condition = 1"),
    )
    .unwrap();
    protocol
}

/// A port free on loopback a moment ago.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Subject 4's two trials of Case 1 filed under `out`, both successes:
/// their rows, traces and recording, the manifest and the scene, which
/// `cwa experiment analyze` reads.
fn subject_4s_two_trials_are_filed(out: &Path) {
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let rows: Vec<&str> = trials.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{trials}");
    assert!(
        rows[0].starts_with("case1-wall,Ty1,4,1,0,")
            && rows[1].starts_with("case1-wall,Ty2,4,1,0,"),
        "{trials}"
    );
    assert!(rows.iter().all(|r| r.contains(",success,")), "{trials}");
    for f in [
        "trials/s004-Ty1-t01.csv",
        "trials/s004-Ty2-t01.csv",
        "sessions/s004-Ty1-t01/session.mcap",
        "manifest.json",
        "scene.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    cwa().args(["experiment", "analyze"]).arg(out).ok();
}
