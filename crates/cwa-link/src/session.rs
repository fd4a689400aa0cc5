//! One link client's session, whatever carries its frames (a TCP line, a
//! WebSocket message): the handshake with the run's token, the driver's
//! seat, every frame's checks, and the seat's release when the driver
//! falls silent. Pure but for the loop's slots it writes and reads, which
//! never wait.

use crate::protocol::{decode_client, ClientMsg, Role, ServerMsg, PROTOCOL_VERSION};
use cwa_net::Token;
use cwa_runtime::live::{clear_stick, monotonic_ns, write_stick_frame, LiveState, Shared};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// What the server tells clients, and its seat rule.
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
    /// A driver whose input has been stale this long loses the seat, s
    /// (`--seat-release-s`, in (0, 600]).
    pub seat_release_s: f64,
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

/// How a session's client proves it may connect.
#[derive(Debug, Clone)]
pub enum Auth {
    /// Its `hello` must carry this token (the TCP link).
    Token(Arc<Token>),
    /// The transport has checked the token already (the `/link`
    /// WebSocket, behind the HTTP server's check); a `hello` that carries
    /// one must still carry this one.
    Checked(Arc<Token>),
}

/// The refusal of a `hello` without the run's token.
pub const BAD_TOKEN: &str = "bad token";

/// One client's session (see the module's docs and `docs/PROTOCOL.md`).
#[derive(Debug)]
pub struct Session {
    addr: SocketAddr,
    auth: Auth,
    role: Option<Role>,
    driving: Option<u64>,
    last_stick_ns: u64,
}

