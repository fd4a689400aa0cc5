//! `GET /state` and the `/ws` stream: the loop's latest state as JSON.
//!
//! The stream takes at most `max_watchers` clients (more get 503 before the
//! upgrade); each is pinged every second and dropped after three pings
//! unanswered, or when a message cannot be sent within 2 s.

use crate::state_view::StateView;
use crate::ws::{send_text, Pinger};
use crate::WebState;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use futures_util::StreamExt;
use serde_json::{json, Value};
use std::sync::atomic::Ordering;
use std::time::Duration;

/// Milliseconds since the Unix epoch, the wall clock a browser on the same
/// machine shares (`Date.now()`), for the display lag.
pub fn wall_ms() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1e3)
}

/// The latest state, or `None` before the loop's first cycle.
pub fn view(st: &WebState) -> Option<StateView> {
    let s = st.shared.latest()?;
    let sonar = st.shared.sonar.read().map(|(a, _)| a).unwrap_or_default();
    let mut v = StateView::of(
        &s,
        st.driver.address().map(|a| a.to_string()),
        sonar.as_slice(),
        !st.shared.feedback_off.load(Ordering::Relaxed),
        wall_ms(),
    );
    v.recording_stopped = st.shared.recording_stopped.get().cloned();
    Some(v)
}

/// The latest state as JSON, or an error object before the loop's first
/// cycle.
pub fn current(st: &WebState) -> Value {
    match view(st).map(serde_json::to_value) {
        Some(Ok(v)) => v,
        _ => json!({ "error": "the loop has not started; try again" }),
    }
}

/// `GET /state`.
pub async fn get_state(State(st): State<WebState>) -> Json<Value> {
    Json(current(&st))
}

/// `GET /ws`: the state every 25 ms (40 Hz); 503 when `max_watchers`
/// streams are open.
pub async fn ws(State(st): State<WebState>, up: WebSocketUpgrade) -> Response {
    let Some(place) = st.watchers.try_take() else {
        return crate::error(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("server full: {} state streams are open", st.watchers.max()),
            None,
        );
    };
    up.protocols([crate::guard::token_protocol(&st.trust.token)])
        .max_message_size(4096)
        .on_upgrade(move |socket| async move {
            stream(socket, st).await;
            drop(place);
        })
        .into_response()
}

async fn stream(socket: WebSocket, st: WebState) {
    let limits = st.limits;
    let (mut tx, mut rx) = socket.split();
    let mut tick = tokio::time::interval(Duration::from_millis(25));
    let mut ping = tokio::time::interval(limits.ping_every);
    let mut pinger = Pinger::default();
    loop {
        tokio::select! {
            _ = tick.tick() => {
                if st.shared.stop.load(Ordering::Relaxed) {
                    break;
                }
                if !send_text(&mut tx, current(&st).to_string(), &limits).await {
                    break;
                }
            }
            _ = ping.tick() => {
                if !pinger.ping(&mut tx, &limits).await {
                    break;
                }
            }
            m = rx.next() => match m {
                Some(Ok(Message::Pong(_))) => pinger.pong(),
                Some(Ok(Message::Close(_))) | Some(Err(_)) | None => break,
                // The stream takes no messages; anything else is ignored.
                Some(Ok(_)) => {}
            },
        }
    }
}
