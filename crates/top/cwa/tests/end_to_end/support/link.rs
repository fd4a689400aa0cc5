//! A link client speaking the protocol (version 3) over blocking TCP, for
//! the end-to-end tests: the handshake through `cwa_link`'s own client
//! side, then every frame sealed to the session (and every reply opened),
//! with raw writes for the tests that send what no client would.
#![allow(dead_code)]

use cwa_link::Channel;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// A link client.
pub struct Link {
    /// The connection's writing side.
    pub w: TcpStream,
    /// The connection's reading side.
    pub r: BufReader<TcpStream>,
    /// The last stick's `seq`.
    pub seq: u64,
    /// The session's channel, once welcomed.
    pub channel: Option<Channel>,
}

impl Link {
    /// Connects to `addr` (`TCP_NODELAY`, reads time out after 10 s).
    pub fn connect(addr: &str) -> Self {
        let s = TcpStream::connect(addr).unwrap();
        s.set_nodelay(true).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        Self {
            r: BufReader::new(s.try_clone().unwrap()),
            w: s,
            seq: 0,
            channel: None,
        }
    }

    /// The whole handshake as `role` with `token`: the client and the
    /// server's last word as a JSON line (or why the handshake failed).
    pub fn shake(addr: &str, token: &str, role: &str) -> (Self, String) {
        let mut c = Self::connect(addr);
        let last = shake_over(&mut c.r, &mut c.w, token, role);
        let said = match last {
            Ok(h) => {
                c.channel = h.channel;
                cwa_link::encode(&h.last)
            }
            Err(e) => format!("handshake failed: {e}"),
        };
        (c, said)
    }

    /// Sends the message `json` (sealed once welcomed) and a newline.
    pub fn send(&mut self, json: &str) {
        let line = match &mut self.channel {
            Some(ch) => ch.sealer.seal(json),
            None => json.to_string(),
        };
        self.send_raw(line.as_bytes());
    }

    /// Sends `bytes` as they are, and a newline.
    pub fn send_raw(&mut self, bytes: &[u8]) {
        let _ = self.w.write_all(bytes);
        let _ = self.w.write_all(b"\n");
    }

    /// The next line as it came ("" at the end).
    pub fn raw_line(&mut self) -> String {
        let mut s = String::new();
        let _ = self.r.read_line(&mut s);
        s
    }

    /// The next reply's JSON with a newline ("" at the end): opened
    /// through the session's seal once welcomed (a frame that fails its
    /// check panics: the server's words never fail it), as it came before.
    pub fn line(&mut self) -> String {
        let raw = self.raw_line();
        let trimmed = raw.trim_end();
        match &mut self.channel {
            Some(ch) if !trimmed.is_empty() && !trimmed.starts_with('{') => {
                let json = ch
                    .opener
                    .open(trimmed.as_bytes())
                    .unwrap_or_else(|e| panic!("{e}: {raw}"));
                format!("{}\n", String::from_utf8_lossy(json))
            }
            _ => raw,
        }
    }

    /// Sends a stick frame and reads its reply.
    pub fn stick(&mut self, fx: f64, fy: f64) -> String {
        self.seq += 1;
        let l = format!(
            "{{\"type\":\"stick\",\"seq\":{},\"fx\":{fx},\"fy\":{fy}}}",
            self.seq
        );
        self.send(&l);
        self.line()
    }

    /// Sends the stick at 50 Hz for `secs`, each reply a feedback.
    pub fn hold(&mut self, fx: f64, fy: f64, secs: f64) {
        let t0 = Instant::now();
        while t0.elapsed().as_secs_f64() < secs {
            let r = self.stick(fx, fy);
            assert!(r.contains("\"type\":\"feedback\""), "{r}");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

/// The whole handshake as `role` with `token` over any line transport
/// (plain TCP, a TLS stream): the server's last word and, once welcomed,
/// the session's channel.
pub fn shake_over(
    r: &mut impl BufRead,
    w: &mut impl Write,
    token: &str,
    role: &str,
) -> Result<cwa_link::handshake::Handshaken, String> {
    let role: cwa_link::Role = serde_json::from_str(&format!("\"{role}\"")).unwrap();
    let token = cwa_net::Token::parse(token, "test").unwrap();
    cwa_link::handshake::blocking_handshake(
        &token,
        role,
        None,
        |l| w.write_all(l.as_bytes()),
        || {
            let mut l = String::new();
            r.read_line(&mut l)?;
            Ok(l)
        },
    )
}

/// The handshake over the `/link` WebSocket `ws` as `role` with `token`:
/// the server's last word and, once welcomed, the session's channel.
pub fn ws_shake(
    ws: &mut tungstenite::WebSocket<TcpStream>,
    token: &str,
    role: &str,
) -> (cwa_link::ServerMsg, Option<Channel>) {
    let role: cwa_link::Role = serde_json::from_str(&format!("\"{role}\"")).unwrap();
    let token = cwa_net::Token::parse(token, "test").unwrap();
    let ws = std::cell::RefCell::new(ws);
    let h = cwa_link::handshake::blocking_handshake(
        &token,
        role,
        Some("test page".into()),
        |l| {
            ws.borrow_mut()
                .send(tungstenite::Message::Text(l.trim_end().into()))
                .map_err(std::io::Error::other)
        },
        || loop {
            // The first text message (a ping may come first on a loaded
            // machine).
            match ws.borrow_mut().read().map_err(std::io::Error::other)? {
                tungstenite::Message::Text(t) => return Ok(t.to_string()),
                tungstenite::Message::Close(_) => return Ok(String::new()),
                _ => continue,
            }
        },
    )
    .unwrap();
    (h.last, h.channel)
}
