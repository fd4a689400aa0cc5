//! Every way into the live system, tried as an attacker would, from
//! loopback: without the token, from a foreign page, through a rebound
//! name, by flooding, by trickling, by never reading, by going silent, by
//! planting files and by crafting them. Each test asserts the refusal and
//! that the chair did not move (or stopped, within its bound).

use crate::support;
use crate::support::{cwa, pose, v};

use serde_json::Value;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::Command;
use std::time::{Duration, Instant};
use support::link::Link;
use support::{authed, request, serve_with, state, Served};

fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("hostile", name)
}

fn serve(name: &str, extra: &[&str]) -> (Served, support::Scratch) {
    let dir = temp_dir(name);
    (serve_with(&dir, 120.0, extra), dir)
}

/// The chair stands where it stood, nobody drives it, and it is at rest.
fn unmoved(srv: &Served, before: &Value) {
    let now = state(&srv.http, &srv.token);
    assert_eq!(pose(&now), pose(before), "the chair moved: {now}");
    assert_eq!(now["v_mps"], 0.0, "{now}");
    assert!(now["client"].is_null(), "somebody drives: {now}");
}

/// A raw WebSocket upgrade of `path` with `headers`: the status line's
/// code (101 when it would be upgraded).
fn upgrade(addr: &str, path: &str, headers: &[(&str, &str)]) -> u16 {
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

fn wait_state(srv: &Served, secs: f64, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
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

#[test]
fn a_foreign_page_cannot_drive_nor_watch_through_the_websockets() {
    let (srv, _d) = serve("ws-origin", &[]);
    let before = state(&srv.http, &srv.token);
    let bearer = format!("Bearer {}", srv.token);
    let own = format!("http://{}", srv.http);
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
    unmoved(&srv, &before);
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
    let before = state(&srv.http, &srv.token);
    let bearer = format!("Bearer {}", srv.token);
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
    let r = authed(&srv.http, &srv.token, "GET", "/state", None);
    assert!(!r.headers.contains("access-control-allow"), "{r:?}");
    let after = state(&srv.http, &srv.token);
    assert_eq!(after["mode"], before["mode"]);
    assert_eq!(after["feedback_on"], true);
    assert_eq!(
        after["params"], before["params"],
        "the parameters did not change"
    );
    let scene = authed(&srv.http, &srv.token, "GET", "/scene", None).json();
    assert_ne!(scene["path"]["name"], "p1", "the path did not change");
    unmoved(&srv, &before);
}

#[test]
fn nothing_but_the_page_itself_is_served_without_the_token() {
    let (srv, _d) = serve("token", &[]);
    for path in ["/state", "/scene", "/api/paths", "/api/paths/p1"] {
        assert_eq!(
            request(&srv.http, "GET", path, &[], None).status,
            401,
            "{path}"
        );
        let wrong = format!("Bearer {}", "0".repeat(64));
        assert_eq!(
            request(&srv.http, "GET", path, &[("Authorization", &wrong)], None).status,
            401,
            "{path}"
        );
        let cookie = format!("cwa_token_1={0}; cwa_token={0}", srv.token);
        assert_eq!(
            request(&srv.http, "GET", path, &[("Cookie", &cookie)], None).status,
            401,
            "a cookie is never a way in, {path}"
        );
    }
    for path in [
        "/",
        "/js/main.js",
        "/js/stream.js",
        "/style.css",
        "/favicon.ico",
    ] {
        assert_eq!(
            request(&srv.http, "GET", path, &[], None).status,
            200,
            "{path}"
        );
    }
    // A name that is not one of the page's modules needs the token (and
    // is no file of the disk either).
    for path in ["/js/../state", "/js/nope.js", "/js/main.js/x", "/app.js"] {
        assert_ne!(
            request(&srv.http, "GET", path, &[], None).status,
            200,
            "{path}"
        );
    }
    // The page's address sets no cookie (a browser would send it to
    // every program listening on this host): the page keeps the token in
    // its tab. Every reply forbids framing by other sites.
    let r = request(
        &srv.http,
        "GET",
        &format!("/?token={}", srv.token),
        &[],
        None,
    );
    assert_eq!(r.status, 200);
    assert!(!r.headers.contains("set-cookie"), "{r:?}");
    assert!(
        r.headers.contains("x-frame-options: deny")
            && r.headers.contains("frame-ancestors 'none'")
            && r.headers.contains("referrer-policy: no-referrer"),
        "{r:?}"
    );
    // A WebSocket shows the token as its subprotocol, which is echoed.
    let own = format!("http://{}", srv.http);
    let proto = format!("cwa.token.{}", srv.token);
    let mut s = TcpStream::connect(&srv.http).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    write!(
        s,
        "GET /ws HTTP/1.1\r\nHost: {}\r\nOrigin: {own}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Protocol: {proto}\r\n\r\n",
        srv.http
    )
    .unwrap();
    let mut head = String::new();
    let mut r = BufReader::new(s);
    while r.read_line(&mut head).unwrap() > 2 && !head.ends_with("\r\n\r\n") {}
    let head = head.to_ascii_lowercase();
    assert!(
        head.starts_with("http/1.1 101")
            && head.contains(&format!(
                "sec-websocket-protocol: {}",
                proto.to_ascii_lowercase()
            )),
        "{head}"
    );
    let wrong = format!("cwa.token.{}", "0".repeat(64));
    assert_eq!(
        upgrade(
            &srv.http,
            "/ws",
            &[("Origin", &own), ("Sec-WebSocket-Protocol", &wrong)]
        ),
        401
    );
    // /api/paths shows names only.
    let r = authed(&srv.http, &srv.token, "GET", "/api/paths", None);
    assert!(r.json().get("dir").is_none(), "{r:?}");
}

#[test]
fn the_link_wants_a_proof_of_the_token_and_gives_none_to_a_squatter() {
    let (srv, dir) = serve("link-token", &[]);
    let before = state(&srv.http, &srv.token);
    // A hello without a nonce (no proof can be made): refused.
    let mut c = Link::connect(&srv.link);
    c.send(r#"{"type":"hello","version":3,"role":"drive"}"#);
    let reply = c.line();
    assert!(
        reply.contains("\"refused\"") && reply.contains("bad token"),
        "{reply}"
    );
    assert_eq!(c.line(), "", "closed after the refusal");
    // Another token: the server's proof does not check out, and the
    // client sends nothing more; a forged answer is refused.
    let (_c, said) = Link::shake(&srv.link, &"f".repeat(64), "drive");
    assert!(
        said.contains("does not prove that it knows the run's token"),
        "{said}"
    );
    let mut c = Link::connect(&srv.link);
    c.send(
        r#"{"type":"hello","version":3,"role":"drive","nonce":"0123456789abcdef0123456789abcdef"}"#,
    );
    assert!(c.line().contains("\"challenge\""));
    c.send(&format!(
        r#"{{"type":"auth","proof":"{}"}}"#,
        "0".repeat(64)
    ));
    let reply = c.line();
    assert!(
        reply.contains("\"refused\"") && reply.contains("bad token"),
        "{reply}"
    );
    // Versions 1 (whose hello had no proof) and 2 (whose frames were not
    // sealed): refused, saying so.
    for v in [1, 2] {
        let mut c = Link::connect(&srv.link);
        c.send(&format!(
            r#"{{"type":"hello","version":{v},"role":"drive","nonce":"0123456789abcdef0123456789abcdef"}}"#
        ));
        let reply = c.line();
        assert!(
            reply.contains(&format!("version {v} is not supported")) && reply.contains("speaks 3"),
            "{reply}"
        );
    }
    // A stick without a hello: an error.
    let mut c = Link::connect(&srv.link);
    let r = c.stick(10.0, 0.0);
    assert!(r.contains("\"error\""), "{r}");
    unmoved(&srv, &before);
    // A program squatting a port the joystick connects to: it answers
    // with a challenge of its own making. The joystick refuses it, and
    // what the squatter got holds nothing of the token.
    let squat = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let squat_addr = squat.local_addr().unwrap().to_string();
    let squatter = std::thread::spawn(move || {
        let (s, _) = squat.accept().unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut r = BufReader::new(s.try_clone().unwrap());
        let mut w = s;
        let mut got = String::new();
        r.read_line(&mut got).unwrap();
        let fake = format!(
            r#"{{"type":"challenge","nonce":"{}","proof":"{}"}}"#,
            "1".repeat(32),
            "2".repeat(64)
        );
        writeln!(w, "{fake}").unwrap();
        let mut rest = Vec::new();
        let _ = r.read_to_end(&mut rest);
        got + &String::from_utf8_lossy(&rest)
    });
    let script = dir.join("squat.toml");
    std::fs::write(&script, "rate_hz = 50\nduration_s = 1\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }]\nat_end = \"disconnect\"\n").unwrap();
    let o = cwa()
        .args(["joystick", "--connect", &squat_addr, "--input"])
        .arg(format!("script:{}", script.display()))
        .env("CWA_TOKEN", &srv.token)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("does not prove that it knows the run's token"),
        "{err}"
    );
    let got = squatter.join().unwrap();
    assert!(
        got.contains("\"hello\"") && !got.contains(&srv.token) && !got.contains("auth"),
        "{got}"
    );
    // With the token: welcomed, and it drives.
    let (mut c, reply) = Link::shake(&srv.link, &srv.token, "drive");
    assert!(
        reply.contains("\"welcome\"") && reply.contains("seat_release_ms"),
        "{reply}"
    );
    c.hold(0.0, 0.0, 0.1);
    c.hold(8.0, 0.0, 1.0);
    assert!(v(&state(&srv.http, &srv.token)) > 0.2);
}

#[test]
fn nothing_listens_beyond_loopback_without_remote() {
    let dir = temp_dir("bind");
    for flag in ["--http", "--link"] {
        let o = cwa()
            .args(["serve", "--duration-s", "1", flag, "0.0.0.0:0"])
            .current_dir(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{flag}: {err}");
        assert!(
            err.contains(flag)
                && err.contains("not a loopback address")
                && err.contains("--remote"),
            "{err}"
        );
        assert!(
            o.stdout.is_empty(),
            "nothing was announced: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
    // A token file others may read is refused, naming it.
    let dir = temp_dir("token-file");
    let f = dir.join("token");
    std::fs::write(&f, "a".repeat(40)).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o644)).unwrap();
    let o = cwa()
        .args(["serve", "--duration-s", "1", "--token-file"])
        .arg(&f)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("0644") && err.contains("chmod 600"),
        "{err}"
    );
}

#[test]
fn caps_refuse_the_excess_at_once() {
    let (srv, _d) = serve("caps", &["--max-link-clients", "2", "--max-watchers", "3"]);
    // Watchers: three state streams, the fourth refused.
    let ws: Vec<_> = (0..3)
        .map(|_| support::websocket(&srv.http, &srv.token, "/ws"))
        .collect();
    let bearer = format!("Bearer {}", srv.token);
    let own = format!("http://{}", srv.http);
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
fn the_hello_deadline_is_absolute_and_headers_have_one_too() {
    let (srv, _d) = serve("deadlines", &[]);
    // One byte every 0.5 s, never a whole hello: closed 2 s after accept.
    let mut s = TcpStream::connect(&srv.link).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let t0 = Instant::now();
    let hello = b"{\"type\":\"hello\",\"version\":2,\"role\":\"drive\"";
    let mut got = Vec::new();
    for &b in hello.iter().cycle() {
        if s.write_all(&[b]).is_err() {
            break;
        }
        let mut buf = [0u8; 512];
        match s.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => got.extend_from_slice(&buf[..n]),
            Err(_) => {}
        }
        std::thread::sleep(Duration::from_millis(400));
        assert!(t0.elapsed().as_secs() < 10, "still open after 10 s");
    }
    let closed = t0.elapsed().as_secs_f64();
    assert!((1.8..3.5).contains(&closed), "closed after {closed} s");
    let said = String::from_utf8_lossy(&got);
    assert!(said.contains("no hello within 2 s"), "{said}");
    // HTTP headers one byte a second (slowloris): cut at 5 s.
    let mut h = TcpStream::connect(&srv.http).unwrap();
    h.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let t0 = Instant::now();
    let head = format!("GET /state HTTP/1.1\r\nHost: {}\r\nX-Slow: ", srv.http);
    let mut ended = false;
    for &b in head.as_bytes().iter().chain(std::iter::repeat(&b'a')) {
        if h.write_all(&[b]).is_err() {
            ended = true;
            break;
        }
        let mut buf = [0u8; 256];
        if let Ok(0) = h.read(&mut buf) {
            ended = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(300));
        if t0.elapsed().as_secs() > 12 {
            break;
        }
    }
    let cut = t0.elapsed().as_secs_f64();
    assert!(
        ended && (4.5..8.0).contains(&cut),
        "slow headers cut after {cut} s"
    );
    // An idle keep-alive connection is closed as well.
    let mut k = TcpStream::connect(&srv.http).unwrap();
    let bearer = srv.token.clone();
    write!(
        k,
        "GET /state HTTP/1.1\r\nHost: {}\r\nAuthorization: Bearer {bearer}\r\n\r\n",
        srv.http
    )
    .unwrap();
    k.set_read_timeout(Some(Duration::from_secs(12))).unwrap();
    let t0 = Instant::now();
    let mut all = Vec::new();
    let _ = k.read_to_end(&mut all);
    let idle = t0.elapsed().as_secs_f64();
    assert!(String::from_utf8_lossy(&all).starts_with("HTTP/1.1 200"));
    assert!(
        (4.0..8.0).contains(&idle),
        "idle keep-alive closed after {idle} s"
    );
}

#[test]
fn a_watcher_that_never_reads_is_dropped() {
    let (srv, _d) = serve("never-reads", &["--max-watchers", "1"]);
    // A state stream whose client reads nothing, with a tiny receive
    // buffer: the server's sends back up, and it drops the client.
    let sock = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
    sock.set_recv_buffer_size(2048).unwrap();
    let addr: std::net::SocketAddr = srv.http.parse().unwrap();
    sock.connect(&addr.into()).unwrap();
    let mut s: TcpStream = sock.into();
    write!(
        s,
        "GET /ws HTTP/1.1\r\nHost: {}\r\nAuthorization: Bearer {}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n",
        srv.http, srv.token
    )
    .unwrap();
    let bearer = format!("Bearer {}", srv.token);
    let own = format!("http://{}", srv.http);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(
        upgrade(
            &srv.http,
            "/ws",
            &[("Origin", &own), ("Authorization", &bearer)]
        ),
        503,
        "the one place is held"
    );
    // Freed once the non-reader is dropped.
    let t0 = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(500));
        if upgrade(
            &srv.http,
            "/ws",
            &[("Origin", &own), ("Authorization", &bearer)],
        ) == 101
        {
            break;
        }
        assert!(
            t0.elapsed().as_secs() < 60,
            "the non-reading watcher is still held after 60 s"
        );
    }
    eprintln!(
        "a non-reading watcher dropped after {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    drop(s);
}

#[test]
fn a_stale_gap_arms_the_inhibit_again() {
    let (srv, _d) = serve("inhibit", &[]);
    let (mut c, r) = Link::shake(&srv.link, &srv.token, "drive");
    assert!(r.contains("welcome"));
    c.hold(0.0, 0.0, 0.1);
    c.hold(6.0, 0.0, 1.0);
    assert!(v(&state(&srv.http, &srv.token)) > 0.2);
    // Silent for 1.5 s with the stick deflected, then deflected again.
    std::thread::sleep(Duration::from_millis(1500));
    let stopped = state(&srv.http, &srv.token);
    c.hold(6.0, 0.0, 1.0);
    let s = state(&srv.http, &srv.token);
    assert_eq!(s["safety"], "inhibited", "{s}");
    assert_eq!(v(&s), 0.0, "{s}");
    assert_eq!(pose(&s), pose(&stopped), "no motion without neutral");
    c.hold(0.0, 0.0, 0.1);
    c.hold(6.0, 0.0, 0.6);
    assert!(
        v(&state(&srv.http, &srv.token)) > 0.1,
        "through neutral it drives again"
    );
}

/// The trickle of the finding: two frames 1 ms apart every 2.9 s, each
/// pair fresh to the loop for a moment, the input stale the rest of the
/// time. It kept the seat for 14.5 s; now the seat is released 3 s after
/// the last fresh input, and another driver is welcomed.
#[test]
fn a_trickle_of_frame_pairs_does_not_keep_the_seat() {
    let (srv, _d) = serve("trickle", &[]);
    let (mut t, r) = Link::shake(&srv.link, &srv.token, "drive");
    assert!(r.contains("welcome"), "{r}");
    let start = Instant::now();
    let mut released = None;
    for _ in 0..6 {
        for _ in 0..2 {
            let r = t.stick(0.0, 0.0);
            if !r.contains("\"feedback\"") {
                released = Some((start.elapsed(), r));
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        if released.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2900));
    }
    let (after, why) = released.expect("the trickle kept the seat");
    assert!(why.contains("seat is released") || why.is_empty(), "{why}");
    assert!(
        after < Duration::from_secs(9),
        "released only after {after:?}"
    );
    let (_d2, r) = Link::shake(&srv.link, &srv.token, "drive");
    assert!(r.contains("welcome"), "another driver: {r}");
}

#[test]
fn the_path_library_refuses_links_and_never_echoes_a_file() {
    let (srv, dir) = serve("library", &[]);
    let paths = dir.join("paths");
    std::fs::create_dir_all(&paths).unwrap();
    let body = r#"{"control_points": [[0.0, 0.0], [4.0, 0.0], [8.0, 1.0]]}"#;
    assert_eq!(
        authed(&srv.http, &srv.token, "PUT", "/api/paths/p1", Some(body)).status,
        200
    );
    // A file the attacker wants overwritten, linked at the names the old
    // writer used for its temporary file.
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "keep me\n").unwrap();
    for n in [
        ".p1.toml.tmp".to_string(),
        format!(".p1.toml.tmp-{}.toml", srv.proc.0.id()),
    ] {
        std::os::unix::fs::symlink(&victim, paths.join(n)).unwrap();
    }
    let r = authed(&srv.http, &srv.token, "PUT", "/api/paths/p1", Some(body));
    assert_eq!(r.status, 200, "{r:?}");
    assert!(
        !r.body.contains(&dir.display().to_string()),
        "names only: {r:?}"
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me\n");
    // A secret linked in as a path: refused, its content never shown.
    let secret = dir.join("secret.toml");
    std::fs::write(&secret, "password = \"hunter2\"\n").unwrap();
    std::os::unix::fs::symlink(&secret, paths.join("leak.toml")).unwrap();
    for (method, path, b) in [
        ("GET", "/api/paths/leak", None),
        ("POST", "/api/paths/leak/select", Some("{}")),
    ] {
        let r = authed(&srv.http, &srv.token, method, path, b);
        assert_eq!(r.status, 403, "{r:?}");
        assert!(
            r.body.contains("symbolic link") && !r.body.contains("hunter2"),
            "{r:?}"
        );
    }
    let r = authed(&srv.http, &srv.token, "PUT", "/api/paths/leak", Some(body));
    assert_eq!(r.status, 403, "{r:?}");
    assert_eq!(
        std::fs::read_to_string(&secret).unwrap(),
        "password = \"hunter2\"\n"
    );
    // A bad file in the folder: where, never what.
    std::fs::write(paths.join("bad.toml"), "control_points = \"hunter2\"\n").unwrap();
    let r = authed(&srv.http, &srv.token, "GET", "/api/paths/bad", None);
    assert_eq!(r.status, 422, "{r:?}");
    assert!(
        r.body.contains("bad.toml") && r.body.contains("line 1") && !r.body.contains("hunter2"),
        "{r:?}"
    );
    // The listing: names only, links left out.
    let l = authed(&srv.http, &srv.token, "GET", "/api/paths", None).json();
    assert!(l.get("dir").is_none(), "{l}");
    assert!(
        !l["paths"]
            .as_array()
            .unwrap()
            .contains(&Value::from("leak")),
        "{l}"
    );
}

#[test]
fn a_crafted_recording_is_refused_not_a_panic() {
    let f = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/crafted-session.mcap");
    for args in [vec!["path", "from-trace"], vec!["replay"]] {
        let scratch = temp_dir("crafted");
        let out = scratch.join("p.toml");
        let mut c = cwa();
        c.args(&args).arg(&f);
        if args[0] == "path" {
            c.arg("--out").arg(&out);
        }
        let o = c.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("crafted-session.mcap") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
        assert!(!out.exists());
    }
}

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
    let before = state(&srv.http, &srv.token);
    let script = dir.join("s.toml");
    std::fs::write(&script, "rate_hz = 50\nduration_s = 3\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 1, fx = 11, fy = 0 }]\nat_end = \"neutral\"\n").unwrap();
    let o = cwa()
        .args(["joystick", "--connect", &srv.link, "--input"])
        .arg(format!("script:{}", script.display()))
        .env("CWA_TOKEN", &srv.token)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("keyframes[1].fx = 11"),
        "{err}"
    );
    // Its goodbye reaches the server a moment after it exits.
    wait_state(&srv, 2.0, "the refused joystick gone", |s| {
        s["client"].is_null()
    });
    unmoved(&srv, &before);
    // Without a token, the joystick says where to get one.
    let o = cwa()
        .args(["joystick", "--connect", &srv.link, "--input"])
        .arg(format!("script:{}", script.display()))
        .env_remove("CWA_TOKEN")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("CWA_TOKEN"), "{err}");
}

