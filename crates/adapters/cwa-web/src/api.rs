//! `/api/mode`, `/api/beta`, `/api/params`, `/api/feedback`, `/api/reset`: the GUI's
//! control-mode and initialisation zones. Each change goes to the loop and
//! takes effect between two cycles.

use crate::{error, WebState};
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use cwa_control::{Mode, Pose2};
use cwa_runtime::live::LiveState;
use cwa_runtime::{Change, ParamPatch};
use serde::Deserialize;
use serde_json::json;
use std::sync::atomic::Ordering;

/// `{"mode": "free" | "constrained" | "elastic" | "auto"}`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeBody {
    /// The mode.
    pub mode: String,
}

/// `POST /api/mode`.
pub async fn set_mode(State(st): State<WebState>, Json(b): Json<ModeBody>) -> Response {
    let mode: Mode = match b.mode.parse() {
        Ok(m) => m,
        Err(_) => {
            return error(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!(
                    "mode: expected free, constrained, elastic or auto, got {:?}",
                    b.mode
                ),
                None,
            )
        }
    };
    match st.ask(Change::Mode(mode)).await {
        Ok(()) => Json(json!({ "mode": mode.as_str() })).into_response(),
        Err(r) => r,
    }
}

/// `{"beta": β}`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BetaBody {
    /// The elastic coefficient's scale `β` (eq. 3.24), ≥ 0.
    pub beta: f64,
}

/// `POST /api/beta`: `β` changed on the parameters in effect when the
/// loop applies it (a patch, [`Change::Patch`]: a change of another field
/// meanwhile is kept), checked by the loop (a refusal comes back with its
/// reason); the reply gives the steady offset at full push,
/// `l_max = β F_ymax / P` (eq. 3.24), of the set in effect after it.
pub async fn set_beta(State(st): State<WebState>, Json(b): Json<BetaBody>) -> Response {
    let patch = ParamPatch {
        beta: Some(b.beta),
        ..ParamPatch::default()
    };
    patch_params(&st, patch).await
}

/// `{"beta"?: β, "auto_speed_mps"?: v}`: the fields to change (at least
/// one).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamsBody {
    /// The elastic coefficient's scale `β` (eq. 3.24), ≥ 0.
    pub beta: Option<f64>,
    /// The forward speed in Auto mode, m/s, in `[0, 10]`.
    pub auto_speed_mps: Option<f64>,
}

/// `POST /api/params`: the fields given changed on the parameters in
/// effect when the loop applies them ([`Change::Patch`]); the reply is
/// as for `/api/beta`, with the Auto mode's speed.
pub async fn set_params(State(st): State<WebState>, Json(b): Json<ParamsBody>) -> Response {
    if b.beta.is_none() && b.auto_speed_mps.is_none() {
        return error(
            StatusCode::UNPROCESSABLE_ENTITY,
            "give at least one of beta, auto_speed_mps",
            None,
        );
    }
    let patch = ParamPatch {
        beta: b.beta,
        auto_speed_mps: b.auto_speed_mps,
    };
    patch_params(&st, patch).await
}

/// Asks the loop for `patch` and replies with the set in effect after it
/// (the loop's answer comes once it is applied; the set is read from the
/// loop's state, published at the end of that cycle).
async fn patch_params(st: &WebState, patch: ParamPatch) -> Response {
    if let Err(r) = st.ask(Change::Patch(patch)).await {
        return r;
    }
    let Some(now) = latest(st) else {
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "the loop has not started",
            None,
        );
    };
    // The state may predate the cycle that applied the patch by one
    // cycle: the reply says the patched fields as asked.
    let p = patch.applied_to(&now.params);
    Json(json!({
        "beta": p.elastic.beta,
        "auto_speed_mps": p.auto_speed_mps,
        "l_max_m": p.l_max_m(),
    }))
    .into_response()
}

/// `{"on": bool}`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedbackBody {
    /// Force feedback on the joystick.
    pub on: bool,
}

/// `POST /api/feedback`: the joystick's force on or off (the force is
/// still computed and shown).
pub async fn set_feedback(State(st): State<WebState>, Json(b): Json<FeedbackBody>) -> Response {
    st.shared.feedback_off.store(!b.on, Ordering::Relaxed);
    Json(json!({ "on": b.on })).into_response()
}

/// `{"x_m", "y_m", "heading_rad"}`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseBody {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// Heading, rad.
    pub heading_rad: f64,
}

/// The latest state, if any.
pub(crate) fn latest(st: &WebState) -> Option<LiveState> {
    st.shared.latest()
}

/// Asks the loop to restart from `pose` (on `path`, if any) and waits for
/// the loop's answer. Refused while the chair moves.
pub(crate) async fn restart(
    st: &WebState,
    path: Option<std::sync::Arc<cwa_path::GuidePath>>,
    pose: Pose2,
) -> Result<(), Response> {
    if !pose.is_finite() || pose.x_m.abs() > 1e6 || pose.y_m.abs() > 1e6 {
        return Err(error(
            StatusCode::UNPROCESSABLE_ENTITY,
            "the pose must be finite and within 1000 km",
            None,
        ));
    }
    let moving = latest(st).is_none_or(|s| s.command.v_mps != 0.0 || s.command.omega_radps != 0.0);
    if moving {
        return Err(error(
            StatusCode::CONFLICT,
            "stop the chair first: a reset or a new path is taken only at rest",
            None,
        ));
    }
    st.ask(Change::Restart { path, pose }).await
}

/// `POST /api/reset`: the chair at a new initial pose (at rest only).
pub async fn reset(State(st): State<WebState>, Json(b): Json<PoseBody>) -> Response {
    let pose = Pose2::new(b.x_m, b.y_m, b.heading_rad);
    match restart(&st, None, pose).await {
        Ok(()) => Json(json!({ "x_m": b.x_m, "y_m": b.y_m, "heading_rad": b.heading_rad }))
            .into_response(),
        Err(r) => r,
    }
}
