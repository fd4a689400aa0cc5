//! `cwa serve` and the main job (`cwa` alone): the state, its stream,
//! one driver at a time, and parameter changes.

use super::temp_dir;
use crate::support;
use crate::support::{cwa, Run};

/// With no subcommand, `cwa` is the live system with its GUI on
/// the simulated chair (the README's first command): it prints the GUI's
/// address, serves the page, and stops cleanly on SIGTERM. Skipped, with
/// the reason, when the default ports are taken on this machine.
#[test]
fn no_subcommand_serves_the_gui() {
    use std::io::{BufRead, BufReader};
    for port in [7420, 8080] {
        if std::net::TcpListener::bind(("127.0.0.1", port)).is_err() {
            eprintln!("skipped: port {port} is in use here");
            return;
        }
    }
    let dir = temp_dir("main-job");
    let child = cwa()
        .current_dir(&dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Stopped even when an assertion fails.
    let mut child = support::Proc(child);
    let mut out = BufReader::new(child.0.stdout.take().unwrap());
    let mut lines = String::new();
    for _ in 0..3 {
        out.read_line(&mut lines).unwrap();
    }
    // The address to open, with the run's token, as Jupyter prints it.
    let open = lines
        .lines()
        .find_map(|l| l.strip_prefix("open http://127.0.0.1:8080/?token="))
        .unwrap_or_else(|| panic!("no open line: {lines}"));
    assert!(open.len() >= 32, "{open}");
    let page = support::request(
        "127.0.0.1:8080",
        "GET",
        &format!("/?token={open}"),
        &[],
        None,
    );
    assert!(
        page.status == 200 && page.body.contains("id=\"display\""),
        "{page:?}"
    );
    assert!(!page.headers.contains("set-cookie"), "no cookie: {page:?}");
    let state = support::state("127.0.0.1:8080", open);
    assert!(state["cycle"].is_u64(), "{state}");
    std::process::Command::new("kill")
        .args(["-TERM", &child.0.id().to_string()])
        .status()
        .unwrap();
    assert!(
        child.finish().success(),
        "SIGTERM ends the main job with exit 0"
    );
    assert!(
        dir.join("out/sessions").is_dir(),
        "the session was recorded"
    );
}

/// `cwa serve` on free loopback ports: it says where it listens,
/// `GET /state` has the state's fields (pose, command, error, safety,
/// loop), `/ws` streams at 30 Hz or more, a refused joystick exits non-zero
/// with the server's reason, and `--duration-s` ends it with exit 0.
#[test]
fn serve_state_ws_and_a_refused_joystick() {
    let dir = temp_dir("serve-js");
    let served = support::serve_for(&dir, 6.0);
    let (link, http, token) = (&served.link, &served.http, &served.token);
    // GET /state, with the token.
    let v = served.state();
    for key in [
        "t_s",
        "cycle",
        "mode",
        "pose",
        "v_mps",
        "omega_radps",
        "wheels",
        "s_d_m",
        "lateral_error_m",
        "lambda",
        "stick",
        "feedback",
        "safety",
        "danger",
        "client",
        "loop",
    ] {
        assert!(v.get(key).is_some(), "/state lacks {key}: {v}");
    }
    assert!(
        ["no-client", "ok", "stale", "inhibited"].contains(&v["safety"].as_str().unwrap()),
        "{v}"
    );
    assert!(v["loop"]["rate_hz"].as_f64() == Some(100.0));
    // /ws: count messages over one second.
    let mut ws = support::websocket(http, token, "/ws");
    let t0 = std::time::Instant::now();
    let mut n = 0;
    while t0.elapsed().as_secs_f64() < 1.0 {
        let m = ws.read().unwrap();
        if let tungstenite::Message::Text(t) = m {
            let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
            assert!(v.get("cycle").is_some());
            n += 1;
        }
    }
    assert!(n >= 30, "{n} messages in 1 s");
    // A second driver is refused, with the reason, and exits non-zero.
    let script = support::script(&dir, "s.toml", "rate_hz = 50\nduration_s = 3\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }]\nat_end = \"disconnect\"\n");
    let first = support::joystick(link, token, &script).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(500));
    let err = support::joystick(link, token, &script).fails();
    assert!(
        err.contains("refused") && err.contains("another client drives"),
        "{err}"
    );
    let first = first.wait_with_output().unwrap();
    assert!(first.status.success());
    let status = served.proc.finish();
    assert!(status.success(), "--duration-s ends with exit 0");
}

