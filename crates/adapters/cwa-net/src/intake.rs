//! The intake: a server's connections accepted, admitted and made ready
//! on a thread of their own, away from the runtime that serves the
//! driver.
//!
//! The intake thread (its own current-thread runtime; over TLS at a lower
//! priority than the servers') takes every connection from the listeners as soon
//! as it comes, so that the listen queue never fills while the server is
//! busy, and sheds the excess right after the accept:
//!
//! - over TLS, a source address with as many handshakes in progress as
//!   allowed, or past its rate ([`crate::sources`]), is closed at once;
//! - when every welcomed place of the server's [`Gate`] is held, a
//!   newcomer is refused at once (a plain one with the server's last
//!   word);
//! - the others wait in a waiting room of `waiting_max` places, the oldest
//!   pushed out to make room for a newcomer.
//!
//! A waiting connection is made ready here: its TLS handshake done (the
//! handshakes' CPU is spent on this thread, never on the driver's), or,
//! plain, its first byte arrived (a stranger who connects and says
//! nothing never reaches the server's runtime, and is told
//! `silent_reply` at the deadline). Only then does it take a pending place
//! of the server's gate (strangers who say nothing push out each other,
//! not a client half-way through its hello), and it is handed to the
//! server ([`Intake::next`]) with its place, detached from this thread's
//! runtime.

use crate::sources::{SourceRules, Sources};
use crate::stream::{Acceptor, Conn, Detached};
use crate::{AcceptBackoff, Gate, Pass};
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// What the intake of one server does.
#[derive(Debug, Clone)]
pub struct IntakeRules {
    /// The intake thread's name (`cwa-link-intake`).
    pub thread: String,
    /// Plain, or TLS.
    pub acceptor: Acceptor,
    /// The server's places.
    pub gate: Arc<Gate>,
    /// Connections waiting to be ready (handshaking, or plain and silent)
    /// at most; a newcomer pushes out the oldest.
    pub waiting_max: usize,
    /// From the accept to the handover: the TLS handshake done or
    /// (plain) the first byte arrived.
    pub ready_within: Duration,
    /// The per-source limits on TLS handshakes.
    pub sources: SourceRules,
    /// What a plain client is told when every welcomed place is held.
    pub full_reply: Option<Vec<u8>>,
    /// What a plain client that sent nothing within `ready_within` is
    /// told.
    pub silent_reply: Option<Vec<u8>>,
    /// The intake thread's niceness (0 to 19; see [`nice_for`]).
    pub nice: i32,
}

/// The intake's niceness for `acceptor`: 10 over TLS (the handshakes are
/// where a flood spends the CPU, and they get a small share of the cores
/// when the servers are busy), 0 for plain TCP (accepting and waiting for
/// a first byte cost little, and a `/state` or a reconnecting joystick
/// waits for it).
pub fn nice_for(acceptor: &Acceptor) -> i32 {
    if acceptor.is_tls() {
        10
    } else {
        0
    }
}

/// A connection made ready by the intake.
#[derive(Debug)]
pub struct Arrival {
    /// The connection, to [attach](Detached::attach) on the serving
    /// runtime.
    pub conn: Detached,
    /// Its peer.
    pub addr: SocketAddr,
    /// Its place in the gate.
    pub pass: Pass,
    /// When it was accepted (its deadlines count from here).
    pub accepted: Instant,
}

/// The receiving end of a server's intake; the intake thread ends when
/// it is dropped.
#[derive(Debug)]
pub struct Intake {
    rx: mpsc::UnboundedReceiver<Arrival>,
}

impl Intake {
    /// Starts the intake thread on `listeners` (non-blocking std
    /// listeners, e.g. from [`crate::listen()`]).
    pub fn spawn(
        listeners: Vec<std::net::TcpListener>,
        rules: IntakeRules,
    ) -> std::io::Result<Self> {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_io()
            .enable_time()
            .build()?;
        let (tx, rx) = mpsc::unbounded_channel();
        std::thread::Builder::new()
            .name(rules.thread.clone())
            .spawn(move || {
                let _ = crate::limits::set_thread_nice(rules.nice);
                rt.block_on(run(listeners, rules, tx));
            })?;
        Ok(Self { rx })
    }

