//! Planted links in the path library and a crafted recording.

use super::{serve, temp_dir};
use crate::support::{cwa, Run};
use serde_json::Value;

#[test]
fn the_path_library_refuses_links_and_never_echoes_a_file() {
    let (srv, dir) = serve("library", &[]);
    let paths = dir.join("paths");
    std::fs::create_dir_all(&paths).unwrap();
    let body = r#"{"control_points": [[0.0, 0.0], [4.0, 0.0], [8.0, 1.0]]}"#;
    assert_eq!(srv.authed("PUT", "/api/paths/p1", Some(body)).status, 200);
    // A file the attacker wants overwritten, linked at the names the old
    // writer used for its temporary file.
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "keep me\n").unwrap();
    for n in [
        ".p1.toml.tmp".to_string(),
        format!(".p1.toml.tmp-{}.toml", srv.proc.0.id()),
    ] {
        std::os::unix::fs::symlink(&victim, paths.join(n)).unwrap();
    }
    let r = srv.authed("PUT", "/api/paths/p1", Some(body));
    assert_eq!(r.status, 200, "{r:?}");
    assert!(
        !r.body.contains(&dir.display().to_string()),
        "names only: {r:?}"
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me\n");
    // A secret linked in as a path: refused, its content never shown.
    let secret = dir.join("secret.toml");
    std::fs::write(&secret, "password = \"hunter2\"\n").unwrap();
    std::os::unix::fs::symlink(&secret, paths.join("leak.toml")).unwrap();
    for (method, path, b) in [
        ("GET", "/api/paths/leak", None),
        ("POST", "/api/paths/leak/select", Some("{}")),
    ] {
        let r = srv.authed(method, path, b);
        assert_eq!(r.status, 403, "{r:?}");
        assert!(
            r.body.contains("symbolic link") && !r.body.contains("hunter2"),
            "{r:?}"
        );
    }
    let r = srv.authed("PUT", "/api/paths/leak", Some(body));
    assert_eq!(r.status, 403, "{r:?}");
    assert_eq!(
        std::fs::read_to_string(&secret).unwrap(),
        "password = \"hunter2\"\n"
    );
    // A bad file in the folder: where, never what.
    std::fs::write(paths.join("bad.toml"), "control_points = \"hunter2\"\n").unwrap();
    let r = srv.authed("GET", "/api/paths/bad", None);
    assert_eq!(r.status, 422, "{r:?}");
    assert!(
        r.body.contains("bad.toml") && r.body.contains("line 1") && !r.body.contains("hunter2"),
        "{r:?}"
    );
    // The listing: names only, links left out.
    let l = srv.authed("GET", "/api/paths", None).json();
    assert!(l.get("dir").is_none(), "{l}");
    assert!(
        !l["paths"]
            .as_array()
            .unwrap()
            .contains(&Value::from("leak")),
        "{l}"
    );
}

#[test]
fn a_crafted_recording_is_refused_not_a_panic() {
    let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/crafted-session.mcap");
    for args in [vec!["path", "from-trace"], vec!["replay"]] {
        let scratch = temp_dir("crafted");
        let out = scratch.join("p.toml");
        let mut c = cwa();
        c.args(&args).arg(&f);
        if args[0] == "path" {
            c.arg("--out").arg(&out);
        }
        let err = c.exits(1).stderr;
        assert!(
            err.contains("crafted-session.mcap") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
        assert!(!out.exists());
    }
}
