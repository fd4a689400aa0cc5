//! The joystick computer's side: connect, hand-shake, and send the stick
//! at the server's rate (50 Hz or more) from an input back end, reading the
//! feedback force back.

use crate::framing::Framer;
use crate::protocol::{decode_server, encode, ClientMsg, Role, ServerMsg, PROTOCOL_VERSION};
use serde::Deserialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// What a script does when its `duration_s` is over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AtEnd {
    /// Send neutral until stopped.
    Neutral,
    /// Keep sending the last value until stopped.
    Hold,
    /// Keep the connection open and send nothing more (the server then
    /// finds the input stale) until stopped.
    Silent,
    /// Close the connection and exit.
    Disconnect,
}

/// One keyframe: from `t_s` on the stick reads `(fx, fy)`, controller units.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Key {
    /// Time from the start, s.
    pub t_s: f64,
    /// Forward stick.
    pub fx: f64,
    /// Leftward stick.
    pub fy: f64,
}

/// A scripted stick (`--input script:FILE`).
///
/// ```toml
/// rate_hz = 50
/// duration_s = 10
/// keyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 1, fx = 6, fy = 0 }]
/// at_end = "neutral"
/// ```
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Script {
    /// Frames a second, in [50, 1000].
    pub rate_hz: f64,
    /// Length of the script, s, in (0, 86 400].
    pub duration_s: f64,
    /// Keyframes in strictly increasing time, each held until the next.
    pub keyframes: Vec<Key>,
    /// What happens at `duration_s`.
    pub at_end: AtEnd,
}

impl Script {
    /// Parses and checks a script; errors name the file and the key.
    pub fn parse(text: &str, label: &str) -> Result<Self, String> {
        let s: Script = toml::from_str(text).map_err(|e| format!("{label}: {}", e.message()))?;
        if !(s.rate_hz.is_finite() && (50.0..=1000.0).contains(&s.rate_hz)) {
            return Err(format!(
                "{label}: rate_hz: must be in [50, 1000] Hz, got {}",
                s.rate_hz
            ));
        }
        if !(s.duration_s.is_finite() && s.duration_s > 0.0 && s.duration_s <= 86_400.0) {
            return Err(format!(
                "{label}: duration_s: must be in (0, 86400] s, got {}",
                s.duration_s
            ));
        }
        let mut last = f64::NEG_INFINITY;
        for (i, k) in s.keyframes.iter().enumerate() {
            for (name, v) in [("t_s", k.t_s), ("fx", k.fx), ("fy", k.fy)] {
                if !v.is_finite() || v.abs() > 1e6 {
                    return Err(format!(
                        "{label}: keyframes[{i}].{name}: must be a finite number, got {v}"
                    ));
                }
            }
            if k.t_s < 0.0 || k.t_s <= last {
                return Err(format!(
                    "{label}: keyframes[{i}].t_s: times must be ≥ 0 and increase strictly"
                ));
            }
            last = k.t_s;
        }
        Ok(s)
    }

    /// The stick at `t_s` (neutral before the first keyframe).
    pub fn at(&self, t_s: f64) -> (f64, f64) {
        let i = self.keyframes.partition_point(|k| k.t_s <= t_s);
        if i == 0 {
            (0.0, 0.0)
        } else {
            let k = self.keyframes[i - 1];
            (k.fx, k.fy)
        }
    }
}

/// How a joystick session ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ended {
    /// The script ended with `disconnect`, or the client was stopped.
    Done,
    /// The server refused the client: its reason.
    Refused(String),
    /// The server reported an error: its reason.
    ServerError(String),
    /// The server closed the connection.
    Closed,
}

/// The latest feedback the server sent.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LastFeedback {
    /// Feedback force, chair frame, forward and leftward.
    pub force: (f64, f64),
    /// The safety word.
    pub safety: String,
    /// Replies received.
    pub replies: u64,
}

async fn read_line(
    stream: &mut TcpStream,
    framer: &mut Framer,
) -> std::io::Result<Option<Vec<u8>>> {
    let mut buf = [0u8; 4096];
    let mut out: Option<Vec<u8>> = None;
    while out.is_none() {
        let n = stream.read(&mut buf).await?;
        if n == 0 {
            return Ok(None);
        }
        framer
            .push(&buf[..n], |f| {
                if out.is_none() {
                    out = Some(f.to_vec());
                }
            })
            .map_err(std::io::Error::other)?;
    }
    Ok(out)
}

