//! The accept loop: each connection accepted on the intake's thread and
//! admitted through a gate (more than it holds are answered 503 at once,
//! before any work), TLS when serving remote clients (the handshake
//! within 5 s, on the intake's thread), then each request's headers
//! within 5 s (an idle keep-alive connection is closed after as long), and
//! accept errors backed off. HTTP/1.1 with upgrades (the WebSockets), by
//! hyper.

use crate::{router, WebState};
use axum::extract::ConnectInfo;
use cwa_net::{Acceptor, Gate};
use hyper_util::rt::{TokioIo, TokioTimer};
use tower::ServiceExt;

/// Serves the router on `listeners` (non-blocking std listeners, e.g.
/// both loopbacks of [`cwa_net::listen()`]; through `acceptor`: plain or
/// TLS) until the loop's stop flag is set.
///
/// Connections are accepted, admitted and TLS-handshaken by an intake on
/// a thread of its own ([`cwa_net::intake`]: per-source caps and rates of
/// handshakes, the excess shed right after the accept), through a
/// [`Gate`]: pending until a request on them shows the token (the guard
/// welcomes them, [`cwa_net::Ticket`]), at most a quarter of
/// `max_connections` pending (the oldest pushed out: strangers with slow
/// headers push out each other), at most `max_connections` welcomed
/// (more are answered 503 at once).
pub async fn serve(
    listeners: Vec<std::net::TcpListener>,
    st: WebState,
    acceptor: Acceptor,
) -> std::io::Result<()> {
    let limits = st.limits;
    let stop = st.shared.clone();
    let app = router(st);
    let gate = Gate::new(limits.max_connections, (limits.max_connections / 4).max(16));
    let body = format!(
        "{{\"error\":\"server full: {} connections are open\"}}",
        gate.max()
    );
    let full = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\ncontent-length: {}\r\nconnection: close\r\n\r\n{body}",
        body.len()
    );
    let nice = cwa_net::intake::nice_for(&acceptor);
    let rules = cwa_net::IntakeRules {
        thread: "cwa-web-intake".into(),
        acceptor,
        gate,
        waiting_max: (limits.max_connections / 4).max(16),
        ready_within: limits.header_within,
        // A browser opens several connections at once (the page, its
        // modules, the streams): more than a joystick's one.
        sources: cwa_net::SourceRules {
            in_progress_max: 16,
            rate_per_s: 32.0,
            burst: 64.0,
            ..cwa_net::SourceRules::default()
        },
        full_reply: Some(full.into_bytes()),
        silent_reply: None,
        nice,
    };
    let mut intake = cwa_net::Intake::spawn(listeners, rules)?;
    let mut stop_check = tokio::time::interval(std::time::Duration::from_millis(50));
    loop {
        tokio::select! {
            a = intake.next() => match a {
                Some(a) => {
                    tokio::spawn(connection(a, app.clone(), limits));
                }
                None => return Ok(()),
            },
            _ = stop_check.tick() => {
                if stop.stop.load(std::sync::atomic::Ordering::Relaxed) {
                    return Ok(());
                }
            }
        }
    }
}

/// One connection, made ready by the intake: HTTP/1.1 until it ends or
/// is pushed out.
async fn connection(arrival: cwa_net::Arrival, app: axum::Router, limits: crate::WebLimits) {
    let cwa_net::Arrival {
        conn, addr, pass, ..
    } = arrival;
    let Ok(io) = conn.attach() else {
        return;
    };
    let ticket = pass.ticket();
    let service =
        hyper::service::service_fn(move |mut req: hyper::Request<hyper::body::Incoming>| {
            req.extensions_mut().insert(ConnectInfo(addr));
            req.extensions_mut().insert(ticket.clone());
            app.clone().oneshot(req)
        });
    let conn = hyper::server::conn::http1::Builder::new()
        .timer(TokioTimer::new())
        .header_read_timeout(limits.header_within)
        .keep_alive(true)
        .serve_connection(TokioIo::new(io), service)
        .with_upgrades();
    tokio::select! {
        _ = pass.evicted() => {}
        _ = conn => {}
    }
}
