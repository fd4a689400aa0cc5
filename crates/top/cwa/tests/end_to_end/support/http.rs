//! Raw HTTP/1.1 to a served session, as a browser or an attacker sends
//! it: a request's head with its `Host` (and whatever `Origin`,
//! `Authorization` or `Cookie` the caller names), a whole request and its
//! reply, a WebSocket upgrade's status, and a WebSocket with the token.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// An HTTP reply.
#[derive(Debug, Clone)]
pub struct Reply {
    /// The status code.
    pub status: u16,
    /// The header block, lowercased names.
    pub headers: String,
    /// The body.
    pub body: String,
}

impl Reply {
    /// The body as JSON (`Null` if it is not).
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.body).unwrap_or(serde_json::Value::Null)
    }
}

/// A request's head to `addr`: the request line, `Host: addr` unless
/// `headers` names another, `headers` in order, and the blank line.
pub fn head(addr: &str, method: &str, path: &str, headers: &[(&str, &str)]) -> String {
    let mut head = format!("{method} {path} HTTP/1.1\r\n");
    if !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
        head.push_str(&format!("Host: {addr}\r\n"));
    }
    for (k, v) in headers {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    head.push_str("\r\n");
    head
}

/// The code of a status line (`HTTP/1.1 200 OK`: 200), 0 if it has none.
pub fn status_of(line: &str) -> u16 {
    line.get(9..12).and_then(|c| c.parse().ok()).unwrap_or(0)
}

/// One HTTP/1.1 request to `addr` (`Host: addr` unless `headers` names
/// another), closed after the reply.
pub fn request(
    addr: &str,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: Option<&str>,
) -> Reply {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let body = body.unwrap_or("");
    let length = body.len().to_string();
    let mut h = vec![("Connection", "close")];
    h.extend_from_slice(headers);
    h.push(("Content-Length", &length));
    s.write_all(head(addr, method, path, &h).as_bytes())
        .unwrap();
    s.write_all(body.as_bytes()).unwrap();
    let mut resp = Vec::new();
    let _ = s.read_to_end(&mut resp);
    let resp = String::from_utf8_lossy(&resp).into_owned();
    let (h, b) = resp.split_once("\r\n\r\n").unwrap_or((&resp, ""));
    Reply {
        status: status_of(&resp),
        headers: h.to_ascii_lowercase(),
        body: b.to_string(),
    }
}

/// A request with the run's token (`Authorization: Bearer`) and, with a
/// body, `Content-Type: application/json`.
pub fn authed(addr: &str, token: &str, method: &str, path: &str, body: Option<&str>) -> Reply {
    let bearer = format!("Bearer {token}");
    let mut h = vec![("Authorization", bearer.as_str())];
    if method != "GET" {
        h.push(("Content-Type", "application/json"));
    }
    request(addr, method, path, &h, body)
}

/// `GET /state` with the token, as JSON.
pub fn state(addr: &str, token: &str) -> serde_json::Value {
    authed(addr, token, "GET", "/state", None).json()
}

/// A WebSocket upgrade's head for `path` of `addr`, with `headers`
/// (`Host: addr` unless they name another).
pub fn upgrade_request(addr: &str, path: &str, headers: &[(&str, &str)]) -> String {
    let mut h = vec![
        ("Upgrade", "websocket"),
        ("Connection", "Upgrade"),
        ("Sec-WebSocket-Version", "13"),
        ("Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ=="),
    ];
    h.extend_from_slice(headers);
    head(addr, "GET", path, &h)
}

/// A raw WebSocket upgrade of `path` with `headers`: the status line's
/// code (101 when it would be upgraded).
pub fn upgrade(addr: &str, path: &str, headers: &[(&str, &str)]) -> u16 {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(upgrade_request(addr, path, headers).as_bytes())
        .unwrap();
    let mut line = String::new();
    BufReader::new(s).read_line(&mut line).unwrap();
    status_of(&line)
}

/// A WebSocket to `path` of `addr` with the token's bearer header and
/// this server's own origin.
pub fn websocket(addr: &str, token: &str, path: &str) -> tungstenite::WebSocket<TcpStream> {
    use tungstenite::client::IntoClientRequest;
    let mut req = format!("ws://{addr}{path}").into_client_request().unwrap();
    let h = req.headers_mut();
    h.insert("Authorization", format!("Bearer {token}").parse().unwrap());
    h.insert("Origin", format!("http://{addr}").parse().unwrap());
    let (ws, _) = tungstenite::client::client(req, TcpStream::connect(addr).unwrap())
        .expect("the WebSocket upgrade");
    ws
}
