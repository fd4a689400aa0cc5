//! Walk-through programming (section 3.4, Fig. 3.5): record the chair's
//! trail while driving, then make control points of it for the editor.
//!
//! Driven in Free Mode (or any mode but Elastic), the trail, thinned to one
//! point every `every_m`, becomes the control points (the thesis's
//! method), or a least-squares fit with `fit` control points and smoothing
//! `smooth` does. Driven in Elastic Mode, the trail is a deviation from the
//! path followed, and renews it (Fig. 3.5c–d): the path up to the
//! deviation, the deviation, and the path on from its end.

use crate::{error, WebState};
use axum::extract::{ConnectInfo, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use cwa_control::Mode;
use cwa_path::fit::{fit_polyline, FitOptions};
use cwa_path::walkthrough::{renew, thin_by_distance};
use cwa_path::{GuidePath, PathError, Vec2};
use serde::Deserialize;
use serde_json::json;
use std::time::Duration;

/// The most trail points one recording keeps (at 1 cm spacing, 1 km).
pub const MAX_TRAIL: usize = 100_000;

/// The most control points a fit may ask for (the fit's own bound).
pub const MAX_FIT_POINTS: usize = cwa_path::fit::MAX_CONTROL_POINTS;

/// The walk-through recording's state.
#[derive(Debug, Default)]
pub struct Recording {
    active: Option<Active>,
    next_id: u64,
}

#[derive(Debug)]
struct Active {
    id: u64,
    mode: Mode,
    trail: Vec<Vec2>,
}

/// `POST /api/wtp/start`: starts recording the trail (sampled every
/// 20 ms, a point kept when the chair has moved 1 cm).
pub async fn start(State(st): State<WebState>) -> Response {
    let Some(now) = crate::api::latest(&st) else {
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "the loop has not started",
            None,
        );
    };
    let id = {
        let Ok(mut rec) = st.wtp.lock() else {
            return error(
                StatusCode::INTERNAL_SERVER_ERROR,
                "the recording is unavailable",
                None,
            );
        };
        if rec.active.is_some() {
            return error(
                StatusCode::CONFLICT,
                "a walk-through recording already runs; stop it first",
                None,
            );
        }
        rec.next_id += 1;
        let id = rec.next_id;
        rec.active = Some(Active {
            id,
            mode: now.mode,
            trail: vec![Vec2::new(now.pose.x_m, now.pose.y_m)],
        });
        id
    };
    let st2 = st.clone();
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(Duration::from_millis(20));
        loop {
            tick.tick().await;
            let pose = crate::api::latest(&st2).map(|s| s.pose);
            let Ok(mut rec) = st2.wtp.lock() else { break };
            let Some(a) = rec.active.as_mut().filter(|a| a.id == id) else {
                break;
            };
            if let Some(p) = pose.filter(|p| p.is_finite()) {
                let q = Vec2::new(p.x_m, p.y_m);
                if a.trail.last().is_none_or(|l| (q - l).norm() >= 0.01)
                    && a.trail.len() < MAX_TRAIL
                {
                    a.trail.push(q);
                }
            }
        }
    });
    Json(json!({ "recording": true, "mode": now.mode.as_str() })).into_response()
}

/// `{"every_m": 0.5, "fit": N, "smooth": W}` (all optional).
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StopBody {
    /// Spacing of the kept points, m (default 0.5).
    pub every_m: Option<f64>,
    /// Fit this many control points instead of thinning.
    pub fit: Option<usize>,
    /// The fit's smoothing weight (default 0).
    pub smooth: Option<f64>,
}

