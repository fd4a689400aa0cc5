//! The link's TCP server (tokio): admission under a cap, the handshake
//! within an absolute deadline, TLS when serving remote clients, and each
//! client's [`Session`]. It writes the driver's stick into the loop's
//! input slot and reads the loop's state slot, both lock-free: it never
//! blocks the control loop, and it runs on a thread and runtime of its own
//! so that the web side's load cannot delay the driver's frames.

use crate::framing::Framer;
use crate::protocol::{encode, ServerMsg};
pub use crate::session::{feedback, Driver, Outcome, ServerConfig, Session, HELLO_WITHIN};
use cwa_net::{AcceptBackoff, Acceptor, Gate, Pass, ServerConn, Token};
use cwa_runtime::live::{monotonic_ns, Shared};
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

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

/// Accepts clients on `listener` until the loop's stop flag is set.
/// Accept errors (descriptors run out) are backed off, never spun on.
pub async fn serve(
    listener: TcpListener,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    config: ServerConfig,
    admission: Admission,
) {
    let mut backoff = AcceptBackoff::default();
    while let Some((stream, addr)) =
        cwa_net::next_connection(&listener, &mut backoff, &shared.stop).await
    {
        match admission.gate.admit() {
            Ok(pass) => {
                let (shared, driver, admission) =
                    (shared.clone(), driver.clone(), admission.clone());
                tokio::spawn(async move {
                    let _ = client(stream, addr, pass, shared, driver, config, admission).await;
                });
            }
            // Every place is held by a welcomed client: refused at once,
            // before any work (no TLS handshake: a TLS client is only
            // closed).
            Err(full) if !admission.acceptor.is_tls() => {
                let reason = format!("server full: {} link clients are connected", full.max);
                let line = encode(&ServerMsg::Refused { reason });
                tokio::spawn(async move { cwa_net::refuse(stream, line.as_bytes()).await });
            }
            Err(_) => drop(stream),
        }
        // A burst of connections (a flood) is taken one at a time between
        // the sessions' frames, never as one long run ahead of them.
        tokio::task::yield_now().await;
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

/// One TCP client: admitted, handshaken within the deadline, then lines
/// in through its [`Session`], replies out.
async fn client(
    stream: TcpStream,
    addr: SocketAddr,
    mut pass: Pass,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    config: ServerConfig,
    admission: Admission,
) -> std::io::Result<()> {
    let hello_by = Instant::now() + admission.hello_within;
    cwa_net::tune_stream(&stream)?;
    // The TLS handshake is the stranger's work too: within the deadline,
    // and given up as soon as the connection is pushed out.
    let mut conn: ServerConn = tokio::select! {
        _ = pass.evicted() => return Ok(()),
        c = tokio::time::timeout_at(hello_by, admission.acceptor.accept(stream)) => match c {
            Ok(Ok(c)) => c,
            _ => return Ok(()),
        },
    };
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
