//! A recording a killed session leaves: read, replayed and recovered, and
//! damage anywhere in it refused.

use super::temp_dir;
use crate::support;
use crate::support::{cwa, Run};
use std::path::Path;

/// The cycles `cwa replay` says it compared, from its first line.
fn cycles_of(replayed: &str) -> u64 {
    replayed
        .trim()
        .strip_prefix("bit-identical (")
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("not a replay's report: {replayed}"))
}

/// `file` with 64 bytes zeroed at each of `n` places spread over it: each
/// copy is refused by `cwa replay`, naming the file.
fn damage_is_refused(file: &Path, dir: &Path, n: usize) {
    let bytes = std::fs::read(file).unwrap();
    for i in 0..n {
        let at = 8 + (bytes.len() - 80) * i / n.max(1);
        let mut b = bytes.clone();
        b[at..at + 64].fill(0);
        let damaged = dir.join(format!("damaged-{i}.mcap"));
        std::fs::write(&damaged, &b).unwrap();
        let err = cwa().arg("replay").arg(&damaged).fails();
        assert!(
            err.contains(&format!("damaged-{i}.mcap")) && !err.contains("panicked"),
            "64 bytes zeroed at {at} of {}: {err}",
            bytes.len()
        );
    }
}

/// A session killed with SIGKILL while a joystick drives keeps its
/// recording under its name, readable to within a second of the kill:
/// `cwa replay` replays it bit for bit and says it is unfinished, `cwa
/// recording recover` writes a finished copy that replays the same, and
/// 64 bytes zeroed anywhere in either are refused.
#[test]
fn a_killed_session_keeps_its_recording_to_within_a_second() {
    let dir = temp_dir("killed");
    let mut served = support::serve_for(&dir, 60.0);
    let script = support::script(&dir, "s.toml", "rate_hz = 50\nduration_s = 30\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.3, fx = 6, fy = 3 }]\nat_end = \"disconnect\"\n");
    let mut stick = support::joystick(&served.link, &served.token, &script)
        .spawn()
        .unwrap();
    let s = served.wait_state(20.0, "six seconds of driving", |s| {
        s["t_s"].as_f64().unwrap_or(0.0) >= 6.0 && s["v_mps"].as_f64().unwrap_or(0.0) > 0.05
    });
    let killed_at_s = s["t_s"].as_f64().unwrap();
    served.proc.0.kill().unwrap();
    served.proc.0.wait().unwrap();
    let _ = stick.wait();
    let rec = dir.join("rec");
    let names: Vec<String> = std::fs::read_dir(&rec)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["session.mcap"],
        "the recording under its own name, alone"
    );
    let file = rec.join("session.mcap");
    let text = cwa().arg("replay").arg(&file).ok();
    assert!(
        text.contains("unfinished") && text.contains("recover"),
        "{text}"
    );
    let cycles = cycles_of(&text);
    // 100 Hz: the cycles up to a second before the kill at least.
    let kept_s = cycles as f64 / 100.0;
    assert!(
        kept_s >= killed_at_s - 1.0,
        "{cycles} cycles ({kept_s:.2} s) kept of a session killed at {killed_at_s:.2} s"
    );
    let copy = dir.join("recovered.mcap");
    let said = cwa()
        .args(["recording", "recover"])
        .arg(&file)
        .arg("--out")
        .arg(&copy)
        .ok();
    assert!(
        said.contains("recovered") && said.contains("unfinished"),
        "{said}"
    );
    let again = cwa().arg("replay").arg(&copy).ok();
    assert_eq!(cycles_of(&again), cycles, "{again}");
    assert!(!again.contains("unfinished"), "{again}");
    // Over the file itself: refused, the recording untouched.
    let before = std::fs::read(&file).unwrap();
    let err = cwa()
        .args(["recording", "recover"])
        .arg(&file)
        .arg("--out")
        .arg(&file)
        .fails();
    assert!(err.contains("the recording itself"), "{err}");
    assert_eq!(std::fs::read(&file).unwrap(), before);
    damage_is_refused(&copy, &dir, 12);
    damage_is_refused(&file, &dir, 6);
    // For the reference reader's check in CI (.ci/read_recording.py).
    if let Some(keep) = std::env::var_os("CWA_KEEP_KILLED_RECORDING") {
        let keep = Path::new(&keep);
        std::fs::create_dir_all(keep).unwrap();
        std::fs::copy(&file, keep.join("session.mcap")).unwrap();
        std::fs::copy(&copy, keep.join("recovered.mcap")).unwrap();
        std::fs::write(keep.join("killed_at_s"), format!("{killed_at_s}\n")).unwrap();
    }
}

