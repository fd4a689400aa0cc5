//! How `cwa serve` listens: both loopbacks held on every loopback port (a
//! program squatting either one refuses the start, naming the address;
//! otherwise both answer), and a flood of TLS handshakes from strangers
//! that does not stop a TLS driver.

use crate::support;
use crate::support::link::shake_over;
use crate::support::{authed, serve_with};
use std::io::{BufRead, Read, Write};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("listen", name)
}

/// Whether this machine has an IPv6 loopback.
fn has_v6() -> bool {
    std::net::TcpListener::bind("[::1]:0").is_ok()
}

/// `cwa serve` with `--link link --http http` until it ends by itself
/// (within 30 s): whether it succeeded, and its stderr.
fn serve_exits(dir: &std::path::Path, link: &str, http: &str) -> (bool, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cwa"))
        .args(["serve", "--link", link, "--http", http, "--duration-s", "3"])
        .arg("--paths")
        .arg(dir.join("paths"))
        .arg("--record")
        .arg(dir.join("rec"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("cwa serve --link {link} --http {http} still running after 30 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    (status.success(), err)
}

#[test]
fn a_squatter_on_either_loopback_refuses_the_start_by_name() {
    if !has_v6() {
        eprintln!("no IPv6 loopback here: nobody can hold [::1] either; nothing to test");
        return;
    }
    let dir = temp_dir("squat");
    let squat = std::net::TcpListener::bind("[::1]:0").unwrap();
    let p = squat.local_addr().unwrap().port();
    for link in [format!("127.0.0.1:{p}"), format!("localhost:{p}")] {
        let (ok, err) = serve_exits(&dir, &link, "127.0.0.1:0");
        assert!(!ok, "started beside a squatter on [::1]:{p}: {err}");
        // The squatter's [::1]:p, named; or 127.0.0.1:p, should another
        // program (a test running beside this one) hold that at the
        // moment: a refusal by name too.
        assert!(
            err.contains(&format!("--link [::1]:{p} is held by another program"))
                || err.contains(&format!("--link 127.0.0.1:{p} is held by another program")),
            "--link {link}: {err}"
        );
        assert!(!dir.join("rec").exists(), "recorded before refusing");
    }
    // The web server the same way, and from the other side.
    let squat4 = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let q = squat4.local_addr().unwrap().port();
    let (ok, err) = serve_exits(&dir, "127.0.0.1:0", &format!("[::1]:{q}"));
    assert!(!ok, "started beside a squatter on 127.0.0.1:{q}: {err}");
    assert!(
        err.contains(&format!("--http 127.0.0.1:{q} is held by another program")),
        "{err}"
    );
    let (ok, err) = serve_exits(&dir, "127.0.0.1:0", &format!("localhost:{p}"));
    assert!(!ok, "{err}");
    assert!(
        err.contains(&format!("--http [::1]:{p} is held by another program")),
        "{err}"
    );
}

/// The handshake's last word from the link at `addr` (as a watcher).
fn shake(addr: &str, token: &str) -> String {
    let (mut r, mut w) = cwa_bench::tls_link::open_link(addr, None).unwrap();
    match shake_over(&mut r, &mut w, token, "watch") {
        Ok(h) => cwa_link::encode(&h.last),
        Err(e) => format!("handshake failed: {e}"),
    }
}

#[test]
fn both_loopbacks_answer_on_the_announced_ports() {
    if !has_v6() {
        eprintln!("no IPv6 loopback here: only 127.0.0.1 is held");
        return;
    }
    let dir = temp_dir("both");
    let srv = serve_with(&dir, 60.0, &[]);
    let link_port = srv.link.rsplit_once(':').unwrap().1;
    let http_port = srv.http.rsplit_once(':').unwrap().1;
    for host in ["127.0.0.1", "[::1]"] {
        let said = shake(&format!("{host}:{link_port}"), &srv.token);
        assert!(said.contains("welcome"), "link on {host}: {said}");
        let r = authed(
            &format!("{host}:{http_port}"),
            &srv.token,
            "GET",
            "/state",
            None,
        );
        assert_eq!(r.status, 200, "http on {host}: {r:?}");
    }
    // Every listener's queue is the deep one (`ss` reports a listening
    // socket's backlog as its Send-Q): a flood being shed never fills it,
    // so a legitimate SYN is never dropped (one second of TCP's
    // retransmission).
    let Some(ss) = crate::support::find_on_path("ss") else {
        eprintln!("no ss (iproute2) here: the listen queues are not checked");
        return;
    };
    let want = std::fs::read_to_string("/proc/sys/net/core/somaxconn")
        .ok()
        .and_then(|t| t.trim().parse::<u64>().ok())
        .map_or(cwa_net::BACKLOG as u64, |m| m.min(cwa_net::BACKLOG as u64));
    let out = Command::new(ss).args(["-ltnH"]).output().unwrap();
    let table = String::from_utf8_lossy(&out.stdout);
    for port in [link_port, http_port] {
        let queues: Vec<u64> = table
            .lines()
            .filter_map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                let local = f.get(3)?;
                (local.rsplit_once(':')?.1 == port).then(|| f.get(2)?.parse().ok())?
            })
            .collect();
        assert_eq!(queues.len(), 2, "port {port} on both loopbacks: {table}");
        assert!(
            queues.iter().all(|&q| q >= want),
            "port {port}: queues {queues:?}, want {want}"
        );
    }
}

#[test]
fn a_tls_handshake_flood_does_not_stop_a_tls_driver() {
    let dir = temp_dir("tls-flood");
    let tls_dir = dir.join("tls").to_string_lossy().into_owned();
    let srv = serve_with(&dir, 120.0, &["--remote", "--tls-dir", &tls_dir]);
    let pin = srv
        .said
        .iter()
        .find_map(|l| l.strip_prefix("tls fingerprint "))
        .expect("the fingerprint");
    let pin = cwa_net::Fingerprint::parse(pin).unwrap();
    let tls = cwa_net::ClientTls::pinned_for_addr(pin, &srv.link, &[]).unwrap();
    let (mut r, mut w) = cwa_bench::tls_link::open_link(&srv.link, Some(&tls)).unwrap();
    let shaken = shake_over(&mut r, &mut w, &srv.token, "drive").unwrap();
    let mut channel = shaken.channel.expect("welcomed");
    // 64 strangers without the token handshake over and over.
    let stop = Arc::new(AtomicBool::new(false));
    let did = Arc::new(Mutex::new(cwa_bench::churn::StrangersDid::default()));
    let flood = {
        let (link, tls, stop, did) = (srv.link.clone(), tls.clone(), stop.clone(), did.clone());
        std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(cwa_bench::churn::tls_strangers(link, tls, 64, stop, did));
        })
    };
    // The driver: 400 frames at 50 Hz (8 s), each reply read. A stale
    // reply counts unless the machine itself paused just before it
    // (support::pauses: a host that caps the VM's CPU stops it whole).
    let pauses = crate::support::pauses::Pauses::watch();
    let mut stale = Vec::new();
    let start = Instant::now();
    for seq in 0..400u64 {
        let frame = format!("{{\"type\":\"stick\",\"seq\":{seq},\"fx\":0.0,\"fy\":0.0}}");
        writeln!(w, "{}", channel.sealer.seal(&frame)).unwrap();
        let mut sealed = String::new();
        assert!(r.read_line(&mut sealed).unwrap() > 0, "the link was closed");
        let line = channel.opener.open(sealed.trim_end().as_bytes()).unwrap();
        let line = String::from_utf8_lossy(line);
        if seq >= 25 && line.contains("\"safety\":\"stale\"") && !pauses.explain(Instant::now()) {
            stale.push(seq);
        }
        let next = start + Duration::from_millis(20 * (seq + 1));
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
    stop.store(true, Ordering::Relaxed);
    flood.join().unwrap();
    let did = did.lock().unwrap();
    eprintln!(
        "strangers: {} handshakes completed, {} closed or refused",
        did.completed, did.refused
    );
    assert!(
        did.completed + did.refused > 64,
        "the flood did not run: {did:?}"
    );
    assert!(
        did.completed > 0,
        "no stranger's handshake completed: {did:?}"
    );
    eprintln!("{}", pauses.summary());
    assert!(stale.is_empty(), "replies said stale at frames {stale:?}");
}
