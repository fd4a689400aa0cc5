//! The floods that come and go: connection churn (strangers connecting
//! and closing fast, about 450 a second) and TLS strangers handshaking
//! continuously, each on the runtime of the caller's thread until `stop`.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::io::AsyncWriteExt;
use tokio::net::TcpStream;

/// Connections opened by the churn: upgrades, link, slow HTTP.
pub type Opened = Arc<[AtomicU64; 3]>;

/// Connections a second of the churn (2 700 in 6 s).
pub const CHURN_PER_S: f64 = 450.0;

/// How long a churned connection is held before it is closed.
const HOLD: Duration = Duration::from_millis(300);

/// Connection churn on `http` and `link` until `stop`: of each 27
/// connections, 15 `/ws` upgrades (half with the token) that never read,
/// 10 silent link connections and 2 HTTP clients that send their headers
/// one byte a second; each closed after 0.3 s (the slow ones after two
/// bytes), at [`CHURN_PER_S`] a second.
pub async fn churn(
    http: String,
    link: String,
    token: String,
    stop: Arc<AtomicBool>,
    opened: Opened,
) {
    let every = Duration::from_secs_f64(1.0 / CHURN_PER_S);
    let mut tick = tokio::time::interval(every);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
    let mut i = 0u64;
    while !stop.load(Ordering::Relaxed) {
        tick.tick().await;
        let (http, link, token, opened) =
            (http.clone(), link.clone(), token.clone(), opened.clone());
        let kind = i % 27;
        tokio::spawn(async move {
            match kind {
                0..15 => upgrade(&http, (kind % 2 == 0).then_some(&token), &opened[0]).await,
                15..25 => idle(&link, &opened[1]).await,
                _ => slow_header(&http, &opened[2]).await,
            }
        });
        i += 1;
    }
}

async fn upgrade(http: &str, token: Option<&String>, opened: &AtomicU64) {
    let Ok(mut s) = TcpStream::connect(http).await else {
        return;
    };
    let auth = token.map_or(String::new(), |t| format!("Authorization: Bearer {t}\r\n"));
    let req = format!(
        "GET /ws HTTP/1.1\r\nHost: {http}\r\nOrigin: http://{http}\r\n{auth}Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n"
    );
    if s.write_all(req.as_bytes()).await.is_ok() {
        opened.fetch_add(1, Ordering::Relaxed);
    }
    tokio::time::sleep(HOLD).await;
}

async fn idle(link: &str, opened: &AtomicU64) {
    if let Ok(s) = TcpStream::connect(link).await {
        opened.fetch_add(1, Ordering::Relaxed);
        tokio::time::sleep(HOLD).await;
        drop(s);
    }
}

async fn slow_header(http: &str, opened: &AtomicU64) {
    let Ok(mut s) = TcpStream::connect(http).await else {
        return;
    };
    opened.fetch_add(1, Ordering::Relaxed);
    for b in b"GE" {
        if s.write_all(&[*b]).await.is_err() {
            return;
        }
        tokio::time::sleep(Duration::from_secs(1)).await;
    }
}

/// What the TLS strangers did: handshakes completed, connections the
/// server closed or refused, and the completed handshakes' times (ms).
#[derive(Debug, Default)]
pub struct StrangersDid {
    /// Handshakes completed.
    pub completed: u64,
    /// Connections closed or refused before the handshake's end.
    pub refused: u64,
    /// The completed handshakes' times, ms.
    pub handshake_ms: Vec<f64>,
}

/// `n` strangers without the token, each handshaking TLS with `link`
/// over and over (closing at once after each handshake; 10 ms after a
/// refusal) until `stop`.
pub async fn tls_strangers(
    link: String,
    tls: cwa_net::ClientTls,
    n: usize,
    stop: Arc<AtomicBool>,
    did: Arc<Mutex<StrangersDid>>,
) {
    let mut tasks = Vec::new();
    for _ in 0..n {
        let (link, tls, stop, did) = (link.clone(), tls.clone(), stop.clone(), did.clone());
        tasks.push(tokio::spawn(async move {
            while !stop.load(Ordering::Relaxed) {
                let t0 = Instant::now();
                let r = cwa_net::connect(&link, Some(&tls)).await;
                let ms = t0.elapsed().as_secs_f64() * 1e3;
                let completed = r.is_ok();
                drop(r);
                if let Ok(mut d) = did.lock() {
                    if completed {
                        d.completed += 1;
                        d.handshake_ms.push(ms);
                    } else {
                        d.refused += 1;
                    }
                }
                if !completed {
                    tokio::time::sleep(Duration::from_millis(10)).await;
                }
            }
        }));
    }
    for t in tasks {
        let _ = t.await;
    }
}
