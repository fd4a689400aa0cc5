//! One link client's session, whatever carries its frames (a TCP line, a
//! WebSocket message): the handshake with the run's token, the driver's
//! seat, every frame's checks, and the seat's release when the driver
//! falls silent. Pure but for the loop's slots it writes and reads, which
//! never wait.

use crate::protocol::{decode_client, ClientMsg, Role, ServerMsg, PROTOCOL_VERSION};
use cwa_control::StickInput;
use cwa_net::{Side, Token};
use cwa_runtime::live::{monotonic_ns, Shared};
use cwa_runtime::supervisor::{is_neutral, StickFrame};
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

/// The driver's seat: who holds it, and the neutral frames it has sent.
#[derive(Debug, Clone, Copy)]
struct Seat {
    id: u64,
    addr: SocketAddr,
    neutrals: u64,
}

/// Who drives now (the session number and the address), and the only way
/// into the loop's input slot: every write and every clear happens under
/// the seat's lock, for the session that holds it, so that the slot has
/// one writer at a time whichever thread a client's session runs on (the
/// link's, the web side's, ROS 2's).
#[derive(Debug, Default)]
pub struct Driver {
    current: Mutex<Option<Seat>>,
    sessions: AtomicU64,
}

impl Driver {
    /// The driving client's address, if any.
    pub fn address(&self) -> Option<SocketAddr> {
        self.current.lock().ok().and_then(|g| g.map(|s| s.addr))
    }

    /// Claims driving for `addr`: its session number, or who drives.
    pub fn claim(&self, addr: SocketAddr) -> Result<u64, SocketAddr> {
        let mut g = self.current.lock().map_err(|_| addr)?;
        if let Some(other) = *g {
            return Err(other.addr);
        }
        let id = self.sessions.fetch_add(1, Ordering::Relaxed) + 1;
        *g = Some(Seat {
            id,
            addr,
            neutrals: 0,
        });
        Ok(id)
    }

    /// Writes `stick` (arrived now, link frame `seq`) into the loop's input
    /// slot for session `id`, if it holds the seat; a neutral stick is
    /// counted. Whether it was written.
    pub fn write(&self, id: u64, shared: &Shared, stick: StickInput, seq: Option<u64>) -> bool {
        let Ok(mut g) = self.current.lock() else {
            return false;
        };
        let Some(seat) = g.as_mut().filter(|s| s.id == id) else {
            return false;
        };
        if is_neutral(stick) {
            seat.neutrals += 1;
        }
        shared.input.write(Some(StickFrame {
            stick,
            received_ns: monotonic_ns(),
            session: id,
            neutrals: seat.neutrals,
            seq,
        }))
    }

