//! A link that jitters still drives: `cwa joystick` (the binary's own
//! client, a scripted stick) through the impairment proxy to a real
//! `cwa serve`. A Wi-Fi-like link (20 ± 15 ms, a 150 ms stall every 2 s)
//! drives nearly as fast as a clean one and never inhibits the held stick;
//! a 2 s stall stops the chair within the stale budget and then wants the
//! stick at the centre. The checks are on the loop's own state (its
//! nominal time, pose and safety word), read while it runs, so that they
//! hold on a loaded machine.

use crate::support::v;
use crate::support::{self, proxy::Impairment, proxy::Proxy};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A straight corridor 40 m long, nothing in the way.
const CORRIDOR: &str = "name = \"corridor\"\n[path]\ncontrol_points = [[0.0, 0.0], [20.0, 0.0], [40.0, 0.0]]\n[start]\nx_m = 1.0\ny_m = 0.0\n";

/// `cwa serve`'s defaults the checks rely on.
const STALE_S: f64 = 0.1;
const RATE_HZ: f64 = 100.0;
/// The chair preset's acceleration (and deceleration) limit, m/s².
const ACCEL_MPS2: f64 = 0.5;

fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("jitter", name)
}

fn serve(dir: &Path) -> support::Served {
    let scenario = dir.join("corridor.toml");
    std::fs::write(&scenario, CORRIDOR).unwrap();
    support::serve_with(dir, 120.0, &[scenario.to_str().unwrap()])
}

/// A stick script: neutral, then `fx` from 0.5 s, and the keyframes
/// `more` after; disconnects at `duration_s`.
fn script(dir: &Path, name: &str, duration_s: f64, more: &str) -> PathBuf {
    let f = dir.join(name);
    std::fs::write(
        &f,
        format!(
            "rate_hz = 50\nduration_s = {duration_s}\nkeyframes = [{{ t_s = 0, fx = 0, fy = 0 }}, {{ t_s = 0.5, fx = 6, fy = 0 }}{more}]\nat_end = \"disconnect\"\n"
        ),
    )
    .unwrap();
    f
}

