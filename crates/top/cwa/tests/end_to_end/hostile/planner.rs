//! The map and the planner: trust, bad bodies, and a flood of plans.

use super::serve;
use crate::support;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};
use support::http::{head, status_of};
use support::link::Link;
use support::{request, Served};

/// The ward on its map (examples/scenarios/10_ward_map.toml).
fn serve_ward(name: &str) -> (Served, support::Scratch) {
    let ward = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/scenarios/10_ward_map.toml");
    serve(name, &[ward.to_str().unwrap()])
}

/// `POST /api/plan` with the token and `body`, from the loopback address
/// `from` (each address is a client of its own to the heavy jobs' rule).
fn plan_from(from: [u8; 4], http: &str, token: &str, body: &str) -> u16 {
    let sock = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
    sock.bind(&std::net::SocketAddr::from((from, 0)).into())
        .unwrap();
    let to: std::net::SocketAddr = http.parse().unwrap();
    sock.connect(&to.into()).unwrap();
    let mut s: TcpStream = sock.into();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let (bearer, length) = (format!("Bearer {token}"), body.len().to_string());
    let post = head(
        http,
        "POST",
        "/api/plan",
        &[
            ("Connection", "close"),
            ("Authorization", &bearer),
            ("Content-Type", "application/json"),
            ("Content-Length", &length),
        ],
    );
    s.write_all((post + body).as_bytes()).unwrap();
    let mut line = String::new();
    let _ = BufReader::new(s).read_line(&mut line);
    status_of(&line)
}

#[test]
fn the_map_and_the_planner_want_the_token_and_this_servers_own_name_and_origin() {
    let (srv, _d) = serve_ward("plan-trust");
    let before = srv.state();
    let goal = r#"{"to": {"x_m": 9.5, "y_m": 4.4, "heading_deg": 0}}"#;
    let json = [("Content-Type", "application/json")];
    // No token: 401, for the image and the planner.
    assert_eq!(request(&srv.http, "GET", "/map.png", &[], None).status, 401);
    assert_eq!(
        request(&srv.http, "POST", "/api/plan", &json, Some(goal)).status,
        401
    );
    let bearer = srv.bearer();
    let auth = ("Authorization", bearer.as_str());
    // A rebound name, a foreign page, a form: refused.
    let r = request(
        &srv.http,
        "GET",
        "/map.png",
        &[auth, ("Host", "evil.example:80")],
        None,
    );
    assert_eq!(r.status, 403, "{r:?}");
    let r = request(
        &srv.http,
        "POST",
        "/api/plan",
        &[auth, json[0], ("Origin", "http://evil.example")],
        Some(goal),
    );
    assert_eq!(r.status, 403, "{r:?}");
    let r = request(
        &srv.http,
        "POST",
        "/api/plan",
        &[auth, ("Content-Type", "text/plain")],
        Some(goal),
    );
    assert_eq!(r.status, 415, "{r:?}");
    // With the token: the PNG, as cached.
    let r = srv.authed("GET", "/map.png", None);
    assert_eq!(r.status, 200, "{r:?}");
    assert!(r.headers.contains("content-type: image/png"), "{r:?}");
    assert!(
        r.body.contains("PNG") && r.body.contains("IHDR"),
        "not a PNG"
    );
    srv.assert_unmoved(&before);
}

