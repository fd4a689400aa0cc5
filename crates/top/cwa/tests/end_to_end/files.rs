//! The files a live session keeps (the path folder, the session's
//! recording, the token file, the TLS folder), tried with what someone
//! who can write beside them could plant: a hard link to a file outside,
//! and a folder swapped for a symbolic link after the start. Each test
//! asserts the refusal, names the file, and checks that the outside
//! file's bytes are unchanged and that nothing landed in a link's target.

use crate::support;
use crate::support::cwa;

use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::time::{Duration, Instant};
use support::{authed, serve_with};

fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("files", name)
}

const BODY: &str = r#"{"control_points": [[0.0, 0.0], [4.0, 0.0], [8.0, 1.0]]}"#;
const OTHER: &str = r#"{"control_points": [[0.0, 0.0], [3.0, 0.0], [6.0, 2.0]]}"#;

/// Every regular file under `dir` (one level) and its bytes.
fn files_in(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect();
    out.sort();
    out
}

#[test]
fn a_hard_link_planted_in_the_path_folder_is_neither_shown_nor_backed_up() {
    let dir = temp_dir("hardlink");
    let paths = dir.join("paths");
    std::fs::create_dir_all(&paths).unwrap();
    let srv = serve_with(&dir, 120.0, &[]);
    let put = |name: &str, body: &str| {
        authed(
            &srv.http,
            &srv.token,
            "PUT",
            &format!("/api/paths/{name}"),
            Some(body),
        )
    };
    assert_eq!(put("p1", BODY).status, 200);
    let first = std::fs::read(paths.join("p1.toml")).unwrap();
    assert_eq!(put("p1", OTHER).status, 200);
    assert_eq!(std::fs::read(paths.join("p1.toml.bak")).unwrap(), first);
    // A file outside the folder (a valid path file, and a secret), given
    // a second name in the folder, new and over the saved p1.
    let secret = dir.join("secret.toml");
    let bytes = b"control_points = [[0.0, 0.0], [9.0, 9.0]]\n# password = \"hunter2\"\n";
    std::fs::write(&secret, bytes).unwrap();
    std::fs::hard_link(&secret, paths.join("leak.toml")).unwrap();
    std::fs::remove_file(paths.join("p1.toml")).unwrap();
    std::fs::hard_link(&secret, paths.join("p1.toml")).unwrap();
    for name in ["leak", "p1"] {
        for (method, path, body) in [
            ("GET", format!("/api/paths/{name}"), None),
            ("POST", format!("/api/paths/{name}/select"), Some("{}")),
            ("PUT", format!("/api/paths/{name}"), Some(BODY)),
        ] {
            let r = authed(&srv.http, &srv.token, method, &path, body);
            assert_eq!(r.status, 403, "{method} {path}: {r:?}");
            let e = r.json()["error"].as_str().unwrap_or_default().to_string();
            assert!(
                e.contains(&format!("{name}.toml in the path folder"))
                    && e.contains("3 names (hard links)"),
                "{method} {path}: {e}"
            );
            assert!(
                !r.body.contains("hunter2") && !r.body.contains(&dir.display().to_string()),
                "{r:?}"
            );
        }
    }
    // The outside file: its bytes and its names as they were.
    assert_eq!(std::fs::read(&secret).unwrap(), bytes);
    assert_eq!(std::fs::metadata(&secret).unwrap().nlink(), 3);
    // No file in the folder but the two links holds its bytes; the backup
    // is still the first save.
    for (name, held) in files_in(&paths) {
        if name != "leak.toml" && name != "p1.toml" {
            assert_ne!(held, bytes, "{name} holds the outside file's bytes");
        }
    }
    assert_eq!(std::fs::read(paths.join("p1.toml.bak")).unwrap(), first);
    assert!(!paths.join("leak.toml.bak").exists());
    // The listing leaves both out.
    let l = authed(&srv.http, &srv.token, "GET", "/api/paths", None).json();
    assert_eq!(l["paths"], serde_json::json!([]), "{l}");
    // Once the other names are gone, p1 is the folder's own file again.
    std::fs::remove_file(&secret).unwrap();
    std::fs::remove_file(paths.join("leak.toml")).unwrap();
    assert_eq!(put("p1", BODY).status, 200);
    assert_eq!(std::fs::read(paths.join("p1.toml.bak")).unwrap(), bytes);
}