/// `cwa joystick --connect addr --input script:FILE`, its stderr piped.
fn joystick(addr: &str, token: &str, script: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_cwa"))
        .args(["joystick", "--connect", addr, "--input"])
        .arg(format!("script:{}", script.display()))
        .env("CWA_TOKEN", token)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Reads `/state` as fast as it answers until stopped: every state read.
fn watch(
    http: String,
    token: String,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<Vec<Value>> {
    std::thread::spawn(move || {
        let mut seen = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            seen.push(support::state(&http, &token));
            std::thread::sleep(Duration::from_millis(5));
        }
        seen
    })
}

fn t(s: &Value) -> f64 {
    s["t_s"].as_f64().unwrap()
}

fn x(s: &Value) -> f64 {
    s["pose"]["x_m"].as_f64().unwrap()
}

fn applied_fx(s: &Value) -> f64 {
    s["stick"]["fx"].as_f64().unwrap()
}

/// Polls `/state` until `pred` holds, at most `secs`.
fn wait_state(
    srv: &support::Served,
    secs: f64,
    what: &str,
    pred: impl Fn(&Value) -> bool,
) -> Value {
    let t0 = Instant::now();
    loop {
        let s = support::state(&srv.http, &srv.token);
        if pred(&s) {
            return s;
        }
        assert!(
            t0.elapsed().as_secs_f64() < secs,
            "{what}: not within {secs} s; last {s}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// What one scripted hold did: the mean speed over the hold (distance over
/// the loop's own time, from the first to the last state that applied the
/// push), the states in it, and the joystick's stderr.
struct Hold {
    mean_mps: f64,
    during: Vec<Value>,
    said: String,
}

/// One scripted hold of `fx = 6` through `addr`.
fn hold(srv: &support::Served, addr: &str, script: &Path) -> Hold {
    wait_state(srv, 20.0, "at rest, nobody driving", |s| {
        v(s) == 0.0 && s["client"].is_null()
    });
    let stop = Arc::new(AtomicBool::new(false));
    let watcher = watch(srv.http.clone(), srv.token.clone(), stop.clone());
    let out = joystick(addr, &srv.token, script)
        .wait_with_output()
        .unwrap();
    stop.store(true, Ordering::Relaxed);
    let seen = watcher.join().unwrap();
    let said = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "the joystick: {said}");
    let first = seen
        .iter()
        .position(|s| applied_fx(s) > 0.0)
        .expect("the push applied");
    let last = seen.iter().rposition(|s| applied_fx(s) > 0.0).unwrap();
    let (a, b) = (&seen[first], &seen[last]);
    let mean_mps = (x(b) - x(a)) / (t(b) - t(a));
    Hold {
        mean_mps,
        during: seen[first..=last].to_vec(),
        said,
    }
}

#[test]
fn a_wifi_like_link_drives_on_without_an_inhibit() {
    let dir = temp_dir("wifi");
    let srv = serve(&dir);
    let s = script(&dir, "hold.toml", 7.0, "");
    let clean = hold(&srv, &srv.link, &s);
    let proxy = Proxy::start(&srv.link);
    proxy.set(Impairment::wifi());
    let wifi = hold(&srv, &proxy.addr, &s);
    let ratio = wifi.mean_mps / clean.mean_mps;
    let gaps: Vec<&Value> = wifi
        .during
        .iter()
        .map(|s| &s["link_gap"])
        .filter(|g| !g.is_null())
        .collect();
    let longest = gaps
        .iter()
        .filter_map(|g| g["ms"].as_f64())
        .fold(0.0, f64::max);
    let counted = gaps.iter().filter_map(|g| g["count"].as_u64()).max();
    eprintln!(
        "mean speed: clean {:.3} m/s, Wi-Fi-like {:.3} m/s ({:.0} %); {} stale gaps, the longest {longest:.0} ms",
        clean.mean_mps,
        wifi.mean_mps,
        ratio * 100.0,
        counted.unwrap_or(0)
    );
    assert!(
        clean.mean_mps > 0.3,
        "the clean link drove: {}",
        clean.mean_mps
    );
    assert!(
        ratio >= 0.7,
        "the Wi-Fi-like link drove at {:.0} %",
        ratio * 100.0
    );
    // The stalls made stale gaps (else this tested nothing), and every one
    // was driven on: never inhibited while the stick was held.
    assert!(
        counted.is_some_and(|n| n >= 1),
        "no stale gap in {} states",
        wifi.during.len()
    );
    assert!(gaps.iter().all(|g| g["resumed"] == true), "{gaps:?}");
    let inhibited: Vec<&Value> = wifi
        .during
        .iter()
        .filter(|s| s["safety"] == "inhibited")
        .collect();
    assert!(
        inhibited.is_empty(),
        "inhibited while held: {:?}",
        inhibited.first()
    );
    // The joystick said so, in words that fit.
    assert!(
        wifi.said.contains("of frames; driving on"),
        "the joystick said: {}",
        wifi.said
    );
    assert!(
        !wifi.said.contains("return to the centre to drive again"),
        "{}",
        wifi.said
    );
}

#[test]
fn a_two_second_stall_stops_the_chair_and_then_wants_neutral() {
    let dir = temp_dir("stall");
    let srv = serve(&dir);
    let proxy = Proxy::start(&srv.link);
    // Pushed, then neutral at 9 s and pushed again from 9.5 s.
    let s = script(
        &dir,
        "stall.toml",
        14.0,
        ", { t_s = 9.0, fx = 0, fy = 0 }, { t_s = 9.5, fx = 6, fy = 0 }",
    );
    let mut js = joystick(&proxy.addr, &srv.token, &s);
    wait_state(&srv, 10.0, "driving through the proxy", |s| {
        s["safety"] == "ok" && v(s) > 0.4
    });
    proxy.update(|i| i.stalled = true);
    let stalled_at = Instant::now();
    // The first state after the stall began: the chair's speed and time.
    let from = support::state(&srv.http, &srv.token);
    let (t1, v1, x1) = (t(&from), v(&from).max(0.0), x(&from));
    // Stale within the budget (`stale_ms`, and a cycle or two: the state
    // read, the frame in flight), then at rest through the deceleration
    // limit: the speed may rise at most `a` until then, and falls at `a`
    // after.
    let budget_s = STALE_S + 3.0 / RATE_HZ;
    let peak = v1 + ACCEL_MPS2 * budget_s;
    let mut rest = None;
    while rest.is_none() {
        let s = support::state(&srv.http, &srv.token);
        let e = t(&s) - t1;
        let bound = ((v1 + ACCEL_MPS2 * e.clamp(0.0, budget_s))
            - ACCEL_MPS2 * (e - budget_s).max(0.0))
        .max(0.0);
        assert!(
            v(&s) <= bound + 1e-6,
            "{:.3} m/s at {:.2} s after the stall began, above {bound:.3}: {s}",
            v(&s),
            t(&s) - t1
        );
        if v(&s) == 0.0 {
            assert_eq!(s["safety"], "stale", "{s}");
            rest = Some(s);
        }
        assert!(
            stalled_at.elapsed() < Duration::from_secs(2),
            "not at rest within the stall"
        );
    }
    let rest = rest.unwrap();
    let d = x(&rest) - x1;
    let budget = peak * budget_s + peak * peak / (2.0 * ACCEL_MPS2) + 0.01;
    eprintln!("stalled at {v1:.2} m/s: at rest in {d:.3} m (budget {budget:.3} m)");
    assert!(d <= budget, "{d} m past the stall, budget {budget} m");
    // The rest of the 2 s, then the frames flood in, still deflected.
    std::thread::sleep(Duration::from_secs(2).saturating_sub(stalled_at.elapsed()));
    proxy.update(|i| i.stalled = false);
    let held = wait_state(&srv, 3.0, "inhibited after the stall", |s| {
        s["safety"] == "inhibited"
    });
    let gap = &held["link_gap"];
    assert_eq!(gap["resumed"], false, "{held}");
    assert!(gap["ms"].as_f64().unwrap() >= 1500.0, "{held}");
    // Held while the script pushes: no motion until the stick is neutral.
    let resting = wait_state(&srv, 12.0, "the script's neutral", |s| {
        assert!(
            s["safety"] != "inhibited" || (v(s) == 0.0 && x(s) == x(&held)),
            "moved while inhibited: {s}"
        );
        s["safety"] == "ok"
    });
    assert_eq!(x(&resting), x(&held), "no motion before neutral");
    wait_state(&srv, 5.0, "through neutral it drives again", |s| {
        s["safety"] == "ok" && v(s) > 0.1
    });
    let out = {
        let _ = js.wait();
        let mut e = String::new();
        use std::io::Read;
        js.stderr.take().unwrap().read_to_string(&mut e).unwrap();
        e
    };
    assert!(
        out.contains("the link was lost for")
            && out.contains("let the stick return to the centre to drive again"),
        "the joystick said: {out}"
    );
}
