//! Slow clients have deadlines: the hello, the headers, an idle
//! keep-alive, a watcher that never reads, a client that never pongs.

use super::serve;
use crate::support;
use crate::support::http::{upgrade, upgrade_request};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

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
    let bearer = srv.bearer();
    let get = support::http::head(&srv.http, "GET", "/state", &[("Authorization", &bearer)]);
    k.write_all(get.as_bytes()).unwrap();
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
    let bearer = srv.bearer();
    let up = upgrade_request(&srv.http, "/ws", &[("Authorization", &bearer)]);
    s.write_all(up.as_bytes()).unwrap();
    let own = srv.origin();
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
fn a_websocket_client_that_never_answers_pings_is_dropped() {
    let (srv, _d) = serve("pings", &[]);
    // Reads everything, answers nothing (no pong): dropped after three
    // pings a second apart.
    let mut s = TcpStream::connect(&srv.http).unwrap();
    let bearer = srv.bearer();
    let up = upgrade_request(&srv.http, "/ws", &[("Authorization", &bearer)]);
    s.write_all(up.as_bytes()).unwrap();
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
