//! `GET /scene`: what the page draws besides the state: the guide path
//! (its control points and the curve sampled by arc length), the world's
//! obstacles and lines, the chair's footprint, the sonar ring and the
//! security circle, the start pose, and where the occupancy map lies (its
//! image is `GET /map.png`, [`crate::map_image`]). (The parameters in
//! effect come with the state: the loop holds them.)

use crate::WebState;
use axum::extract::State;
use axum::Json;
use cwa_control::Pose2;
use cwa_map::OccupancyGrid;
use cwa_path::GuidePath;
use cwa_world::{Footprint, RingParams, World};
use serde_json::{json, Value};
use std::sync::Arc;

/// What is being driven.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The scenario's name.
    pub name: String,
    /// The guide path's name (a path file's, or the scenario's).
    pub path_name: String,
    /// The guide path.
    pub path: Arc<GuidePath>,
    /// The obstacles and lines.
    pub world: World,
    /// The chair's footprint.
    pub footprint: Footprint,
    /// The sonar ring.
    pub ring: RingParams,
    /// Radius of the security region, m.
    pub r_s_m: f64,
    /// The start pose.
    pub start: Pose2,
    /// The occupancy map the world was built from, if any (drawn under
    /// everything, and planned on by `POST /api/plan`).
    pub map: Option<Arc<OccupancyGrid>>,
    /// How `POST /api/plan` plans (`PlanParams::for_chair` of the
    /// scenario's limits).
    pub plan_params: cwa_plan::PlanParams,
}

/// The curve sampled every `step_m` (and at its end): `[x, y, s]`.
pub fn path_samples(path: &GuidePath, step_m: f64) -> Vec<[f64; 3]> {
    let l = path.length_m();
    let n = (l / step_m.max(1e-3)).ceil().clamp(1.0, 20_000.0) as usize;
    (0..=n)
        .map(|k| {
            let s = l * k as f64 / n as f64;
            let p = path.position(s);
            [p.x, p.y, s]
        })
        .collect()
}

/// The scene as JSON.
pub fn scene_json(sc: &Scene) -> Value {
    let cp: Vec<[f64; 2]> = sc
        .path
        .control_points()
        .iter()
        .map(|p| [p.x, p.y])
        .collect();
    let lines: Vec<Value> = sc
        .world
        .lines()
        .map(|(name, a, b)| json!({ "name": name, "a": [a.x, a.y], "b": [b.x, b.y] }))
        .collect();
    let sensors: Vec<f64> = (0..sc.ring.count)
        .map(|i| (i as f64 * sc.ring.spacing_deg).to_radians())
        .collect();
    json!({
        "name": sc.name,
        "path": {
            "name": sc.path_name,
            "control_points": cp,
            "samples": path_samples(&sc.path, 0.05),
            "length_m": sc.path.length_m(),
        },
        "obstacles": sc.world.outlines(),
        "lines": lines,
        "footprint": {
            "length_m": sc.footprint.length_m,
            "width_m": sc.footprint.width_m,
            "offset_m": sc.footprint.offset_m,
        },
        "ring": {
            "angles_rad": sensors,
            "mount_radius_m": sc.ring.mount_radius_m,
            "max_range_m": sc.ring.max_range_m,
        },
        "security_radius_m": sc.r_s_m,
        "start": { "x_m": sc.start.x_m, "y_m": sc.start.y_m, "heading_rad": sc.start.heading_rad },
        "map": sc.map.as_deref().map(crate::map_image::map_json),
    })
}

/// `GET /scene`.
pub async fn get_scene(State(st): State<WebState>) -> Json<Value> {
    let v = match st.scene.lock() {
        Ok(sc) => scene_json(&sc),
        Err(_) => json!({ "error": "the scene is unavailable" }),
    };
    Json(v)
}
