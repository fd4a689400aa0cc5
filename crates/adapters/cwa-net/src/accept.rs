//! What both servers do with a connection before it is theirs: take it
//! from the listener (backing off when accept fails, stopping on the
//! loop's flag), or refuse it at once with a last word that reaches the
//! client.

use crate::AcceptBackoff;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

/// How often a waiting accept looks at the stop flag.
const STOP_EVERY: Duration = Duration::from_millis(50);

/// The next connection of `listener`, or `None` once `stop` is set (seen
/// within 50 ms). A failed accept (descriptors run out) is retried after
/// `backoff`'s wait, never in a spin.
pub async fn next_connection(
    listener: &TcpListener,
    backoff: &mut AcceptBackoff,
    stop: &AtomicBool,
) -> Option<(TcpStream, SocketAddr)> {
    loop {
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        match tokio::time::timeout(STOP_EVERY, listener.accept()).await {
            Err(_) => continue,
            Ok(Err(_)) => tokio::time::sleep(backoff.failed()).await,
            Ok(Ok(c)) => {
                backoff.succeeded();
                return Some(c);
            }
        }
    }
}

/// Refuses `tcp` with `reply` (written within 0.5 s), then closes it
/// gently: writing is shut down and what the client still sends is read
/// and dropped for up to 0.3 s, so that closing does not reset the
/// connection and lose the reply.
pub async fn refuse(mut tcp: TcpStream, reply: &[u8]) {
    let written = tokio::time::timeout(Duration::from_millis(500), tcp.write_all(reply)).await;
    if matches!(written, Ok(Ok(()))) {
        let _ = tcp.shutdown().await;
        let mut sink = [0u8; 4096];
        let _ = tokio::time::timeout(Duration::from_millis(300), async {
            while matches!(tcp.read(&mut sink).await, Ok(n) if n > 0) {}
        })
        .await;
    }
}
