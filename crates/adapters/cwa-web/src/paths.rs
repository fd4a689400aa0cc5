//! The motion-guidance and edit zones: the folder of path files
//! ([`crate::library`]), a live preview of an edited path, saving
//! (atomic, the previous version kept as `NAME.toml.bak`), and choosing
//! the path to follow. Each request's file and geometry work runs as a
//! heavy job ([`crate::heavy`]).

use crate::library::{check_name, LibraryError};
use crate::{error, WebState};
use axum::extract::{ConnectInfo, Path as UrlPath, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use cwa_path::{GuidePath, PathFile, PathFormat, Vec2};
use serde::Deserialize;
use serde_json::json;
use std::net::SocketAddr;
use std::sync::Arc;

/// The most control points a request may carry.
pub const MAX_POINTS: usize = 10_000;

fn library_error(e: LibraryError) -> Response {
    let status = match e {
        LibraryError::BadName(_) => StatusCode::UNPROCESSABLE_ENTITY,
        LibraryError::NotFound(_) => StatusCode::NOT_FOUND,
        LibraryError::Invalid { .. } => StatusCode::UNPROCESSABLE_ENTITY,
        LibraryError::Quota(_) => StatusCode::INSUFFICIENT_STORAGE,
        LibraryError::Symlink(_) | LibraryError::Linked(_) | LibraryError::NotAFile(_) => {
            StatusCode::FORBIDDEN
        }
        LibraryError::Io(_) => StatusCode::INTERNAL_SERVER_ERROR,
    };
    error(status, e.to_string(), None)
}

/// The control points of a request, with the path they make, or the error
/// naming the point at fault.
fn build(points: &[[f64; 2]]) -> Result<GuidePath, Response> {
    if points.len() > MAX_POINTS {
        return Err(error(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!("at most {MAX_POINTS} control points"),
            None,
        ));
    }
    let pts: Vec<Vec2> = points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
    GuidePath::new(&pts).map_err(|e| {
        error(
            StatusCode::UNPROCESSABLE_ENTITY,
            e.to_string(),
            e.point_index(),
        )
    })
}

/// `{"control_points": [[x, y], …]}`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointsBody {
    /// Control points, m, world frame.
    pub control_points: Vec<[f64; 2]>,
}

/// `GET /api/paths`: the names of the path files, and the path followed.
pub async fn list(
    State(st): State<WebState>,
    ConnectInfo(addr): ConnectInfo<SocketAddr>,
) -> Response {
    let lib = st.paths.clone();
    let names = match st
        .heavy
        .run(addr.ip(), move || lib.list().map_err(library_error))
        .await
    {
        Ok(n) => n,
        Err(r) => return r,
    };
    let current = st
        .scene
        .lock()
        .map(|s| s.path_name.clone())
        .unwrap_or_default();
    Json(json!({ "paths": names, "current": current })).into_response()
}

/// `GET /api/paths/{name}`.
pub async fn get_path(
    State(st): State<WebState>,
    ConnectInfo(addr): ConnectInfo<SocketAddr>,
    UrlPath(name): UrlPath<String>,
) -> Response {
    let lib = st.paths.clone();
    let n = name.clone();
    match st
        .heavy
        .run(addr.ip(), move || lib.read(&n).map_err(library_error))
        .await
    {
        Ok(f) => Json(json!({ "name": name, "control_points": f.control_points })).into_response(),
        Err(r) => r,
    }
}

/// `POST /api/paths/preview`: the curve of these control points, sampled
/// every 5 cm, or why they make no path (with the point at fault).
pub async fn preview(
    State(st): State<WebState>,
    ConnectInfo(addr): ConnectInfo<SocketAddr>,
    Json(b): Json<PointsBody>,
) -> Response {
    let job = move || {
        let path = build(&b.control_points)?;
        Ok(json!({
            "samples": crate::scene::path_samples(&path, 0.05),
            "length_m": path.length_m(),
        }))
    };
    match st.heavy.run(addr.ip(), job).await {
        Ok(v) => Json(v).into_response(),
        Err(r) => r,
    }
}

/// `PUT /api/paths/{name}`: saves a valid path as `NAME.toml`, atomically;
/// an older version is kept as `NAME.toml.bak`.
pub async fn save(
    State(st): State<WebState>,
    ConnectInfo(addr): ConnectInfo<SocketAddr>,
    UrlPath(name): UrlPath<String>,
    Json(b): Json<PointsBody>,
) -> Response {
    if let Err(e) = check_name(&name) {
        return library_error(e);
    }
    let lib = st.paths.clone();
    let n = name.clone();
    let count = b.control_points.len();
    let job = move || {
        let path = build(&b.control_points)?;
        let text = PathFile::from_path(&path, Some(n.clone()))
            .to_text(PathFormat::Toml)
            .map_err(|e| error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string(), None))?;
        lib.save(&n, &text).map_err(library_error)
    };
    match st.heavy.run(addr.ip(), job).await {
        Ok(()) => Json(json!({ "saved": name, "control_points": count })).into_response(),
        Err(r) => r,
    }
}

/// `POST /api/paths/{name}/select`: follow this path from where the chair
/// stands (at rest only).
pub async fn select(
    State(st): State<WebState>,
    ConnectInfo(addr): ConnectInfo<SocketAddr>,
    UrlPath(name): UrlPath<String>,
) -> Response {
    let lib = st.paths.clone();
    let n = name.clone();
    let job = move || {
        let file = lib.read(&n).map_err(library_error)?;
        build(&file.control_points)
    };
    let path = match st.heavy.run(addr.ip(), job).await {
        Ok(p) => Arc::new(p),
        Err(r) => return r,
    };
    let Some(now) = crate::api::latest(&st) else {
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "the loop has not started",
            None,
        );
    };
    if let Err(r) = crate::api::restart(&st, Some(path.clone()), now.pose).await {
        return r;
    }
    if let Ok(mut sc) = st.scene.lock() {
        sc.path = path;
        sc.path_name = name.clone();
    }
    Json(json!({ "current": name })).into_response()
}
