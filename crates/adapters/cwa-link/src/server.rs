//! The link's TCP server (tokio): admission under a cap, the handshake
//! within an absolute deadline, TLS when serving remote clients, and each
//! client's [`Session`]; connections are accepted and handshaken on an
//! intake thread of their own ([`cwa_net::intake`]). It writes the driver's stick into the loop's
//! input slot and reads the loop's state slot, both lock-free: it never
//! blocks the control loop, and it runs on a thread and runtime of its own
//! so that the web side's load cannot delay the driver's frames.

use crate::framing::Framer;
use crate::protocol::{encode, ServerMsg};
pub use crate::session::{feedback, Outcome, ServerConfig, Session, HELLO_WITHIN};
use cwa_net::{Acceptor, Gate, Pass, ServerConn, Token};
use cwa_runtime::live::Driver;
use cwa_runtime::live::{monotonic_ns, Shared};
use std::sync::Arc;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::net::TcpListener;

use tokio::time::Instant;

/// Connections that may be saying hello at once; a new one pushes out the
/// oldest.
pub const PENDING_PLACES: usize = 128;

/// Who may connect, and the deadlines that keep strangers from holding a
/// place.
#[derive(Debug, Clone)]
pub struct Admission {
    /// The run's token, required in every `hello`.
    pub token: Arc<Token>,
    /// The link's places (`--max-link-clients` welcomed, and
    /// [`PENDING_PLACES`] still saying hello).
    pub gate: Arc<Gate>,
    /// Plain TCP (loopback) or TLS (`--remote`).
    pub acceptor: Acceptor,
    /// From accept to a welcomed `hello`, TLS handshake included.
    pub hello_within: Duration,
    /// A reply that cannot be written for this long (a client that never
    /// reads) ends the connection.
    pub write_within: Duration,
}

impl Admission {
    /// The defaults round `token` and `gate`: plain, hello within 2 s,
    /// writes within 2 s.
    pub fn new(token: Arc<Token>, gate: Arc<Gate>) -> Self {
        Self {
            token,
            gate,
            acceptor: Acceptor::plain(),
            hello_within: HELLO_WITHIN,
            write_within: Duration::from_secs(2),
        }
    }
}

/// Accepts clients on `listener` until the loop's stop flag is set (see
/// [`serve_on`]).
pub async fn serve(
    listener: TcpListener,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    config: ServerConfig,
    admission: Admission,
) {
    match listener.into_std() {
        Ok(l) => serve_on(vec![l], shared, driver, config, admission).await,
        Err(e) => eprintln!("error: the link server could not start: {e}"),
    }
}

/// The intake's rules of the link: the TLS handshake (or the first byte)
/// within the hello deadline, the server's last words for a full server
/// and a silent client.
fn intake_rules(admission: &Admission) -> cwa_net::IntakeRules {
    let full = format!(
        "server full: {} link clients are connected",
        admission.gate.max()
    );
    let silent = format!(
        "no hello within {:.0} s",
        admission.hello_within.as_secs_f64()
    );
    cwa_net::IntakeRules {
        thread: "cwa-link-intake".into(),
        acceptor: admission.acceptor.clone(),
        gate: admission.gate.clone(),
        waiting_max: PENDING_PLACES,
        ready_within: admission.hello_within,
        sources: cwa_net::SourceRules::default(),
        full_reply: Some(encode(&ServerMsg::Refused { reason: full }).into_bytes()),
        silent_reply: Some(encode(&ServerMsg::Refused { reason: silent }).into_bytes()),
        nice: cwa_net::intake::nice_for(&admission.acceptor),
    }
}

/// Serves clients from `listeners` (non-blocking, e.g. both loopbacks of
/// [`cwa_net::listen()`]) until the loop's stop flag is set.
///
/// Connections are accepted, admitted through the gate and TLS-handshaken
/// by the intake, on a thread of its own at a lower priority
/// ([`cwa_net::intake`]): a flood of strangers, their handshakes
/// included, spends its CPU there, never on this runtime, which serves
/// the sessions only.
pub async fn serve_on(
    listeners: Vec<std::net::TcpListener>,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    config: ServerConfig,
    admission: Admission,
) {
    let mut intake = match cwa_net::Intake::spawn(listeners, intake_rules(&admission)) {
        Ok(i) => i,
        Err(e) => {
            eprintln!("error: the link server's intake could not start: {e}");
            return;
        }
    };
    let mut stop_check = tokio::time::interval(Duration::from_millis(50));
    loop {
        let arrival = tokio::select! {
            a = intake.next() => match a {
                Some(a) => a,
                None => return,
            },
            _ = stop_check.tick() => {
                if shared.stop.load(std::sync::atomic::Ordering::Relaxed) {
                    return;
                }
                continue;
            }
        };
        let (shared, driver, admission) = (shared.clone(), driver.clone(), admission.clone());
        tokio::spawn(async move {
            let _ = client(arrival, shared, driver, config, admission).await;
        });
    }
}

