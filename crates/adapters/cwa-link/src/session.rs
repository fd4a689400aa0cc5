//! One link client's session, whatever carries its frames (a TCP line, a
//! WebSocket message): the handshake with the run's token, the session's
//! seal on every later frame, the driver's seat, every frame's checks,
//! and the seat's release when the driver's input is no longer fresh.
//! Pure but for the loop's slots it writes and reads, which never wait.

use crate::duty::Duty;
use crate::protocol::{decode_client, encode_json, ClientMsg, Role, ServerMsg, PROTOCOL_VERSION};
use crate::seal::Channel;
use cwa_control::StickInput;
use cwa_net::{Side, Token};
use cwa_runtime::live::{monotonic_ns, Driver, Shared};
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;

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
    /// A driver whose input has not been fresh (a duty of fresh frames,
    /// [`crate::duty`]) for this long loses the seat, s
    /// (`--seat-release-s`, in (0, 600]).
    pub seat_release_s: f64,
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
    /// Send this reply (through [`Session::wire`]) and go on.
    Reply(ServerMsg),
    /// Send this (if any, through [`Session::wire`]), then close.
    Close(Option<ServerMsg>),
}

/// From the connection to a welcomed `hello`, at most (TLS handshake
/// included), on every transport.
pub const HELLO_WITHIN: std::time::Duration = std::time::Duration::from_secs(2);

/// The refusal of a `hello` without the run's token.
pub const BAD_TOKEN: &str = "bad token";

/// A challenge sent, awaiting the client's `auth`.
#[derive(Debug)]
struct Challenge {
    role: Role,
    client_nonce: String,
    server_nonce: String,
}

/// One client's session (see the module's docs and `docs/PROTOCOL.md`).
#[derive(Debug)]
pub struct Session {
    addr: SocketAddr,
    token: Arc<Token>,
    role: Option<Role>,
    challenge: Option<Challenge>,
    /// The session's seal, from the welcome on (both ways).
    channel: Option<Channel>,
    driving: Option<u64>,
    /// The driver's stick frames of the last second, for the duty.
    duty: Duty,
    /// When the driver's input was last fresh (by the duty), or the
    /// claim, ns.
    last_fresh_ns: u64,
}

