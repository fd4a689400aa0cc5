//! The GUI's files, compiled into the binary (no CDN, no build step: the
//! machines that run it may be offline).

use axum::extract::Path;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};

/// The page.
pub const INDEX_HTML: &str = include_str!("../assets/index.html");
/// Its script: ES modules (no build step), by file name.
pub const MODULES: &[(&str, &str)] = &[
    ("main.js", include_str!("../assets/js/main.js")),
    ("common.js", include_str!("../assets/js/common.js")),
    ("api.js", include_str!("../assets/js/api.js")),
    ("scene.js", include_str!("../assets/js/scene.js")),
    ("stream.js", include_str!("../assets/js/stream.js")),
    ("link.js", include_str!("../assets/js/link.js")),
    ("hmac.js", include_str!("../assets/js/hmac.js")),
    ("inputs.js", include_str!("../assets/js/inputs.js")),
    ("display.js", include_str!("../assets/js/display.js")),
    ("pointer.js", include_str!("../assets/js/pointer.js")),
    ("editor.js", include_str!("../assets/js/editor.js")),
    ("planner.js", include_str!("../assets/js/planner.js")),
    ("plots.js", include_str!("../assets/js/plots.js")),
    ("controls.js", include_str!("../assets/js/controls.js")),
];
/// Its style.
pub const STYLE_CSS: &str = include_str!("../assets/style.css");
/// Its icon (32 × 32 PNG: the stick seen from above).
pub const FAVICON_PNG: &[u8] = include_bytes!("../assets/favicon.png");

/// `GET /`.
pub async fn index() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
        INDEX_HTML,
    )
}

/// `GET /js/{file}`: one of [`MODULES`] (404 for any other name).
pub async fn module(Path(file): Path<String>) -> Response {
    match MODULES.iter().find(|(name, _)| *name == file) {
        Some((_, text)) => (
            [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
            *text,
        )
            .into_response(),
        None => (StatusCode::NOT_FOUND, "no such module").into_response(),
    }
}

/// `GET /style.css`.
pub async fn style_css() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/css; charset=utf-8")],
        STYLE_CSS,
    )
}

/// `GET /favicon.ico` (a PNG, which browsers take at that name), so that
/// loading the page logs no missing resource.
pub async fn favicon() -> impl IntoResponse {
    (
        [
            (header::CONTENT_TYPE, "image/png"),
            (header::CACHE_CONTROL, "max-age=86400"),
        ],
        FAVICON_PNG,
    )
}