/// Writes `msg` as `session` puts it on the wire (sealed once the session
/// has its key), with its newline, within `within`.
async fn send<S: AsyncWrite + Unpin>(
    stream: &mut S,
    session: &mut Session,
    msg: &ServerMsg,
    within: Duration,
) -> std::io::Result<()> {
    let mut line = session.wire(msg);
    line.push('\n');
    match tokio::time::timeout(within, async {
        stream.write_all(line.as_bytes()).await?;
        stream.flush().await
    })
    .await
    {
        Ok(r) => r,
        Err(_) => Err(std::io::Error::new(
            std::io::ErrorKind::TimedOut,
            "the client does not read its replies",
        )),
    }
}

/// How often a session checks its driver's silence.
pub const TICK: Duration = Duration::from_millis(250);

/// One client, made ready by the intake (admitted, TLS-handshaken):
/// lines in through its [`Session`], replies out, its hello within the
/// deadline counted from the accept.
async fn client(
    arrival: cwa_net::Arrival,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    config: ServerConfig,
    admission: Admission,
) -> std::io::Result<()> {
    let cwa_net::Arrival {
        conn,
        addr,
        mut pass,
        accepted,
    } = arrival;
    let hello_by = Instant::from_std(accepted) + admission.hello_within;
    let mut conn: ServerConn = conn.attach()?;
    let mut session = Session::new(addr, admission.token.clone());
    let result = run(
        &mut conn,
        &mut session,
        &mut pass,
        hello_by,
        &shared,
        &driver,
        &config,
        &admission,
    )
    .await;
    session.end(&shared, &driver);
    let _ = tokio::time::timeout(Duration::from_millis(200), conn.shutdown()).await;
    result
}

#[allow(clippy::too_many_arguments)]
async fn run(
    conn: &mut ServerConn,
    session: &mut Session,
    pass: &mut Pass,
    hello_by: Instant,
    shared: &Shared,
    driver: &Driver,
    config: &ServerConfig,
    admission: &Admission,
) -> std::io::Result<()> {
    let mut framer = Framer::new(crate::protocol::MAX_FRAME_BYTES);
    let mut buf = vec![0u8; 8192];
    let mut frames: Vec<Vec<u8>> = Vec::new();
    let mut tick = tokio::time::interval(TICK);
    let within = admission.write_within;
    loop {
        let welcomed = session.welcomed();
        let n = tokio::select! {
            _ = pass.evicted(), if !welcomed => return Ok(()),
            _ = tokio::time::sleep_until(hello_by), if !welcomed => {
                let reason = format!("no hello within {:.0} s", admission.hello_within.as_secs_f64());
                return send(conn, session, &ServerMsg::Refused { reason }, within).await;
            }
            _ = tick.tick() => {
                if let Some(Outcome::Close(m)) = session.tick(monotonic_ns(), shared, driver, config) {
                    if let Some(m) = m {
                        send(conn, session, &m, within).await?;
                    }
                    return Ok(());
                }
                continue;
            }
            r = conn.read(&mut buf) => match r {
                Ok(0) | Err(_) => return Ok(()),
                Ok(n) => n,
            },
        };
        frames.clear();
        if let Err(e) = framer.push(&buf[..n], |f| frames.push(f.to_vec())) {
            let reason = e.to_string();
            return send(conn, session, &ServerMsg::Error { reason }, within).await;
        }
        for f in &frames {
            match session.on_frame(f, shared, driver, config) {
                Outcome::Reply(m) => {
                    if matches!(m, ServerMsg::Welcome { .. }) && !pass.welcome() {
                        // Evicted while its hello was on the way.
                        return Ok(());
                    }
                    send(conn, session, &m, within).await?
                }
                Outcome::Close(m) => {
                    if let Some(m) = m {
                        send(conn, session, &m, within).await?;
                    }
                    return Ok(());
                }
            }
        }
    }
}
