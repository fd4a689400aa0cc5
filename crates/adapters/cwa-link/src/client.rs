//! The joystick computer's side: connect (plain on loopback, or TLS
//! trusting one pinned certificate), hand-shake with the run's token, and
//! send the stick at the server's rate (50 Hz or more) from an input back
//! end, reading the feedback force back.

use crate::framing::Framer;
use crate::handshake::{open_welcome, Answer, ClientHandshake};
use crate::input::{InputError, Sample, StickScale, StickSource};
use crate::protocol::{decode_server, encode, encode_json, ClientMsg, Role, ServerMsg};
use crate::seal::{Channel, Opener, Sealer};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::task::JoinHandle;

/// The handshake, from the connection to the welcome, at most.
pub const HANDSHAKE_WITHIN: Duration = Duration::from_secs(5);

/// Where and how to connect.
#[derive(Clone)]
pub struct Target {
    /// `HOST:PORT`.
    pub addr: String,
    /// The run's token, sent in `hello`.
    pub token: cwa_net::Token,
    /// TLS trusting one pinned certificate; `None` for plain TCP on
    /// loopback.
    pub tls: Option<cwa_net::ClientTls>,
}

/// How a joystick session ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ended {
    /// The source disconnected (a script's `disconnect`, `q` on the
    /// keyboard), or the client was stopped.
    Done,
    /// The server refused the client: its reason.
    Refused(String),
    /// The server reported an error: its reason.
    ServerError(String),
    /// The server closed the connection.
    Closed,
    /// The input back end failed (a device unplugged, a terminal lost):
    /// neutral was sent and the connection closed.
    InputFault(String),
    /// A frame from the server failed its seal's check (changed on its
    /// way, or not from the server of the handshake): the session was
    /// ended, and the server stops the chair when the frames stop.
    Tampered(String),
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

async fn read_line<R: AsyncRead + Unpin>(
    stream: &mut R,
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

/// Reads the server's next message during the handshake.
async fn read_reply<R: AsyncRead + Unpin>(
    stream: &mut R,
    framer: &mut Framer,
    addr: &str,
) -> Result<ServerMsg, String> {
    let line = read_line(stream, framer)
        .await
        .map_err(|e| format!("{addr}: {e}"))?
        .ok_or("the server closed the connection during the handshake")?;
    decode_server(&line).map_err(|e| e.to_string())
}

/// Writes one handshake message, unsealed, and flushes it (a TLS stream
/// holds bytes until flushed).
async fn put<W: AsyncWrite + Unpin>(wr: &mut W, msg: &ClientMsg) -> std::io::Result<()> {
    wr.write_all(encode(msg).as_bytes()).await?;
    wr.flush().await
}

/// Writes one message sealed by `sealer`, and flushes it.
async fn put_sealed<W: AsyncWrite + Unpin>(
    wr: &mut W,
    sealer: &mut Sealer,
    msg: &ClientMsg,
) -> std::io::Result<()> {
    let mut line = sealer.seal(&encode_json(msg));
    line.push('\n');
    wr.write_all(line.as_bytes()).await?;
    wr.flush().await
}

/// Drives the server at `target` from `source` until it disconnects,
/// fails, or `stop` is set. `TCP_NODELAY` and keepalive are set; over TLS
/// only the pinned certificate is accepted; the stick is sent at the
/// source's rate on absolute deadlines; the feedback is kept in `last` and
/// handed to the source. A failing source sends neutral, then closes: the
/// chair stops.
pub async fn drive(
    target: &Target,
    source: &mut dyn StickSource,
    stop: Arc<AtomicBool>,
    last: Arc<Mutex<LastFeedback>>,
) -> Result<Ended, String> {
    let addr = &target.addr;
    let mut stream = cwa_net::connect(addr, target.tls.as_ref())
        .await
        .map_err(|e| format!("connect {addr}: {e}"))?;
    let (scale, channel) = match handshake(&mut stream, target).await? {
        Ok(welcomed) => welcomed,
        Err(ended) => return Ok(ended),
    };
    let Channel { mut sealer, opener } = channel;
    let (rd, mut wr) = tokio::io::split(stream);
    if let Err(e) = source.welcome(scale) {
        let _ = put_sealed(&mut wr, &mut sealer, &ClientMsg::Bye).await;
        return Ok(Ended::InputFault(e.0));
    }
    // Replies, read as they come.
    let reader = tokio::spawn(read_replies(rd, opener, last.clone()));
    let mut out = Out {
        wr: &mut wr,
        sealer,
    };
    Ok(send_stick(&mut out, reader, source, &stop, &last).await)
}

/// The writing half and the seal of what it sends.
struct Out<'a, W> {
    wr: &'a mut W,
    sealer: Sealer,
}

