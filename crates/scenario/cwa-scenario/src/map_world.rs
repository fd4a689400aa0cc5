//! `[world] map`: a ROS map's occupied cells as the world's obstacles.

use crate::error::ScenarioError;
use crate::limits::check_coordinate;
use crate::map_file::{load_map, LoadedMap};
use crate::toml_error::{err, part};
use cwa_world::ObstacleSpec;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The most rectangles a map may make (its occupied cells merged by rows
/// and columns, [`cwa_map::OccupancyGrid::occupied_rectangles`]).
pub const MAX_MAP_RECTANGLES: usize = 100_000;

/// Reads the map `file` names (relative to `base_dir`) and makes its
/// occupied cells rectangles named `map#k`, in the map frame, which is the
/// scenario's world frame. Errors name `world.map` and what is wrong.
pub(crate) fn map_obstacles(
    f: &str,
    base_dir: Option<&Path>,
    file: &str,
) -> Result<(Arc<LoadedMap>, Vec<ObstacleSpec>), ScenarioError> {
    let full: PathBuf = base_dir.map_or_else(|| PathBuf::from(file), |d| d.join(file));
    let map = load_map(&full).map_err(|e| part(f, "world.map", e))?;
    let rects = map
        .grid
        .occupied_rectangles_at_most(MAX_MAP_RECTANGLES)
        .map_err(|_| {
            err(
                f,
                "world.map",
                format!(
                    "{}: its occupied cells make more than {MAX_MAP_RECTANGLES} rectangles",
                    full.display()
                ),
            )
        })?;
    let mut out = Vec::with_capacity(rects.len());
    for (k, r) in rects.iter().enumerate() {
        let key = format!("world.map (the centre of its occupied rectangle {k})");
        check_coordinate(f, &key, r.centre_in_map[0])?;
        check_coordinate(f, &key, r.centre_in_map[1])?;
        out.push(ObstacleSpec::Rectangle {
            name: Some(format!("map#{k}")),
            x_m: r.centre_in_map[0],
            y_m: r.centre_in_map[1],
            length_m: r.length_m,
            width_m: r.width_m,
            angle_deg: r.yaw_rad.to_degrees(),
        });
    }
    Ok((Arc::new(map), out))
}
