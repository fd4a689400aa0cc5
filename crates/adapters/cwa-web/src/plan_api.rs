//! `POST /api/plan`: a guide path planned on the scenario's map from the
//! chair's current pose (as the loop last published it) to a goal pose
//! ([`cwa_plan::plan`], docs/MAPS.md), as a heavy job ([`crate::heavy`]):
//! off the async threads, niced, one per client and bounded in all, so
//! that plans asked in a loop delay neither the driver's frames nor the
//! state stream. The answer is a preview: nothing changes until the page
//! saves it (`PUT /api/paths/{name}`) and selects it.
//!
//! Answers: 200 with the path's control points, its samples every 5 cm,
//! its length, the footprint's least clearance and the largest curvature
//! (as [`cwa_plan::check_path`] measured them every centimetre); 422 with
//! the planner's refusal (what and where) or the field at fault; 409 when
//! the scenario has no map; 503 before the loop's first cycle; 429 while
//! the client's last heavy request runs.

use crate::{error, WebState};
use axum::extract::rejection::JsonRejection;
use axum::extract::{ConnectInfo, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use cwa_plan::{PlanParams, PlanPose, Planned};
use serde::Deserialize;
use serde_json::{json, Value};
use std::net::SocketAddr;

/// The largest body `/api/plan` reads, bytes (a goal takes under 100).
pub const MAX_PLAN_BODY: usize = 4096;

/// The farthest a goal may lie from the map frame's origin, m.
pub const MAX_GOAL_M: f64 = 1e6;

/// The goal: `{"x_m", "y_m", "heading_deg"}`, map frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalBody {
    /// x, m, within ±[`MAX_GOAL_M`].
    pub x_m: f64,
    /// y, m, within ±[`MAX_GOAL_M`].
    pub y_m: f64,
    /// Heading, degrees counter-clockwise from x, within −360…360.
    pub heading_deg: f64,
}

/// `{"to": {…}}`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanBody {
    /// Where the path ends, and its heading there.
    pub to: GoalBody,
}

impl GoalBody {
    /// The goal as the planner's pose, or the field out of range named
    /// (`to.x_m`, `to.y_m`, `to.heading_deg`).
    pub fn pose(&self) -> Result<PlanPose, String> {
        for (name, v, bound) in [
            ("to.x_m", self.x_m, MAX_GOAL_M),
            ("to.y_m", self.y_m, MAX_GOAL_M),
            ("to.heading_deg", self.heading_deg, 360.0),
        ] {
            if !(v.is_finite() && v.abs() <= bound) {
                return Err(format!("{name}: must be within ±{bound}, got {v}"));
            }
        }
        Ok(PlanPose::from_deg(self.x_m, self.y_m, self.heading_deg))
    }
}

/// A plan's answer: the path (control points, samples `[x, y, s]` every
/// 5 cm), its length (m), the least clearance of the footprint to a
/// blocked cell (m, capped at the check's window) and the largest `|κ_d|`
/// (1/m) with where each is, the poses expanded and the fits tried.
pub fn planned_json(p: &Planned, from: &PlanPose, to: &PlanPose, params: &PlanParams) -> Value {
    let cp: Vec<[f64; 2]> = p.path.control_points().iter().map(|q| [q.x, q.y]).collect();
    json!({
        "from": { "x_m": from.x_m, "y_m": from.y_m, "heading_deg": from.yaw_rad.to_degrees() },
        "to": { "x_m": to.x_m, "y_m": to.y_m, "heading_deg": to.yaw_rad.to_degrees() },
        "control_points": cp,
        "samples": crate::scene::path_samples(&p.path, 0.05),
        "length_m": p.check.length_m,
        "min_clearance_m": p.check.min_clearance_m,
        "min_clearance_at": p.check.min_clearance_at,
        "max_kappa_per_m": p.check.max_kappa_per_m,
        "max_kappa_at": p.check.max_kappa_at,
        "margin_m": params.margin_m,
        "kappa_max_per_m": params.kappa_max_per_m,
        "expansions": p.expansions,
        "fits": p.fits,
    })
}

