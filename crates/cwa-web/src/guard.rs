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
//!    token, as `Authorization: Bearer TOKEN` or as the cookie the page
//!    gets when opened at `/?token=TOKEN` (HttpOnly, SameSite=Strict,
//!    Secure over TLS; named after the port, so two servers on one machine
//!    keep theirs apart). Else 401, and nothing changes.
//! 4. **JSON**: a change must be sent as `application/json`; else 415 (a
//!    cross-site form or `text/plain` request can carry none).

use crate::WebState;
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde_json::json;

/// The page's static files: served without the token.
pub const STATIC_PATHS: [&str; 4] = ["/", "/app.js", "/style.css", "/favicon.ico"];

/// The cookie's name for the server on `port`.
pub fn cookie_name(port: u16) -> String {
    format!("cwa_token_{port}")
}

fn refuse(status: StatusCode, message: String) -> Response {
    (status, Json(json!({ "error": message }))).into_response()
}

/// The token a request shows: its bearer header, else its cookie.
fn shown_token<'a>(headers: &'a HeaderMap, cookie: &str) -> Option<&'a str> {
    if let Some(v) = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
    {
        return v.strip_prefix("Bearer ").map(str::trim);
    }
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .filter_map(|kv| kv.trim().split_once('='))
        .find(|(k, _)| *k == cookie)
        .map(|(_, v)| v)
}

/// The `token` parameter of a query string, if any.
fn query_token(query: Option<&str>) -> Option<&str> {
    query?
        .split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == "token")
        .map(|(_, v)| v)
}

fn is_websocket(headers: &HeaderMap) -> bool {
    headers
        .get(header::UPGRADE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.eq_ignore_ascii_case("websocket"))
}

/// The middleware (see the module's docs).
pub async fn guard(State(st): State<WebState>, req: Request, next: Next) -> Response {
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
    let cookie = cookie_name(hosts.port());
    let path = req.uri().path();
    if STATIC_PATHS.contains(&path) {
        // Opening the page with ?token= hands it the cookie.
        let given = (path == "/")
            .then(|| query_token(req.uri().query()))
            .flatten()
            .map(str::to_string);
        let Some(t) = given else {
            return next.run(req).await;
        };
        if !st.trust.token.matches(&t) {
            return (
                StatusCode::UNAUTHORIZED,
                [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
                "<!doctype html><title>CWA: wrong token</title><p>This address's token is not \
                 this server's. Open the address that <code>cwa serve</code> printed \
                 (<code>open …/?token=…</code>).</p>",
            )
                .into_response();
        }
        let secure = if hosts.scheme() == "https" {
            "; Secure"
        } else {
            ""
        };
        let mut resp = next.run(req).await;
        let value = format!("{cookie}={t}; Path=/; HttpOnly; SameSite=Strict{secure}");
        if let Ok(v) = HeaderValue::from_str(&value) {
            resp.headers_mut().append(header::SET_COOKIE, v);
        }
        return resp;
    }
    let authorised = shown_token(headers, &cookie).is_some_and(|t| st.trust.token.matches(t));
    if !authorised {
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
    fn tokens_are_found_in_the_header_the_cookie_and_the_query() {
        let mut h = HeaderMap::new();
        h.insert(
            header::COOKIE,
            HeaderValue::from_static("a=1; cwa_token_8080=abc; b=2"),
        );
        assert_eq!(shown_token(&h, "cwa_token_8080"), Some("abc"));
        assert_eq!(shown_token(&h, "cwa_token_8081"), None);
        h.insert(
            header::AUTHORIZATION,
            HeaderValue::from_static("Bearer xyz"),
        );
        assert_eq!(shown_token(&h, "cwa_token_8080"), Some("xyz"));
        h.insert(header::AUTHORIZATION, HeaderValue::from_static("Basic xyz"));
        assert_eq!(shown_token(&h, "cwa_token_8080"), None);
        assert_eq!(query_token(Some("a=1&token=t0k")), Some("t0k"));
        assert_eq!(query_token(Some("tokens=1")), None);
        assert_eq!(query_token(None), None);
    }
}