    /// The next connection made ready; `None` once the intake has ended.
    pub async fn next(&mut self) -> Option<Arrival> {
        self.rx.recv().await
    }
}

async fn run(
    listeners: Vec<std::net::TcpListener>,
    rules: IntakeRules,
    tx: mpsc::UnboundedSender<Arrival>,
) {
    let rules = Arc::new(rules);
    let shed = Shed {
        sources: Sources::new(rules.sources),
        waiting: Gate::new(1, rules.waiting_max),
        epoch: Instant::now(),
    };
    let mut loops = Vec::new();
    for l in listeners {
        match tokio::net::TcpListener::from_std(l) {
            Ok(l) => {
                let (rules, shed, tx) = (rules.clone(), shed.clone(), tx.clone());
                loops.push(tokio::spawn(accept_loop(l, rules, shed, tx)));
            }
            Err(e) => eprintln!("error: {}: a listener could not start: {e}", rules.thread),
        }
    }
    // Until the server drops its end.
    tx.closed().await;
    for l in loops {
        l.abort();
    }
}

/// What the accept loops share: the sources' limits, the waiting room
/// and the sources' clock.
#[derive(Clone)]
struct Shed {
    sources: Arc<Sources>,
    waiting: Arc<Gate>,
    epoch: Instant,
}

async fn accept_loop(
    listener: tokio::net::TcpListener,
    rules: Arc<IntakeRules>,
    shed: Shed,
    tx: mpsc::UnboundedSender<Arrival>,
) {
    let mut backoff = AcceptBackoff::default();
    loop {
        let (tcp, addr) = match listener.accept().await {
            Ok(c) => {
                backoff.succeeded();
                c
            }
            Err(_) => {
                tokio::time::sleep(backoff.failed()).await;
                continue;
            }
        };
        let accepted = Instant::now();
        let tls = rules.acceptor.is_tls();
        if rules.gate.is_full() {
            if let (false, Some(reply)) = (tls, rules.full_reply.clone()) {
                tokio::spawn(async move { crate::refuse(tcp, &reply).await });
            }
            continue;
        }
        let in_progress = if tls {
            match shed
                .sources
                .start(addr.ip(), shed.epoch.elapsed().as_secs_f64())
            {
                Ok(p) => Some(p),
                // Closed at once: no handshake, no place.
                Err(_) => continue,
            }
        } else {
            None
        };
        // Tuned only once kept: the shed cost no more than the accept.
        if crate::tune_stream(&tcp).is_err() {
            continue;
        }
        let Ok(wait) = shed.waiting.admit() else {
            continue;
        };
        let (rules, tx) = (rules.clone(), tx.clone());
        tokio::spawn(async move {
            let ready = make_ready(tcp, &wait, &rules).await;
            drop((in_progress, wait));
            // Full meanwhile: closed (it had its word at the accept).
            if let (Some(conn), Ok(pass)) = (ready, rules.gate.admit()) {
                let _ = tx.send(Arrival {
                    conn,
                    addr,
                    pass,
                    accepted,
                });
            }
        });
    }
}

/// The TLS handshake, or (plain) the first byte, within the deadline and
/// while the connection keeps its place; the connection detached.
async fn make_ready(
    tcp: tokio::net::TcpStream,
    pass: &Pass,
    rules: &IntakeRules,
) -> Option<Detached> {
    let within = rules.ready_within;
    if rules.acceptor.is_tls() {
        let conn = tokio::select! {
            _ = pass.evicted() => return None,
            c = tokio::time::timeout(within, rules.acceptor.accept(tcp)) => c.ok()?.ok()?,
        };
        return conn.detach().ok();
    }
    // A byte, not the end: a stranger who closes without a word never
    // takes a pending place.
    let mut byte = [0u8; 1];
    let first = tokio::select! {
        _ = pass.evicted() => return None,
        r = tokio::time::timeout(within, tcp.peek(&mut byte)) => r,
    };
    match first {
        Ok(Ok(1..)) => Conn::Plain(tcp).detach().ok(),
        Ok(_) => None,
        Err(_) => {
            if let Some(reply) = &rules.silent_reply {
                tokio::select! {
                    _ = pass.evicted() => {}
                    _ = crate::refuse(tcp, reply) => {}
                }
            }
            None
        }
    }
}