/// Drives the server at `addr` from `script` until the script ends with
/// `disconnect` or `stop` is set. `TCP_NODELAY` is set; the stick is sent
/// at the script's rate on absolute deadlines; feedback is kept in `last`.
pub async fn drive_script(
    addr: &str,
    script: &Script,
    stop: Arc<AtomicBool>,
    last: Arc<Mutex<LastFeedback>>,
) -> Result<Ended, String> {
    let mut stream = TcpStream::connect(addr)
        .await
        .map_err(|e| format!("connect {addr}: {e}"))?;
    stream.set_nodelay(true).map_err(|e| e.to_string())?;
    let hello = ClientMsg::Hello {
        version: PROTOCOL_VERSION,
        role: Role::Drive,
        client: Some(format!("cwa-joystick {}", env!("CARGO_PKG_VERSION"))),
    };
    stream
        .write_all(encode(&hello).as_bytes())
        .await
        .map_err(|e| e.to_string())?;
    let mut framer = Framer::new(crate::protocol::MAX_FRAME_BYTES);
    let first = read_line(&mut stream, &mut framer)
        .await
        .map_err(|e| e.to_string())?
        .ok_or("the server closed the connection during the handshake")?;
    match decode_server(&first).map_err(|e| e.to_string())? {
        ServerMsg::Welcome { .. } => {}
        ServerMsg::Refused { reason } => return Ok(Ended::Refused(reason)),
        ServerMsg::Error { reason } => return Ok(Ended::ServerError(reason)),
        other => return Err(format!("unexpected handshake reply {other:?}")),
    }
    let (mut rd, mut wr) = stream.into_split();
    // Replies, read as they come.
    let reader = {
        let last = last.clone();
        tokio::spawn(async move {
            let mut framer = Framer::new(crate::protocol::MAX_FRAME_BYTES);
            let mut buf = [0u8; 8192];
            loop {
                let n = match rd.read(&mut buf).await {
                    Ok(0) | Err(_) => return Ended::Closed,
                    Ok(n) => n,
                };
                let mut end = None;
                let pushed = framer.push(&buf[..n], |f| match decode_server(f) {
                    Ok(ServerMsg::Feedback {
                        ffx, ffy, safety, ..
                    }) => {
                        if let Ok(mut l) = last.lock() {
                            l.force = (ffx, ffy);
                            l.safety = safety;
                            l.replies += 1;
                        }
                    }
                    Ok(ServerMsg::Error { reason }) => end = Some(Ended::ServerError(reason)),
                    _ => {}
                });
                if pushed.is_err() {
                    return Ended::Closed;
                }
                if let Some(e) = end {
                    return e;
                }
            }
        })
    };
    let period = Duration::from_secs_f64(1.0 / script.rate_hz);
    let start = Instant::now();
    let mut k: u64 = 0;
    let mut last_value = (0.0, 0.0);
    loop {
        if stop.load(Ordering::Relaxed) {
            let _ = wr.write_all(encode(&ClientMsg::Bye).as_bytes()).await;
            reader.abort();
            return Ok(Ended::Done);
        }
        if reader.is_finished() {
            return Ok(reader.await.unwrap_or(Ended::Closed));
        }
        let t = k as f64 / script.rate_hz;
        let value = if t < script.duration_s {
            script.at(t)
        } else {
            match script.at_end {
                AtEnd::Neutral => (0.0, 0.0),
                AtEnd::Hold => last_value,
                AtEnd::Silent => {
                    tokio::time::sleep(period).await;
                    k += 1;
                    continue;
                }
                AtEnd::Disconnect => {
                    let _ = wr.write_all(encode(&ClientMsg::Bye).as_bytes()).await;
                    reader.abort();
                    return Ok(Ended::Done);
                }
            }
        };
        last_value = value;
        let frame = ClientMsg::Stick {
            seq: k,
            fx: value.0,
            fy: value.1,
        };
        if wr.write_all(encode(&frame).as_bytes()).await.is_err() {
            return Ok(Ended::Closed);
        }
        k += 1;
        let next = start + period * k as u32;
        tokio::time::sleep_until(next.into()).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_are_checked_and_held() {
        let s = Script::parse(
            "rate_hz = 50\nduration_s = 3\nkeyframes = [{ t_s = 0, fx = 0, fy = 0 }, { t_s = 1, fx = 6, fy = -2 }]\nat_end = \"hold\"\n",
            "s.toml",
        )
        .unwrap();
        assert_eq!(s.at(0.5), (0.0, 0.0));
        assert_eq!(s.at(2.0), (6.0, -2.0));
        for (bad, key) in [
            ("rate_hz = 10\nduration_s = 3\nkeyframes = []\nat_end = \"hold\"\n", "rate_hz"),
            ("rate_hz = 50\nduration_s = nan\nkeyframes = []\nat_end = \"hold\"\n", "duration_s"),
            ("rate_hz = 50\nduration_s = 3\nkeyframes = [{ t_s = 1, fx = 0, fy = 0 }, { t_s = 0.5, fx = 0, fy = 0 }]\nat_end = \"hold\"\n", "keyframes[1].t_s"),
            ("rate_hz = 50\nduration_s = 3\nkeyframes = []\nat_end = \"explode\"\n", "unknown variant"),
        ] {
            let e = Script::parse(bad, "s.toml").unwrap_err();
            assert!(e.contains("s.toml") && e.contains(key), "{e}");
        }
    }
}