    /// Releases session `id`'s claim and clears the input slot (the chair
    /// stops); whether it held it.
    pub fn release(&self, id: u64, shared: &Shared) -> bool {
        if let Ok(mut g) = self.current.lock() {
            if g.is_some_and(|s| s.id == id) {
                *g = None;
                shared.input.write(None);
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
    let st = shared.latest();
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
    /// By the challenge (the TCP link): the server proves it knows this
    /// token over the client's nonce, then the client over the server's
    /// (`docs/PROTOCOL.md`).
    Token(Arc<Token>),
    /// The transport has checked the token already (the `/link`
    /// WebSocket, behind the HTTP server's check): the `hello` is welcomed
    /// at once.
    Checked,
}

/// From the connection to a welcomed `hello`, at most (TLS handshake
/// included), on every transport.
pub const HELLO_WITHIN: std::time::Duration = std::time::Duration::from_secs(2);

/// The refusal of a `hello` without the run's token.
pub const BAD_TOKEN: &str = "bad token";

/// One client's session (see the module's docs and `docs/PROTOCOL.md`).
#[derive(Debug)]
pub struct Session {
    addr: SocketAddr,
    auth: Auth,
    role: Option<Role>,
    /// A challenge sent, awaiting the client's `auth`: (the role asked
    /// for, the client's nonce, the server's).
    challenge: Option<(Role, String, String)>,
    driving: Option<u64>,
    /// When the last stick frame came, ns.
    last_frame_ns: u64,
    /// When the driver's input was last fresh (a frame within `stale_ms`
    /// of the one before, or the claim), ns.
    last_fresh_ns: u64,
}

impl Session {
    /// A session for the client at `addr`, before its hello.
    pub fn new(addr: SocketAddr, auth: Auth) -> Self {
        Self {
            addr,
            auth,
            role: None,
            challenge: None,
            driving: None,
            last_frame_ns: 0,
            last_fresh_ns: 0,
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
        let now = monotonic_ns();
        self.last_frame_ns = now;
        self.last_fresh_ns = now;
        Ok(())
    }

    /// Welcomes the client as `role` (claiming the seat for a driver).
    fn welcome(&mut self, role: Role, driver: &Driver, config: &ServerConfig) -> Outcome {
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

    /// The answer to a `hello`: the challenge over TCP, the welcome over a
    /// transport that has checked the token.
    fn hello(
        &mut self,
        version: u32,
        role: Role,
        nonce: Option<String>,
        driver: &Driver,
        config: &ServerConfig,
    ) -> Outcome {
        let refuse = |reason: String| Outcome::Close(Some(ServerMsg::Refused { reason }));
        if version != PROTOCOL_VERSION {
            return refuse(format!(
                "protocol version {version} is not supported; this server speaks \
                 {PROTOCOL_VERSION} (its handshake proves the run's token: see docs/PROTOCOL.md)"
            ));
        }
        let token = match &self.auth {
            Auth::Checked => return self.welcome(role, driver, config),
            Auth::Token(t) => t.clone(),
        };
        let Some(client_nonce) = nonce else {
            return refuse(format!(
                "{BAD_TOKEN}: the hello carries no nonce (protocol version 2 proves the run's \
                 token; see docs/PROTOCOL.md)"
            ));
        };
        let Ok(server_nonce) = cwa_net::nonce() else {
            return refuse("the server could not make a nonce".into());
        };
        let proof = token.proof(Side::Server, &client_nonce, &server_nonce);
        self.challenge = Some((role, client_nonce, server_nonce.clone()));
        Outcome::Reply(ServerMsg::Challenge {
            nonce: server_nonce,
            proof,
        })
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
                    nonce,
                    ..
                },
            ) if self.challenge.is_none() => self.hello(version, role, nonce, driver, config),
            (None, ClientMsg::Auth { proof }) => {
                let (Some((role, client_nonce, server_nonce)), Auth::Token(token)) =
                    (self.challenge.take(), &self.auth)
                else {
                    return error("auth answers a challenge: say hello first".into());
                };
                if !token.check_proof(Side::Client, &server_nonce, &client_nonce, &proof) {
                    return Outcome::Close(Some(ServerMsg::Refused {
                        reason: BAD_TOKEN.into(),
                    }));
                }
                self.welcome(role, driver, config)
            }
            (None, _) if self.challenge.is_some() => {
                error("the answer to the challenge must be auth".into())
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
                let Some(id) = self.driving else {
                    return Outcome::Reply(feedback(shared, seq, false));
                };
                if !driver.write(id, shared, StickInput::new(fx, fy), Some(seq)) {
                    self.driving = None;
                    return Outcome::Reply(feedback(shared, seq, false));
                }
                let now = monotonic_ns();
                if now.saturating_sub(self.last_frame_ns) as f64 <= config.stale_ms * 1e6 {
                    self.last_fresh_ns = now;
                }
                self.last_frame_ns = now;
                Outcome::Reply(feedback(shared, seq, true))
            }
            (Some(_), ClientMsg::Release { seq }) => {
                if let Some(id) = self.driving.take() {
                    driver.release(id, shared);
                }
                Outcome::Reply(feedback(shared, seq, false))
            }
            (Some(_), ClientMsg::Ping { seq }) => {
                Outcome::Reply(feedback(shared, seq, self.driving.is_some()))
            }
            (Some(_), ClientMsg::Bye) => Outcome::Close(None),
            (Some(_), ClientMsg::Hello { .. }) => error("hello twice".into()),
            (Some(_), ClientMsg::Auth { .. }) => error("auth after the welcome".into()),
        }
    }

    /// Called on the transport's timer (every few hundred ms): a driver
    /// whose input has been stale for `seat_release_s` at `now_ns` (no two
    /// frames within `stale_ms` of each other since then) loses the seat,
    /// and the chair stops. A `drive` client is then told so and closed; a
    /// `drive-if-free` one (the page) stays, watching, and takes the seat
    /// again with its next stick if it is free.
    pub fn tick(
        &mut self,
        now_ns: u64,
        shared: &Shared,
        driver: &Driver,
        config: &ServerConfig,
    ) -> Option<Outcome> {
        let id = self.driving?;
        let stale_s = now_ns.saturating_sub(self.last_fresh_ns) as f64 / 1e9;
        if stale_s <= config.seat_release_s {
            return None;
        }
        self.driving = None;
        driver.release(id, shared);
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
            driver.release(id, shared);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::handshake::{Answer, ClientHandshake};
    use crate::protocol::encode;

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

    /// The whole handshake of a client of `role` with the test token:
    /// the outcome of its last step (the welcome, or the refusal).
    fn shake(s: &mut Session, role: &str, shared: &Shared, driver: &Driver) -> Outcome {
        let role: Role = serde_json::from_str(&format!("\"{role}\"")).unwrap();
        let (hs, hello) = ClientHandshake::start(role, None).unwrap();
        let o = s.on_frame(
            encode(&hello).trim_end().as_bytes(),
            shared,
            driver,
            &CONFIG,
        );
        match &o {
            Outcome::Reply(m @ ServerMsg::Challenge { .. }) => {
                match hs.answer(&token(), m).unwrap() {
                    Answer::Auth(a) => {
                        s.on_frame(encode(&a).trim_end().as_bytes(), shared, driver, &CONFIG)
                    }
                    other => panic!("{other:?}"),
                }
            }
            _ => o,
        }
    }

    /// The page's role: a watcher that becomes the driver with its first
    /// stick frame when nobody drives, and whose frames are not applied
    /// while someone else drives.
    #[test]
    fn drive_if_free_claims_on_its_first_stick_and_yields_to_a_driver() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let stick = |seq: u64| format!(r#"{{"type":"stick","seq":{seq},"fx":0,"fy":0}}"#);
        let t = token();
        let mut page = Session::new(addr(1), Auth::Checked);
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
        let f = shared.input.read().unwrap().0.unwrap();
        assert_eq!(
            (f.seq, f.neutrals),
            (Some(7), 1),
            "seq 7 in the slot, one neutral frame"
        );
        // A joystick asking to drive is refused; a second page only watches.
        let mut js = Session::new(addr(2), Auth::Token(t.clone()));
        assert!(matches!(
            shake(&mut js, "drive", &shared, &driver),
            Outcome::Close(Some(ServerMsg::Refused { .. }))
        ));
        let mut other = Session::new(addr(3), Auth::Checked);
        shake(&mut other, "drive-if-free", &shared, &driver);
        assert!(!driving(&other.on_frame(
            stick(50).as_bytes(),
            &shared,
            &driver,
            &CONFIG
        )));
        assert_eq!(
            shared.input.read().unwrap().0.unwrap().seq,
            Some(7),
            "not applied"
        );
        // The first page leaves: the slot is cleared, the other may drive.
        page.end(&shared, &driver);
        assert_eq!(shared.input.read().unwrap().0, None);
        assert!(driving(&other.on_frame(
            stick(51).as_bytes(),
            &shared,
            &driver,
            &CONFIG
        )));
        // A pure watcher that sends a stick is closed with an error.
        let mut w = Session::new(addr(4), Auth::Token(t));
        shake(&mut w, "watch", &shared, &driver);
        assert!(matches!(
            w.on_frame(stick(1).as_bytes(), &shared, &driver, &CONFIG),
            Outcome::Close(Some(ServerMsg::Error { .. }))
        ));
    }

    #[test]
    fn a_client_without_the_token_is_refused_and_a_squatter_learns_nothing() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let refused = |line: &str, s: &mut Session| -> String {
            match s.on_frame(line.as_bytes(), &shared, &driver, &CONFIG) {
                Outcome::Close(Some(ServerMsg::Refused { reason })) => reason,
                o => panic!("{line}: {o:?}"),
            }
        };
        let t = token();
        // No nonce: refused.
        let mut s = Session::new(addr(9), Auth::Token(t.clone()));
        let r = refused(r#"{"type":"hello","version":2,"role":"drive"}"#, &mut s);
        assert!(r.starts_with(BAD_TOKEN) && r.contains("nonce"), "{r}");
        // Version 1: refused, saying so.
        let mut s = Session::new(addr(9), Auth::Token(t.clone()));
        let r = refused(r#"{"type":"hello","version":1,"role":"drive"}"#, &mut s);
        assert!(r.contains("version 1") && r.contains("speaks 2"), "{r}");
        // A client with another token: the server's proof does not check
        // out on its side, so it sends no auth; a forged auth is refused.
        let other = Arc::new(Token::parse(&"j".repeat(40), "test").unwrap());
        let mut s = Session::new(addr(9), Auth::Token(t.clone()));
        let (hs, hello) = ClientHandshake::start(Role::Drive, None).unwrap();
        let Outcome::Reply(challenge) = s.on_frame(
            encode(&hello).trim_end().as_bytes(),
            &shared,
            &driver,
            &CONFIG,
        ) else {
            panic!("no challenge")
        };
        assert!(
            hs.answer(&other, &challenge).is_err(),
            "a squatter's challenge is not answered"
        );
        let forged = format!(r#"{{"type":"auth","proof":"{}"}}"#, "0".repeat(64));
        assert_eq!(refused(&forged, &mut s), BAD_TOKEN);
        // A server without the token (a squatter) cannot make the proof.
        let (hs, _) = ClientHandshake::start(Role::Drive, None).unwrap();
        let fake = ServerMsg::Challenge {
            nonce: cwa_net::nonce().unwrap(),
            proof: other.proof(Side::Server, "x", "y"),
        };
        assert!(hs.answer(&t, &fake).is_err());
        // Auth before hello, a stick before the welcome: errors.
        let mut s = Session::new(addr(9), Auth::Token(t));
        let o = s.on_frame(forged.as_bytes(), &shared, &driver, &CONFIG);
        assert!(
            matches!(o, Outcome::Close(Some(ServerMsg::Error { .. }))),
            "{o:?}"
        );
        assert!(driver.address().is_none(), "nobody got the seat");
    }

    #[test]
    fn a_trickle_of_frames_does_not_keep_the_seat() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let mut js = Session::new(addr(8), Auth::Token(token()));
        shake(&mut js, "drive", &shared, &driver);
        let stick = |js: &mut Session| {
            js.on_frame(
                br#"{"type":"stick","seq":1,"fx":0,"fy":0}"#,
                &shared,
                &driver,
                &CONFIG,
            )
        };
        // Frames 20 ms apart: fresh input.
        stick(&mut js);
        let fresh = js.last_fresh_ns;
        assert!(fresh > 0);
        // The last frame came 2.9 s ago (a trickle): this one is fresh to
        // the loop for a moment, but the input was stale all along.
        let gap = 2_900_000_000;
        js.last_frame_ns -= gap;
        js.last_fresh_ns -= gap;
        let before = js.last_fresh_ns;
        stick(&mut js);
        assert_eq!(
            js.last_fresh_ns, before,
            "a lone frame after a gap is not fresh input"
        );
        let now = monotonic_ns();
        let o = js.tick(now + 200_000_000, &shared, &driver, &CONFIG);
        assert!(
            matches!(o, Some(Outcome::Close(Some(ServerMsg::Error { .. })))),
            "{o:?}"
        );
        assert!(driver.address().is_none());
    }

    #[test]
    fn a_released_seat_is_given_back_and_the_slot_cleared() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let mut page = Session::new(addr(9), Auth::Checked);
        shake(&mut page, "drive-if-free", &shared, &driver);
        page.on_frame(
            br#"{"type":"stick","seq":1,"fx":0,"fy":0}"#,
            &shared,
            &driver,
            &CONFIG,
        );
        assert!(page.driving());
        let o = page.on_frame(br#"{"type":"release","seq":2}"#, &shared, &driver, &CONFIG);
        assert!(
            matches!(
                o,
                Outcome::Reply(ServerMsg::Feedback { driving: false, .. })
            ),
            "{o:?}"
        );
        assert!(driver.address().is_none());
        assert_eq!(shared.input.read().unwrap().0, None, "the slot is cleared");
        // A stale session's write is refused: one writer at a time.
        let id = driver.claim(addr(10)).unwrap();
        assert!(!driver.write(id + 1, &shared, StickInput::new(5.0, 0.0), None));
        assert!(driver.write(id, &shared, StickInput::new(5.0, 0.0), None));
    }

    #[test]
    fn a_silent_driver_loses_the_seat() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let t = token();
        let mut js = Session::new(addr(5), Auth::Token(t.clone()));
        shake(&mut js, "drive", &shared, &driver);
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
            shake(&mut next, "drive", &shared, &driver),
            Outcome::Reply(ServerMsg::Welcome { .. })
        ));
        // The page keeps its connection, watching.
        next.end(&shared, &driver);
        let mut page = Session::new(addr(7), Auth::Checked);
        shake(&mut page, "drive-if-free", &shared, &driver);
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
