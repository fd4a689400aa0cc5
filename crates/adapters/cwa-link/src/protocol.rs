//! The link's messages (see `docs/PROTOCOL.md`): one JSON object a line,
//! tagged by `"type"`. Unknown fields and types are errors; every number is
//! checked finite and in range before it reaches the controller.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The protocol's version; a client of another version is refused.
/// Version 2 added the proof of the run's token (`hello` with a nonce, the
/// server's `challenge`, the client's `auth`), `release`, and
/// `seat_release_ms` in `welcome`. Version 3 seals every frame after the
/// handshake, both ways, to the session ([`crate::seal`]), over TCP and
/// over the `/link` WebSocket alike.
pub const PROTOCOL_VERSION: u32 = 3;

/// The largest frame, bytes (its seal included, the newline excluded). A
/// larger one is an error and a disconnect.
pub const MAX_FRAME_BYTES: usize = 4096;

/// What a client asks to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// Sends the stick; at most one driver at a time.
    Drive,
    /// Only watches (sends pings, gets the state).
    Watch,
    /// Watches, and becomes the driver with its first stick frame if
    /// nobody drives then (the GUI's page). While another client drives,
    /// its frames are answered (with `driving: false`) but not applied.
    DriveIfFree,
}

/// Client → server.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ClientMsg {
    /// The first message: version, role and the client's nonce.
    Hello {
        /// Must be [`PROTOCOL_VERSION`].
        version: u32,
        /// Drive or watch.
        role: Role,
        /// A fresh nonce (32 hex digits) for the server's proof of the
        /// run's token and the session's key. Required.
        #[serde(default)]
        nonce: Option<String>,
        /// A free name for logs (at most 64 printable characters).
        #[serde(default)]
        client: Option<String>,
    },
    /// The answer to the server's `challenge`: the client's proof of the
    /// run's token (`cwa_net::Token::proof`).
    Auth {
        /// `HMAC-SHA256(token, "cwa link v3 client\n" + server nonce + "\n"
        /// + client nonce)`, 64 hex digits.
        proof: String,
    },
    /// The stick, in the controller's units (`|fx| ≤ fx_max`, `|fy| ≤
    /// fy_max` of the welcome), x forward, y left; at 50 Hz or more.
    Stick {
        /// Sequence number, increasing.
        seq: u64,
        /// Forward stick.
        fx: f64,
        /// Leftward stick.
        fy: f64,
    },
    /// A watcher's (or an idle driver's) request for the state.
    Ping {
        /// Sequence number.
        seq: u64,
    },
    /// The driver gives the seat back and stays connected, watching (the
    /// page does so after a while at neutral, so that a joystick may
    /// drive); answered like a ping.
    Release {
        /// Sequence number.
        seq: u64,
    },
    /// Orderly close.
    Bye,
}