/// `POST /api/wtp/stop`: ends the recording and returns its control points
/// (for the editor; nothing is saved until the editor saves).
pub async fn stop(
    State(st): State<WebState>,
    ConnectInfo(addr): ConnectInfo<std::net::SocketAddr>,
    body: Option<Json<StopBody>>,
) -> Response {
    let b = body.map(|Json(b)| b).unwrap_or_default();
    let every_m = b.every_m.unwrap_or(0.5);
    if let Err(r) = admit(&st, addr.ip(), b.fit) {
        return r;
    }
    // A copy of the recording: it ends only once the job has run, so that a
    // refused request loses nothing.
    let (id, mode, trail) = match recording_copy(&st) {
        Ok(a) => a,
        Err(r) => return r,
    };
    if trail.len() < 2 {
        end_recording(&st, id);
        return error(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!(
                "the recording has {} point: drive the chair while recording",
                trail.len()
            ),
            None,
        );
    }
    let renewed = mode == Mode::Elastic;
    let path = if renewed {
        match st.scene.lock() {
            Ok(sc) => Some(sc.path.clone()),
            Err(_) => {
                return error(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    "the scene is unavailable",
                    None,
                )
            }
        }
    } else {
        None
    };
    let (fit, smooth) = (b.fit, b.smooth.unwrap_or(0.0));
    let recorded = trail.len();
    let job = move || {
        Ok(control_points(
            path.as_deref(),
            &trail,
            every_m,
            fit,
            smooth,
        ))
    };
    let points = match st.heavy.run(addr.ip(), job).await {
        Ok(p) => p,
        // Not run (refused, or no thread): the recording goes on.
        Err(r) => return r,
    };
    end_recording(&st, id);
    match points {
        Ok(p) => Json(json!({
            "control_points": p.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>(),
            "renewed": renewed,
            "recorded_points": recorded,
            "mode": mode.as_str(),
        }))
        .into_response(),
        Err(e) => error(StatusCode::UNPROCESSABLE_ENTITY, e.to_string(), None),
    }
}

/// Whether a stop request may go on: a fit of at most [`MAX_FIT_POINTS`]
/// control points, and no other heavy request of the client running; the
/// refusal otherwise.
fn admit(st: &WebState, ip: std::net::IpAddr, fit: Option<usize>) -> Result<(), Response> {
    if let Some(n) = fit.filter(|n| *n > MAX_FIT_POINTS) {
        return Err(error(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!("fit: at most {MAX_FIT_POINTS} control points, got {n}"),
            None,
        ));
    }
    if st.heavy.busy(ip) {
        return Err(error(
            StatusCode::TOO_MANY_REQUESTS,
            "one heavy request at a time: wait for the last one's answer",
            None,
        ));
    }
    Ok(())
}

/// A copy of the running recording: its id, the mode it was started in
/// and its trail; the refusal when none runs or the state is unavailable.
fn recording_copy(st: &WebState) -> Result<(u64, Mode, Vec<Vec2>), Response> {
    let active = match st.wtp.lock() {
        Ok(rec) => rec.active.as_ref().map(|a| (a.id, a.mode, a.trail.clone())),
        Err(_) => {
            return Err(error(
                StatusCode::INTERNAL_SERVER_ERROR,
                "the recording is unavailable",
                None,
            ))
        }
    };
    active.ok_or_else(|| error(StatusCode::CONFLICT, "no walk-through recording runs", None))
}

/// Ends recording `id`, if it is still the one running.
fn end_recording(st: &WebState, id: u64) {
    if let Ok(mut rec) = st.wtp.lock() {
        if rec.active.as_ref().is_some_and(|a| a.id == id) {
            rec.active = None;
        }
    }
}

/// The control points of a `trail`: with the `path` followed (Elastic
/// Mode), the path renewed by the deviation; otherwise a least-squares fit
/// of `fit` control points with smoothing `smooth`, or the trail thinned
/// to one point every `every_m`.
fn control_points(
    path: Option<&GuidePath>,
    trail: &[Vec2],
    every_m: f64,
    fit: Option<usize>,
    smooth: f64,
) -> Result<Vec<Vec2>, PathError> {
    match (path, fit) {
        (Some(path), _) => renew(path, trail, every_m),
        (None, Some(n)) => fit_polyline(
            trail,
            &FitOptions {
                control_points: n,
                smoothing: smooth,
            },
        )
        .map(|f| f.path.control_points().to_vec()),
        (None, None) => thin_by_distance(trail, every_m),
    }
}
