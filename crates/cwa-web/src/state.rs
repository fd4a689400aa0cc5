//! `GET /state` and the `/ws` stream: the loop's latest state as JSON.
//!
//! The stream takes at most `max_watchers` clients (more get 503 before the
//! upgrade); each is pinged every second and dropped after three pings
//! unanswered, or when a message cannot be sent within 2 s.

use crate::ws::{send_text, Pinger};
use crate::WebState;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use cwa_runtime::live::LiveState;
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

/// The state as `/state` and `/ws` send it: the live loop's fields, and
/// `sonar_m` (each sensor's range, `null` for no echo), `feedback_on` and
/// `server_ms` (when it was read, wall clock).
pub fn state_json(
    s: &LiveState,
    client: Option<String>,
    sonar: &[f64],
    feedback_on: bool,
) -> Value {
    let num = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
    json!({
        "t_s": s.t_s,
        "cycle": s.cycle,
        "mode": s.mode.as_str(),
        "pose": { "x_m": num(s.pose.x_m), "y_m": num(s.pose.y_m), "heading_rad": num(s.pose.heading_rad) },
        "v_mps": s.command.v_mps,
        "omega_radps": s.command.omega_radps,
        "wheels": { "left_mps": s.wheels.0, "right_mps": s.wheels.1 },
        "s_d_m": s.s_d_m,
        "lateral_error_m": s.lateral_error_m,
        "lambda": s.lambda,
        "stick": { "fx": s.stick.fx, "fy": s.stick.fy, "age_ms": num(s.age_ms) },
        "feedback": { "fx": s.feedback[0], "fy": s.feedback[1] },
        "feedback_on": feedback_on,
        "safety": s.safety.as_str(),
        "danger": s.danger,
        "client": client,
        "sonar_m": sonar.iter().map(|&r| num(r)).collect::<Vec<_>>(),
        "loop": {
            "rate_hz": s.rate_hz,
            "period_p50_us": s.period_us[0],
            "period_p99_us": s.period_us[1],
            "period_max_us": s.period_us[2],
            "overruns": s.overruns,
        },
        "server_ms": wall_ms(),
    })
}

/// The latest state, or an error object while it is being written.
pub fn current(st: &WebState) -> Value {
    let sonar = st.shared.sonar.read_retry().map(|(a, _)| a);
    let ranges: &[f64] = match &sonar {
        Some(a) => {
            let n = (a[0] as usize).min(a.len() - 1);
            &a[1..=n]
        }
        None => &[],
    };
    match st.shared.state.read_retry() {
        Some((a, version)) if version > 0 => state_json(
            &LiveState::from_array(&a),
            st.driver.address().map(|a| a.to_string()),
            ranges,
            !st.shared.feedback_off.load(Ordering::Relaxed),
        ),
        _ => {
            json!({ "error": "the state is being written or the loop has not started; try again" })
        }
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