/// Server → client.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ServerMsg {
    /// Over TCP, the answer to `hello`: the server's nonce and its proof
    /// of the run's token. The client checks it before it answers with
    /// `auth`, so that nothing of use reaches a program squatting the
    /// server's port.
    Challenge {
        /// A fresh nonce, 32 hex digits.
        nonce: String,
        /// `HMAC-SHA256(token, "cwa link v3 server\n" + client nonce +
        /// "\n" + server nonce)`, 64 hex digits.
        proof: String,
    },
    /// The handshake's answer: the role granted and the stick's scale.
    Welcome {
        /// [`PROTOCOL_VERSION`].
        version: u32,
        /// The role granted.
        role: Role,
        /// The control loop's rate, Hz.
        rate_hz: f64,
        /// Input older than this stops the chair, ms.
        stale_ms: f64,
        /// Full forward stick.
        fx_max: f64,
        /// Full sideways stick.
        fy_max: f64,
        /// A driver that sends no stick for this long loses the driver's
        /// seat (and, over TCP, the connection), ms.
        seat_release_ms: f64,
    },
    /// The handshake refused, with the reason; the server then closes.
    Refused {
        /// Why.
        reason: String,
    },
    /// The answer to each stick frame (and ping): the feedback force for
    /// the joystick and a short state.
    Feedback {
        /// The frame answered.
        seq: u64,
        /// The control cycle the state is from.
        cycle: u64,
        /// The `seq` of the driver's stick frame that cycle's command was
        /// computed from (`null`: none yet). A client learns from it when
        /// a frame it sent has reached the chair.
        #[serde(default)]
        applied_seq: Option<u64>,
        /// Feedback force `F_FB`, chair frame, forward (±2.5, thesis note 12).
        ffx: f64,
        /// Feedback force, leftward.
        ffy: f64,
        /// `ok`, `no-client`, `stale`, `inhibited` or `fault`.
        safety: String,
        /// `free`, `constrained`, `elastic` or `auto`.
        mode: String,
        /// Commanded speed, m/s.
        v_mps: f64,
        /// Commanded turn rate, rad/s.
        omega_radps: f64,
        /// In the security region's danger state.
        danger: bool,
        /// Whether this client is the driver (its sticks are applied).
        #[serde(default)]
        driving: bool,
    },
    /// A bad frame: the reason; the server then closes.
    Error {
        /// What was wrong.
        reason: String,
    },
}

/// A frame that cannot be accepted.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LinkError {
    /// Not valid UTF-8 JSON of a known message.
    #[error("malformed frame: {0}")]
    Malformed(String),
    /// A number that is not finite.
    #[error("{field} is not finite")]
    NonFinite {
        /// The field.
        field: &'static str,
    },
    /// A number out of its range.
    #[error("{field} = {value} is out of range (at most {max} in magnitude)")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The value.
        value: f64,
        /// The bound.
        max: f64,
    },
    /// A frame larger than [`MAX_FRAME_BYTES`].
    #[error("frame larger than {0} bytes")]
    Oversized(usize),
}

/// One message as JSON, without a newline.
pub fn encode_json<T: Serialize>(msg: &T) -> String {
    serde_json::to_string(msg)
        .unwrap_or_else(|e| format!("{{\"type\":\"error\",\"reason\":\"cannot encode: {e}\"}}"))
}

/// One message as a line (with its newline), unsealed: the handshake's
/// messages.
pub fn encode<T: Serialize>(msg: &T) -> String {
    let mut s = encode_json(msg);
    s.push('\n');
    s
}

/// Decodes and checks a client frame: known type and fields, finite
/// numbers, stick within `fx_max`, `fy_max` (a tolerance of 1e-9
/// relative), names printable and short.
pub fn decode_client(line: &[u8], fx_max: f64, fy_max: f64) -> Result<ClientMsg, LinkError> {
    if line.len() > MAX_FRAME_BYTES {
        return Err(LinkError::Oversized(MAX_FRAME_BYTES));
    }
    let text = std::str::from_utf8(line).map_err(|e| LinkError::Malformed(e.to_string()))?;
    let msg: ClientMsg =
        serde_json::from_str(text).map_err(|e| LinkError::Malformed(e.to_string()))?;
    match &msg {
        ClientMsg::Stick { fx, fy, .. } => {
            for (field, v, max) in [("fx", *fx, fx_max), ("fy", *fy, fy_max)] {
                if !v.is_finite() {
                    return Err(LinkError::NonFinite { field });
                }
                if v.abs() > max * (1.0 + 1e-9) {
                    return Err(LinkError::OutOfRange {
                        field,
                        value: v,
                        max,
                    });
                }
            }
        }
        ClientMsg::Hello {
            client: Some(name), ..
        } if name.chars().count() > 64 || name.chars().any(not_printable) => {
            return Err(LinkError::Malformed(
                "client: at most 64 printable characters".into(),
            ));
        }
        ClientMsg::Hello { nonce: Some(n), .. } if !cwa_net::token::is_nonce(n) => {
            return Err(LinkError::Malformed("nonce: 32 to 128 hex digits".into()));
        }
        ClientMsg::Auth { proof } if !is_proof(proof) => {
            return Err(LinkError::Malformed("proof: 64 hex digits".into()));
        }
        _ => {}
    }
    Ok(msg)
}