impl Session {
    /// A session for the client at `addr`, before its hello; it must prove
    /// that it knows `token` (over TCP and over the `/link` WebSocket alike).
    pub fn new(addr: SocketAddr, token: Arc<Token>) -> Self {
        Self {
            addr,
            token,
            role: None,
            challenge: None,
            channel: None,
            driving: None,
            duty: Duty::default(),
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

    /// The reply `msg` as it goes on the wire (without a newline): sealed
    /// once the session has its key (the welcome and everything after it),
    /// plain before (the challenge, a refusal).
    pub fn wire(&mut self, msg: &ServerMsg) -> String {
        let json = encode_json(msg);
        match &mut self.channel {
            Some(c) => c.sealer.seal(&json),
            None => json,
        }
    }

    fn claim(&mut self, driver: &Driver, now_ns: u64) -> Result<(), SocketAddr> {
        let id = driver.claim(self.addr)?;
        self.driving = Some(id);
        self.duty = Duty::default();
        self.last_fresh_ns = now_ns;
        Ok(())
    }

    /// Welcomes the client as `role` (claiming the seat for a driver).
    fn welcome(&mut self, role: Role, driver: &Driver, config: &ServerConfig) -> Outcome {
        if role == Role::Drive {
            if let Err(other) = self.claim(driver, monotonic_ns()) {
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

    /// The answer to a `hello`: the challenge.
    fn hello(&mut self, version: u32, role: Role, nonce: Option<String>) -> Outcome {
        let refuse = |reason: String| Outcome::Close(Some(ServerMsg::Refused { reason }));
        if version != PROTOCOL_VERSION {
            return refuse(format!(
                "protocol version {version} is not supported; this server speaks \
                 {PROTOCOL_VERSION}, which proves the run's token and seals every later frame \
                 to the session (see docs/PROTOCOL.md): update the joystick's cwa"
            ));
        }
        let Some(client_nonce) = nonce else {
            return refuse(format!(
                "{BAD_TOKEN}: the hello carries no nonce (protocol version {PROTOCOL_VERSION} \
                 proves the run's token; see docs/PROTOCOL.md)"
            ));
        };
        let Ok(server_nonce) = cwa_net::nonce() else {
            return refuse("the server could not make a nonce".into());
        };
        let proof = self.token.proof(Side::Server, &client_nonce, &server_nonce);
        self.challenge = Some(Challenge {
            role,
            client_nonce,
            server_nonce: server_nonce.clone(),
        });
        Outcome::Reply(ServerMsg::Challenge {
            nonce: server_nonce,
            proof,
        })
    }

    /// The answer to `auth`: the welcome (sealed, the session's key made)
    /// when its proof checks out.
    fn auth(&mut self, proof: &str, driver: &Driver, config: &ServerConfig) -> Outcome {
        let Some(c) = self.challenge.take() else {
            return Outcome::Close(Some(ServerMsg::Error {
                reason: "auth answers a challenge: say hello first".into(),
            }));
        };
        let t = self.token.clone();
        if !t.check_proof(Side::Client, &c.server_nonce, &c.client_nonce, proof) {
            return Outcome::Close(Some(ServerMsg::Refused {
                reason: BAD_TOKEN.into(),
            }));
        }
        let outcome = self.welcome(c.role, driver, config);
        if matches!(outcome, Outcome::Reply(_)) {
            self.channel = Some(Channel::server(&t, &c.client_nonce, &c.server_nonce));
        }
        outcome
    }

    /// Handles one frame (its bytes, without the newline), arrived now.
    pub fn on_frame(
        &mut self,
        frame: &[u8],
        shared: &Shared,
        driver: &Driver,
        config: &ServerConfig,
    ) -> Outcome {
        self.on_frame_at(monotonic_ns(), frame, shared, driver, config)
    }

    /// [`Session::on_frame`] for a frame that arrived at `now_ns` (the
    /// loop's monotonic clock).
    pub fn on_frame_at(
        &mut self,
        now_ns: u64,
        frame: &[u8],
        shared: &Shared,
        driver: &Driver,
        config: &ServerConfig,
    ) -> Outcome {
        let error = |reason: String| Outcome::Close(Some(ServerMsg::Error { reason }));
        let frame = match &mut self.channel {
            Some(c) => match c.opener.open(frame) {
                Ok(json) => json,
                Err(e) => return error(e.to_string()),
            },
            None => frame,
        };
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
            ) if self.challenge.is_none() => self.hello(version, role, nonce),
            (None, ClientMsg::Auth { proof }) => self.auth(&proof, driver, config),
            (None, _) if self.challenge.is_some() => {
                error("the answer to the challenge must be auth".into())
            }
            (None, _) => error("the first message must be hello".into()),
            (Some(role), ClientMsg::Stick { seq, fx, fy }) => {
                let stick = StickInput::new(fx, fy);
                self.stick(now_ns, role, (seq, stick), shared, driver, config)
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

    /// A stick frame of a welcomed client of `role`: applied if it holds
    /// (or, as `drive-if-free`, may take) the seat; the duty counted.
    fn stick(
        &mut self,
        now_ns: u64,
        role: Role,
        (seq, stick): (u64, StickInput),
        shared: &Shared,
        driver: &Driver,
        config: &ServerConfig,
    ) -> Outcome {
        if self.driving.is_none() {
            match role {
                Role::DriveIfFree => {
                    if self.claim(driver, now_ns).is_err() {
                        // Someone else drives: not applied, and said so.
                        return Outcome::Reply(feedback(shared, seq, false));
                    }
                }
                Role::Drive => {
                    return Outcome::Close(Some(ServerMsg::Error {
                        reason: "this client no longer holds the driver's seat (released after \
                                 its input was not fresh); connect again to drive"
                            .into(),
                    }))
                }
                Role::Watch => {
                    return Outcome::Close(Some(ServerMsg::Error {
                        reason: "a watcher cannot drive".into(),
                    }))
                }
            }
        }
        let Some(id) = self.driving else {
            return Outcome::Reply(feedback(shared, seq, false));
        };
        if !driver.write(id, shared, stick, Some(seq)) {
            self.driving = None;
            return Outcome::Reply(feedback(shared, seq, false));
        }
        self.duty.frame(now_ns, (config.stale_ms * 1e6) as u64);
        if self.duty.fresh(now_ns) {
            self.last_fresh_ns = now_ns;
        }
        Outcome::Reply(feedback(shared, seq, true))
    }

    /// Called on the transport's timer (every few hundred ms): a driver
    /// whose input has not been fresh for `seat_release_s` at `now_ns`
    /// (less than [`crate::duty::FRESH_DUTY`] of a second covered by
    /// frames within `stale_ms`, all that time) loses the seat, and the
    /// chair stops. A `drive` client is then told so and closed; a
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
        if self.duty.fresh(now_ns) {
            self.last_fresh_ns = self.last_fresh_ns.max(now_ns);
        }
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
                    "the stick's frames have not come steadily for {:.1} s: the driver's seat \
                     is released",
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
    use crate::handshake::{open_welcome, Answer, ClientHandshake};
    use crate::protocol::encode;

    const CONFIG: ServerConfig = ServerConfig {
        rate_hz: 100.0,
        stale_ms: 100.0,
        fx_max: 10.0,
        fy_max: 10.0,
        seat_release_s: 3.0,
    };

    const MS: u64 = 1_000_000;

    fn addr(port: u16) -> SocketAddr {
        SocketAddr::from(([127, 0, 0, 1], port))
    }

    fn driving(o: &Outcome) -> bool {
        matches!(o, Outcome::Reply(ServerMsg::Feedback { driving: true, .. }))
    }

    fn closed_with_error(o: &Outcome) -> bool {
        matches!(o, Outcome::Close(Some(ServerMsg::Error { .. })))
    }

    fn token() -> Arc<Token> {
        Arc::new(Token::parse(&"k".repeat(40), "test").unwrap())
    }

    fn role(name: &str) -> Role {
        serde_json::from_str(&format!("\"{name}\"")).unwrap()
    }

    /// A client's end: its channel after the welcome.
    struct Client {
        channel: Option<Channel>,
    }

    impl Client {
        /// Sends `json` sealed to `s`.
        fn send(
            &mut self,
            s: &mut Session,
            json: &str,
            shared: &Shared,
            driver: &Driver,
        ) -> Outcome {
            let ch = self.channel.as_mut().expect("welcomed");
            s.on_frame(ch.sealer.seal(json).as_bytes(), shared, driver, &CONFIG)
        }
    }

    /// The whole handshake of a client of `role` with the test token: the
    /// outcome of its last step (the welcome, or the refusal), and the
    /// client's channel once welcomed (the welcome opened through it, as a
    /// client reads it off the wire).
    fn shake(s: &mut Session, name: &str, shared: &Shared, driver: &Driver) -> (Outcome, Client) {
        let (hs, hello) = ClientHandshake::start(role(name), None).unwrap();
        let o = s.on_frame(
            encode(&hello).trim_end().as_bytes(),
            shared,
            driver,
            &CONFIG,
        );
        let Outcome::Reply(m @ ServerMsg::Challenge { .. }) = &o else {
            return (o, Client { channel: None });
        };
        let Answer::Auth(a, mut channel) = hs.answer(&token(), m).unwrap() else {
            panic!("no auth")
        };
        let o = s.on_frame(encode(&a).trim_end().as_bytes(), shared, driver, &CONFIG);
        let (Outcome::Reply(w) | Outcome::Close(Some(w))) = &o else {
            panic!("{o:?}")
        };
        let on_wire = s.wire(w);
        let opened = open_welcome(on_wire.as_bytes(), &mut channel, role(name)).unwrap();
        assert_eq!(&opened, w, "the reply opens as it was sent");
        let welcomed = matches!(opened, ServerMsg::Welcome { .. });
        assert_eq!(
            welcomed,
            !on_wire.starts_with('{'),
            "a welcome is sealed, a refusal not"
        );
        let channel = welcomed.then_some(*channel);
        (o, Client { channel })
    }

    fn stick(seq: u64, fx: f64) -> String {
        format!(r#"{{"type":"stick","seq":{seq},"fx":{fx},"fy":0}}"#)
    }

    /// The page's role: a watcher that becomes the driver with its first
    /// stick frame when nobody drives, and whose frames are not applied
    /// while someone else drives.
    #[test]
    fn drive_if_free_claims_on_its_first_stick_and_yields_to_a_driver() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let mut page = Session::new(addr(1), token());
        let (o, mut pc) = shake(&mut page, "drive-if-free", &shared, &driver);
        assert!(matches!(o, Outcome::Reply(ServerMsg::Welcome { .. })));
        assert!(!page.driving() && driver.address().is_none());
        assert!(driving(&pc.send(
            &mut page,
            &stick(7, 0.0),
            &shared,
            &driver
        )));
        assert_eq!(driver.address(), Some(addr(1)));
        let f = shared.input.read().unwrap().0.unwrap();
        assert_eq!(
            (f.seq, f.neutrals),
            (Some(7), 1),
            "seq 7 in the slot, one neutral frame"
        );
        // A joystick asking to drive is refused; a second page only watches.
        let mut js = Session::new(addr(2), token());
        assert!(matches!(
            shake(&mut js, "drive", &shared, &driver).0,
            Outcome::Close(Some(ServerMsg::Refused { .. }))
        ));
        let mut other = Session::new(addr(3), token());
        let (_, mut oc) = shake(&mut other, "drive-if-free", &shared, &driver);
        assert!(!driving(&oc.send(
            &mut other,
            &stick(50, 0.0),
            &shared,
            &driver
        )));
        assert_eq!(
            shared.input.read().unwrap().0.unwrap().seq,
            Some(7),
            "not applied"
        );
        // The first page leaves: the slot is cleared, the other may drive.
        page.end(&shared, &driver);
        assert_eq!(shared.input.read().unwrap().0, None);
        assert!(driving(&oc.send(
            &mut other,
            &stick(51, 0.0),
            &shared,
            &driver
        )));
        // A pure watcher that sends a stick is closed with an error.
        let mut w = Session::new(addr(4), token());
        let (_, mut wc) = shake(&mut w, "watch", &shared, &driver);
        assert!(closed_with_error(&wc.send(
            &mut w,
            &stick(1, 0.0),
            &shared,
            &driver
        )));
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
        let mut s = Session::new(addr(9), t.clone());
        let r = refused(r#"{"type":"hello","version":3,"role":"drive"}"#, &mut s);
        assert!(r.starts_with(BAD_TOKEN) && r.contains("nonce"), "{r}");
        // Versions 1 and 2: refused, saying why.
        for v in [1, 2] {
            let mut s = Session::new(addr(9), t.clone());
            let hello = format!(
                r#"{{"type":"hello","version":{v},"role":"drive","nonce":"{}"}}"#,
                "ab".repeat(16)
            );
            let r = refused(&hello, &mut s);
            assert!(
                r.contains(&format!("version {v} is not supported")) && r.contains("speaks 3"),
                "{r}"
            );
            assert!(r.contains("seals every later frame"), "{r}");
        }
        // A client with another token: the server's proof does not check
        // out on its side, so it sends no auth; a forged auth is refused.
        let other = Arc::new(Token::parse(&"j".repeat(40), "test").unwrap());
        let mut s = Session::new(addr(9), t.clone());
        let (hs, hello) = ClientHandshake::start(Role::Drive, None).unwrap();
        let Outcome::Reply(challenge) = s.on_frame(
            encode(&hello).trim_end().as_bytes(),
            &shared,
            &driver,
            &CONFIG,
        ) else {
            panic!("no challenge")
        };
        let e = hs.answer(&other, &challenge).unwrap_err();
        assert!(
            e.contains("token"),
            "a squatter's challenge is not answered: {e}"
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
        let mut s = Session::new(addr(9), t);
        let o = s.on_frame(forged.as_bytes(), &shared, &driver, &CONFIG);
        assert!(closed_with_error(&o), "{o:?}");
        assert!(driver.address().is_none(), "nobody got the seat");
    }

    /// What a relay between the two ends could do after the handshake:
    /// rewrite a frame, send one of its own (unsealed, or sealed with a
    /// key of its own), play one again, reflect the server's. Each is an
    /// error and a close, and moves nothing.
    #[test]
    fn frames_after_the_welcome_are_bound_to_the_session() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let t = token();
        let fresh = |role_name: &str| {
            let mut s = Session::new(addr(20), t.clone());
            let (_, c) = shake(&mut s, role_name, &shared, &driver);
            (s, c)
        };
        let slot = || shared.input.read().unwrap().0.map(|f| (f.seq, f.stick.fx));
        // The genuine frame drives.
        let (mut s, mut c) = fresh("drive");
        let ch = c.channel.as_mut().unwrap();
        let good = ch.sealer.seal(&stick(1, 0.0));
        assert!(driving(&s.on_frame(
            good.as_bytes(),
            &shared,
            &driver,
            &CONFIG
        )));
        assert_eq!(slot(), Some((Some(1), 0.0)));
        // Played again: refused, and nothing new in the slot.
        let o = s.on_frame(good.as_bytes(), &shared, &driver, &CONFIG);
        assert!(closed_with_error(&o), "{o:?}");
        let Outcome::Close(Some(m)) = &o else {
            unreachable!()
        };
        let back = s.wire(m);
        let err = ch
            .opener
            .open(back.as_bytes())
            .expect("the error is sealed too");
        assert!(
            String::from_utf8_lossy(err).contains("out of order"),
            "{back}"
        );
        s.end(&shared, &driver);
        // Rewritten on its way (fx 0 → 6): refused.
        let (mut s, mut c) = fresh("drive");
        let sealed = c.channel.as_mut().unwrap().sealer.seal(&stick(2, 0.0));
        let rewritten = sealed.replace("\"fx\":0", "\"fx\":6");
        assert_ne!(rewritten, sealed);
        let o = s.on_frame(rewritten.as_bytes(), &shared, &driver, &CONFIG);
        assert!(closed_with_error(&o), "{o:?}");
        assert!(driver.address().is_none() || slot().is_none_or(|(_, fx)| fx == 0.0));
        s.end(&shared, &driver);
        assert_eq!(slot(), None, "the chair stops");
        // Unsealed, and sealed with another session's key: refused.
        for make in [
            Box::new(|_: &mut Client| stick(3, 6.0)) as Box<dyn Fn(&mut Client) -> String>,
            Box::new(|_: &mut Client| {
                let mut other = Channel::client(&t, "c", "s");
                other.sealer.seal(&stick(3, 6.0))
            }),
        ] {
            let (mut s, mut c) = fresh("drive");
            let line = make(&mut c);
            let o = s.on_frame(line.as_bytes(), &shared, &driver, &CONFIG);
            assert!(closed_with_error(&o), "{line}: {o:?}");
            assert_eq!(slot(), None, "{line}: not applied");
            s.end(&shared, &driver);
        }
        // The server's own frame reflected back to it: refused.
        let (mut s, _) = fresh("drive");
        let reflected = s.wire(&feedback(&shared, 1, true));
        let o = s.on_frame(reflected.as_bytes(), &shared, &driver, &CONFIG);
        assert!(closed_with_error(&o), "{o:?}");
        s.end(&shared, &driver);
    }

    #[test]
    fn a_trickle_of_frames_does_not_keep_the_seat() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let mut js = Session::new(addr(8), token());
        let (_, mut c) = shake(&mut js, "drive", &shared, &driver);
        let start = monotonic_ns();
        // Two frames 1 ms apart every 2.9 s, the tick every 250 ms.
        let mut seq = 0;
        let mut released_at = None;
        for k in 0..6u64 {
            for dt in [0, MS] {
                let t = start + k * 2_900 * MS + dt;
                let line = c.channel.as_mut().unwrap().sealer.seal(&stick(seq, 0.0));
                seq += 1;
                let o = js.on_frame_at(t, line.as_bytes(), &shared, &driver, &CONFIG);
                if released_at.is_some() {
                    assert!(closed_with_error(&o), "{o:?}");
                }
            }
            for q in 1..12u64 {
                let t = start + k * 2_900 * MS + q * 250 * MS;
                if let Some(o) = js.tick(t, &shared, &driver, &CONFIG) {
                    assert!(closed_with_error(&o), "{o:?}");
                    released_at.get_or_insert(t - start);
                }
            }
            if released_at.is_some() {
                break;
            }
        }
        let at = released_at.expect("the trickle lost the seat");
        assert!(
            (3_000 * MS..=3_300 * MS).contains(&at),
            "released {} ms after the claim",
            at / MS
        );
        assert!(driver.address().is_none());
        // A driver at 50 Hz keeps it for a minute.
        let (shared, driver) = (Shared::default(), Driver::default());
        let mut js = Session::new(addr(8), token());
        let (_, mut c) = shake(&mut js, "drive", &shared, &driver);
        let start = monotonic_ns();
        for k in 0..3_000u64 {
            let t = start + k * 20 * MS;
            let line = c.channel.as_mut().unwrap().sealer.seal(&stick(k, 0.0));
            assert!(driving(&js.on_frame_at(
                t,
                line.as_bytes(),
                &shared,
                &driver,
                &CONFIG
            )));
            if k % 12 == 0 {
                assert_eq!(
                    js.tick(t + MS, &shared, &driver, &CONFIG),
                    None,
                    "frame {k}"
                );
            }
        }
    }

    #[test]
    fn a_released_seat_is_given_back_and_the_slot_cleared() {
        let (shared, driver) = (Shared::default(), Driver::default());
        let mut page = Session::new(addr(9), token());
        let (_, mut pc) = shake(&mut page, "drive-if-free", &shared, &driver);
        pc.send(&mut page, &stick(1, 0.0), &shared, &driver);
        assert!(page.driving());
        let o = pc.send(&mut page, r#"{"type":"release","seq":2}"#, &shared, &driver);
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
        let mut js = Session::new(addr(5), token());
        shake(&mut js, "drive", &shared, &driver);
        let now = monotonic_ns();
        assert_eq!(js.tick(now + 2_900 * MS, &shared, &driver, &CONFIG), None);
        assert!(driver.address().is_some());
        let o = js.tick(now + 3_200 * MS, &shared, &driver, &CONFIG);
        assert!(
            matches!(&o, Some(Outcome::Close(Some(ServerMsg::Error { reason }))) if reason.contains("seat is released")),
            "{o:?}"
        );
        assert!(driver.address().is_none());
        // Another may now drive.
        let mut next = Session::new(addr(6), token());
        assert!(matches!(
            shake(&mut next, "drive", &shared, &driver).0,
            Outcome::Reply(ServerMsg::Welcome { .. })
        ));
        // The page keeps its connection, watching.
        next.end(&shared, &driver);
        let mut page = Session::new(addr(7), token());
        let (_, mut pc) = shake(&mut page, "drive-if-free", &shared, &driver);
        pc.send(&mut page, &stick(1, 0.0), &shared, &driver);
        assert!(page.driving());
        let later = monotonic_ns() + 4_000 * MS;
        assert_eq!(page.tick(later, &shared, &driver, &CONFIG), None);
        assert!(!page.driving() && driver.address().is_none());
    }
}