#[test]
fn bad_plan_bodies_get_their_field_named_and_the_server_stays_up() {
    let (srv, _d) = serve_ward("plan-bodies");
    let post = |body: &str| srv.authed("POST", "/api/plan", Some(body));
    for (body, status, says) in [
        (r#"{"to": {"x_m": 9.5, "y_m": 4.4}}"#, 422, "heading_deg"),
        (
            r#"{"to": {"x_m": "NaN", "y_m": 4.4, "heading_deg": 0}}"#,
            422,
            "x_m",
        ),
        (
            r#"{"to": {"x_m": 1e7, "y_m": 4.4, "heading_deg": 0}}"#,
            422,
            "to.x_m",
        ),
        (
            r#"{"to": {"x_m": 9.5, "y_m": 4.4, "heading_deg": 1e300}}"#,
            422,
            "to.heading_deg",
        ),
        (
            r#"{"to": {"x_m": 9.5, "y_m": 4.4, "heading_deg": 0}, "via": 1}"#,
            422,
            "via",
        ),
        (r#"{"from": {}}"#, 422, "from"),
        (r#"{"to": "#, 400, "EOF"),
        // The goal inside the bed: the planner's refusal says where.
        (
            r#"{"to": {"x_m": 9.5, "y_m": 5.4, "heading_deg": 0}}"#,
            422,
            "the goal (9.50, 5.40) is occupied",
        ),
    ] {
        let r = post(body);
        assert_eq!(r.status, status, "{body}: {r:?}");
        assert!(
            r.json()["error"].as_str().unwrap_or("").contains(says),
            "{body}: {r:?}"
        );
    }
    let huge = format!(
        r#"{{"to": {{"x_m": 9.5, "y_m": 4.4, "heading_deg": 0}}, "pad": "{}"}}"#,
        "x".repeat(100_000)
    );
    let r = post(&huge);
    assert_eq!(r.status, 413, "{r:?}");
    assert!(
        r.json()["error"].as_str().unwrap().contains("4096 bytes"),
        "{r:?}"
    );
    // And a good one: the path from where the chair stands, through the
    // door, with its figures.
    let r = post(r#"{"to": {"x_m": 9.5, "y_m": 4.4, "heading_deg": 0}}"#);
    assert_eq!(r.status, 200, "{r:?}");
    let v = r.json();
    let through_door = v["samples"].as_array().unwrap().iter().any(|p| {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        (5.6..=6.4).contains(&x) && (y - 2.575).abs() < 0.05
    });
    assert!(through_door, "{v}");
    assert!(v["min_clearance_m"].as_f64().unwrap() >= 0.05, "{v}");
    assert!(v["max_kappa_per_m"].as_f64().unwrap() <= v["kappa_max_per_m"].as_f64().unwrap());
    assert!(v["length_m"].as_f64().unwrap() > 8.0, "{v}");
    assert!(
        srv.state()["cycle"].as_u64().unwrap() > 0,
        "the server is up"
    );
    // Without a map: 409, for the planner and the image.
    let (lab, _d) = serve("plan-no-map", &[]);
    let r = lab.authed(
        "POST",
        "/api/plan",
        Some(r#"{"to": {"x_m": 1, "y_m": 0, "heading_deg": 0}}"#),
    );
    assert_eq!(r.status, 409, "{r:?}");
    assert_eq!(lab.authed("GET", "/map.png", None).status, 409);
}

#[test]
fn a_flood_of_plans_from_several_clients_does_not_delay_the_driver() {
    let (srv, _d) = serve_ward("plan-flood");
    let (mut c, r) = Link::shake(&srv.link, &srv.token, "drive");
    assert!(r.contains("welcome"), "{r}");
    // The driver's round trip at 50 Hz, at rest (plans start from here),
    // for at least `secs` and until `done` (at most 90 s). A stale reply
    // counts against the server unless the machine itself paused just
    // before it (support::pauses: a host that caps the VM's CPU stops it
    // whole for up to 100 ms, and the chair rightly stops after that).
    let pauses = support::pauses::Pauses::watch();
    let rtt = |c: &mut Link, secs: f64, done: &dyn Fn() -> bool| -> (Vec<f64>, Vec<String>) {
        let t0 = Instant::now();
        let (mut out, mut stale) = (Vec::new(), Vec::new());
        while t0.elapsed().as_secs_f64() < secs || (!done() && t0.elapsed().as_secs() < 90) {
            let t = Instant::now();
            let r = c.stick(0.0, 0.0);
            out.push(t.elapsed().as_secs_f64() * 1e3);
            assert!(r.contains("\"type\":\"feedback\""), "{r}");
            if r.contains("\"safety\":\"stale\"") && !pauses.explain(Instant::now()) {
                stale.push(r);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        out.sort_by(f64::total_cmp);
        (out, stale)
    };
    let p99 = |v: &[f64]| v[((v.len() - 1) as f64 * 0.99).round() as usize];
    let (quiet, stale_quiet) = rtt(&mut c, 1.5, &|| true);
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let planned_now = std::sync::Arc::new(std::sync::atomic::AtomicU32::new(0));
    // Three clients, each looping plans as fast as answered: one a goal
    // beside the bed, one the same goal heading into the wall (the search
    // runs to its budget), one alternating.
    let goals = [
        r#"{"to": {"x_m": 9.5, "y_m": 4.4, "heading_deg": 0}}"#,
        r#"{"to": {"x_m": 9.5, "y_m": 4.4, "heading_deg": 90}}"#,
        r#"{"to": {"x_m": 3.0, "y_m": 4.5, "heading_deg": 180}}"#,
    ];
    let floods: Vec<_> = (0..3u8)
        .map(|k| {
            let (http, token, stop) = (srv.http.clone(), srv.token.clone(), stop.clone());
            let planned_now = planned_now.clone();
            std::thread::spawn(move || {
                let mut answers = std::collections::BTreeMap::<u16, u32>::new();
                let mut i = 0usize;
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    let g = goals[(k as usize + i) % goals.len()];
                    let code = plan_from([127, 0, 0, 1 + k], &http, &token, g);
                    if code == 200 {
                        planned_now.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    }
                    *answers.entry(code).or_default() += 1;
                    i += 1;
                }
                answers
            })
        })
        .collect();
    // Under the plans for 4 s, and on until three have been answered
    // (a loaded machine plans more slowly: wait for the event).
    let (flooded, stale) = rtt(&mut c, 4.0, &|| {
        planned_now.load(std::sync::atomic::Ordering::Relaxed) >= 3
    });
    let t = Instant::now();
    let s = srv.state();
    let state_ms = t.elapsed().as_secs_f64() * 1e3;
    let s_paused = s["safety"] == "stale" && pauses.explain(t);
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let answers: Vec<_> = floods.into_iter().map(|f| f.join().unwrap()).collect();
    eprintln!(
        "driver round trip p99 {:.2} ms quiet, {:.2} ms (max {:.2}) under the plans; /state {state_ms:.1} ms; answers by client {answers:?}",
        p99(&quiet),
        p99(&flooded),
        flooded[flooded.len() - 1]
    );
    assert!(
        stale_quiet.is_empty(),
        "stale before the plans: {stale_quiet:?}"
    );
    eprintln!("{}", pauses.summary());
    assert!(stale.is_empty(), "stale under the plans: {stale:?}");
    assert!(s["safety"] == "ok" || s_paused, "{s}");
    let planned: u32 = answers
        .iter()
        .map(|a| a.get(&200).copied().unwrap_or(0))
        .sum();
    assert!(planned >= 3, "the plans did not run: {answers:?}");
    assert!(
        answers
            .iter()
            .all(|a| a.keys().all(|k| [200, 422, 429].contains(k))),
        "{answers:?}"
    );
    assert!(
        p99(&flooded) <= (3.0 * p99(&quiet)).max(15.0),
        "the driver was delayed: p99 {:.2} ms under the plans, {:.2} ms before",
        p99(&flooded),
        p99(&quiet)
    );
    assert!(state_ms < 200.0, "/state took {state_ms:.0} ms");
}
