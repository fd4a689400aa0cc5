//! The link's TCP server (tokio): the handshake, one driver at a time,
//! every frame validated, each stick frame answered with the feedback force
//! and a short state read from the loop's state slot. The server never
//! blocks the control loop: it writes the driver's stick into the loop's
//! input slot and reads the loop's state slot, both lock-free.

use crate::framing::Framer;
use crate::protocol::{decode_client, encode, ClientMsg, Role, ServerMsg, PROTOCOL_VERSION};
use cwa_runtime::live::{clear_stick, monotonic_ns, write_stick_frame, LiveState, Shared};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

/// What the server tells clients, and its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServerConfig {
    /// The loop's rate, Hz.
    pub rate_hz: f64,
    /// The staleness limit, ms.
    pub stale_ms: f64,
    /// Full forward stick.
    pub fx_max: f64,
    /// Full sideways stick.
    pub fy_max: f64,
}

/// Who drives now: the session number and the address.
#[derive(Debug, Default)]
pub struct Driver {
    current: Mutex<Option<(u64, SocketAddr)>>,
    sessions: AtomicU64,
}

impl Driver {
    /// The driving client's address, if any.
    pub fn address(&self) -> Option<SocketAddr> {
        self.current.lock().ok().and_then(|g| g.map(|(_, a)| a))
    }

    fn claim(&self, addr: SocketAddr) -> Result<u64, SocketAddr> {
        let mut g = self.current.lock().map_err(|_| addr)?;
        if let Some((_, other)) = *g {
            return Err(other);
        }
        let id = self.sessions.fetch_add(1, Ordering::Relaxed) + 1;
        *g = Some((id, addr));
        Ok(id)
    }

    fn release(&self, id: u64) -> bool {
        if let Ok(mut g) = self.current.lock() {
            if g.is_some_and(|(s, _)| s == id) {
                *g = None;
                return true;
            }
        }
        false
    }
}

/// The feedback reply for frame `seq` from the loop's latest state.
pub fn feedback(shared: &Shared, seq: u64) -> ServerMsg {
    let st = shared
        .state
        .read_retry()
        .map(|(a, _)| LiveState::from_array(&a));
    match st {
        Some(s) => ServerMsg::Feedback {
            seq,
            cycle: s.cycle,
            applied_seq: s.frame_seq,
            ffx: s.feedback[0],
            ffy: s.feedback[1],
            safety: s.safety.as_str().into(),
            mode: s.mode.as_str().into(),
            v_mps: s.command.v_mps,
            omega_radps: s.command.omega_radps,
            danger: s.danger,
        },
        None => ServerMsg::Feedback {
            seq,
            cycle: 0,
            applied_seq: None,
            ffx: 0.0,
            ffy: 0.0,
            safety: "no-client".into(),
            mode: "elastic".into(),
            v_mps: 0.0,
            omega_radps: 0.0,
            danger: false,
        },
    }
}

/// Accepts clients on `listener` until the loop's stop flag is set.
pub async fn serve(
    listener: TcpListener,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    config: ServerConfig,
) {
    loop {
        let accepted = tokio::time::timeout(Duration::from_millis(100), listener.accept()).await;
        if shared.stop.load(Ordering::Relaxed) {
            break;
        }
        let Ok(Ok((stream, addr))) = accepted else {
            continue;
        };
        let (shared, driver) = (shared.clone(), driver.clone());
        tokio::spawn(async move {
            let _ = client(stream, addr, shared, driver, config).await;
        });
    }
}

async fn send(stream: &mut TcpStream, msg: &ServerMsg) -> std::io::Result<()> {
    stream.write_all(encode(msg).as_bytes()).await
}

/// One client's session: handshake, then frames until it leaves or errs.
async fn client(
    mut stream: TcpStream,
    addr: SocketAddr,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    config: ServerConfig,
) -> std::io::Result<()> {
    stream.set_nodelay(true)?;
    let mut framer = Framer::new(crate::protocol::MAX_FRAME_BYTES);
    let mut buf = vec![0u8; 8192];
    let mut session: Option<u64> = None;
    let mut hello_done = false;
    let result = async {
        loop {
            let n = match tokio::time::timeout(Duration::from_secs(5), stream.read(&mut buf)).await {
                Ok(Ok(0)) | Ok(Err(_)) => return Ok(()),
                Ok(Ok(n)) => n,
                Err(_) if !hello_done => {
                    send(&mut stream, &ServerMsg::Refused { reason: "no hello within 5 s".into() }).await?;
                    return Ok(());
                }
                Err(_) => continue,
            };
            let mut frames: Vec<Vec<u8>> = Vec::new();
            if let Err(e) = framer.push(&buf[..n], |f| frames.push(f.to_vec())) {
                send(&mut stream, &ServerMsg::Error { reason: e.to_string() }).await?;
                return Ok(());
            }
            for f in frames {
                let msg = match decode_client(&f, config.fx_max, config.fy_max) {
                    Ok(m) => m,
                    Err(e) => {
                        send(&mut stream, &ServerMsg::Error { reason: e.to_string() }).await?;
                        return Ok(());
                    }
                };
                match (hello_done, msg) {
                    (false, ClientMsg::Hello { version, role, .. }) => {
                        if version != PROTOCOL_VERSION {
                            let reason = format!("protocol version {version} is not supported; this server speaks {PROTOCOL_VERSION}");
                            send(&mut stream, &ServerMsg::Refused { reason }).await?;
                            return Ok(());
                        }
                        if role == Role::Drive {
                            match driver.claim(addr) {
                                Ok(id) => session = Some(id),
                                Err(other) => {
                                    let reason = format!("another client drives ({other}); connect with role \"watch\" to watch");
                                    send(&mut stream, &ServerMsg::Refused { reason }).await?;
                                    return Ok(());
                                }
                            }
                        }
                        hello_done = true;
                        send(
                            &mut stream,
                            &ServerMsg::Welcome {
                                version: PROTOCOL_VERSION,
                                role,
                                rate_hz: config.rate_hz,
                                stale_ms: config.stale_ms,
                                fx_max: config.fx_max,
                                fy_max: config.fy_max,
                            },
                        )
                        .await?;
                    }
                    (false, _) => {
                        send(&mut stream, &ServerMsg::Error { reason: "the first message must be hello".into() }).await?;
                        return Ok(());
                    }
                    (true, ClientMsg::Stick { seq, fx, fy }) => {
                        let Some(id) = session else {
                            send(&mut stream, &ServerMsg::Error { reason: "a watcher cannot drive".into() }).await?;
                            return Ok(());
                        };
                        write_stick_frame(&shared.input, cwa_control::StickInput::new(fx, fy), monotonic_ns(), id, seq);
                        send(&mut stream, &feedback(&shared, seq)).await?;
                    }
                    (true, ClientMsg::Ping { seq }) => send(&mut stream, &feedback(&shared, seq)).await?,
                    (true, ClientMsg::Bye) => return Ok(()),
                    (true, ClientMsg::Hello { .. }) => {
                        send(&mut stream, &ServerMsg::Error { reason: "hello twice".into() }).await?;
                        return Ok(());
                    }
                }
            }
        }
    }
    .await;
    if let Some(id) = session {
        if driver.release(id) {
            clear_stick(&shared.input);
        }
    }
    result
}
