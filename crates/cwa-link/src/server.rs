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

    /// Claims driving for `addr`: its session number, or who drives.
    pub fn claim(&self, addr: SocketAddr) -> Result<u64, SocketAddr> {
        let mut g = self.current.lock().map_err(|_| addr)?;
        if let Some((_, other)) = *g {
            return Err(other);
        }
        let id = self.sessions.fetch_add(1, Ordering::Relaxed) + 1;
        *g = Some((id, addr));
        Ok(id)
    }

    /// Releases session `id`'s claim; whether it held it.
    pub fn release(&self, id: u64) -> bool {
        if let Ok(mut g) = self.current.lock() {
            if g.is_some_and(|(s, _)| s == id) {
                *g = None;
                return true;
            }
        }
        false
    }
}

/// The feedback reply for frame `seq` from the loop's latest state;
/// `driving` tells the client whether it is the driver. With the
/// feedback switched off ([`Shared::feedback_off`]) the force is 0.
pub fn feedback(shared: &Shared, seq: u64, driving: bool) -> ServerMsg {
    let st = shared
        .state
        .read_retry()
        .map(|(a, _)| LiveState::from_array(&a));
    let off = shared.feedback_off.load(Ordering::Relaxed);
    match st {
        Some(s) => ServerMsg::Feedback {
            seq,
            cycle: s.cycle,
            applied_seq: s.frame_seq,
            ffx: if off { 0.0 } else { s.feedback[0] },
            ffy: if off { 0.0 } else { s.feedback[1] },
            safety: s.safety.as_str().into(),
            mode: s.mode.as_str().into(),
            v_mps: s.command.v_mps,
            omega_radps: s.command.omega_radps,
            danger: s.danger,
            driving,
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
            driving,
        },
    }
}

/// What to do after a frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Send this reply and go on.
    Reply(ServerMsg),
    /// Send this (if any), then close.
    Close(Option<ServerMsg>),
}

/// One client's session, whatever carries its frames (a TCP line, a
/// WebSocket message): the handshake, the driver's claim and every frame's
/// checks (docs/PROTOCOL.md). Pure but for the loop's slots it writes and
/// reads, which never wait.
#[derive(Debug)]
pub struct Session {
    addr: SocketAddr,
    role: Option<Role>,
    driving: Option<u64>,
}

impl Session {
    /// A session for the client at `addr`, before its hello.
    pub fn new(addr: SocketAddr) -> Self {
        Self {
            addr,
            role: None,
            driving: None,
        }
    }

    /// Whether the hello has been accepted.
    pub fn welcomed(&self) -> bool {
        self.role.is_some()
    }

    /// Whether this client drives.
    pub fn driving(&self) -> bool {
        self.driving.is_some()
    }

    /// Handles one frame (its bytes, without the newline).
    pub fn on_frame(
        &mut self,
        frame: &[u8],
        shared: &Shared,
        driver: &Driver,
        config: &ServerConfig,
    ) -> Outcome {
        let error = |reason: String| Outcome::Close(Some(ServerMsg::Error { reason }));
        let msg = match decode_client(frame, config.fx_max, config.fy_max) {
            Ok(m) => m,
            Err(e) => return error(e.to_string()),
        };
        match (self.role, msg) {
            (None, ClientMsg::Hello { version, role, .. }) => {
                if version != PROTOCOL_VERSION {
                    let reason = format!("protocol version {version} is not supported; this server speaks {PROTOCOL_VERSION}");
                    return Outcome::Close(Some(ServerMsg::Refused { reason }));
                }
                if role == Role::Drive {
                    match driver.claim(self.addr) {
                        Ok(id) => self.driving = Some(id),
                        Err(other) => {
                            let reason = format!("another client drives ({other}); connect with role \"watch\" to watch");
                            return Outcome::Close(Some(ServerMsg::Refused { reason }));
                        }
                    }
                }
                self.role = Some(role);
                Outcome::Reply(ServerMsg::Welcome {
                    version: PROTOCOL_VERSION,
                    role,
                    rate_hz: config.rate_hz,
                    stale_ms: config.stale_ms,
                    fx_max: config.fx_max,
                    fy_max: config.fy_max,
                })
            }
            (None, _) => error("the first message must be hello".into()),
            (Some(role), ClientMsg::Stick { seq, fx, fy }) => {
                if self.driving.is_none() {
                    match role {
                        Role::DriveIfFree => match driver.claim(self.addr) {
                            Ok(id) => self.driving = Some(id),
                            // Someone else drives: not applied, and said so.
                            Err(_) => return Outcome::Reply(feedback(shared, seq, false)),
                        },
                        _ => return error("a watcher cannot drive".into()),
                    }
                }
                if let Some(id) = self.driving {
                    write_stick_frame(
                        &shared.input,
                        cwa_control::StickInput::new(fx, fy),
                        monotonic_ns(),
                        id,
                        seq,
                    );
                }
                Outcome::Reply(feedback(shared, seq, true))
            }
            (Some(_), ClientMsg::Ping { seq }) => {
                Outcome::Reply(feedback(shared, seq, self.driving.is_some()))
            }
            (Some(_), ClientMsg::Bye) => Outcome::Close(None),
            (Some(_), ClientMsg::Hello { .. }) => error("hello twice".into()),
        }
    }

