//! The accept loop: each connection admitted through a gate (more than it
//! holds are answered 503 at once, before any work), TLS when serving
//! remote clients (the handshake within 5 s), then each request's headers
//! within 5 s (an idle keep-alive connection is closed after as long), and
//! accept errors backed off. HTTP/1.1 with upgrades (the WebSockets), by
//! hyper.

use crate::{router, WebState};
use axum::extract::ConnectInfo;
use cwa_net::{AcceptBackoff, Acceptor, Gate};
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::net::TcpListener;
use tower::ServiceExt;

/// Serves the router on `listener` (through `acceptor`: plain or TLS)
/// until the loop's stop flag is set.
///
/// Connections are admitted through a [`Gate`]: pending until a request on
/// them shows the token (the guard welcomes them, [`cwa_net::Ticket`]), at most a
/// quarter of `max_connections` pending (the oldest pushed out: strangers
/// with slow headers push out each other), at most `max_connections`
/// welcomed (more are answered 503 at once).
pub async fn serve(
    listeners: Vec<TcpListener>,
    st: WebState,
    acceptor: Acceptor,
) -> std::io::Result<()> {
    let limits = st.limits;
    let stop = st.shared.clone();
    let app = router(st);
    let gate = Gate::new(limits.max_connections, (limits.max_connections / 4).max(16));
    let loops = listeners.into_iter().map(|listener| {
        let (app, acceptor, gate, stop) = (app.clone(), acceptor.clone(), gate.clone(), stop.clone());
        tokio::spawn(async move {
            let mut backoff = AcceptBackoff::default();
            while let Some((tcp, addr)) =
                cwa_net::next_connection(&listener, &mut backoff, &stop.stop).await
            {
                match gate.admit() {
                    Ok(pass) => {
                        tokio::spawn(connection(tcp, addr, pass, app.clone(), acceptor.clone(), limits));
                    }
                    Err(full) if !acceptor.is_tls() => {
                        let body = format!("{{\"error\":\"server full: {} connections are open\"}}", full.max);
                        let reply = format!(
                            "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\ncontent-length: {}\r\nconnection: close\r\n\r\n{body}",
                            body.len()
                        );
                        tokio::spawn(async move { cwa_net::refuse(tcp, reply.as_bytes()).await });
                    }
                    Err(_) => drop(tcp),
                }
            }
        })
    });
    for l in loops.collect::<Vec<_>>() {
        let _ = l.await;
    }
    Ok(())
}

/// One connection: the TLS handshake (within the header deadline), then
/// HTTP/1.1 until it ends or is pushed out.
async fn connection(
    tcp: tokio::net::TcpStream,
    addr: std::net::SocketAddr,
    pass: cwa_net::Pass,
    app: axum::Router,
    acceptor: Acceptor,
    limits: crate::WebLimits,
) {
    let _ = tcp.set_nodelay(true);
    let ticket = pass.ticket();
    let io = tokio::select! {
        _ = pass.evicted() => return,
        io = tokio::time::timeout(limits.header_within, acceptor.accept(tcp)) => match io {
            Ok(Ok(io)) => io,
            _ => return,
        },
    };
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
