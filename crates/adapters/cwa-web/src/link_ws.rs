//! The link over a WebSocket (`/link`): the GUI's page is one more link
//! client, through the same [`Session`] as a TCP joystick, so the same
//! rules hold (one driver, stale input stops the chair, switch-on
//! inhibit, the seat released after stale input, bad frames answered with
//! an `error` and closed). The upgrade request shows the token (the page
//! offers it as the subprotocol `cwa.token.TOKEN`) and comes from the
//! server's own origin; inside the WebSocket the page then makes the same
//! handshake as a joystick (both ends prove the token over fresh nonces)
//! and every later frame is sealed to the session, so that a relay between
//! the page and the server cannot change a frame unnoticed. At most
//! `max_watchers` pages at a time; the hello within 2 s; pinged every
//! second.

use crate::ws::{send_text, Pinger, Tx};
use crate::WebState;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{ConnectInfo, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use cwa_link::server::{Outcome, Session};
use cwa_link::{ServerMsg, MAX_FRAME_BYTES};
use cwa_runtime::live::monotonic_ns;
use futures_util::StreamExt;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::time::Duration;

/// The largest WebSocket message read whole (1 MiB): a message over
/// [`MAX_FRAME_BYTES`] but within this is read to its end and answered
/// with an `error`, then the close; a larger one is cut where the bound
/// is passed, answered the same way, and the connection closed a moment
/// later (closing at once, with its rest unread, would reset the
/// connection and lose the answer).
pub const MAX_WS_MESSAGE: usize = 1024 * 1024;

/// `GET /link`; 503 when `max_watchers` pages are connected.
pub async fn link(
    State(st): State<WebState>,
    ConnectInfo(addr): ConnectInfo<SocketAddr>,
    up: WebSocketUpgrade,
) -> Response {
    let Some(place) = st.pages.try_take() else {
        return crate::error(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("server full: {} pages hold the link", st.pages.max()),
            None,
        );
    };
    up.protocols([crate::guard::token_protocol(&st.trust.token)])
        .max_message_size(MAX_WS_MESSAGE)
        .max_frame_size(MAX_WS_MESSAGE)
        .on_upgrade(move |socket| async move {
            session(socket, addr, st).await;
            drop(place);
        })
        .into_response()
}

/// Sends `msg` as the session puts it on the wire (sealed once it has its
/// key).
async fn send(tx: &mut Tx, s: &mut Session, msg: &ServerMsg, st: &WebState) -> bool {
    send_text(tx, s.wire(msg), &st.limits).await
}

async fn session(socket: WebSocket, addr: SocketAddr, st: WebState) {
    let mut s = Session::new(addr, st.trust.token.clone());
    let (mut tx, mut rx) = socket.split();
    let mut ping = tokio::time::interval(st.limits.ping_every);
    let mut pinger = Pinger::default();
    let mut tick = tokio::time::interval(cwa_link::server::TICK);
    let hello_by = tokio::time::Instant::now() + st.limits.hello_within;
    loop {
        let welcomed = s.welcomed();
        let msg = tokio::select! {
            _ = tokio::time::sleep_until(hello_by), if !welcomed => {
                let reason = format!("no hello within {:.0} s", st.limits.hello_within.as_secs_f64());
                send(&mut tx, &mut s, &ServerMsg::Refused { reason }, &st).await;
                break;
            }
            _ = ping.tick() => {
                if !pinger.ping(&mut tx, &st.limits).await {
                    break;
                }
                continue;
            }
            _ = tick.tick() => {
                if st.shared.stop.load(Ordering::Relaxed) {
                    break;
                }
                if let Some(Outcome::Close(m)) = s.tick(monotonic_ns(), &st.shared, &st.driver, &st.link) {
                    if let Some(m) = m {
                        send(&mut tx, &mut s, &m, &st).await;
                    }
                    break;
                }
                continue;
            }
            m = rx.next() => m,
        };
        let text = match msg {
            None | Some(Ok(Message::Close(_))) => break,
            Some(Err(e)) => {
                // A message past the size bound ends here: say why.
                let too_big = e
                    .into_inner()
                    .downcast_ref::<tungstenite::Error>()
                    .is_some_and(|t| matches!(t, tungstenite::Error::Capacity(_)));
                if too_big {
                    let reason = format!(
                        "frame larger than {MAX_FRAME_BYTES} bytes (this one passed {MAX_WS_MESSAGE})"
                    );
                    send(&mut tx, &mut s, &ServerMsg::Error { reason }, &st).await;
                    // The rest of the big message is still unread: closing
                    // at once would reset the connection and lose the
                    // reply. Say goodbye, and give it time to arrive.
                    let _ = crate::ws::send_within(
                        &mut tx,
                        Message::Close(None),
                        st.limits.send_within,
                    )
                    .await;
                    tokio::time::sleep(Duration::from_millis(1000)).await;
                }
                break;
            }
            Some(Ok(Message::Text(t))) => t,
            Some(Ok(Message::Binary(_))) => {
                let reason = "the link takes text frames of JSON".to_string();
                send(&mut tx, &mut s, &ServerMsg::Error { reason }, &st).await;
                break;
            }
            Some(Ok(Message::Pong(_))) => {
                pinger.pong();
                continue;
            }
            Some(Ok(_)) => continue,
        };
        if text.len() > MAX_FRAME_BYTES {
            let reason = format!("frame larger than {MAX_FRAME_BYTES} bytes");
            send(&mut tx, &mut s, &ServerMsg::Error { reason }, &st).await;
            break;
        }
        match s.on_frame(text.as_bytes(), &st.shared, &st.driver, &st.link) {
            Outcome::Reply(m) => {
                if !send(&mut tx, &mut s, &m, &st).await {
                    break;
                }
            }
            Outcome::Close(m) => {
                if let Some(m) = m {
                    send(&mut tx, &mut s, &m, &st).await;
                }
                break;
            }
        }
    }
    s.end(&st.shared, &st.driver);
}
