//! The link over a WebSocket (`/link`): the GUI's page is one more link
//! client, through the same [`Session`] as a TCP joystick, so the same
//! rules hold (one driver, stale input stops the chair, switch-on
//! inhibit, bad frames close the connection).

use crate::WebState;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{ConnectInfo, State};
use axum::response::IntoResponse;
use cwa_link::server::{Outcome, Session};
use cwa_link::{ServerMsg, MAX_FRAME_BYTES};
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::time::Duration;

/// `GET /link`.
pub async fn link(
    State(st): State<WebState>,
    ConnectInfo(addr): ConnectInfo<SocketAddr>,
    up: WebSocketUpgrade,
) -> impl IntoResponse {
    up.max_message_size(64 * 1024)
        .on_upgrade(move |socket| session(socket, addr, st))
}

async fn send(socket: &mut WebSocket, msg: &ServerMsg) -> bool {
    match serde_json::to_string(msg) {
        Ok(t) => socket.send(Message::Text(t.into())).await.is_ok(),
        Err(_) => false,
    }
}

async fn session(mut socket: WebSocket, addr: SocketAddr, st: WebState) {
    let mut s = Session::new(addr);
    loop {
        if st.shared.stop.load(Ordering::Relaxed) {
            break;
        }
        let msg = match tokio::time::timeout(Duration::from_secs(5), socket.recv()).await {
            Err(_) if !s.welcomed() => {
                let reason = "no hello within 5 s".to_string();
                send(&mut socket, &ServerMsg::Refused { reason }).await;
                break;
            }
            Err(_) => continue,
            Ok(None) | Ok(Some(Err(_))) => break,
            Ok(Some(Ok(m))) => m,
        };
        let text = match msg {
            Message::Text(t) => t,
            Message::Close(_) => break,
            Message::Binary(_) => {
                let reason = "the link takes text frames of JSON".to_string();
                send(&mut socket, &ServerMsg::Error { reason }).await;
                break;
            }
            _ => continue,
        };
        if text.len() > MAX_FRAME_BYTES {
            let reason = format!("frame larger than {MAX_FRAME_BYTES} bytes");
            send(&mut socket, &ServerMsg::Error { reason }).await;
            break;
        }
        match s.on_frame(text.as_bytes(), &st.shared, &st.driver, &st.link) {
            Outcome::Reply(m) => {
                if !send(&mut socket, &m).await {
                    break;
                }
            }
            Outcome::Close(m) => {
                if let Some(m) = m {
                    send(&mut socket, &m).await;
                }
                break;
            }
        }
    }
    s.end(&st.shared, &st.driver);
}
