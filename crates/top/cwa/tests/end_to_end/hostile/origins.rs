//! A foreign page and a rebound name: refused by origin and by host.

use super::serve;
use crate::support;
use crate::support::upgrade;
use std::time::Duration;
use support::request;

#[test]
fn a_foreign_page_cannot_drive_nor_watch_through_the_websockets() {
    let (srv, _d) = serve("ws-origin", &[]);
    let before = srv.state();
    let bearer = srv.bearer();
    let own = srv.origin();
    for path in ["/link", "/ws"] {
        // A page of another site, even one holding the token.
        assert_eq!(
            upgrade(
                &srv.http,
                path,
                &[
                    ("Origin", "https://evil.example"),
                    ("Authorization", &bearer)
                ]
            ),
            403,
            "{path}"
        );
        // DNS rebinding: the attacker's name resolving to 127.0.0.1.
        assert_eq!(
            upgrade(
                &srv.http,
                path,
                &[
                    ("Host", "attacker.evil.example:8080"),
                    ("Origin", "http://attacker.evil.example:8080")
                ]
            ),
            403,
            "{path}"
        );
        // The server's own origin, without the token.
        assert_eq!(upgrade(&srv.http, path, &[("Origin", &own)]), 401, "{path}");
        // An opaque origin (a sandboxed frame, a file).
        assert_eq!(
            upgrade(
                &srv.http,
                path,
                &[("Origin", "null"), ("Authorization", &bearer)]
            ),
            403,
            "{path}"
        );
        // The real page: its origin and its token.
        assert_eq!(
            upgrade(
                &srv.http,
                path,
                &[("Origin", &own), ("Authorization", &bearer)]
            ),
            101,
            "{path}"
        );
    }
    std::thread::sleep(Duration::from_millis(300));
    srv.assert_unmoved(&before);
}

#[test]
fn cross_site_and_rebound_requests_change_nothing() {
    let (srv, dir) = serve("api", &[]);
    std::fs::create_dir_all(dir.join("paths")).unwrap();
    std::fs::write(
        dir.join("paths/p1.toml"),
        "control_points = [[0.0, 3.0], [4.0, 3.0], [8.0, 3.0]]\n",
    )
    .unwrap();
    let before = srv.state();
    let bearer = srv.bearer();
    let evil = [("Origin", "https://evil.example")];
    // A cross-site form post (text/plain needs no preflight), with and
    // without the token: refused by origin, by type, by token.
    let r = request(
        &srv.http,
        "POST",
        "/api/paths/p1/select",
        &[
            evil[0],
            ("Content-Type", "text/plain"),
            ("Authorization", &bearer),
        ],
        Some("x"),
    );
    assert_eq!(r.status, 403, "{r:?}");
    let r = request(
        &srv.http,
        "POST",
        "/api/paths/p1/select",
        &[("Content-Type", "text/plain"), ("Authorization", &bearer)],
        Some("x"),
    );
    assert_eq!(r.status, 415, "{r:?}");
    let r = request(
        &srv.http,
        "POST",
        "/api/paths/p1/select",
        &[("Content-Type", "application/json")],
        Some("{}"),
    );
    assert_eq!(r.status, 401, "{r:?}");
    // Without the token, the parameters.
    for (path, body) in [
        ("/api/params", r#"{"auto_speed_mps":0.1}"#),
        ("/api/beta", r#"{"beta":0.9}"#),
    ] {
        let r = request(
            &srv.http,
            "POST",
            path,
            &[("Content-Type", "application/json")],
            Some(body),
        );
        assert_eq!(r.status, 401, "{path}: {r:?}");
    }
    // DNS rebinding to the mode, the force feedback and the parameters.
    for (path, body) in [
        ("/api/mode", r#"{"mode":"free"}"#),
        ("/api/feedback", r#"{"on":false}"#),
        ("/api/params", r#"{"auto_speed_mps":0.1}"#),
        ("/api/beta", r#"{"beta":0.9}"#),
    ] {
        let r = request(
            &srv.http,
            "POST",
            path,
            &[
                ("Host", "attacker.evil.example:8080"),
                ("Content-Type", "application/json"),
                ("Authorization", &bearer),
            ],
            Some(body),
        );
        assert_eq!(r.status, 403, "{path}: {r:?}");
        let r = request(
            &srv.http,
            "POST",
            path,
            &[
                evil[0],
                ("Content-Type", "application/json"),
                ("Authorization", &bearer),
            ],
            Some(body),
        );
        assert_eq!(r.status, 403, "{path}: {r:?}");
    }
    // No CORS headers, ever.
    let r = srv.authed("GET", "/state", None);
    assert!(!r.headers.contains("access-control-allow"), "{r:?}");
    let after = srv.state();
    assert_eq!(after["mode"], before["mode"]);
    assert_eq!(after["feedback_on"], true);
    assert_eq!(
        after["params"], before["params"],
        "the parameters did not change"
    );
    let scene = srv.authed("GET", "/scene", None).json();
    assert_ne!(scene["path"]["name"], "p1", "the path did not change");
    srv.assert_unmoved(&before);
}
