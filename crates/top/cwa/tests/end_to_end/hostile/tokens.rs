//! The token: nothing but the page without it, and the link wants a
//! proof of it.

use super::serve;
use crate::support;
use crate::support::http::{upgrade, upgrade_request};
use crate::support::{v, Run};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::time::Duration;
use support::link::Link;
use support::request;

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
    let own = srv.origin();
    let proto = format!("cwa.token.{}", srv.token);
    let mut s = TcpStream::connect(&srv.http).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let up = upgrade_request(
        &srv.http,
        "/ws",
        &[("Origin", &own), ("Sec-WebSocket-Protocol", &proto)],
    );
    s.write_all(up.as_bytes()).unwrap();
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
    let r = srv.authed("GET", "/api/paths", None);
    assert!(r.json().get("dir").is_none(), "{r:?}");
}

#[test]
fn the_link_wants_a_proof_of_the_token_and_gives_none_to_a_squatter() {
    let (srv, dir) = serve("link-token", &[]);
    let before = srv.state();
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
    srv.assert_unmoved(&before);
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
    let script = support::script(&dir, "squat.toml", "rate_hz = 50\nduration_s = 1\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }]\nat_end = \"disconnect\"\n");
    let err = support::joystick(&squat_addr, &srv.token, &script).fails();
    assert!(
        err.contains("does not prove that it knows the run's token"),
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
    assert!(v(&srv.state()) > 0.2);
}
