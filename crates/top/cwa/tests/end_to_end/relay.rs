//! A relay in the middle of the link: a program (another local user's, say)
//! that the joystick or the page reaches instead of `cwa serve`, which
//! passes the handshake through untouched and then rewrites the frames.
//! Every frame after the handshake is sealed to the session, so a
//! rewritten frame is refused and the chair never moves for it; a
//! rewritten reply ends the joystick's session.

use crate::support::pose;
use crate::support::{self, serve_with, state, Served};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::process::Command;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("relay", name)
}

/// What the relay rewrites, after the first `pass` lines each way.
#[derive(Clone, Copy)]
struct Rewrite {
    /// In the client's frames: from, to.
    up: Option<(&'static str, &'static str)>,
    /// In the server's frames: from, to.
    down: Option<(&'static str, &'static str)>,
}

/// Copies lines from `from` to `to`, the first `pass` as they are, the
/// rest with `rw` applied (counting the lines it changed).
fn pump(
    from: TcpStream,
    mut to: TcpStream,
    pass: usize,
    rw: Option<(&'static str, &'static str)>,
    changed: Arc<AtomicUsize>,
) {
    let mut r = BufReader::new(from);
    let mut n = 0;
    loop {
        let mut line = String::new();
        match r.read_line(&mut line) {
            Ok(0) | Err(_) => break,
            Ok(_) => {}
        }
        n += 1;
        if n > pass {
            if let Some((a, b)) = rw {
                if line.contains(a) {
                    line = line.replace(a, b);
                    changed.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
        if to.write_all(line.as_bytes()).is_err() {
            break;
        }
    }
    let _ = to.shutdown(std::net::Shutdown::Write);
}

/// A relay on `bind` (port 0) to `upstream` for one connection: its
/// address, and the count of frames it rewrote.
fn relay(bind: &str, upstream: &str, rw: Rewrite) -> Option<(String, Arc<AtomicUsize>)> {
    let l = match TcpListener::bind(bind) {
        Ok(l) => l,
        Err(e) if e.kind() == std::io::ErrorKind::AddrNotAvailable => return None,
        Err(e) => panic!("{bind}: {e}"),
    };
    let addr = l.local_addr().unwrap().to_string();
    let changed = Arc::new(AtomicUsize::new(0));
    let (c, up) = (changed.clone(), upstream.to_string());
    std::thread::spawn(move || {
        let (client, _) = l.accept().unwrap();
        let server = TcpStream::connect(up).unwrap();
        let (c2, s2) = (client.try_clone().unwrap(), server.try_clone().unwrap());
        let cc = c.clone();
        // Client → server: hello and auth pass; server → client: the
        // challenge and the welcome pass.
        std::thread::spawn(move || pump(c2, s2, 2, rw.up, cc));
        pump(server, client, 2, rw.down, c);
    });
    Some((addr, changed))
}

/// Watches `/state` until `done`: the fastest speed seen and the farthest
/// the chair got from where it stood.
fn watch(srv: &Served, done: Arc<AtomicBool>) -> std::thread::JoinHandle<(f64, f64)> {
    let (http, token) = (srv.http.clone(), srv.token.clone());
    std::thread::spawn(move || {
        let start = pose(&state(&http, &token));
        let (mut v_max, mut d_max) = (0.0f64, 0.0f64);
        while !done.load(Ordering::Relaxed) {
            let s = state(&http, &token);
            let p = pose(&s);
            v_max = v_max.max(s["v_mps"].as_f64().unwrap().abs());
            d_max = d_max.max((p.0 - start.0).hypot(p.1 - start.1));
            std::thread::sleep(Duration::from_millis(20));
        }
        (v_max, d_max)
    })
}

/// `cwa joystick` through `addr`, its script holding the stick at `fx`
/// for `secs`: its exit status and what it said.
fn joystick(addr: &str, token: &str, dir: &std::path::Path, fx: f64, secs: f64) -> (bool, String) {
    let script = dir.join("hold.toml");
    std::fs::write(
        &script,
        format!(
            "rate_hz = 50\nduration_s = {secs}\nkeyframes = [{{ t_s = 0, fx = 0, fy = 0 }}, {{ t_s = 0.3, fx = {fx}, fy = 0 }}]\nat_end = \"disconnect\"\n"
        ),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_cwa"))
        .args(["joystick", "--connect", addr, "--input"])
        .arg(format!("script:{}", script.display()))
        .env("CWA_TOKEN", token)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The relay of the finding: the joystick holds neutral, the relay
/// rewrites every stick to `fx = 6`. On both loopbacks.
#[test]
fn a_relay_that_rewrites_the_drivers_frames_moves_nothing() {
    let dir = temp_dir("up");
    let srv = serve_with(&dir, 120.0, &[]);
    let mut tried = 0;
    for bind in ["127.0.0.1:0", "[::1]:0"] {
        let rw = Rewrite {
            up: Some(("\"fx\":0.0", "\"fx\":6.0")),
            down: None,
        };
        let Some((addr, changed)) = relay(bind, &srv.link, rw) else {
            eprintln!("{bind}: no such loopback on this machine; skipped");
            continue;
        };
        tried += 1;
        let done = Arc::new(AtomicBool::new(false));
        let watcher = watch(&srv, done.clone());
        let (ok, said) = joystick(&addr, &srv.token, &dir, 0.0, 3.0);
        done.store(true, Ordering::Relaxed);
        let (v_max, d_max) = watcher.join().unwrap();
        assert!(
            changed.load(Ordering::Relaxed) >= 1,
            "{bind}: the relay rewrote nothing"
        );
        assert_eq!(v_max, 0.0, "{bind}: the chair moved for a rewritten frame");
        assert_eq!(d_max, 0.0, "{bind}");
        assert!(!ok, "{bind}: the joystick did not notice: {said}");
        assert!(said.contains("failed its check"), "{bind}: {said}");
        let s = state(&srv.http, &srv.token);
        assert!(
            s["client"].is_null(),
            "{bind}: the relay kept the seat: {s}"
        );
    }
    assert!(tried >= 1);
    // Without a relay the same joystick drives (the test can fail).
    let done = Arc::new(AtomicBool::new(false));
    let watcher = watch(&srv, done.clone());
    let (ok, said) = joystick(&srv.link, &srv.token, &dir, 6.0, 2.0);
    done.store(true, Ordering::Relaxed);
    let (v_max, _) = watcher.join().unwrap();
    assert!(ok, "{said}");
    assert!(v_max > 0.2, "{v_max}");
    let _ = std::fs::remove_dir_all(dir);
}

/// A relay that rewrites the server's replies (what the joystick would
/// feel): the joystick refuses the first one and ends its session, and
/// the chair stops.
#[test]
fn a_relay_that_rewrites_the_servers_replies_is_caught_by_the_joystick() {
    let dir = temp_dir("down");
    let srv = serve_with(&dir, 120.0, &[]);
    let rw = Rewrite {
        up: None,
        down: Some(("\"cycle\":", "\"cycle\":1")),
    };
    let (addr, changed) = relay("127.0.0.1:0", &srv.link, rw).unwrap();
    let t0 = Instant::now();
    let (ok, said) = joystick(&addr, &srv.token, &dir, 6.0, 20.0);
    assert!(
        changed.load(Ordering::Relaxed) >= 1,
        "the relay rewrote nothing"
    );
    assert!(
        !ok && said.contains("tampered") && said.contains("failed its check"),
        "{said}"
    );
    assert!(t0.elapsed() < Duration::from_secs(15), "not caught at once");
    let s = support::state(&srv.http, &srv.token);
    assert_eq!(s["v_mps"], 0.0, "{s}");
    let _ = std::fs::remove_dir_all(dir);
}

/// The page's link: a relay between the page and the server that does
/// the WebSocket upgrade itself (with the page's own token and origin,
/// as a byte relay would pass them) and rewrites the page's messages.
#[test]
fn a_relay_between_the_page_and_the_server_cannot_rewrite_a_frame() {
    let dir = temp_dir("ws");
    let srv = serve_with(&dir, 120.0, &[]);
    let before = state(&srv.http, &srv.token);
    // The relay: one WebSocket to the page, one to the server.
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let relay_addr = l.local_addr().unwrap().to_string();
    let (http, token) = (srv.http.clone(), srv.token.clone());
    let changed = Arc::new(AtomicUsize::new(0));
    let c = changed.clone();
    let relay = std::thread::spawn(move || {
        let (tcp, _) = l.accept().unwrap();
        let mut page = tungstenite::accept(tcp).unwrap();
        let mut server = support::websocket(&http, &token, "/link");
        let mut n = 0;
        let mut last = None;
        // The page's messages, each rewritten after hello and auth, and
        // the server's answer to each.
        while let Ok(m) = page.read() {
            let tungstenite::Message::Text(t) = m else {
                continue;
            };
            n += 1;
            let mut t = t.to_string();
            if n > 2 && t.contains("\"fx\":0.0") {
                t = t.replace("\"fx\":0.0", "\"fx\":6.0");
                c.fetch_add(1, Ordering::Relaxed);
            }
            if server.send(tungstenite::Message::Text(t.into())).is_err() {
                break;
            }
            let reply = loop {
                match server.read() {
                    Ok(tungstenite::Message::Text(r)) => break Some(r.to_string()),
                    Ok(tungstenite::Message::Close(_)) | Err(_) => break None,
                    Ok(_) => continue,
                }
            };
            let Some(reply) = reply else { break };
            last = Some(reply.clone());
            if page.send(tungstenite::Message::Text(reply.into())).is_err() {
                break;
            }
        }
        last
    });
    // The page (a test client making the page's handshake).
    let mut ws = support::websocket(&relay_addr, &srv.token, "/link");
    let (welcome, channel) = support::link::ws_shake(&mut ws, &srv.token, "drive-if-free");
    assert!(
        matches!(welcome, cwa_link::ServerMsg::Welcome { .. }),
        "{welcome:?}"
    );
    let mut ch = channel.unwrap();
    let frame = ch
        .sealer
        .seal(r#"{"type":"stick","seq":1,"fx":0.0,"fy":0.0}"#);
    ws.send(tungstenite::Message::Text(frame.into())).unwrap();
    let reply = loop {
        match ws.read() {
            Ok(tungstenite::Message::Text(t)) => break t.to_string(),
            Ok(_) => continue,
            Err(e) => panic!("{e}"),
        }
    };
    let json = ch
        .opener
        .open(reply.as_bytes())
        .expect("the server's reply is sealed");
    let json = String::from_utf8_lossy(json);
    assert!(
        json.contains("\"error\"") && json.contains("failed its check"),
        "{json}"
    );
    drop(ws);
    let last = relay.join().unwrap();
    assert_eq!(changed.load(Ordering::Relaxed), 1, "{last:?}");
    let now = state(&srv.http, &srv.token);
    assert_eq!(pose(&now), pose(&before), "the chair moved: {now}");
    assert_eq!(now["v_mps"], 0.0, "{now}");
    let _ = std::fs::remove_dir_all(dir);
}