#[test]
fn heavy_requests_are_bounded() {
    let (srv, _d) = serve("heavy", &[]);
    let r = authed(&srv.http, &srv.token, "POST", "/api/wtp/start", Some("{}"));
    assert_eq!(r.status, 200, "{r:?}");
    let r = authed(
        &srv.http,
        &srv.token,
        "POST",
        "/api/wtp/stop",
        Some(r#"{"fit": 3000}"#),
    );
    assert_eq!(r.status, 422, "{r:?}");
    assert!(r.body.contains("at most 2000"), "{r:?}");
    let points: Vec<[f64; 2]> = (0..10_001).map(|i| [i as f64 * 0.5, 0.0]).collect();
    let body = serde_json::json!({ "control_points": points }).to_string();
    let r = authed(
        &srv.http,
        &srv.token,
        "POST",
        "/api/paths/preview",
        Some(&body),
    );
    assert_eq!(r.status, 422, "{r:?}");
    assert!(r.body.contains("at most 10000"), "{r:?}");
}

#[test]
fn running_out_of_descriptors_is_backed_off_not_spun() {
    let dir = temp_dir("emfile");
    // The server with 64 descriptors in all.
    let child = Command::new("prlimit")
        .args(["--nofile=64:64", "--"])
        .arg(env!("CARGO_BIN_EXE_cwa"))
        .args([
            "serve",
            "--link",
            "127.0.0.1:0",
            "--http",
            "127.0.0.1:0",
            "--duration-s",
            "60",
            "--max-link-clients",
            "200",
            "--record",
        ])
        .arg(dir.join("rec"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id();
    let mut proc = support::Proc(child);
    let mut out = BufReader::new(proc.0.stdout.take().unwrap());
    let (mut link, mut token) = (String::new(), String::new());
    while token.is_empty() {
        let mut l = String::new();
        assert!(out.read_line(&mut l).unwrap() > 0, "serve ended");
        if let Some(a) = l.trim().strip_prefix("link listening on ") {
            link = a.to_string();
        }
        if let Some((_, t)) = l.trim().split_once("/?token=") {
            token = t.to_string();
        }
    }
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
    drop(out);
}

/// The degraded link: `cwa joystick` through the impairment proxy.
mod degraded {
    use super::*;
    use support::proxy::{Impairment, Proxy};

    fn joystick(srv: &Served, via: &str, script: &str, dir: &std::path::Path) -> support::Proc {
        let f = dir.join(format!("js-{}.toml", Instant::now().elapsed().as_nanos()));
        std::fs::write(&f, script).unwrap();
        support::Proc(
            cwa()
                .args(["joystick", "--connect", via, "--input"])
                .arg(format!("script:{}", f.display()))
                .env("CWA_TOKEN", &srv.token)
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
            let before = wait_state(&srv, 8.0, "driving through 50 ± 20 ms of delay", |s| {
                v(s) > 0.5 && s["safety"] == "ok"
            });
            if k == 0 {
                // The frames come late, but in time: never stale, unless
                // the machine itself paused (support::pauses).
                let pauses = crate::support::pauses::Pauses::watch();
                let t = Instant::now();
                while t.elapsed().as_secs_f64() < 1.5 {
                    let at = Instant::now();
                    let s = state(&srv.http, &srv.token);
                    assert!(
                        s["safety"] == "ok" || pauses.explain(at),
                        "stale under 50 ± 20 ms of delay: {s}"
                    );
                    std::thread::sleep(Duration::from_millis(20));
                }
                eprintln!("{}", pauses.summary());
            }
            let before = if k == 0 {
                state(&srv.http, &srv.token)
            } else {
                before
            };
            let v0 = v(&before);
            proxy.update(|i| i.stalled = true);
            let stale = wait_state(&srv, 1.0, "stale in the stall", |s| s["safety"] == "stale");
            let _ = stale;
            std::thread::sleep(Duration::from_secs_f64(stall_s));
            proxy.update(|i| i.stalled = false);
            // The backlog and the frames after it are deflected: the
            // chair is held until neutral, and comes to rest.
            let rest = wait_state(&srv, v0 / 0.5 + 1.0, "at rest after the stall", |s| {
                v(s) == 0.0
            });
            // Held at rest: stale while the frames after the stall do not
            // flow yet (on a loaded machine the joystick's own frames come
            // late), then inhibited once they do, the stick deflected.
            let t = Instant::now();
            loop {
                let after = state(&srv.http, &srv.token);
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
            wait_state(&srv, 3.0, "the joystick gone", |s| s["client"].is_null());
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
        wait_state(&srv, 4.0, "driving", |s| v(s) > 0.3);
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
            let s = state(&srv.http, &srv.token);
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
        wait_state(&srv, 4.0, "through neutral, it drives again", |s| {
            v(s) > 0.3 && s["safety"] == "ok"
        });
    }

    #[test]
    fn a_half_open_cut_frees_the_seat_for_another_joystick() {
        let (srv, dir) = serve("cut", &[]);
        let proxy = Proxy::start(&srv.link);
        let _js = joystick(&srv, &proxy.addr, FORWARD, &dir);
        let before = wait_state(&srv, 6.0, "driving", |s| v(s) > 0.5);
        let driver = before["client"].clone();
        proxy.update(|i| i.cut = true);
        let v0 = v(&before);
        let rest = wait_state(&srv, 0.1 + v0 / 0.5 + 0.5, "stopped after the cut", |s| {
            v(s) == 0.0
        });
        assert!(
            rest["safety"] == "stale" || rest["safety"] == "no-client",
            "{rest}"
        );
        // The seat is released after 3 s of stale input.
        let cut = Instant::now();
        let freed = wait_state(&srv, 5.0, "the seat released", |s| s["client"].is_null());
        eprintln!(
            "seat released {:.1} s after the cut (driver was {driver})",
            cut.elapsed().as_secs_f64()
        );
        assert_eq!(v(&freed), 0.0);
        // A new joystick, straight to the server, drives.
        let _js2 = joystick(&srv, &srv.link, FORWARD, &dir);
        let s = wait_state(&srv, 6.0, "the new joystick drives", |s| v(s) > 0.3);
        assert_ne!(s["client"], driver, "{s}");
    }

    #[test]
    fn a_throttled_link_stops_the_chair_rather_than_lag() {
        let (srv, dir) = serve("throttle", &[]);
        let proxy = Proxy::start(&srv.link);
        let _js = joystick(&srv, &proxy.addr, FORWARD, &dir);
        wait_state(&srv, 6.0, "driving", |s| v(s) > 0.5);
        // 400 bytes a second: a frame every ~0.12 s at best, slower than
        // the stale time allows.
        proxy.update(|i| i.bytes_per_s = 400.0);
        let s = wait_state(&srv, 4.0, "stale under the throttle", |s| {
            s["safety"] == "stale" || s["safety"] == "inhibited"
        });
        let _ = s;
        wait_state(&srv, 4.0, "at rest", |s| v(s) == 0.0);
    }
}

/// `GET path` over TLS trusting only `pin`, with the token: the reply.
fn https_get(addr: &str, pin: &str, path: &str, token: &str) -> Result<String, String> {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let tls = cwa_net::ClientTls::pinned_for_addr(
            cwa_net::Fingerprint::parse(pin).map_err(|e| e.to_string())?,
            addr,
            &[b"http/1.1"],
        )
        .map_err(|e| e.to_string())?;
        let mut c = cwa_net::connect(addr, Some(&tls)).await.map_err(|e| e.to_string())?;
        let req = format!(
            "GET {path} HTTP/1.1\r\nHost: {addr}\r\nAuthorization: Bearer {token}\r\nConnection: close\r\n\r\n"
        );
        c.write_all(req.as_bytes()).await.map_err(|e| e.to_string())?;
        c.flush().await.map_err(|e| e.to_string())?;
        let mut out = Vec::new();
        let _ = c.read_to_end(&mut out).await;
        Ok(String::from_utf8_lossy(&out).into_owned())
    })
}

#[test]
fn remote_serving_speaks_tls_and_the_joystick_pins_its_certificate() {
    let dir = temp_dir("tls");
    let tls_dir = dir.join("tls");
    let args = ["--remote", "--tls-dir", tls_dir.to_str().unwrap()];
    let srv = serve_with(&dir, 60.0, &args);
    let fp = srv
        .said
        .iter()
        .find_map(|l| l.strip_prefix("tls fingerprint "))
        .expect("the fingerprint line")
        .to_string();
    assert!(fp.starts_with("sha256:") && fp.len() == 71, "{fp}");
    assert!(
        srv.said.iter().any(|l| l.starts_with("open https://")),
        "{:?}",
        srv.said
    );
    // The fingerprint is the certificate's, as openssl would print it.
    let pem = std::fs::read_to_string(tls_dir.join("cert.pem")).unwrap();
    let b64: String = pem.lines().filter(|l| !l.starts_with("-----")).collect();
    let der = base64_decode(&b64);
    assert_eq!(cwa_net::Fingerprint::of(&der).to_string(), fp);
    // The page and /state over https, with the pin.
    let r = https_get(&srv.http, &fp, "/state", &srv.token).unwrap();
    assert!(
        r.starts_with("HTTP/1.1 200") && r.contains("\"cycle\""),
        "{r}"
    );
    // Plain HTTP to the TLS port gets nothing.
    let plain = request(&srv.http, "GET", "/", &[], None);
    assert_eq!(plain.status, 0, "{plain:?}");
    // Another pin: refused.
    let wrong = format!("sha256:{}", "0".repeat(64));
    let e = https_get(&srv.http, &wrong, "/state", &srv.token).unwrap_err();
    assert!(e.contains("not the pinned"), "{e}");
    // The joystick: pinned, it drives; another pin or plain TCP, refused.
    let script = dir.join("s.toml");
    std::fs::write(&script, "rate_hz = 50\nduration_s = 2.5\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 0.3, fx = 8, fy = 0 }]\nat_end = \"disconnect\"\n").unwrap();
    let js = |extra: &[&str]| {
        cwa()
            .args(["joystick", "--connect", &srv.link, "--input"])
            .arg(format!("script:{}", script.display()))
            .args(extra)
            .env("CWA_TOKEN", &srv.token)
            .output()
            .unwrap()
    };
    let o = js(&["--tls", "--pin", &wrong]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("not the pinned"),
        "{err}"
    );
    let o = js(&[]);
    assert!(!o.status.success(), "plain TCP to a TLS link");
    let o = js(&["--tls", "--pin", &fp]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = https_get(&srv.http, &fp, "/state", &srv.token).unwrap();
    let body = &s[s.find("\r\n\r\n").unwrap() + 4..];
    let body = body.trim_start_matches(|c: char| c.is_ascii_hexdigit() || c == '\r' || c == '\n');
    let x: f64 = body
        .split("\"x_m\":")
        .nth(1)
        .and_then(|t| t.split([',', '}']).next())
        .and_then(|t| t.parse().ok())
        .unwrap_or(0.0);
    assert!(x > 0.3, "the pinned joystick drove the chair: {s}");
    drop(srv);
    // Run again: the kept certificate, the same fingerprint.
    let again = serve_with(&dir, 5.0, &args);
    assert!(
        again
            .said
            .iter()
            .any(|l| l == &format!("tls fingerprint {fp}")),
        "{:?}",
        again.said
    );
}

/// Standard base64 (for the PEM's body).
fn base64_decode(s: &str) -> Vec<u8> {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes().filter(|c| *c != b'=') {
        let v = A.iter().position(|a| *a == c).unwrap() as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

#[test]
fn a_websocket_client_that_never_answers_pings_is_dropped() {
    let (srv, _d) = serve("pings", &[]);
    // Reads everything, answers nothing (no pong): dropped after three
    // pings a second apart.
    let mut s = TcpStream::connect(&srv.http).unwrap();
    write!(
        s,
        "GET /ws HTTP/1.1\r\nHost: {}\r\nAuthorization: Bearer {}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n",
        srv.http, srv.token
    )
    .unwrap();
    s.set_read_timeout(Some(Duration::from_secs(15))).unwrap();
    let t0 = Instant::now();
    let mut buf = [0u8; 65536];
    let mut pings = 0;
    while let Ok(n) = s.read(&mut buf) {
        if n == 0 {
            break;
        }
        // A server ping is the two bytes 0x89 0x00 (no payload).
        pings += buf[..n].windows(2).filter(|w| w == &[0x89, 0x00]).count();
        assert!(t0.elapsed().as_secs() < 15, "still open after 15 s");
    }
    let dropped = t0.elapsed().as_secs_f64();
    assert!((2.5..6.0).contains(&dropped), "dropped after {dropped} s");
    assert!(pings >= 3, "{pings} pings seen");
    // A client that answers (tungstenite does) stays.
    let mut ws = support::websocket(&srv.http, &srv.token, "/ws");
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < 6.0 {
        let m = ws.read().expect("an answering client stays connected");
        let _ = m;
    }
}

#[test]
fn sizes_that_would_fill_memory_are_refused() {
    let (srv, dir) = serve("sizes", &[]);
    // A walk-through renewal at a spacing of 1e-10 m: refused, the server up.
    let (mut c, _) = Link::shake(&srv.link, &srv.token, "drive");
    c.hold(0.0, 0.0, 0.1);
    for every in ["1e-10", "1e-300"] {
        let r = authed(&srv.http, &srv.token, "POST", "/api/wtp/start", Some("{}"));
        assert_eq!(r.status, 200, "{r:?}");
        c.hold(4.0, 8.0, 1.0);
        c.hold(0.0, 0.0, 0.3);
        let body = format!(r#"{{"every_m": {every}}}"#);
        let r = authed(&srv.http, &srv.token, "POST", "/api/wtp/stop", Some(&body));
        assert_eq!(r.status, 422, "{every}: {r:?}");
        assert!(r.body.contains("at most"), "{r:?}");
    }
    assert!(
        state(&srv.http, &srv.token)["cycle"].as_u64().unwrap() > 0,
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
    let o = cwa()
        .args(["path", "from-trace"])
        .arg(&csv)
        .args(["--fit", "2500", "--out"])
        .arg(dir.join("o.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("at most 2000"), "{err}");
}

#[test]
fn the_page_is_served_on_both_loopbacks_and_the_joystick_stays_home() {
    let (srv, _d) = serve("loopbacks", &[]);
    let port = srv.http.rsplit_once(':').unwrap().1.to_string();
    // [::1] is served too (where IPv6 loopback exists), so that no other
    // program can take `localhost`'s port there.
    let v6 = format!("[::1]:{port}");
    if std::net::TcpStream::connect(&v6).is_ok() {
        let r = authed(&v6, &srv.token, "GET", "/state", None);
        assert_eq!(r.status, 200, "{r:?}");
    } else {
        assert!(
            std::net::TcpListener::bind(&v6).is_err(),
            "[::1]:{port} is free: the server should hold it"
        );
    }
    // A plain joystick to another machine is refused before it connects.
    let o = cwa()
        .args([
            "joystick",
            "--connect",
            "192.0.2.1:7420",
            "--input",
            "keyboard",
        ])
        .env("CWA_TOKEN", &srv.token)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("--tls --pin"), "{err}");
}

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
    let head = format!(
        "POST /api/plan HTTP/1.1\r\nHost: {}\r\nConnection: close\r\nAuthorization: Bearer {}\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        http,
        token,
        body.len()
    );
    s.write_all(head.as_bytes()).unwrap();
    let mut line = String::new();
    let _ = BufReader::new(s).read_line(&mut line);
    line.get(9..12).and_then(|c| c.parse().ok()).unwrap_or(0)
}

#[test]
fn the_map_and_the_planner_want_the_token_and_this_servers_own_name_and_origin() {
    let (srv, _d) = serve_ward("plan-trust");
    let before = state(&srv.http, &srv.token);
    let goal = r#"{"to": {"x_m": 9.5, "y_m": 4.4, "heading_deg": 0}}"#;
    let json = [("Content-Type", "application/json")];
    // No token: 401, for the image and the planner.
    assert_eq!(request(&srv.http, "GET", "/map.png", &[], None).status, 401);
    assert_eq!(
        request(&srv.http, "POST", "/api/plan", &json, Some(goal)).status,
        401
    );
    let bearer = format!("Bearer {}", srv.token);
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
    let r = authed(&srv.http, &srv.token, "GET", "/map.png", None);
    assert_eq!(r.status, 200, "{r:?}");
    assert!(r.headers.contains("content-type: image/png"), "{r:?}");
    assert!(
        r.body.contains("PNG") && r.body.contains("IHDR"),
        "not a PNG"
    );
    unmoved(&srv, &before);
}

#[test]
fn bad_plan_bodies_get_their_field_named_and_the_server_stays_up() {
    let (srv, _d) = serve_ward("plan-bodies");
    let post = |body: &str| authed(&srv.http, &srv.token, "POST", "/api/plan", Some(body));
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
        state(&srv.http, &srv.token)["cycle"].as_u64().unwrap() > 0,
        "the server is up"
    );
    // Without a map: 409, for the planner and the image.
    let (lab, _d) = serve("plan-no-map", &[]);
    let r = authed(
        &lab.http,
        &lab.token,
        "POST",
        "/api/plan",
        Some(r#"{"to": {"x_m": 1, "y_m": 0, "heading_deg": 0}}"#),
    );
    assert_eq!(r.status, 409, "{r:?}");
    assert_eq!(
        authed(&lab.http, &lab.token, "GET", "/map.png", None).status,
        409
    );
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
    let s = state(&srv.http, &srv.token);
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