/// A body that does not parse, as the API's JSON error naming what.
fn rejected(r: JsonRejection) -> Response {
    let status = match r.status() {
        StatusCode::PAYLOAD_TOO_LARGE => StatusCode::PAYLOAD_TOO_LARGE,
        StatusCode::UNSUPPORTED_MEDIA_TYPE => StatusCode::UNSUPPORTED_MEDIA_TYPE,
        s if s.is_client_error() => s,
        _ => StatusCode::BAD_REQUEST,
    };
    let text = match status {
        StatusCode::PAYLOAD_TOO_LARGE => {
            format!("the body is larger than {MAX_PLAN_BODY} bytes")
        }
        _ => r.body_text(),
    };
    error(status, text, None)
}

/// `POST /api/plan` (see the module's docs).
pub async fn plan(
    State(st): State<WebState>,
    ConnectInfo(addr): ConnectInfo<SocketAddr>,
    body: Result<Json<PlanBody>, JsonRejection>,
) -> Response {
    let Json(b) = match body {
        Ok(b) => b,
        Err(r) => return rejected(r),
    };
    let goal = match b.to.pose() {
        Ok(g) => g,
        Err(e) => return error(StatusCode::UNPROCESSABLE_ENTITY, e, None),
    };
    let (grid, footprint, params) = match st.scene.lock() {
        Ok(sc) => (sc.map.clone(), sc.footprint, sc.plan_params),
        Err(_) => {
            return error(
                StatusCode::INTERNAL_SERVER_ERROR,
                "the scene is unavailable",
                None,
            )
        }
    };
    let Some(grid) = grid else {
        return error(
            StatusCode::CONFLICT,
            "the scenario has no map to plan on ([world] map = \"….yaml\")",
            None,
        );
    };
    let Some(now) = crate::api::latest(&st) else {
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            "the loop has not started",
            None,
        );
    };
    let from = PlanPose {
        x_m: now.pose.x_m,
        y_m: now.pose.y_m,
        yaw_rad: now.pose.heading_rad,
    };
    let job = move || match cwa_plan::plan(&grid, &footprint, &from, &goal, &params) {
        Ok(p) => Ok(planned_json(&p, &from, &goal, &params)),
        Err(e) => Err(error(StatusCode::UNPROCESSABLE_ENTITY, e.to_string(), None)),
    };
    match st.heavy.run(addr.ip(), job).await {
        Ok(v) => Json(v).into_response(),
        Err(r) => r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_goal_field_out_of_range_is_named() {
        let good = GoalBody {
            x_m: 9.5,
            y_m: 4.4,
            heading_deg: 0.0,
        };
        let p = good.pose().unwrap();
        assert_eq!((p.x_m, p.y_m, p.yaw_rad), (9.5, 4.4, 0.0));
        for (bad, field) in [
            (
                GoalBody {
                    x_m: f64::NAN,
                    ..good
                },
                "to.x_m",
            ),
            (GoalBody { y_m: 2e6, ..good }, "to.y_m"),
            (
                GoalBody {
                    heading_deg: f64::INFINITY,
                    ..good
                },
                "to.heading_deg",
            ),
            (
                GoalBody {
                    heading_deg: 361.0,
                    ..good
                },
                "to.heading_deg",
            ),
        ] {
            let e = bad.pose().unwrap_err();
            assert!(e.starts_with(field), "{field}: {e}");
        }
    }

    #[test]
    fn missing_and_unknown_fields_are_refused_by_name() {
        let e = serde_json::from_str::<PlanBody>(r#"{"to": {"x_m": 1, "y_m": 2}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("heading_deg"), "{e}");
        let e = serde_json::from_str::<PlanBody>(
            r#"{"to": {"x_m": 1, "y_m": 2, "heading_deg": 0}, "via": []}"#,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("via"), "{e}");
    }
}
