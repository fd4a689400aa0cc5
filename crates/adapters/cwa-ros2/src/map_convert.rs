//! `nav_msgs/OccupancyGrid` ↔ [`cwa_map::OccupancyGrid`], and a goal
//! (`geometry_msgs/PoseStamped`, RViz's "2D Goal Pose") as the planner's
//! [`cwa_plan::PlanPose`].

use crate::convert::{finite, reject, Reject};
use crate::msgs::geometry::PoseStamped;
use crate::msgs::geometry::{Point, Pose, Quaternion};
use crate::msgs::nav::{MapMetaData, OccupancyGrid as GridMsg};
use crate::msgs::{Header, Time};
use cwa_map::{MapOrigin, OccupancyGrid};
use cwa_plan::PlanPose;

/// The frame must be `want` itself (an empty one refused: a map or a
/// goal names its frame).
fn in_frame(got: &str, want: &str) -> Result<(), Reject> {
    let got = got.trim_start_matches('/');
    if got == want.trim_start_matches('/') {
        Ok(())
    } else {
        Err(reject(
            "header.frame_id",
            format!("frame '{got}', expected the path's frame '{want}'"),
        ))
    }
}

/// Refuses a rotation with more than `tilt_max` of x or y in its unit
/// quaternion (`q` of norm `n`): not a turn about z alone.
fn planar(field: &str, q: &Quaternion, n: f64, tilt_max: f64) -> Result<(), Reject> {
    if (q.x / n).abs() > tilt_max || (q.y / n).abs() > tilt_max {
        return Err(reject(field, "tilted out of the plane"));
    }
    Ok(())
}

/// The grid of a `/map` message in `map_frame`: the origin's position and
/// yaw (a rotation about z only: `|q_x|, |q_y| ≤ 10⁻⁶` after
/// normalising), the resolution, the size and the data, checked by
/// [`OccupancyGrid::new`]. A foreign frame, a tilted origin, a non-finite
/// number or a size that does not match the data is refused, naming the
/// field.
pub fn grid_from_msg(m: &GridMsg, map_frame: &str) -> Result<OccupancyGrid, Reject> {
    in_frame(&m.header.frame_id, map_frame)?;
    let o = &m.info.origin;
    let q = &o.orientation;
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !(o.position.x.is_finite() && o.position.y.is_finite() && n.is_finite() && n > 0.5) {
        return Err(reject("info.origin", "not a finite pose"));
    }
    planar("info.origin.orientation", q, n, 1e-6)?;
    let origin = MapOrigin {
        x_m: o.position.x,
        y_m: o.position.y,
        yaw_rad: q.yaw_rad(),
    };
    OccupancyGrid::new(
        m.info.width as usize,
        m.info.height as usize,
        f64::from(m.info.resolution),
        origin,
        m.data.clone(),
    )
    .map_err(|e| reject("info", e.to_string()))
}

/// The goal of a `goal_pose` message in `map_frame`: its position and its
/// yaw `ψ = atan2(2(w z + x y), 1 − 2(y² + z²))` (rad; the quaternion
/// normalised, a rotation about z only: `|q_x|, |q_y| ≤ 10⁻³`, as RViz's
/// tool makes it). A frame that is not `map_frame` (an empty one
/// included: a goal names its frame), a non-finite number or a tilted
/// orientation is refused, naming the field.
pub fn goal_from_msg(m: &PoseStamped, map_frame: &str) -> Result<PlanPose, Reject> {
    in_frame(&m.header.frame_id, map_frame)?;
    let (p, q) = (&m.pose.position, &m.pose.orientation);
    finite("pose.position.x", p.x)?;
    finite("pose.position.y", p.y)?;
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !(q.is_finite() && n > 0.5) {
        return Err(reject("pose.orientation", "not a finite unit quaternion"));
    }
    planar("pose.orientation", q, n, 1e-3)?;
    Ok(PlanPose {
        x_m: p.x,
        y_m: p.y,
        yaw_rad: q.yaw_rad(),
    })
}