impl Session {
    /// A session for the client at `addr`, before its hello.
    pub fn new(addr: SocketAddr, auth: Auth) -> Self {
        Self {
            addr,
            auth,
            role: None,
            driving: None,
            last_stick_ns: 0,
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

    fn claim(&mut self, driver: &Driver) -> Result<(), SocketAddr> {
        let id = driver.claim(self.addr)?;
        self.driving = Some(id);
        self.last_stick_ns = monotonic_ns();
        Ok(())
    }

    fn token_ok(&self, given: Option<&str>) -> bool {
        match (&self.auth, given) {
            (Auth::Token(t), Some(g)) | (Auth::Checked(t), Some(g)) => t.matches(g),
            (Auth::Checked(_), None) => true,
            (Auth::Token(_), None) => false,
        }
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
            (
                None,
                ClientMsg::Hello {
                    version,
                    role,
                    token,
                    ..
                },
            ) => {
                if version != PROTOCOL_VERSION {
                    let reason = format!(
                        "protocol version {version} is not supported; this server speaks \
                         {PROTOCOL_VERSION} (its hello carries the run's token: see docs/PROTOCOL.md)"
                    );
                    return Outcome::Close(Some(ServerMsg::Refused { reason }));
                }
                if !self.token_ok(token.as_deref()) {
                    return Outcome::Close(Some(ServerMsg::Refused {
                        reason: BAD_TOKEN.into(),
                    }));
                }
                if role == Role::Drive {
                    if let Err(other) = self.claim(driver) {
                        let reason = format!(
                            "another client drives ({other}); connect with role \"watch\" to watch"
                        );
                        return Outcome::Close(Some(ServerMsg::Refused { reason }));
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
                    seat_release_ms: config.seat_release_s * 1e3,
                })
            }
            (None, _) => error("the first message must be hello".into()),
            (Some(role), ClientMsg::Stick { seq, fx, fy }) => {
                if self.driving.is_none() {
                    match role {
                        Role::DriveIfFree => {
                            if self.claim(driver).is_err() {
                                // Someone else drives: not applied, and said so.
                                return Outcome::Reply(feedback(shared, seq, false));
                            }
                        }
                        Role::Drive => {
                            return error(
                                "this client no longer holds the driver's seat (released after \
                                 stale input); connect again to drive"
                                    .into(),
                            )
                        }
                        Role::Watch => return error("a watcher cannot drive".into()),
                    }
                }
                if let Some(id) = self.driving {
                    let now = monotonic_ns();
                    self.last_stick_ns = now;
                    write_stick_frame(
                        &shared.input,
                        cwa_control::StickInput::new(fx, fy),
                        now,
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

    /// Called on the transport's timer (every few hundred ms): a driver
    /// that has sent no stick for `seat_release_s` at `now_ns` loses the
    /// seat, and the chair stops. A `drive` client is then told so and
    /// closed; a `drive-if-free` one (the page) stays, watching, and takes
    /// the seat again with its next stick if it is free.
    pub fn tick(
        &mut self,
        now_ns: u64,
        shared: &Shared,
        driver: &Driver,
        config: &ServerConfig,
    ) -> Option<Outcome> {
        let id = self.driving?;
        let silent_s = now_ns.saturating_sub(self.last_stick_ns) as f64 / 1e9;
        if silent_s <= config.seat_release_s {
            return None;
        }
        self.driving = None;
        if driver.release(id) {
            clear_stick(&shared.input);
        }
        match self.role {
            Some(Role::DriveIfFree) => None,
            _ => Some(Outcome::Close(Some(ServerMsg::Error {
                reason: format!(
                    "no stick frame for {:.1} s: the driver's seat is released",
                    config.seat_release_s
                ),
            }))),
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

#[cfg(test)]
mod tests {
    use super::*;

    const CONFIG: ServerConfig = ServerConfig {
        rate_hz: 100.0,
        stale_ms: 100.0,
        fx_max: 10.0,
        fy_max: 10.0,
        seat_release_s: 3.0,
    };

    fn addr(port: u16) -> SocketAddr {
        SocketAddr::from(([127, 0, 0, 1], port))
    }

    fn driving(o: &Outcome) -> bool {
        matches!(o, Outcome::Reply(ServerMsg::Feedback { driving: true, .. }))
    }

    fn token() -> Arc<Token> {
        Arc::new(Token::parse(&"k".repeat(40), "test").unwrap())
    }

    fn hello(role: &str) -> String {
        format!(
            r#"{{"type":"hello","version":2,"role":"{role}","token":"{}"}}"#,
            "k".repeat(40)
        )
    }

    /// The page's role: a watcher that becomes the driver with its first
    /// stick frame when nobody drives, and whose frames are not applied
    /// while someone else drives.
    #[test]
    fn drive_if_free_claims_on_its_first_stick_and_yields_to_a_driver() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let stick = |seq: u64| format!(r#"{{"type":"stick","seq":{seq},"fx":0,"fy":0}}"#);
        let t = token();
        let mut page = Session::new(addr(1), Auth::Checked(t.clone()));
        // Over the WebSocket the hello may leave the token out.
        assert!(matches!(
            page.on_frame(
                br#"{"type":"hello","version":2,"role":"drive-if-free"}"#,
                &shared,
                &driver,
                &CONFIG
            ),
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
        let mut js = Session::new(addr(2), Auth::Token(t.clone()));
        assert!(matches!(
            js.on_frame(hello("drive").as_bytes(), &shared, &driver, &CONFIG),
            Outcome::Close(Some(ServerMsg::Refused { .. }))
        ));
        let mut other = Session::new(addr(3), Auth::Checked(t.clone()));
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
        let mut w = Session::new(addr(4), Auth::Token(t));
        w.on_frame(hello("watch").as_bytes(), &shared, &driver, &CONFIG);
        assert!(matches!(
            w.on_frame(stick(1).as_bytes(), &shared, &driver, &CONFIG),
            Outcome::Close(Some(ServerMsg::Error { .. }))
        ));
    }

    #[test]
    fn a_hello_without_the_token_or_of_version_1_is_refused() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let refused = |auth: Auth, line: &str| -> String {
            let mut s = Session::new(addr(9), auth);
            match s.on_frame(line.as_bytes(), &shared, &driver, &CONFIG) {
                Outcome::Close(Some(ServerMsg::Refused { reason })) => reason,
                o => panic!("{line}: {o:?}"),
            }
        };
        let t = token();
        let no_token = r#"{"type":"hello","version":2,"role":"drive"}"#;
        assert_eq!(refused(Auth::Token(t.clone()), no_token), BAD_TOKEN);
        let wrong = format!(
            r#"{{"type":"hello","version":2,"role":"drive","token":"{}"}}"#,
            "j".repeat(40)
        );
        assert_eq!(refused(Auth::Token(t.clone()), &wrong), BAD_TOKEN);
        assert_eq!(refused(Auth::Checked(t.clone()), &wrong), BAD_TOKEN);
        let v1 = r#"{"type":"hello","version":1,"role":"drive"}"#;
        let r = refused(Auth::Token(t), v1);
        assert!(r.contains("version 1") && r.contains("speaks 2"), "{r}");
        assert!(driver.address().is_none(), "nobody got the seat");
    }

    #[test]
    fn a_silent_driver_loses_the_seat() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let t = token();
        let mut js = Session::new(addr(5), Auth::Token(t.clone()));
        js.on_frame(hello("drive").as_bytes(), &shared, &driver, &CONFIG);
        let now = monotonic_ns();
        assert_eq!(
            js.tick(now + 2_900_000_000, &shared, &driver, &CONFIG),
            None
        );
        assert!(driver.address().is_some());
        let o = js.tick(now + 3_200_000_000, &shared, &driver, &CONFIG);
        assert!(
            matches!(&o, Some(Outcome::Close(Some(ServerMsg::Error { reason }))) if reason.contains("seat is released")),
            "{o:?}"
        );
        assert!(driver.address().is_none());
        // Another may now drive.
        let mut next = Session::new(addr(6), Auth::Token(t.clone()));
        assert!(matches!(
            next.on_frame(hello("drive").as_bytes(), &shared, &driver, &CONFIG),
            Outcome::Reply(ServerMsg::Welcome { .. })
        ));
        // The page keeps its connection, watching.
        next.end(&shared, &driver);
        let mut page = Session::new(addr(7), Auth::Checked(t));
        page.on_frame(hello("drive-if-free").as_bytes(), &shared, &driver, &CONFIG);
        page.on_frame(
            br#"{"type":"stick","seq":1,"fx":0,"fy":0}"#,
            &shared,
            &driver,
            &CONFIG,
        );
        assert!(page.driving());
        let later = monotonic_ns() + 4_000_000_000;
        assert_eq!(page.tick(later, &shared, &driver, &CONFIG), None);
        assert!(!page.driving() && driver.address().is_none());
    }
}
