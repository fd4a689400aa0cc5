//! The degraded link: `cwa joystick` through the impairment proxy.

use super::serve;
use crate::support;
use crate::support::{pose, v, Served};
use std::time::{Duration, Instant};
use support::proxy::{Impairment, Proxy};

fn joystick(srv: &Served, via: &str, script: &str, dir: &std::path::Path) -> support::Proc {
    let name = format!("js-{}.toml", Instant::now().elapsed().as_nanos());
    let f = support::script(dir, &name, script);
    support::Proc(
        support::joystick(via, &srv.token, &f)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap(),
    )
}

/// Forward 6 (of 10) from 0.3 s, for a minute.
const FORWARD: &str = "rate_hz = 50\nduration_s = 60\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.3, fx = 6, fy = 0 }]\nat_end = \"hold\"\n";

#[test]
fn delay_and_jitter_still_drive_and_each_stall_stops_within_the_bound() {
    let (srv, dir) = serve("stall", &[]);
    let proxy = Proxy::start(&srv.link);
    proxy.set(Impairment {
        delay_ms: 50.0,
        jitter_ms: 20.0,
        ..Default::default()
    });
    // Each stall longer than the resume window (0.5 s): the chair is
    // held until neutral after it (a stall within the window drives
    // on: jitter.rs).
    for (k, stall_s) in [0.7, 1.0, 2.0].into_iter().enumerate() {
        // A joystick that starts at neutral, then pushes forward.
        let js = joystick(&srv, &proxy.addr, FORWARD, &dir);
        let before = srv.wait_state(8.0, "driving through 50 ± 20 ms of delay", |s| {
            v(s) > 0.5 && s["safety"] == "ok"
        });
        if k == 0 {
            // The frames come late, but in time: never stale, unless
            // the machine itself paused (support::pauses).
            let pauses = crate::support::pauses::Pauses::watch();
            let t = Instant::now();
            while t.elapsed().as_secs_f64() < 1.5 {
                let at = Instant::now();
                let s = srv.state();
                assert!(
                    s["safety"] == "ok" || pauses.explain(at),
                    "stale under 50 ± 20 ms of delay: {s}"
                );
                std::thread::sleep(Duration::from_millis(20));
            }
            eprintln!("{}", pauses.summary());
        }
        let before = if k == 0 { srv.state() } else { before };
        let v0 = v(&before);
        proxy.update(|i| i.stalled = true);
        let stale = srv.wait_state(1.0, "stale in the stall", |s| s["safety"] == "stale");
        let _ = stale;
        std::thread::sleep(Duration::from_secs_f64(stall_s));
        proxy.update(|i| i.stalled = false);
        // The backlog and the frames after it are deflected: the
        // chair is held until neutral, and comes to rest.
        let rest = srv.wait_state(v0 / 0.5 + 1.0, "at rest after the stall", |s| v(s) == 0.0);
        // Held at rest: stale while the frames after the stall do not
        // flow yet (on a loaded machine the joystick's own frames come
        // late), then inhibited once they do, the stick deflected.
        let t = Instant::now();
        loop {
            let after = srv.state();
            assert!(
                v(&after) == 0.0
                    && ["stale", "inhibited"].contains(&after["safety"].as_str().unwrap_or("")),
                "after a {stall_s} s stall the deflected stick drove on: {after}"
            );
            if after["safety"] == "inhibited" && t.elapsed() > Duration::from_millis(300) {
                break;
            }
            assert!(
                t.elapsed() < Duration::from_secs(3),
                "after a {stall_s} s stall the frames never flowed again: {after}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        let (a, b) = (pose(&rest), pose(&before));
        let d = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
        // Stale time, the delay in flight and a period, then the ramp
        // at the chair's 0.5 m/s².
        let bound = v0 * (0.1 + 0.07 + 0.02) + v0 * v0 / (2.0 * 0.5) + 0.03;
        eprintln!("stall {stall_s} s: stopped in {d:.3} m (bound {bound:.3} m)");
        assert!(
            d <= bound,
            "moved {d} m in a {stall_s} s stall, bound {bound} m"
        );
        drop(js);
        srv.wait_state(3.0, "the joystick gone", |s| s["client"].is_null());
    }
}

#[test]
fn after_a_stall_the_chair_moves_only_through_neutral() {
    let (srv, dir) = serve("neutral-after", &[]);
    let proxy = Proxy::start(&srv.link);
    // Forward, a stall at 2 s for 1 s (the script keeps pushing), then
    // neutral at 5 s and forward again at 5.5 s.
    let script = "rate_hz = 50\nduration_s = 30\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.3, fx = 6, fy = 0 }, { t_s = 5.0, fx = 0, fy = 0 }, { t_s = 5.5, fx = 6, fy = 0 }]\nat_end = \"hold\"\n";
    let t0 = Instant::now();
    let _js = joystick(&srv, &proxy.addr, script, &dir);
    srv.wait_state(4.0, "driving", |s| v(s) > 0.3);
    while t0.elapsed().as_secs_f64() < 2.0 {
        std::thread::sleep(Duration::from_millis(10));
    }
    proxy.update(|i| i.stalled = true);
    std::thread::sleep(Duration::from_secs(1));
    proxy.update(|i| i.stalled = false);
    // Deflected frames again, but the inhibit holds until 5 s.
    // Inhibited, the chair only slows (to rest), never speeds up.
    let mut seen_inhibited = false;
    let mut last_v = f64::INFINITY;
    while t0.elapsed().as_secs_f64() < 4.8 {
        let s = srv.state();
        if s["safety"] == "inhibited" {
            seen_inhibited = true;
            assert!(v(&s) <= last_v + 1e-12, "it sped up while inhibited: {s}");
            last_v = v(&s);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(last_v, 0.0, "at rest before neutral");
    assert!(
        seen_inhibited,
        "the deflected frames after the stall were not held"
    );
    srv.wait_state(4.0, "through neutral, it drives again", |s| {
        v(s) > 0.3 && s["safety"] == "ok"
    });
}

#[test]
fn a_half_open_cut_frees_the_seat_for_another_joystick() {
    let (srv, dir) = serve("cut", &[]);
    let proxy = Proxy::start(&srv.link);
    let _js = joystick(&srv, &proxy.addr, FORWARD, &dir);
    let before = srv.wait_state(6.0, "driving", |s| v(s) > 0.5);
    let driver = before["client"].clone();
    proxy.update(|i| i.cut = true);
    let v0 = v(&before);
    let rest = srv.wait_state(0.1 + v0 / 0.5 + 0.5, "stopped after the cut", |s| {
        v(s) == 0.0
    });
    assert!(
        rest["safety"] == "stale" || rest["safety"] == "no-client",
        "{rest}"
    );
    // The seat is released after 3 s of stale input.
    let cut = Instant::now();
    let freed = srv.wait_state(5.0, "the seat released", |s| s["client"].is_null());
    eprintln!(
        "seat released {:.1} s after the cut (driver was {driver})",
        cut.elapsed().as_secs_f64()
    );
    assert_eq!(v(&freed), 0.0);
    // A new joystick, straight to the server, drives.
    let _js2 = joystick(&srv, &srv.link, FORWARD, &dir);
    let s = srv.wait_state(6.0, "the new joystick drives", |s| v(s) > 0.3);
    assert_ne!(s["client"], driver, "{s}");
}

#[test]
fn a_throttled_link_stops_the_chair_rather_than_lag() {
    let (srv, dir) = serve("throttle", &[]);
    let proxy = Proxy::start(&srv.link);
    let _js = joystick(&srv, &proxy.addr, FORWARD, &dir);
    srv.wait_state(6.0, "driving", |s| v(s) > 0.5);
    // 400 bytes a second: a frame every ~0.12 s at best, slower than
    // the stale time allows.
    proxy.update(|i| i.bytes_per_s = 400.0);
    let s = srv.wait_state(4.0, "stale under the throttle", |s| {
        s["safety"] == "stale" || s["safety"] == "inhibited"
    });
    let _ = s;
    srv.wait_state(4.0, "at rest", |s| v(s) == 0.0);
}
