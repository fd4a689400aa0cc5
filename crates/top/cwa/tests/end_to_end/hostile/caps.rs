//! The caps on clients refuse the excess at once, and running out of
//! descriptors is backed off.

use super::{serve, temp_dir};
use crate::support;
use crate::support::upgrade;
use std::net::TcpStream;
use std::process::Command;
use std::time::{Duration, Instant};
use support::link::Link;

#[test]
fn caps_refuse_the_excess_at_once() {
    let (srv, _d) = serve("caps", &["--max-link-clients", "2", "--max-watchers", "3"]);
    // Watchers: three state streams, the fourth refused.
    let ws: Vec<_> = (0..3)
        .map(|_| support::websocket(&srv.http, &srv.token, "/ws"))
        .collect();
    let bearer = srv.bearer();
    let own = srv.origin();
    assert_eq!(
        upgrade(
            &srv.http,
            "/ws",
            &[("Origin", &own), ("Authorization", &bearer)]
        ),
        503
    );
    drop(ws);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(
        upgrade(
            &srv.http,
            "/ws",
            &[("Origin", &own), ("Authorization", &bearer)]
        ),
        101
    );
    // Link: two welcomed clients hold both places; a third is refused.
    let (_a, r) = Link::shake(&srv.link, &srv.token, "drive");
    assert!(r.contains("welcome"), "{r}");
    let (w, r) = Link::shake(&srv.link, &srv.token, "watch");
    assert!(r.contains("welcome"), "{r}");
    let mut third = Link::connect(&srv.link);
    let r = third.line();
    assert!(
        r.contains("\"refused\"") && r.contains("server full"),
        "{r}"
    );
    drop(w);
    std::thread::sleep(Duration::from_millis(300));
    // Strangers who say nothing push each other out; a client with the
    // token gets in among them.
    let silent: Vec<TcpStream> = (0..10)
        .map(|_| TcpStream::connect(&srv.link).unwrap())
        .collect();
    let (b, r) = Link::shake(&srv.link, &srv.token, "watch");
    assert!(r.contains("welcome"), "{r}");
    drop((silent, b));
    std::thread::sleep(Duration::from_millis(300));
    // While a stranger opens silent connections as fast as it can, a
    // client with the token still gets in, every time.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flood = {
        let (link, stop) = (srv.link.clone(), stop.clone());
        std::thread::spawn(move || {
            let mut held = std::collections::VecDeque::new();
            let mut n = 0u64;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                if let Ok(s) = TcpStream::connect(&link) {
                    held.push_back(s);
                    n += 1;
                }
                if held.len() > 300 {
                    held.pop_front();
                }
            }
            n
        })
    };
    std::thread::sleep(Duration::from_millis(200));
    for _ in 0..5 {
        let (c, r) = Link::shake(&srv.link, &srv.token, "watch");
        assert!(r.contains("welcome"), "pushed out by the flood: {r}");
        // Gone before the next (two places in all).
        drop(c);
        std::thread::sleep(Duration::from_millis(300));
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let n = flood.join().unwrap();
    eprintln!("{n} silent connections opened meanwhile");
    assert!(n > 100, "the flood did not run: {n}");
}

#[test]
fn running_out_of_descriptors_is_backed_off_not_spun() {
    let dir = temp_dir("emfile");
    // The server with 64 descriptors in all.
    let child = Command::new("prlimit")
        .args(["--nofile=64:64", "--"])
        .arg(env!("CARGO_BIN_EXE_cwa"))
        .args(support::serve_args(
            "127.0.0.1:0",
            60.0,
            &dir,
            &dir.join("rec"),
        ))
        .args(["--max-link-clients", "200"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id();
    let srv = support::announced(child);
    let (link, token) = (srv.link.clone(), srv.token.clone());
    // Silent connections until accept fails for want of descriptors.
    let flood: Vec<TcpStream> = (0..200)
        .filter_map(|_| TcpStream::connect(&link).ok())
        .collect();
    let cpu = |pid: u32| -> f64 {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
        let f: Vec<&str> = stat
            .rsplit_once(')')
            .unwrap()
            .1
            .split_whitespace()
            .collect();
        (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
    };
    let (c0, t0) = (cpu(pid), Instant::now());
    std::thread::sleep(Duration::from_secs(3));
    let share = (cpu(pid) - c0) / t0.elapsed().as_secs_f64();
    assert!(
        share < 0.5,
        "serve used {:.0} % of a core while out of descriptors",
        share * 100.0
    );
    drop(flood);
    // Once they are gone, a driver connects and is welcomed.
    std::thread::sleep(Duration::from_millis(2500));
    let (_c, r) = Link::shake(&link, &token, "drive");
    assert!(r.contains("welcome"), "{r}");
    drop(srv);
}