/// `cwa serve` recording into `disk/rec`, `disk` a file system of
/// `size` made for it alone (a tmpfs in a mount namespace of its own,
/// `unshare -rm`: as root, or in a user namespace), its stderr into
/// `stderr`.
fn serve_on_a_small_disk(dir: &Path, disk: &Path, size: &str, stderr: &Path) -> support::Served {
    std::fs::create_dir_all(disk).unwrap();
    let child = std::process::Command::new("unshare")
        .args([
            "-rm",
            "sh",
            "-c",
            "mount -t tmpfs -o \"size=$0\" tmpfs \"$1\" && shift && exec \"$@\"",
        ])
        .arg(size)
        .arg(disk)
        .arg(env!("CARGO_BIN_EXE_cwa"))
        .args(support::serve_args(
            "127.0.0.1:0",
            14.0,
            dir,
            &disk.join("rec"),
        ))
        .stdout(std::process::Stdio::piped())
        .stderr(std::fs::File::create(stderr).unwrap())
        .spawn()
        .expect("unshare (util-linux) runs the server on a file system of its own");
    support::announced(child)
}

/// Recording to a 1 MiB disk while a joystick drives: the disk fills in
/// a few seconds, the recorder stops with one line (on stderr and in
/// `/state`), and the chair drives on as before: the loop's cycles keep
/// coming at its rate, the safety stays ok, the speed follows the stick,
/// and the process stays up to its end, which names what stopped the
/// recording. What was recorded before the disk filled replays bit for
/// bit.
#[test]
fn a_full_disk_stops_the_recording_and_never_the_chair() {
    let dir = temp_dir("full-disk");
    let disk = dir.join("disk");
    let stderr = dir.join("stderr.txt");
    let mut served = serve_on_a_small_disk(&dir, &disk, "1m", &stderr);
    let script = support::script(&dir, "s.toml", "rate_hz = 50\nduration_s = 11\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.3, fx = 6, fy = 2 }]\nat_end = \"disconnect\"\n");
    let mut stick = support::joystick(&served.link, &served.token, &script)
        .spawn()
        .unwrap();
    let at_stop = served.wait_state(12.0, "the recording stopped", |s| {
        !s["recording_stopped"].is_null()
    });
    let why = at_stop["recording_stopped"].as_str().unwrap().to_string();
    assert!(
        why.contains("No space left") && why.contains("the chair goes on"),
        "{why}"
    );
    // The chair drives on: two more seconds of cycles at the loop's rate
    // (2 s of cycles within 3.5 s, on a machine that may pause), its
    // safety ok, its speed following the stick.
    let t0 = std::time::Instant::now();
    let later = served.wait_state(4.0, "two seconds more of driving", |s| {
        s["t_s"].as_f64().unwrap() >= at_stop["t_s"].as_f64().unwrap() + 2.0
    });
    let took_s = t0.elapsed().as_secs_f64();
    assert!(took_s < 3.5, "2 s of cycles took {took_s:.2} s: {later}");
    assert_eq!(later["safety"], "ok", "{later}");
    assert!(
        later["v_mps"].as_f64().unwrap() > 0.1,
        "the chair follows the stick: {later}"
    );
    // What was written stays: read from the server's own mount
    // namespace while it runs.
    let pid = served.proc.0.id();
    let inside = Path::new("/proc")
        .join(pid.to_string())
        .join("root")
        .join(disk.join("rec/session.mcap").strip_prefix("/").unwrap());
    let kept = dir.join("kept.mcap");
    std::fs::copy(&inside, &kept).unwrap();
    let _ = stick.wait();
    let status = served.proc.0.wait().unwrap();
    let said = std::fs::read_to_string(&stderr).unwrap();
    assert_eq!(
        said.matches("the recording stopped at cycle").count(),
        2,
        "one line when it stopped, and the session's end names it: {said}"
    );
    assert!(
        !status.success(),
        "the session ends saying the recording is short"
    );
    assert!(!said.contains("panicked"), "{said}");
    let replayed = cwa().arg("replay").arg(&kept).ok();
    assert!(
        replayed.contains("bit-identical") && replayed.contains("unfinished"),
        "{replayed}"
    );
    assert!(cycles_of(&replayed) > 100, "{replayed}");
}