/// Whether `s` is a proof as `cwa_net::Token::proof` writes it.
fn is_proof(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| b.is_ascii_hexdigit())
}

/// Control and format characters (direction overrides such as U+202E
/// among them) are not printable in a name.
fn not_printable(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2060}'..='\u{206f}' | '\u{feff}')
}

/// Decodes a server frame (for clients).
pub fn decode_server(line: &[u8]) -> Result<ServerMsg, LinkError> {
    if line.len() > MAX_FRAME_BYTES {
        return Err(LinkError::Oversized(MAX_FRAME_BYTES));
    }
    let text = std::str::from_utf8(line).map_err(|e| LinkError::Malformed(e.to_string()))?;
    serde_json::from_str(text).map_err(|e| LinkError::Malformed(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_the_wire_form() {
        let m = ClientMsg::Stick {
            seq: 7,
            fx: 2.5,
            fy: -1.0,
        };
        let line = encode(&m);
        assert_eq!(
            line,
            "{\"type\":\"stick\",\"seq\":7,\"fx\":2.5,\"fy\":-1.0}\n"
        );
        assert_eq!(
            decode_client(line.trim_end().as_bytes(), 10.0, 10.0).unwrap(),
            m
        );
        let n = "0123456789abcdef0123456789abcdef";
        let line = format!(r#"{{"type":"hello","version":3,"role":"drive","nonce":"{n}"}}"#);
        assert_eq!(
            decode_client(line.as_bytes(), 10.0, 10.0).unwrap(),
            ClientMsg::Hello {
                version: 3,
                role: Role::Drive,
                nonce: Some(n.into()),
                client: None
            }
        );
    }

    #[test]
    fn bad_frames_are_named() {
        let bad: [(&[u8], &str); 7] = [
            (b"not json", "malformed"),
            (
                br#"{"type":"stick","seq":1,"fx":1e999,"fy":0}"#,
                "malformed",
            ),
            (br#"{"type":"stick","seq":1,"fx":11,"fy":0}"#, "fx = 11"),
            (
                br#"{"type":"stick","seq":1,"fx":0,"fy":-10.5}"#,
                "fy = -10.5",
            ),
            (
                br#"{"type":"stick","seq":1,"fx":0,"fy":0,"z":1}"#,
                "unknown field",
            ),
            (br#"{"type":"warp","seq":1}"#, "unknown variant"),
            (b"\xff\xfe", "malformed"),
        ];
        for (line, want) in bad {
            let e = decode_client(line, 10.0, 10.0).unwrap_err().to_string();
            assert!(e.contains(want), "{e}");
        }
        let long = vec![b' '; MAX_FRAME_BYTES + 1];
        assert!(matches!(
            decode_client(&long, 10.0, 10.0),
            Err(LinkError::Oversized(_))
        ));
        let name = format!(
            r#"{{"type":"hello","version":2,"role":"watch","client":"{}"}}"#,
            "a".repeat(65)
        );
        assert!(decode_client(name.as_bytes(), 10.0, 10.0).is_err());
        for bad in [
            r#"{"type":"hello","version":2,"role":"watch","nonce":"xyz"}"#.to_string(),
            format!(
                r#"{{"type":"hello","version":2,"role":"watch","nonce":"{}"}}"#,
                "a".repeat(130)
            ),
            r#"{"type":"auth","proof":"00"}"#.to_string(),
            r#"{"type":"hello","version":2,"role":"watch","client":"a\u202eb"}"#.to_string(),
            r#"{"type":"hello","version":2,"role":"watch","token":"x"}"#.to_string(),
        ] {
            assert!(decode_client(bad.as_bytes(), 10.0, 10.0).is_err(), "{bad}");
        }
    }
}
