//! The accept loop: each connection under the connection cap (more are
//! answered 503 at once, before any work), TLS when serving remote
//! clients, the request headers (and the TLS handshake) within 5 s — an
//! idle keep-alive connection is closed after as long — and accept errors
//! backed off. HTTP/1.1 with upgrades (the WebSockets), by hyper.

use crate::{router, WebState};
use axum::extract::ConnectInfo;
use cwa_net::{AcceptBackoff, Acceptor, Cap};
use hyper_util::rt::{TokioIo, TokioTimer};
use std::sync::atomic::Ordering;
use std::time::Duration;
use tokio::io::AsyncWriteExt;
use tokio::net::{TcpListener, TcpStream};
use tower::ServiceExt;

/// Serves the router on `listener` (through `acceptor`: plain or TLS)
/// until the loop's stop flag is set.
pub async fn serve(listener: TcpListener, st: WebState, acceptor: Acceptor) -> std::io::Result<()> {
    let limits = st.limits;
    let stop = st.shared.clone();
    let app = router(st);
    let conns = Cap::new(limits.max_connections);
    let mut backoff = AcceptBackoff::default();
    loop {
        let accepted = tokio::time::timeout(Duration::from_millis(50), listener.accept()).await;
        if stop.stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        let (tcp, addr) = match accepted {
            Err(_) => continue,
            Ok(Err(_)) => {
                tokio::time::sleep(backoff.failed()).await;
                continue;
            }
            Ok(Ok(c)) => c,
        };
        backoff.succeeded();
        let Some(place) = conns.try_take() else {
            tokio::spawn(refuse_full(tcp, limits.max_connections, !acceptor.is_tls()));
            continue;
        };
        let (app, acceptor) = (app.clone(), acceptor.clone());
        tokio::spawn(async move {
            let _place = place;
            let _ = tcp.set_nodelay(true);
            let io = match tokio::time::timeout(limits.header_within, acceptor.accept(tcp)).await {
                Ok(Ok(io)) => io,
                _ => return,
            };
            let service = hyper::service::service_fn(
                move |mut req: hyper::Request<hyper::body::Incoming>| {
                    req.extensions_mut().insert(ConnectInfo(addr));
                    app.clone().oneshot(req)
                },
            );
            let _ = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(limits.header_within)
                .keep_alive(true)
                .serve_connection(TokioIo::new(io), service)
                .with_upgrades()
                .await;
        });
    }
}

/// The answer when `max` connections are open: 503 at once (over TLS the
/// connection is only closed: no handshake is spent on it).
async fn refuse_full(mut tcp: TcpStream, max: usize, plain: bool) {
    if plain {
        let body = format!("{{\"error\":\"server full: {max} connections are open\"}}");
        let reply = format!(
            "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\ncontent-length: {}\r\nconnection: close\r\n\r\n{body}",
            body.len()
        );
        let _ =
            tokio::time::timeout(Duration::from_millis(500), tcp.write_all(reply.as_bytes())).await;
    }
}