impl<W: AsyncWrite + Unpin> Out<'_, W> {
    async fn put(&mut self, msg: &ClientMsg) -> std::io::Result<()> {
        put_sealed(self.wr, &mut self.sealer, msg).await
    }
}

/// The handshake on `stream`, all within [`HANDSHAKE_WITHIN`] (a server
/// that accepts and says nothing does not hold the joystick): the stick's
/// full scale from the welcome and the session's channel, or how the
/// server ended it (refused, an error).
async fn handshake<S: AsyncRead + AsyncWrite + Unpin>(
    stream: &mut S,
    target: &Target,
) -> Result<Result<(StickScale, Channel), Ended>, String> {
    let addr = &target.addr;
    let (hs, hello) = ClientHandshake::start(
        Role::Drive,
        Some(format!("cwa-joystick {}", env!("CARGO_PKG_VERSION"))),
    )?;
    let mut framer = Framer::new(crate::protocol::MAX_FRAME_BYTES);
    let exchange = exchange(stream, &mut framer, &hs, &hello, target);
    let (welcome, channel) = match tokio::time::timeout(HANDSHAKE_WITHIN, exchange).await {
        Err(_) => {
            return Err(format!(
                "{addr}: no welcome within {} s (is it `cwa serve`?)",
                HANDSHAKE_WITHIN.as_secs()
            ))
        }
        Ok(r) => match r? {
            Ok(m) => m,
            Err(ended) => return Ok(Err(ended)),
        },
    };
    match welcome {
        ServerMsg::Welcome { fx_max, fy_max, .. } => {
            Ok(Ok((StickScale { fx_max, fy_max }, channel)))
        }
        ServerMsg::Refused { reason } => Ok(Err(Ended::Refused(reason))),
        ServerMsg::Error { reason } => Ok(Err(Ended::ServerError(reason))),
        other => Err(format!("unexpected handshake reply {other:?}")),
    }
}

/// The handshake's messages: `hello`, the server's challenge, our proof
/// (the run's token), and the server's last reply (the sealed welcome, if
/// all went well) with the session's channel; or how the server ended it
/// after `hello`.
async fn exchange<S: AsyncRead + AsyncWrite + Unpin>(
    stream: &mut S,
    framer: &mut Framer,
    hs: &ClientHandshake,
    hello: &ClientMsg,
    target: &Target,
) -> Result<Result<(ServerMsg, Channel), Ended>, String> {
    let addr = &target.addr;
    put(stream, hello)
        .await
        .map_err(|e| format!("{addr}: {e}"))?;
    let first = read_reply(stream, framer, addr).await?;
    let (auth, mut channel) = match hs.answer(&target.token, &first)? {
        Answer::Auth(a, c) => (a, *c),
        Answer::Refused(r) => return Ok(Err(Ended::Refused(r))),
        Answer::Error(r) => return Ok(Err(Ended::ServerError(r))),
    };
    put(stream, &auth)
        .await
        .map_err(|e| format!("{addr}: {e}"))?;
    let line = read_line(stream, framer)
        .await
        .map_err(|e| format!("{addr}: {e}"))?
        .ok_or("the server closed the connection during the handshake")?;
    let last = open_welcome(&line, &mut channel, hs.role())?;
    Ok(Ok((last, channel)))
}

