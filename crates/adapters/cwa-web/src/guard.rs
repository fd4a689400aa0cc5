//! The checks in front of every route, in this order:
//!
//! 1. **Host**: the `Host` header must be one of this server's names with
//!    its port ([`cwa_net::HostRule`]); else 403. This closes DNS
//!    rebinding (a stranger's name resolving to 127.0.0.1).
//! 2. **Origin**: a WebSocket upgrade or a request that changes something
//!    (any method but GET, HEAD, OPTIONS) whose `Origin` is present and not
//!    this server's own gets 403: a page of another site in the user's
//!    browser cannot drive or change the chair. No CORS headers are ever
//!    sent.
//! 3. **Token**: everything but the page's static files needs the run's
//!    token, as `Authorization: Bearer TOKEN`, or, on a WebSocket upgrade
//!    (where a browser cannot set that header), as the subprotocol
//!    `cwa.token.TOKEN` that the server echoes. Else 401, and nothing
//!    changes. No cookie is ever set or read: a browser sends a host's
//!    cookies to every port of it, so any other program listening on
//!    127.0.0.1 would receive the token. The page opened at
//!    `/?token=TOKEN` keeps the token in its tab's session storage (scoped
//!    to this origin, port included) and drops it from the address bar.
//! 4. **JSON**: a change must be sent as `application/json`; else 415 (a
//!    cross-site form or `text/plain` request can carry none).

use crate::WebState;
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::json;

/// The page's static files: served without the token (and the page's
/// modules, `/js/NAME.js`: [`is_static`]).
pub const STATIC_PATHS: [&str; 3] = ["/", "/style.css", "/favicon.ico"];

/// Whether `path` is one of the page's static files or modules (they hold
/// nothing secret and are the same for everyone).
pub fn is_static(path: &str) -> bool {
    STATIC_PATHS.contains(&path)
        || path
            .strip_prefix("/js/")
            .is_some_and(|f| crate::assets::MODULES.iter().any(|(name, _)| *name == f))
}

/// The prefix of the WebSocket subprotocol that carries the token.
pub const TOKEN_PROTOCOL: &str = "cwa.token.";

/// The subprotocol a WebSocket upgrade offers to show `token` (the
/// server echoes it when it accepts the upgrade).
pub fn token_protocol(token: &cwa_net::Token) -> String {
    format!("{TOKEN_PROTOCOL}{}", token.expose())
}

fn refuse(status: StatusCode, message: String) -> Response {
    (status, Json(json!({ "error": message }))).into_response()
}

/// The token a request shows: its bearer header, else (a WebSocket
/// upgrade) its `cwa.token.` subprotocol.
fn shown_token(headers: &HeaderMap) -> Option<&str> {
    if let Some(v) = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
    {
        return v.strip_prefix("Bearer ").map(str::trim);
    }
    headers
        .get_all(header::SEC_WEBSOCKET_PROTOCOL)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .find_map(|p| p.trim().strip_prefix(TOKEN_PROTOCOL))
}

/// Hardening every reply carries: no framing by other sites (no
/// clickjacking), no type sniffing, no referrer (the page's address may
/// hold the token), nothing cached.
fn harden(resp: &mut Response) {
    let h = resp.headers_mut();
    for (k, v) in [
        (header::X_FRAME_OPTIONS, "DENY"),
        (header::CONTENT_SECURITY_POLICY, "frame-ancestors 'none'"),
        (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        (header::REFERRER_POLICY, "no-referrer"),
        (header::CACHE_CONTROL, "no-store"),
    ] {
        h.insert(k, HeaderValue::from_static(v));
    }
}

fn is_websocket(headers: &HeaderMap) -> bool {
    headers
        .get(header::UPGRADE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.eq_ignore_ascii_case("websocket"))
}

/// The middleware (see the module's docs).
pub async fn guard(State(st): State<WebState>, req: Request, next: Next) -> Response {
    let mut resp = check(st, req, next).await;
    harden(&mut resp);
    resp
}

async fn check(st: WebState, req: Request, next: Next) -> Response {
    let hosts = &st.trust.hosts;
    let headers = req.headers();
    let host = headers
        .get(header::HOST)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    if !hosts.allows_host(host) {
        return refuse(
            StatusCode::FORBIDDEN,
            format!(
                "Host {host:?} is not this server's name: open {}://127.0.0.1:{}/ (or name the \
                 host with --allow-host)",
                hosts.scheme(),
                hosts.port()
            ),
        );
    }
    let changes = !matches!(*req.method(), Method::GET | Method::HEAD | Method::OPTIONS);
    if changes || is_websocket(headers) {
        if let Some(origin) = headers.get(header::ORIGIN) {
            let o = origin.to_str().unwrap_or("");
            if !hosts.allows_origin(o) {
                return refuse(
                    StatusCode::FORBIDDEN,
                    format!("origin {o:?} is not this server's: refused"),
                );
            }
        }
    }
    if is_static(req.uri().path()) {
        return next.run(req).await;
    }
    let authorised = shown_token(headers).is_some_and(|t| st.trust.token.matches(t));
    if authorised {
        // The connection has shown the token: it keeps its place.
        if let Some(t) = req.extensions().get::<cwa_net::Ticket>() {
            t.welcome();
        }
    } else {
        return refuse(
            StatusCode::UNAUTHORIZED,
            "this needs the run's token: open the address `cwa serve` printed (…/?token=…), or \
             send Authorization: Bearer TOKEN"
                .into(),
        );
    }
    if changes {
        let json = headers
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| {
                v.split(';')
                    .next()
                    .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json"))
            });
        if !json {
            return refuse(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "changes are sent as Content-Type: application/json".into(),
            );
        }
    }
    next.run(req).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_found_in_the_bearer_header_and_the_subprotocol_only() {
        let mut h = HeaderMap::new();
        h.insert(
            header::COOKIE,
            HeaderValue::from_static("cwa_token_8080=abc"),
        );
        assert_eq!(shown_token(&h), None, "cookies are never read");
        h.insert(
            header::SEC_WEBSOCKET_PROTOCOL,
            HeaderValue::from_static("chat, cwa.token.xyz"),
        );
        assert_eq!(shown_token(&h), Some("xyz"));
        h.insert(
            header::AUTHORIZATION,
            HeaderValue::from_static("Bearer abc"),
        );
        assert_eq!(shown_token(&h), Some("abc"));
        h.insert(header::AUTHORIZATION, HeaderValue::from_static("Basic abc"));
        assert_eq!(shown_token(&h), None);
    }
}
