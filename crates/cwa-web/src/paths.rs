//! The motion-guidance and edit zones: the folder of path files
//! (`--paths DIR`), a live preview of an edited path, saving (atomic, the
//! previous version kept as `NAME.toml.bak`), and choosing the path to
//! follow.

use crate::{error, WebState};
use axum::extract::{Path as UrlPath, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use cwa_path::{GuidePath, PathFile, PathFormat, Vec2};
use serde::Deserialize;
use serde_json::json;
use std::path::PathBuf;
use std::sync::Arc;

/// A path's name: 1–64 of `A–Z a–z 0–9 _ -`, starting with a letter or
/// digit (it becomes `NAME.toml` in the folder).
pub fn check_name(name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        && name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphanumeric());
    if ok {
        Ok(())
    } else {
        Err(format!(
            "name {name:?}: use 1 to 64 letters, digits, '_' or '-', starting with a letter or digit"
        ))
    }
}

fn file_of(st: &WebState, name: &str) -> PathBuf {
    st.paths_dir.join(format!("{name}.toml"))
}

/// The control points of a request, with the path they make, or the error
/// naming the point at fault.
fn build(points: &[[f64; 2]]) -> Result<GuidePath, Response> {
    if points.len() > 10_000 {
        return Err(error(
            StatusCode::UNPROCESSABLE_ENTITY,
            "at most 10 000 control points",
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
pub async fn list(State(st): State<WebState>) -> Response {
    let mut names = Vec::new();
    if let Ok(dir) = std::fs::read_dir(&st.paths_dir) {
        for e in dir.flatten() {
            let p = e.path();
            let is_path = p
                .extension()
                .and_then(|x| x.to_str())
                .and_then(PathFormat::from_extension)
                .is_some();
            if let (true, Some(stem)) = (is_path, p.file_stem().and_then(|s| s.to_str())) {
                if check_name(stem).is_ok() {
                    names.push(stem.to_string());
                }
            }
        }
    }
    names.sort();
    names.dedup();
    let current = st
        .scene
        .lock()
        .map(|s| s.path_name.clone())
        .unwrap_or_default();
    Json(json!({ "paths": names, "current": current, "dir": st.paths_dir.display().to_string() }))
        .into_response()
}

fn read_path(st: &WebState, name: &str) -> Result<PathFile, Response> {
    check_name(name).map_err(|e| error(StatusCode::BAD_REQUEST, e, None))?;
    for (ext, format) in [("toml", PathFormat::Toml), ("json", PathFormat::Json)] {
        let f = st.paths_dir.join(format!("{name}.{ext}"));
        if f.exists() {
            let text = cwa_sim::files::read_text(&f)
                .map_err(|e| error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string(), None))?;
            return PathFile::parse(&text, format).map_err(|e| {
                error(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    format!("{}: {e}", f.display()),
                    None,
                )
            });
        }
    }
    Err(error(
        StatusCode::NOT_FOUND,
        format!("no path {name:?} in {}", st.paths_dir.display()),
        None,
    ))
}

/// `GET /api/paths/{name}`.
pub async fn get_path(State(st): State<WebState>, UrlPath(name): UrlPath<String>) -> Response {
    match read_path(&st, &name) {
        Ok(f) => Json(json!({ "name": name, "control_points": f.control_points })).into_response(),
        Err(r) => r,
    }
}

/// `POST /api/paths/preview`: the curve of these control points, sampled
/// every 5 cm, or why they make no path (with the point at fault).
pub async fn preview(Json(b): Json<PointsBody>) -> Response {
    match build(&b.control_points) {
        Ok(path) => Json(json!({
            "samples": crate::scene::path_samples(&path, 0.05),
            "length_m": path.length_m(),
        }))
        .into_response(),
        Err(r) => r,
    }
}

/// `PUT /api/paths/{name}`: saves a valid path as `NAME.toml`, atomically;
/// an older version is kept as `NAME.toml.bak`.
pub async fn save(
    State(st): State<WebState>,
    UrlPath(name): UrlPath<String>,
    Json(b): Json<PointsBody>,
) -> Response {
    if let Err(e) = check_name(&name) {
        return error(StatusCode::UNPROCESSABLE_ENTITY, e, None);
    }
    let path = match build(&b.control_points) {
        Ok(p) => p,
        Err(r) => return r,
    };
    let text = match PathFile::from_path(&path, Some(name.clone())).to_text(PathFormat::Toml) {
        Ok(t) => t,
        Err(e) => return error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string(), None),
    };
    let file = file_of(&st, &name);
    let written = (|| -> Result<(), String> {
        std::fs::create_dir_all(&st.paths_dir)
            .map_err(|e| format!("{}: {e}", st.paths_dir.display()))?;
        if file.exists() {
            let old = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            let bak = st.paths_dir.join(format!("{name}.toml.bak"));
            cwa_sim::files::write_atomic(&bak, &old).map_err(|e| e.to_string())?;
        }
        cwa_sim::files::write_atomic(&file, text.as_bytes()).map_err(|e| e.to_string())
    })();
    match written {
        Ok(()) => Json(json!({ "saved": file.display().to_string(), "control_points": b.control_points.len() })).into_response(),
        Err(e) => error(StatusCode::INTERNAL_SERVER_ERROR, e, None),
    }
}

/// `POST /api/paths/{name}/select`: follow this path from where the chair
/// stands (at rest only).
pub async fn select(State(st): State<WebState>, UrlPath(name): UrlPath<String>) -> Response {
    let file = match read_path(&st, &name) {
        Ok(f) => f,
        Err(r) => return r,
    };
    let path = match build(&file.control_points) {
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
