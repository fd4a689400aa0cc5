//! `cwa replay`: a recorded session, run again bit for bit.

use super::temp_dir;
use crate::support;
use crate::support::{cwa, Run};

/// A served session is recorded, and `cwa replay` runs its inputs
/// through the same cycle bit for bit; a changed command is refused by its
/// chunk's CRC, a truncated file with an error, never a panic.
#[test]
fn a_recorded_session_replays_bit_for_bit() {
    let dir = temp_dir("record");
    let served = support::serve_for(&dir, 3.0);
    let rec = dir.join("rec");
    let link = served.link.clone();
    let script = support::script(&dir, "s.toml", "rate_hz = 50\nduration_s = 2\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.3, fx = 8, fy = 4 }]\nat_end = \"disconnect\"\n");
    support::joystick(&link, &served.token, &script).ok();
    assert!(served.proc.finish().success());
    let file = rec.join("session.mcap");
    let text = cwa().arg("replay").arg(&file).ok();
    assert!(text.contains("bit-identical ("), "{text}");
    // --out: the session's cwa sim outputs, one trace row a cycle.
    let cycles: usize = text
        .trim()
        .strip_prefix("bit-identical (")
        .and_then(|t| t.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    let outd = dir.join("replayed");
    cwa().arg("replay").arg(&file).arg("--out").arg(&outd).ok();
    let trace = std::fs::read_to_string(outd.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), cycles + 1);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(outd.join("summary.json")).unwrap()).unwrap();
    assert!(summary["distance_m"].as_f64().unwrap() > 0.1, "{summary}");
    assert!(
        std::fs::metadata(outd.join("trajectory.png"))
            .unwrap()
            .len()
            > 1000
    );
    // Walk-through programming works on the recording too.
    cwa()
        .args(["path", "from-trace"])
        .arg(&file)
        .args(["--every-m", "0.3", "--out"])
        .arg(dir.join("from-session.toml"))
        .ok();
    assert!(dir.join("from-session.toml").is_file());
    // The sonar ring's 24 ranges are a channel of their own.
    let raw = std::fs::read(&file).unwrap();
    let sonar = String::from_utf8_lossy(&raw);
    let at = sonar
        .find("{\"cycle\":100,\"ranges_m\":[")
        .expect("a /sonar message");
    let list = &sonar[at..];
    let list = &list[list.find('[').unwrap() + 1..list.find(']').unwrap()];
    assert_eq!(list.split(',').count(), 24, "{list}");
    // A command changed in the file: its chunk's CRC disagrees, and the
    // file is refused naming the chunk (a changed command in a whole
    // file, its replay naming the cycle: cwa-sim's live_loop test).
    let mut bytes = std::fs::read(&file).unwrap();
    let needle = b"\"v_mps\":0.";
    let at = bytes
        .windows(needle.len())
        .enumerate()
        .filter(|(_, w)| *w == needle)
        .map(|(i, _)| i)
        .nth(60)
        .expect("a moving cycle");
    let d = at + needle.len();
    bytes[d] = if bytes[d] == b'9' { b'8' } else { b'9' };
    let tampered = dir.join("tampered.mcap");
    std::fs::write(&tampered, &bytes).unwrap();
    let err = cwa().arg("replay").arg(&tampered).fails();
    assert!(
        err.contains("tampered.mcap") && err.contains("CRC") && err.contains("damaged"),
        "{err}"
    );
    // Truncated: an error that names the file, no panic.
    let truncated = dir.join("truncated.mcap");
    std::fs::write(&truncated, &std::fs::read(&file).unwrap()[..5000]).unwrap();
    let err = cwa().arg("replay").arg(&truncated).fails();
    assert!(
        err.contains("truncated.mcap") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn a_session_with_a_gui_reset_replays_bit_for_bit() {
    // The loop records the restarts it applies, so the replay restarts at
    // the same cycle (before, a reset made the replay differ).
    let dir = temp_dir("reset-replay");
    let served = support::serve_for(&dir, 3.0);
    std::thread::sleep(std::time::Duration::from_millis(500));
    let body = r#"{"x_m": 1.0, "y_m": 0.5, "heading_rad": 0.25}"#;
    let reply = served.authed("POST", "/api/reset", Some(body));
    assert_eq!(reply.status, 200, "{reply:?}");
    assert!(served.proc.finish().success());
    let trace = support::replayed_trace(&dir.join("rec/session.mcap"), &dir.join("replayed"));
    // The replayed chair stands at the reset pose at the end.
    let last: Vec<&str> = trace.lines().last().unwrap().split(',').collect();
    assert_eq!(
        (last[1], last[2], last[3]),
        ("1", "0.5", "0.25"),
        "{:?}",
        &last[..4]
    );
    let _ = std::fs::remove_dir_all(dir);
}