    /// Ends the session: a driver's claim is released and the input slot
    /// cleared, so the chair stops (stale).
    pub fn end(&mut self, shared: &Shared, driver: &Driver) {
        if let Some(id) = self.driving.take() {
            if driver.release(id) {
                clear_stick(&shared.input);
            }
        }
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

/// One TCP client: lines in, through its [`Session`], replies out.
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
    let mut session = Session::new(addr);
    let result = async {
        loop {
            let n = match tokio::time::timeout(Duration::from_secs(5), stream.read(&mut buf)).await
            {
                Ok(Ok(0)) | Ok(Err(_)) => return Ok(()),
                Ok(Ok(n)) => n,
                Err(_) if !session.welcomed() => {
                    send(
                        &mut stream,
                        &ServerMsg::Refused {
                            reason: "no hello within 5 s".into(),
                        },
                    )
                    .await?;
                    return Ok(());
                }
                Err(_) => continue,
            };
            let mut frames: Vec<Vec<u8>> = Vec::new();
            if let Err(e) = framer.push(&buf[..n], |f| frames.push(f.to_vec())) {
                send(
                    &mut stream,
                    &ServerMsg::Error {
                        reason: e.to_string(),
                    },
                )
                .await?;
                return Ok(());
            }
            for f in frames {
                match session.on_frame(&f, &shared, &driver, &config) {
                    Outcome::Reply(m) => send(&mut stream, &m).await?,
                    Outcome::Close(m) => {
                        if let Some(m) = m {
                            send(&mut stream, &m).await?;
                        }
                        return Ok(());
                    }
                }
            }
        }
    }
    .await;
    session.end(&shared, &driver);
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    const CONFIG: ServerConfig = ServerConfig {
        rate_hz: 100.0,
        stale_ms: 100.0,
        fx_max: 10.0,
        fy_max: 10.0,
    };

    fn addr(port: u16) -> SocketAddr {
        SocketAddr::from(([127, 0, 0, 1], port))
    }

    fn driving(o: &Outcome) -> bool {
        matches!(o, Outcome::Reply(ServerMsg::Feedback { driving: true, .. }))
    }

    /// The page's role: a watcher that becomes the driver with its first
    /// stick frame when nobody drives, and whose frames are not applied
    /// while someone else drives.
    #[test]
    fn drive_if_free_claims_on_its_first_stick_and_yields_to_a_driver() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let hello = |role: &str| format!(r#"{{"type":"hello","version":1,"role":"{role}"}}"#);
        let stick = |seq: u64| format!(r#"{{"type":"stick","seq":{seq},"fx":0,"fy":0}}"#);
        let mut page = Session::new(addr(1));
        assert!(matches!(
            page.on_frame(hello("drive-if-free").as_bytes(), &shared, &driver, &CONFIG),
            Outcome::Reply(ServerMsg::Welcome { .. })
        ));
        assert!(!page.driving() && driver.address().is_none());
        assert!(driving(&page.on_frame(
            stick(7).as_bytes(),
            &shared,
            &driver,
            &CONFIG
        )));
        assert_eq!(driver.address(), Some(addr(1)));
        assert_eq!(shared.input.read().unwrap().0[5], 8.0, "seq 7 in the slot");
        // A joystick asking to drive is refused; a second page only watches.
        let mut js = Session::new(addr(2));
        assert!(matches!(
            js.on_frame(hello("drive").as_bytes(), &shared, &driver, &CONFIG),
            Outcome::Close(Some(ServerMsg::Refused { .. }))
        ));
        let mut other = Session::new(addr(3));
        other.on_frame(hello("drive-if-free").as_bytes(), &shared, &driver, &CONFIG);
        assert!(!driving(&other.on_frame(
            stick(50).as_bytes(),
            &shared,
            &driver,
            &CONFIG
        )));
        assert_eq!(shared.input.read().unwrap().0[5], 8.0, "not applied");
        // The first page leaves: the slot is cleared, the other may drive.
        page.end(&shared, &driver);
        assert_eq!(shared.input.read().unwrap().0[0], 0.0);
        assert!(driving(&other.on_frame(
            stick(51).as_bytes(),
            &shared,
            &driver,
            &CONFIG
        )));
        // A pure watcher that sends a stick is closed with an error.
        let mut w = Session::new(addr(4));
        w.on_frame(hello("watch").as_bytes(), &shared, &driver, &CONFIG);
        assert!(matches!(
            w.on_frame(stick(1).as_bytes(), &shared, &driver, &CONFIG),
            Outcome::Close(Some(ServerMsg::Error { .. }))
        ));
    }
}
