//! The live system's HTTP side: the GUI and the state for others, on axum
//! behind hyper, with every request checked before it does anything.
//!
//! - `GET /` and its assets: the GUI, a page with no build step and no CDN
//!   (its files are compiled into the binary, [`assets`]);
//! - `GET /state`, and the WebSocket `/ws` streaming the same object every
//!   25 ms ([`state`]);
//! - the WebSocket `/link`: the link's protocol (docs/PROTOCOL.md) for the
//!   page, one message a frame, under the same rules as a TCP joystick
//!   ([`link_ws`]);
//! - `GET /scene`: the path, the world, the footprint and the ring to draw
//!   ([`scene`]), and `GET /map.png`, the occupancy map under them
//!   ([`map_image`]);
//! - `/api/…`: mode, `β`, force feedback, the initial pose ([`api`]), the
//!   path files ([`paths`], on disk in [`library`]) and walk-through
//!   programming ([`wtp`]), and a path planned on the map to a goal
//!   ([`plan_api`]).
//!
//! Trust ([`guard`], docs/SECURITY.md): every request must name this
//! server as its `Host`; WebSocket upgrades and changes must come from its
//! own origin, changes as JSON; everything but the page's static files
//! needs the run's token (a bearer header, or on a WebSocket upgrade the
//! subprotocol `cwa.token.TOKEN`; never a cookie). Load ([`server`]): connections, watchers
//! and heavy jobs are capped, headers and handshakes have deadlines, a
//! client that does not read is dropped, heavy work runs off the async
//! threads ([`heavy`]).
//!
//! The state is read from the loop's lock-free slots and requests go to
//! the loop by a channel it drains between two cycles: nothing here can
//! make the control loop wait.

pub mod api;
pub mod assets;
pub mod guard;
pub mod heavy;
pub mod library;
pub mod link_ws;
pub mod map_image;
pub mod paths;
pub mod plan_api;
pub mod scene;
pub mod server;
pub mod state;
pub mod state_view;
pub mod ws;
pub mod wtp;

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use cwa_link::server::ServerConfig;
use cwa_net::{HostRule, Token};
use cwa_runtime::live::Driver;
use cwa_runtime::live::{Request, Shared};
use cwa_runtime::Change;
use cwa_runtime::RuntimeError;
use serde_json::json;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

pub use scene::Scene;
pub use server::serve;
pub use state_view::{state_schema, StateView};

/// The web side's caps and deadlines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WebLimits {
    /// Open `/ws` streams at most, and `/link` pages at most
    /// (`--max-watchers`, each).
    pub max_watchers: usize,
    /// Open HTTP connections at most; more are answered 503 at once.
    pub max_connections: usize,
    /// A request's headers (and a TLS handshake) must arrive within this.
    pub header_within: Duration,
    /// A WebSocket message that cannot be sent for this long (a client
    /// that does not read) drops the client.
    pub send_within: Duration,
    /// WebSocket clients are pinged this often …
    pub ping_every: Duration,
    /// … and dropped after this many pings unanswered.
    pub missed_pongs: u32,
    /// A `/link` page must say hello within this of its upgrade.
    pub hello_within: Duration,
}

impl Default for WebLimits {
    fn default() -> Self {
        Self {
            max_watchers: 16,
            max_connections: 4096,
            header_within: Duration::from_secs(5),
            send_within: Duration::from_secs(2),
            ping_every: Duration::from_secs(1),
            missed_pongs: 3,
            hello_within: cwa_link::server::HELLO_WITHIN,
        }
    }
}

/// Who may use the web side, and how it is reached.
#[derive(Debug, Clone)]
pub struct WebTrust {
    /// The run's token.
    pub token: Arc<Token>,
    /// The server's own hosts and origin.
    pub hosts: HostRule,
}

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
    pub paths: Arc<library::PathLibrary>,
    /// The walk-through recording, if one runs.
    pub wtp: Arc<Mutex<wtp::Recording>>,
    /// Who may come in.
    pub trust: Arc<WebTrust>,
    /// Caps and deadlines.
    pub limits: WebLimits,
    /// `/ws` streams open.
    pub watchers: Arc<cwa_net::gate::Cap>,
    /// `/link` pages open.
    pub pages: Arc<cwa_net::gate::Cap>,
    /// Heavy jobs running, one per client at a time.
    pub heavy: Arc<heavy::HeavyJobs>,
    /// The scene's map as a PNG, encoded once at the start (or why it
    /// could not be); `None` without a map.
    pub map_png: Option<Result<axum::body::Bytes, String>>,
}