/// Reads the server's replies as they come, each opened through `opener`
/// (a frame that fails its check ends the session: the server's words
/// were changed on their way), keeping each feedback in `last`, until the
/// connection closes (or a frame is too long) or the server reports an
/// error.
async fn read_replies<R: AsyncRead + Unpin>(
    mut rd: R,
    mut opener: Opener,
    last: Arc<Mutex<LastFeedback>>,
) -> Ended {
    let mut framer = Framer::new(crate::protocol::MAX_FRAME_BYTES);
    let mut buf = [0u8; 8192];
    loop {
        let n = match rd.read(&mut buf).await {
            Ok(0) | Err(_) => return Ended::Closed,
            Ok(n) => n,
        };
        let mut end = None;
        let pushed = framer.push(&buf[..n], |f| {
            if end.is_some() {
                return;
            }
            end = match opener.open(f) {
                Ok(json) => on_reply(json, &last),
                Err(e) => Some(Ended::Tampered(e.to_string())),
            };
        });
        if pushed.is_err() {
            return Ended::Closed;
        }
        if let Some(e) = end {
            return e;
        }
    }
}

/// One reply frame: a feedback is kept in `last` (and counted); an error
/// ends the session; anything else is ignored.
fn on_reply(frame: &[u8], last: &Mutex<LastFeedback>) -> Option<Ended> {
    match decode_server(frame) {
        Ok(ServerMsg::Feedback {
            ffx, ffy, safety, ..
        }) => {
            if let Ok(mut l) = last.lock() {
                l.force = (ffx, ffy);
                l.safety = safety;
                l.replies += 1;
            }
            None
        }
        Ok(ServerMsg::Error { reason }) => Some(Ended::ServerError(reason)),
        _ => None,
    }
}

/// Sends the stick from `source` at its rate, on absolute deadlines
/// (frame `k` at `k / rate`), until `stop` is set, the source disconnects
/// or fails (neutral first), the reader ends, or a write fails.
async fn send_stick<W: AsyncWrite + Unpin>(
    wr: &mut Out<'_, W>,
    reader: JoinHandle<Ended>,
    source: &mut dyn StickSource,
    stop: &AtomicBool,
    last: &Mutex<LastFeedback>,
) -> Ended {
    let rate_hz = source.rate_hz();
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let start = Instant::now();
    let mut k: u64 = 0;
    let mut seq: u64 = 0;
    let mut felt = 0u64;
    loop {
        if stop.load(Ordering::Relaxed) {
            bye(wr, &reader).await;
            return Ended::Done;
        }
        if reader.is_finished() {
            return reader.await.unwrap_or(Ended::Closed);
        }
        let value = match next_sample(source, last, &mut felt, k as f64 / rate_hz) {
            Ok(Sample::Stick(fx, fy)) => Some((fx, fy)),
            Ok(Sample::Silent) => None,
            Ok(Sample::Disconnect) => {
                bye(wr, &reader).await;
                return Ended::Done;
            }
            Err(e) => {
                let neutral = ClientMsg::Stick {
                    seq,
                    fx: 0.0,
                    fy: 0.0,
                };
                let _ = wr.put(&neutral).await;
                bye(wr, &reader).await;
                return Ended::InputFault(e.0);
            }
        };
        if let Some((fx, fy)) = value {
            let frame = ClientMsg::Stick { seq, fx, fy };
            seq += 1;
            if wr.put(&frame).await.is_err() {
                return Ended::Closed;
            }
        }
        k += 1;
        let next = start + period.mul_f64(k as f64);
        tokio::time::sleep_until(next.into()).await;
    }
}

/// The source's sample at `t_s`, after handing it the feedback force if a
/// reply has come since the last one it felt (`felt`: the replies counted
/// then).
fn next_sample(
    source: &mut dyn StickSource,
    last: &Mutex<LastFeedback>,
    felt: &mut u64,
    t_s: f64,
) -> Result<Sample, InputError> {
    let feedback = last.lock().map(|l| (l.replies, l.force)).ok();
    match feedback {
        Some((n, force)) if n != *felt => {
            *felt = n;
            source.feel(force)
        }
        _ => Ok(()),
    }
    .and_then(|()| source.sample(t_s))
}

/// Says `bye` (ignoring a failed write) and stops the reader.
async fn bye<W: AsyncWrite + Unpin>(wr: &mut Out<'_, W>, reader: &JoinHandle<Ended>) {
    let _ = wr.put(&ClientMsg::Bye).await;
    reader.abort();
}