/// Two changes of different parameters sent at once by two clients (β by
/// `/api/beta`, the Auto mode's speed by `/api/params`), 20 times each
/// with new values: the state ends with both last values, never one lost
/// to the other (each is a patch the loop resolves on the set in effect).
/// A body with neither field, or an unknown one, is refused naming it.
#[test]
fn two_changes_of_different_fields_at_once_both_take_effect() {
    let dir = temp_dir("patches");
    let served = support::serve_for(&dir, 20.0);
    let (http, token) = (served.http.clone(), served.token.clone());
    for round in 0..20u32 {
        let beta = 0.2 + 0.01 * f64::from(round);
        let speed = 0.3 + 0.01 * f64::from(round);
        let (h1, t1) = (http.clone(), token.clone());
        let a = std::thread::spawn(move || {
            support::authed(
                &h1,
                &t1,
                "POST",
                "/api/beta",
                Some(&format!("{{\"beta\": {beta}}}")),
            )
        });
        let (h2, t2) = (http.clone(), token.clone());
        let b = std::thread::spawn(move || {
            support::authed(
                &h2,
                &t2,
                "POST",
                "/api/params",
                Some(&format!("{{\"auto_speed_mps\": {speed}}}")),
            )
        });
        let (ra, rb) = (a.join().unwrap(), b.join().unwrap());
        assert_eq!((ra.status, rb.status), (200, 200), "{ra:?} {rb:?}");
        // Both answered: the loop applied both; the next state has both.
        let st = served.wait_state(1.0, &format!("round {round}: both"), |st| {
            st["params"]["beta"].as_f64() == Some(beta)
                && st["params"]["auto_speed_mps"].as_f64() == Some(speed)
        });
        assert_eq!(
            (
                st["params"]["beta"].as_f64(),
                st["params"]["auto_speed_mps"].as_f64()
            ),
            (Some(beta), Some(speed)),
            "round {round}: {}",
            st["params"]
        );
    }
    for (body, word) in [("{}", "at least one"), (r#"{"gamma": 1}"#, "gamma")] {
        let r = served.authed("POST", "/api/params", Some(body));
        assert!(r.status == 422 || r.status == 400, "{body}: {r:?}");
        assert!(r.body.contains(word), "{body}: {}", r.body);
    }
}

#[test]
fn a_beta_the_loop_refuses_reaches_the_gui_with_its_reason_and_the_state_shows_the_one_in_effect() {
    let dir = temp_dir("beta-answer");
    let served = support::serve_for(&dir, 6.0);
    let before = served.state();
    let beta0 = before["params"]["beta"].as_f64().unwrap();
    let refused = served.authed("POST", "/api/beta", Some(r#"{"beta": -1.0}"#));
    assert_eq!(refused.status, 422, "{refused:?}");
    assert!(refused.body.contains("beta"), "{}", refused.body);
    assert_eq!(served.state()["params"]["beta"].as_f64(), Some(beta0));
    let taken = served.authed("POST", "/api/beta", Some(r#"{"beta": 0.25}"#));
    assert_eq!(taken.status, 200, "{taken:?}");
    let l_max = taken.json()["l_max_m"].as_f64().unwrap();
    // The loop answered before its cycle's state went out: the next state
    // has it.
    let st = served.wait_state(1.0, "the new beta", |st| {
        st["params"]["beta"].as_f64() == Some(0.25)
    });
    assert_eq!(st["params"]["beta"].as_f64(), Some(0.25));
    // l_max = β F_ymax / P, from the loop's parameters.
    let fy_max = st["params"]["fy_max"].as_f64().unwrap();
    assert!((st["params"]["l_max_m"].as_f64().unwrap() - l_max).abs() < 1e-12);
    assert!(l_max > 0.0 && (l_max / (0.25 * fy_max)).is_finite());
    // The scene holds no copy of the parameters.
    let scene = served.authed("GET", "/scene", None).json();
    assert!(scene.get("beta").is_none(), "{scene}");
    served.proc.finish();
    let _ = std::fs::remove_dir_all(dir);
}
