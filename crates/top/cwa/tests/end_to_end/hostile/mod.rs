//! Every way into the live system, tried as an attacker would, from
//! loopback: without the token, from a foreign page, through a rebound
//! name, by flooding, by trickling, by never reading, by going silent, by
//! planting files and by crafting them. Each test asserts the refusal and
//! that the chair did not move (or stopped, within its bound).
//!
//! One file an idea: origins and rebound names (`origins`), the token
//! (`tokens`), what listens where (`loopback`), TLS (`tls`), the caps on
//! clients (`caps`), the deadlines for slow clients (`deadlines`), the seat
//! kept without driving (`seat`), planted and crafted files (`files`),
//! sizes beyond their bounds (`bounds`), the planner (`planner`) and a
//! degraded link (`degraded`).

mod bounds;
mod caps;
mod deadlines;
mod degraded;
mod files;
mod loopback;
mod origins;
mod planner;
mod seat;
mod tls;
mod tokens;

use crate::support;
use crate::support::pose;

use serde_json::Value;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};
use support::{serve_with, state, Served};

pub(super) fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("hostile", name)
}

pub(super) fn serve(name: &str, extra: &[&str]) -> (Served, support::Scratch) {
    let dir = temp_dir(name);
    (serve_with(&dir, 120.0, extra), dir)
}

/// The chair stands where it stood, nobody drives it, and it is at rest.
pub(super) fn unmoved(srv: &Served, before: &Value) {
    let now = state(&srv.http, &srv.token);
    assert_eq!(pose(&now), pose(before), "the chair moved: {now}");
    assert_eq!(now["v_mps"], 0.0, "{now}");
    assert!(now["client"].is_null(), "somebody drives: {now}");
}

/// A raw WebSocket upgrade of `path` with `headers`: the status line's
/// code (101 when it would be upgraded).
pub(super) fn upgrade(addr: &str, path: &str, headers: &[(&str, &str)]) -> u16 {
    let mut h = vec![
        ("Upgrade", "websocket"),
        ("Connection", "Upgrade"),
        ("Sec-WebSocket-Version", "13"),
        ("Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ=="),
    ];
    h.extend_from_slice(headers);
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut head = format!("GET {path} HTTP/1.1\r\n");
    if !h.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
        head.push_str(&format!("Host: {addr}\r\n"));
    }
    for (k, v) in &h {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    head.push_str("\r\n");
    s.write_all(head.as_bytes()).unwrap();
    let mut line = String::new();
    BufReader::new(s).read_line(&mut line).unwrap();
    line.get(9..12).and_then(|c| c.parse().ok()).unwrap_or(0)
}

pub(super) fn wait_state(
    srv: &Served,
    secs: f64,
    what: &str,
    pred: impl Fn(&Value) -> bool,
) -> Value {
    let t = Instant::now();
    loop {
        let s = state(&srv.http, &srv.token);
        if pred(&s) {
            return s;
        }
        assert!(
            t.elapsed().as_secs_f64() < secs,
            "{what}: not within {secs} s: {s}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}
