//! The live system's HTTP side (issue 10): `GET /state` returns the loop's
//! latest state as JSON, and a WebSocket at `/ws` streams the same object
//! at 30 Hz or more. The state is read from the loop's lock-free state slot;
//! nothing here can make the control loop wait.
#![warn(missing_docs)]

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::response::IntoResponse;
use axum::routing::get;
use axum::{Json, Router};
use cwa_link::server::Driver;
use cwa_runtime::live::{LiveState, Shared};
use serde_json::{json, Value};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

/// What the handlers read.
#[derive(Clone)]
pub struct WebState {
    /// The loop's slots.
    pub shared: Arc<Shared>,
    /// Who drives.
    pub driver: Arc<Driver>,
}

/// The state as `/state` and `/ws` send it (the fields of issue 10).
pub fn state_json(s: &LiveState, client: Option<String>) -> Value {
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
        "safety": s.safety.as_str(),
        "danger": s.danger,
        "client": client,
        "loop": {
            "rate_hz": s.rate_hz,
            "period_p50_us": s.period_us[0],
            "period_p99_us": s.period_us[1],
            "period_max_us": s.period_us[2],
            "overruns": s.overruns,
        },
    })
}

fn current(st: &WebState) -> Value {
    match st.shared.state.read_retry() {
        Some((a, _)) => state_json(
            &LiveState::from_array(&a),
            st.driver.address().map(|a| a.to_string()),
        ),
        None => json!({ "error": "the state is being written; try again" }),
    }
}

async fn get_state(State(st): State<WebState>) -> Json<Value> {
    Json(current(&st))
}

async fn ws(State(st): State<WebState>, up: WebSocketUpgrade) -> impl IntoResponse {
    up.on_upgrade(move |socket| stream(socket, st))
}

/// Sends the state every 25 ms (40 Hz) until the client leaves or the loop
/// stops.
async fn stream(mut socket: WebSocket, st: WebState) {
    let mut tick = tokio::time::interval(Duration::from_millis(25));
    loop {
        tick.tick().await;
        if st.shared.stop.load(Ordering::Relaxed) {
            break;
        }
        let text = current(&st).to_string();
        if socket.send(Message::Text(text.into())).await.is_err() {
            break;
        }
    }
}

/// The router: `GET /state`, `GET /ws`.
pub fn router(st: WebState) -> Router {
    Router::new()
        .route("/state", get(get_state))
        .route("/ws", get(ws))
        .with_state(st)
}

/// Serves `router` on `listener` until the loop's stop flag is set.
pub async fn serve(listener: tokio::net::TcpListener, st: WebState) -> std::io::Result<()> {
    let stop = st.shared.clone();
    axum::serve(listener, router(st))
        .with_graceful_shutdown(async move {
            while !stop.stop.load(Ordering::Relaxed) {
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        })
        .await
}