/// A `/map` message of `grid` in `map_frame`, stamped `stamp`.
pub fn grid_msg(grid: &OccupancyGrid, map_frame: &str, stamp: Time) -> GridMsg {
    let o = grid.origin();
    GridMsg {
        header: Header {
            stamp,
            frame_id: map_frame.to_string(),
        },
        info: MapMetaData {
            map_load_time: stamp,
            resolution: grid.resolution_m() as f32,
            width: grid.width() as u32,
            height: grid.height() as u32,
            origin: Pose {
                position: Point {
                    x: o.x_m,
                    y: o.y_m,
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(o.yaw_rad),
            },
        },
        data: grid.data().to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> OccupancyGrid {
        let origin = MapOrigin {
            x_m: -1.0,
            y_m: 2.0,
            yaw_rad: 0.3,
        };
        OccupancyGrid::new(3, 2, 0.05, origin, vec![0, 100, -1, 0, 0, 100]).unwrap()
    }

    #[test]
    fn a_grid_goes_out_and_comes_back() {
        let m = grid_msg(&grid(), "map", Time::default());
        let back = grid_from_msg(&m, "map").unwrap();
        assert_eq!(back.data(), grid().data());
        assert_eq!((back.width(), back.height()), (3, 2));
        // The resolution passes through f32.
        assert!((back.resolution_m() - 0.05).abs() < 1e-8);
        assert!((back.origin().yaw_rad - 0.3).abs() < 1e-12);
    }

    fn goal(frame: &str, x: f64, yaw_deg: f64) -> PoseStamped {
        PoseStamped {
            header: Header {
                stamp: Time::default(),
                frame_id: frame.into(),
            },
            pose: crate::convert::pose_msg(x, 4.4, yaw_deg.to_radians()),
        }
    }

    #[test]
    fn a_goal_in_the_map_frame_is_read_with_its_yaw() {
        let g = goal_from_msg(&goal("/map", 9.5, 90.0), "map").unwrap();
        assert_eq!((g.x_m, g.y_m), (9.5, 4.4));
        // The quaternion (0, 0, sin 45°, cos 45°) is 90°.
        assert!((g.yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn bad_goals_are_refused_by_field() {
        let mut tilted = goal("map", 1.0, 0.0);
        tilted.pose.orientation.x = 0.2;
        let mut zero = goal("map", 1.0, 0.0);
        zero.pose.orientation.w = 0.0;
        for (m, field) in [
            (goal("odom", 1.0, 0.0), "header.frame_id"),
            (goal("", 1.0, 0.0), "header.frame_id"),
            (goal("map", f64::NAN, 0.0), "pose.position.x"),
            (tilted, "pose.orientation"),
            (zero, "pose.orientation"),
        ] {
            let e = goal_from_msg(&m, "map").unwrap_err();
            assert_eq!(e.field, field, "{e}");
        }
    }

    #[test]
    fn bad_maps_are_refused_by_field() {
        let good = grid_msg(&grid(), "map", Time::default());
        let mut foreign = good.clone();
        foreign.header.frame_id = "odom".into();
        let mut short = good.clone();
        short.data.pop();
        let mut tilted = good.clone();
        tilted.info.origin.orientation.x = 0.3;
        let mut nan = good.clone();
        nan.info.origin.position.x = f64::NAN;
        let mut huge = good.clone();
        huge.info.width = u32::MAX;
        let mut odd = good.clone();
        odd.data[0] = -7;
        for (m, field) in [
            (foreign, "header.frame_id"),
            (short, "info"),
            (tilted, "info.origin.orientation"),
            (nan, "info.origin"),
            (huge, "info"),
            (odd, "info"),
        ] {
            let e = grid_from_msg(&m, "map").unwrap_err();
            assert_eq!(e.field, field, "{e}");
        }
    }
}
