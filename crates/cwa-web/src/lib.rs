//! The live system's HTTP side: the GUI (issue 11) and the state for
//! others (issue 10), on axum.
//!
//! - `GET /` and its assets: the GUI, a page with no build step and no CDN
//!   (its files are compiled into the binary, [`assets`]);
//! - `GET /state`, and the WebSocket `/ws` streaming the same object every
//!   25 ms ([`state`]);
//! - the WebSocket `/link`: the link's protocol (docs/PROTOCOL.md) for the
//!   page, one message a frame, under the same rules as a TCP joystick
//!   ([`link_ws`]);
//! - `GET /scene`: the path, the world, the footprint and the ring to draw
//!   ([`scene`]);
//! - `/api/…`: mode, `β`, force feedback, the initial pose ([`api`]), the
//!   path files ([`paths`]) and walk-through programming ([`wtp`]).
//!
//! The state is read from the loop's lock-free slots and requests go to
//! the loop by a channel it drains between two cycles: nothing here can
//! make the control loop wait.
#![warn(missing_docs)]

pub mod api;
pub mod assets;
pub mod link_ws;
pub mod paths;
pub mod scene;
pub mod state;
pub mod wtp;

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use cwa_link::server::{Driver, ServerConfig};
use cwa_runtime::live::{Request, Shared};
use serde_json::json;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Duration;

pub use scene::Scene;
pub use state::state_json;

/// What the handlers share.
#[derive(Clone)]
pub struct WebState {
    /// The loop's slots.
    pub shared: Arc<Shared>,
    /// Who drives.
    pub driver: Arc<Driver>,
    /// The link's settings (for `/link`).
    pub link: ServerConfig,
    /// Requests to the loop, applied between two cycles.
    pub requests: std::sync::mpsc::Sender<Request>,
    /// What is being driven: path, world, chair, parameters.
    pub scene: Arc<Mutex<Scene>>,
    /// The folder of path files (`--paths`).
    pub paths_dir: PathBuf,
    /// The walk-through recording, if one runs.
    pub wtp: Arc<Mutex<wtp::Recording>>,
}

impl WebState {
    /// The state for `shared`, `driver` and `scene`; requests go to
    /// `requests`, path files live in `paths_dir`.
    pub fn new(
        shared: Arc<Shared>,
        driver: Arc<Driver>,
        link: ServerConfig,
        requests: std::sync::mpsc::Sender<Request>,
        scene: Scene,
        paths_dir: PathBuf,
    ) -> Self {
        Self {
            shared,
            driver,
            link,
            requests,
            scene: Arc::new(Mutex::new(scene)),
            paths_dir,
            wtp: Arc::new(Mutex::new(wtp::Recording::default())),
        }
    }

    /// Sends a request to the loop.
    fn request(&self, r: Request) -> Result<(), Response> {
        self.requests.send(r).map_err(|_| {
            error(
                StatusCode::SERVICE_UNAVAILABLE,
                "the control loop has stopped",
                None,
            )
        })
    }
}

/// An error reply: `{"error": …, "index": …}` (the control point at
/// fault, for the editor).
pub fn error(status: StatusCode, message: impl Into<String>, index: Option<usize>) -> Response {
    (
        status,
        Json(json!({ "error": message.into(), "index": index })),
    )
        .into_response()
}

/// The router.
pub fn router(st: WebState) -> Router {
    Router::new()
        .route("/", get(assets::index))
        .route("/app.js", get(assets::app_js))
        .route("/style.css", get(assets::style_css))
        .route("/state", get(state::get_state))
        .route("/ws", get(state::ws))
        .route("/link", get(link_ws::link))
        .route("/scene", get(scene::get_scene))
        .route("/api/mode", post(api::set_mode))
        .route("/api/beta", post(api::set_beta))
        .route("/api/feedback", post(api::set_feedback))
        .route("/api/reset", post(api::reset))
        .route("/api/paths", get(paths::list))
        .route("/api/paths/preview", post(paths::preview))
        .route("/api/paths/{name}", get(paths::get_path).put(paths::save))
        .route("/api/paths/{name}/select", post(paths::select))
        .route("/api/wtp/start", post(wtp::start))
        .route("/api/wtp/stop", post(wtp::stop))
        .with_state(st)
}

/// Serves the router on `listener` until the loop's stop flag is set.
pub async fn serve(listener: tokio::net::TcpListener, st: WebState) -> std::io::Result<()> {
    let stop = st.shared.clone();
    axum::serve(
        listener,
        router(st).into_make_service_with_connect_info::<SocketAddr>(),
    )
    .with_graceful_shutdown(async move {
        while !stop.stop.load(Ordering::Relaxed) {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    })
    .await
}
