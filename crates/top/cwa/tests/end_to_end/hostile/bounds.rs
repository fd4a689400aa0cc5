//! Inputs beyond their bounds: a frame, a script, heavy requests and
//! sizes that would fill memory.

use super::serve;
use crate::support;
use crate::support::{cwa, Run};
use support::link::Link;

#[test]
fn an_oversized_websocket_frame_gets_an_error_before_the_close() {
    let (srv, _d) = serve("big-frame", &[]);
    let mut ws = support::websocket(&srv.http, &srv.token, "/link");
    let (welcome, _) = support::link::ws_shake(&mut ws, &srv.token, "drive-if-free");
    assert!(
        matches!(welcome, cwa_link::ServerMsg::Welcome { .. }),
        "{welcome:?}"
    );
    let big = format!(
        "{{\"type\":\"stick\",\"seq\":1,\"fx\":0,\"fy\":0,\"pad\":\"{}\"}}",
        "x".repeat(70 * 1024)
    );
    let _ = ws.send(tungstenite::Message::Text(big.into()));
    let mut error = None;
    while let Ok(m) = ws.read() {
        if let tungstenite::Message::Text(t) = m {
            if t.contains("\"error\"") {
                error = Some(t.to_string());
            }
        }
    }
    let e = error.expect("an error reply before the close");
    assert!(e.contains("frame larger than 4096 bytes"), "{e}");
}

#[test]
fn a_script_beyond_the_full_stick_is_refused_before_it_drives() {
    let (srv, dir) = serve("script-range", &[]);
    let before = srv.state();
    let script = support::script(&dir, "s.toml", "rate_hz = 50\nduration_s = 3\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 1, fx = 11, fy = 0 }]\nat_end = \"neutral\"\n");
    let err = support::joystick(&srv.link, &srv.token, &script).fails();
    assert!(err.contains("keyframes[1].fx = 11"), "{err}");
    // Its goodbye reaches the server a moment after it exits.
    srv.wait_state(2.0, "the refused joystick gone", |s| s["client"].is_null());
    srv.assert_unmoved(&before);
    // Without a token, the joystick says where to get one.
    let err = support::joystick(&srv.link, &srv.token, &script)
        .env_remove("CWA_TOKEN")
        .fails();
    assert!(err.contains("CWA_TOKEN"), "{err}");
}

#[test]
fn heavy_requests_are_bounded() {
    let (srv, _d) = serve("heavy", &[]);
    let r = srv.authed("POST", "/api/wtp/start", Some("{}"));
    assert_eq!(r.status, 200, "{r:?}");
    let r = srv.authed("POST", "/api/wtp/stop", Some(r#"{"fit": 3000}"#));
    assert_eq!(r.status, 422, "{r:?}");
    assert!(r.body.contains("at most 2000"), "{r:?}");
    let points: Vec<[f64; 2]> = (0..10_001).map(|i| [i as f64 * 0.5, 0.0]).collect();
    let body = serde_json::json!({ "control_points": points }).to_string();
    let r = srv.authed("POST", "/api/paths/preview", Some(&body));
    assert_eq!(r.status, 422, "{r:?}");
    assert!(r.body.contains("at most 10000"), "{r:?}");
}

#[test]
fn sizes_that_would_fill_memory_are_refused() {
    let (srv, dir) = serve("sizes", &[]);
    // A walk-through renewal at a spacing of 1e-10 m: refused, the server up.
    let (mut c, _) = Link::shake(&srv.link, &srv.token, "drive");
    c.hold(0.0, 0.0, 0.1);
    for every in ["1e-10", "1e-300"] {
        let r = srv.authed("POST", "/api/wtp/start", Some("{}"));
        assert_eq!(r.status, 200, "{r:?}");
        c.hold(4.0, 8.0, 1.0);
        c.hold(0.0, 0.0, 0.3);
        let body = format!(r#"{{"every_m": {every}}}"#);
        let r = srv.authed("POST", "/api/wtp/stop", Some(&body));
        assert_eq!(r.status, 422, "{every}: {r:?}");
        assert!(r.body.contains("at most"), "{r:?}");
    }
    assert!(
        srv.state()["cycle"].as_u64().unwrap() > 0,
        "the server is up"
    );
    // The command line's fit is bounded as the GUI's is.
    let csv = dir.join("trail.csv");
    let mut text = String::from("t_s,x_m,y_m\n");
    for i in 0..3000 {
        text.push_str(&format!(
            "{},{},{}\n",
            i as f64 * 0.01,
            i as f64 * 0.01,
            0.0
        ));
    }
    std::fs::write(&csv, text).unwrap();
    let err = cwa()
        .args(["path", "from-trace"])
        .arg(&csv)
        .args(["--fit", "2500", "--out"])
        .arg(dir.join("o.toml"))
        .exits(1)
        .stderr;
    assert!(err.contains("at most 2000"), "{err}");
}
