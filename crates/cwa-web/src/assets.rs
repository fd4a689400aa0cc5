//! The GUI's files, compiled into the binary (no CDN, no build step: the
//! machines that run it may be offline).

use axum::http::header;
use axum::response::IntoResponse;

/// The page.
pub const INDEX_HTML: &str = include_str!("../assets/index.html");
/// Its script.
pub const APP_JS: &str = include_str!("../assets/app.js");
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

/// `GET /app.js`.
pub async fn app_js() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
        APP_JS,
    )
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