#[test]
fn a_path_folder_swapped_for_a_link_after_the_start_keeps_the_saves() {
    let dir = temp_dir("swapped-paths");
    let paths = dir.join("paths");
    std::fs::create_dir_all(&paths).unwrap();
    let srv = serve_with(&dir, 120.0, &[]);
    assert_eq!(
        authed(&srv.http, &srv.token, "PUT", "/api/paths/p1", Some(BODY)).status,
        200
    );
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::rename(&paths, dir.join("moved")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, &paths).unwrap();
    for name in ["p1", "p2"] {
        let r = authed(
            &srv.http,
            &srv.token,
            "PUT",
            &format!("/api/paths/{name}"),
            Some(OTHER),
        );
        assert_eq!(r.status, 200, "{r:?}");
    }
    assert!(
        files_in(&elsewhere).is_empty(),
        "{:?}",
        files_in(&elsewhere)
    );
    let moved: Vec<String> = files_in(&dir.join("moved"))
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(moved, ["p1.toml", "p1.toml.bak", "p2.toml"], "{moved:?}");
    let r = authed(&srv.http, &srv.token, "GET", "/api/paths/p2", None);
    assert_eq!(r.json()["control_points"][2], serde_json::json!([6.0, 2.0]));
}

#[test]
fn a_session_folder_swapped_for_a_link_during_the_session_gets_no_recording() {
    let dir = temp_dir("swapped-session");
    let rec = dir.join("rec");
    let mut srv = serve_with(&dir, 5.0, &[]);
    // The recorder makes and opens its folder as the session starts.
    let t = Instant::now();
    while !rec.is_dir() {
        assert!(t.elapsed() < Duration::from_secs(30), "no session folder");
        std::thread::sleep(Duration::from_millis(20));
    }
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::rename(&rec, dir.join("moved")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, &rec).unwrap();
    // Swapped while the session still records.
    assert!(
        srv.proc.0.try_wait().unwrap().is_none(),
        "the session ended before the swap; the test proves nothing"
    );
    let status = srv.proc.finish();
    assert!(status.success(), "{status:?}");
    assert!(
        std::fs::read_dir(&elsewhere).unwrap().next().is_none(),
        "nothing in the link's target"
    );
    let kept = dir.join("moved/session.mcap");
    assert!(std::fs::metadata(&kept).unwrap().len() > 0);
    // The recording is whole: it replays.
    let o = cwa().arg("replay").arg(&kept).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A session folder that is a link at the start: refused before the
    // servers start, naming it.
    let o = cwa()
        .args(["serve", "--duration-s", "5", "--http", "127.0.0.1:0"])
        .args(["--link", "127.0.0.1:0", "--paths"])
        .arg(dir.join("paths"))
        .arg("--record")
        .arg(&rec)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("the session folder") && err.contains("symbolic link"),
        "{err}"
    );
    assert!(
        !String::from_utf8_lossy(&o.stdout).contains("open http"),
        "not served"
    );
    assert!(std::fs::read_dir(&elsewhere).unwrap().next().is_none());
}

#[test]
fn a_token_file_with_a_second_name_is_refused() {
    let dir = temp_dir("token");
    let f = dir.join("token");
    std::fs::write(&f, "a".repeat(40)).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
    std::fs::hard_link(&f, dir.join("elsewhere")).unwrap();
    let o = cwa()
        .args(["serve", "--duration-s", "1", "--http", "127.0.0.1:0"])
        .args(["--link", "127.0.0.1:0", "--paths"])
        .arg(dir.join("paths"))
        .arg("--token-file")
        .arg(&f)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("--token-file") && err.contains("token in ") && err.contains("2 names"),
        "{err}"
    );
    assert!(!err.contains(&"a".repeat(40)), "{err}");
    assert!(
        o.stdout.is_empty(),
        "nothing announced: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(std::fs::read(&f).unwrap(), "a".repeat(40).as_bytes());
}

#[test]
fn a_tls_folder_holding_a_hard_linked_key_is_refused() {
    let dir = temp_dir("tls");
    let tls = dir.join("tls");
    let args = ["--remote", "--tls-dir", tls.to_str().unwrap()];
    // The first run makes the certificate and key.
    drop(serve_with(&dir, 60.0, &args));
    let key = std::fs::read(tls.join("key.pem")).unwrap();
    std::fs::hard_link(tls.join("key.pem"), dir.join("key-copy.pem")).unwrap();
    let o = cwa()
        .args(["serve", "--duration-s", "1", "--http", "127.0.0.1:0"])
        .args(["--link", "127.0.0.1:0", "--paths"])
        .arg(dir.join("paths"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("key.pem in the TLS folder") && err.contains("2 names"),
        "{err}"
    );
    assert!(
        !String::from_utf8_lossy(&o.stdout).contains("open https://"),
        "not served"
    );
    assert_eq!(std::fs::read(tls.join("key.pem")).unwrap(), key);
    // The folder itself a link: refused too.
    std::fs::remove_file(dir.join("key-copy.pem")).unwrap();
    std::fs::rename(&tls, dir.join("real-tls")).unwrap();
    std::os::unix::fs::symlink(dir.join("real-tls"), &tls).unwrap();
    let o = cwa()
        .args(["serve", "--duration-s", "1", "--http", "127.0.0.1:0"])
        .args(["--link", "127.0.0.1:0", "--paths"])
        .arg(dir.join("paths"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("symbolic link") && err.contains("TLS folder"),
        "{err}"
    );
}