impl WebState {
    /// The state for `shared`, `driver` and `scene`; requests go to
    /// `requests`, path files live in `paths_dir`; `trust` and `limits`
    /// say who may come in and how much.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        shared: Arc<Shared>,
        driver: Arc<Driver>,
        link: ServerConfig,
        requests: std::sync::mpsc::Sender<Request>,
        scene: Scene,
        paths_dir: PathBuf,
        trust: WebTrust,
        limits: WebLimits,
    ) -> Self {
        let map_png = scene.map.as_deref().map(|g| {
            map_image::encode_png(g)
                .map(axum::body::Bytes::from)
                .map_err(|e| e.to_string())
        });
        Self {
            shared,
            driver,
            link,
            requests,
            scene: Arc::new(Mutex::new(scene)),
            paths: Arc::new(library::PathLibrary::new(paths_dir)),
            wtp: Arc::new(Mutex::new(wtp::Recording::default())),
            trust: Arc::new(trust),
            limits,
            watchers: cwa_net::gate::Cap::new(limits.max_watchers),
            pages: cwa_net::gate::Cap::new(limits.max_watchers),
            heavy: Arc::new(heavy::HeavyJobs::default()),
            map_png,
        }
    }

    /// Asks the loop for `change` and waits for its answer (the loop
    /// answers between two cycles; at most 2 s). A refusal reaches the
    /// caller with the loop's reason: 409 for a chair that moves, 422 for
    /// a parameter out of range, 503 when the loop has stopped.
    pub(crate) async fn ask(&self, change: Change) -> Result<(), Response> {
        let stopped = || {
            error(
                StatusCode::SERVICE_UNAVAILABLE,
                "the control loop has stopped",
                None,
            )
        };
        let (request, answer) = Request::ask(change);
        self.requests.send(request).map_err(|_| stopped())?;
        let deadline = tokio::time::Instant::now() + std::time::Duration::from_secs(2);
        loop {
            match answer.try_recv() {
                Ok(Ok(())) => return Ok(()),
                Ok(Err(e)) => {
                    let status = match e {
                        RuntimeError::Moving => StatusCode::CONFLICT,
                        _ => StatusCode::UNPROCESSABLE_ENTITY,
                    };
                    return Err(error(status, e.to_string(), None));
                }
                Err(std::sync::mpsc::TryRecvError::Disconnected) => return Err(stopped()),
                Err(std::sync::mpsc::TryRecvError::Empty) => {}
            }
            if tokio::time::Instant::now() >= deadline {
                return Err(error(
                    StatusCode::SERVICE_UNAVAILABLE,
                    "the control loop did not answer within 2 s",
                    None,
                ));
            }
            tokio::time::sleep(std::time::Duration::from_millis(2)).await;
        }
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

/// The router, with the trust checks of [`guard`] in front of every
/// route.
pub fn router(st: WebState) -> Router {
    Router::new()
        .route("/", get(assets::index))
        .route("/js/{file}", get(assets::module))
        .route("/style.css", get(assets::style_css))
        .route("/favicon.ico", get(assets::favicon))
        .route("/state", get(state::get_state))
        .route("/ws", get(state::ws))
        .route("/link", get(link_ws::link))
        .route("/scene", get(scene::get_scene))
        .route("/map.png", get(map_image::get_map_png))
        .route(
            "/api/plan",
            post(plan_api::plan).layer(axum::extract::DefaultBodyLimit::max(
                plan_api::MAX_PLAN_BODY,
            )),
        )
        .route("/api/mode", post(api::set_mode))
        .route("/api/beta", post(api::set_beta))
        .route("/api/params", post(api::set_params))
        .route("/api/feedback", post(api::set_feedback))
        .route("/api/reset", post(api::reset))
        .route("/api/paths", get(paths::list))
        .route("/api/paths/preview", post(paths::preview))
        .route("/api/paths/{name}", get(paths::get_path).put(paths::save))
        .route("/api/paths/{name}/select", post(paths::select))
        .route("/api/wtp/start", post(wtp::start))
        .route("/api/wtp/stop", post(wtp::stop))
        .layer(axum::middleware::from_fn_with_state(
            st.clone(),
            guard::guard,
        ))
        .with_state(st)
}
