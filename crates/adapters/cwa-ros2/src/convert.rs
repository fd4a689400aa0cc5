//! Messages to the controller's inputs and its outputs to messages: pure
//! functions, no DDS. A message with a non-finite value, or out of its
//! declared frame, is refused with the field named ([`Reject`]); the node
//! ignores it and reports it.

use crate::config::JoyMapping;
use crate::msgs::geometry::{Point, Pose, PoseStamped, Quaternion, Twist, Vector3, Vector3Stamped};
use crate::msgs::nav::{Odometry, Path};
use crate::msgs::sensor::{Joy, LaserScan, Range};
use crate::msgs::Header;
use crate::tf_buffer::Transform2;
use cwa_control::{Command, Pose2, StickInput};
use cwa_path::GuidePath;
use cwa_world::{Echo, RingParams};

/// Why a message was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reject {
    /// The field at fault (`pose.pose.position.x`, `axes[1]`, …).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for Reject {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

pub(crate) fn reject(field: impl Into<String>, message: impl Into<String>) -> Reject {
    Reject {
        field: field.into(),
        message: message.into(),
    }
}

pub(crate) fn finite(field: &str, v: f64) -> Result<f64, Reject> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(reject(field, format!("{v} is not finite")))
    }
}

fn frame_ok(field: &str, got: &str, want: &str) -> Result<(), Reject> {
    if got.is_empty() || got.trim_start_matches('/') == want.trim_start_matches('/') {
        Ok(())
    } else {
        Err(reject(field, format!("frame '{got}', expected '{want}'")))
    }
}

/// The chair's pose from `nav_msgs/Odometry`: `(x, y)` of the position and
/// the yaw of the orientation ([`Quaternion::yaw_rad`]), in the odometry
/// frame `odom_frame` (an empty `frame_id` is taken as it).
pub fn pose_from_odometry(m: &Odometry, odom_frame: &str) -> Result<Pose2, Reject> {
    frame_ok("header.frame_id", &m.header.frame_id, odom_frame)?;
    let p = &m.pose.pose;
    let x = finite("pose.pose.position.x", p.position.x)?;
    let y = finite("pose.pose.position.y", p.position.y)?;
    if !p.orientation.is_finite() {
        return Err(reject("pose.pose.orientation", "not finite"));
    }
    let n = (p.orientation.x.powi(2)
        + p.orientation.y.powi(2)
        + p.orientation.z.powi(2)
        + p.orientation.w.powi(2))
    .sqrt();
    if !(0.5..=1.5).contains(&n) {
        return Err(reject(
            "pose.pose.orientation",
            format!("|q| = {n} is not a rotation"),
        ));
    }
    Ok(Pose2::new(x, y, p.orientation.yaw_rad()))
}

/// The stick from `sensor_msgs/Joy` (teleop_twist_joy's reading): with the
/// deadman button held (or none configured),
/// `f_x = fx_max · clamp(axes[axis_forward] / scale_forward, −1, 1)` and
/// `f_y = fy_max · clamp(axes[axis_sideways] / scale_sideways, −1, 1)`
/// (positive to the left); the deadman released, neutral. A missing axis,
/// a missing deadman button or a non-finite axis is refused.
pub fn stick_from_joy(
    m: &Joy,
    map: &JoyMapping,
    fx_max: f64,
    fy_max: f64,
) -> Result<StickInput, Reject> {
    let axis = |i: usize| -> Result<f64, Reject> {
        let field = format!("axes[{i}]");
        let v = *m.axes.get(i).ok_or_else(|| {
            reject(
                &field,
                format!("missing: the message has {} axes", m.axes.len()),
            )
        })?;
        finite(&field, f64::from(v))
    };
    let (fwd, side) = (axis(map.axis_forward)?, axis(map.axis_sideways)?);
    if map.deadman_button >= 0 {
        let b = map.deadman_button as usize;
        let held = *m.buttons.get(b).ok_or_else(|| {
            reject(
                format!("buttons[{b}]"),
                format!("missing: the message has {} buttons", m.buttons.len()),
            )
        })?;
        if held == 0 {
            return Ok(StickInput::new(0.0, 0.0));
        }
    }
    Ok(StickInput::new(
        fx_max * (fwd / map.scale_forward).clamp(-1.0, 1.0),
        fy_max * (side / map.scale_sideways).clamp(-1.0, 1.0),
    ))
}

/// One sensor's echo from `sensor_msgs/Range`: `range` within
/// `[min_range, max_range]` is an echo at that range; `+∞` or beyond
/// `max_range` is none; `−∞` (too close to measure) or below `min_range`
/// is an echo at `min_range`. NaN, or bad limits, is refused.
pub fn echo_from_range(m: &Range) -> Result<Echo, Reject> {
    let (lo, hi) = (f64::from(m.min_range), f64::from(m.max_range));
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi >= lo) {
        return Err(reject("min_range", format!("bad limits [{lo}, {hi}]")));
    }
    let r = f64::from(m.range);
    if r.is_nan() {
        return Err(reject("range", "NaN"));
    }
    Ok(if r == f64::INFINITY || r > hi {
        Echo::NoEcho
    } else if r < lo {
        Echo::Range(lo)
    } else {
        Echo::Range(r)
    })
}

/// The ring's echoes from one `sensor_msgs/LaserScan` (in the chair's
/// frame, about the VCP): sensor `i` of the ring (angle `θ_i`, beam width
/// `w`, mount radius `r_m`, [`RingParams`]) reads the shortest valid ray
/// within `θ_i ± w/2`, less `r_m` (its distance from the sensor rather
/// than the centre), or no echo. Rays outside `[range_min, range_max]` or
/// not finite are skipped; a scan with a non-finite angle is refused.
/// With `mount` (the scan frame's pose in the body frame, from TF), each
/// ray's end `p = mount · (r cos a, r sin a)` is read at the angle
/// `atan2(p_y, p_x)` and range `|p|` about the VCP instead.
pub fn echoes_from_scan(
    m: &LaserScan,
    ring: &RingParams,
    mount: Option<&Transform2>,
    out: &mut Vec<Echo>,
) -> Result<(), Reject> {
    let (a0, da) = (f64::from(m.angle_min), f64::from(m.angle_increment));
    finite("angle_min", a0)?;
    finite("angle_increment", da)?;
    out.clear();
    out.resize(ring.count, Echo::NoEcho);
    let half = 0.5 * ring.beam_width_deg.to_radians();
    for (k, r) in m.ranges.iter().enumerate() {
        let r = f64::from(*r);
        if !(r.is_finite() && r >= f64::from(m.range_min) && r <= f64::from(m.range_max)) {
            continue;
        }
        let (a, r) = match mount {
            None => (a0 + da * k as f64, r),
            Some(t) => {
                let a = a0 + da * k as f64;
                let (px, py) = t.apply(r * a.cos(), r * a.sin());
                (py.atan2(px), px.hypot(py))
            }
        };
        for (i, e) in out.iter_mut().enumerate() {
            let th = (i as f64 * ring.spacing_deg).to_radians();
            let d = (a - th + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            if d.abs() <= half {
                let from_sensor = (r - ring.mount_radius_m).max(0.0);
                *e = match *e {
                    Echo::Range(old) if old <= from_sensor => Echo::Range(old),
                    _ => Echo::Range(from_sensor),
                };
            }
        }
    }
    Ok(())
}

/// A guide path from `nav_msgs/Path`: its poses' positions as the cubic
/// B-spline's control points (as a path file's are), in the path's frame `path_frame`. Fewer
/// than 2 poses, a non-finite position, a pose in another frame, or a
/// path the B-spline refuses (see [`GuidePath::from_xy`]) is refused,
/// naming the pose.
pub fn path_from_msg(m: &Path, path_frame: &str) -> Result<GuidePath, Reject> {
    frame_ok("header.frame_id", &m.header.frame_id, path_frame)?;
    if m.poses.len() < 2 || m.poses.len() > 10_000 {
        return Err(reject(
            "poses",
            format!("needs 2–10000 poses, got {}", m.poses.len()),
        ));
    }
    let mut pts = Vec::with_capacity(m.poses.len());
    for (i, p) in m.poses.iter().enumerate() {
        frame_ok(
            &format!("poses[{i}].header.frame_id"),
            &p.header.frame_id,
            path_frame,
        )?;
        let x = finite(&format!("poses[{i}].pose.position.x"), p.pose.position.x)?;
        let y = finite(&format!("poses[{i}].pose.position.y"), p.pose.position.y)?;
        pts.push([x, y]);
    }
    GuidePath::from_xy(&pts).map_err(|e| reject("poses", e.to_string()))
}

/// `geometry_msgs/Twist` of a command: `linear.x = v` (m/s), `angular.z =
/// ω` (rad/s), the rest 0 (REP 103, `base_link`).
pub fn twist(c: Command) -> Twist {
    Twist {
        linear: Vector3 {
            x: c.v_mps,
            y: 0.0,
            z: 0.0,
        },
        angular: Vector3 {
            x: 0.0,
            y: 0.0,
            z: c.omega_radps,
        },
    }
}

/// The command in a `geometry_msgs/Twist` (`linear.x`, `angular.z`); a
/// non-finite one is refused.
pub fn command_from_twist(t: &Twist) -> Result<Command, Reject> {
    Ok(Command {
        v_mps: finite("linear.x", t.linear.x)?,
        omega_radps: finite("angular.z", t.angular.z)?,
    })
}

/// A pose as `geometry_msgs/Pose` (z = 0).
pub fn pose_msg(x_m: f64, y_m: f64, heading_rad: f64) -> Pose {
    Pose {
        position: Point {
            x: x_m,
            y: y_m,
            z: 0.0,
        },
        orientation: Quaternion::from_yaw(heading_rad),
    }
}

/// The guide path as `nav_msgs/Path`: a pose every `step_m` of arc length
/// (and at the end), each facing along the path's tangent.
pub fn path_msg(path: &GuidePath, frame: &str, step_m: f64) -> Path {
    let header = Header::now(frame);
    let len = path.length_m();
    let n = ((len / step_m.max(0.01)).ceil() as usize).clamp(1, 20_000);
    let poses = (0..=n)
        .map(|i| {
            let s = len * i as f64 / n as f64;
            let p = path.position(s);
            let t = path.tangent(s);
            PoseStamped {
                header: header.clone(),
                pose: pose_msg(p.x, p.y, t.y.atan2(t.x)),
            }
        })
        .collect();
    Path { header, poses }
}

/// A `geometry_msgs/Vector3Stamped` `(x, y, 0)` in `frame`.
pub fn vector_msg(frame: &str, x: f64, y: f64) -> Vector3Stamped {
    Vector3Stamped {
        header: Header::now(frame),
        vector: Vector3 { x, y, z: 0.0 },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::geometry::PoseWithCovariance;

    fn joy(axes: &[f32], buttons: &[i32]) -> Joy {
        Joy {
            header: Header::default(),
            axes: axes.to_vec(),
            buttons: buttons.to_vec(),
        }
    }

    #[test]
    fn joy_axes_map_to_the_stick_with_the_deadman() {
        let map = JoyMapping::default();
        let s = stick_from_joy(&joy(&[0.5, -1.0], &[1]), &map, 10.0, 8.0).unwrap();
        assert_eq!((s.fx, s.fy), (-10.0, 4.0), "axis 1 forward, axis 0 left");
        let s = stick_from_joy(&joy(&[0.5, 1.7], &[1]), &map, 10.0, 8.0).unwrap();
        assert_eq!(s.fx, 10.0, "beyond ±1 is a full stick");
        let s = stick_from_joy(&joy(&[0.5, 1.0], &[0]), &map, 10.0, 8.0).unwrap();
        assert_eq!((s.fx, s.fy), (0.0, 0.0), "deadman released");
        let e = stick_from_joy(&joy(&[f32::NAN, 1.0], &[1]), &map, 10.0, 8.0).unwrap_err();
        assert_eq!(e.field, "axes[0]");
        let e = stick_from_joy(&joy(&[0.0], &[1]), &map, 10.0, 8.0).unwrap_err();
        assert_eq!(e.field, "axes[1]");
        let e = stick_from_joy(&joy(&[0.0, 0.0], &[]), &map, 10.0, 8.0).unwrap_err();
        assert_eq!(e.field, "buttons[0]");
        let none = JoyMapping {
            deadman_button: -1,
            ..JoyMapping::default()
        };
        let s = stick_from_joy(&joy(&[0.0, 0.25], &[]), &none, 10.0, 8.0).unwrap();
        assert_eq!(s.fx, 2.5);
    }

    fn odom(x: f64, yaw: f64, frame: &str) -> Odometry {
        Odometry {
            header: Header {
                frame_id: frame.into(),
                ..Header::default()
            },
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: pose_msg(x, 2.0, yaw),
                ..PoseWithCovariance::default()
            },
            ..Odometry::default()
        }
    }

    #[test]
    fn odometry_gives_the_pose_and_refuses_bad_ones() {
        let p = pose_from_odometry(&odom(1.5, 2.5, "odom"), "odom").unwrap();
        assert!((p.x_m - 1.5).abs() < 1e-15 && (p.y_m - 2.0).abs() < 1e-15);
        assert!((p.heading_rad - 2.5).abs() < 1e-12, "{}", p.heading_rad);
        assert!(pose_from_odometry(&odom(1.5, 2.5, ""), "odom").is_ok());
        assert_eq!(
            pose_from_odometry(&odom(f64::NAN, 0.0, "odom"), "odom")
                .unwrap_err()
                .field,
            "pose.pose.position.x"
        );
        assert_eq!(
            pose_from_odometry(&odom(0.0, 0.0, "map"), "odom")
                .unwrap_err()
                .field,
            "header.frame_id"
        );
        let mut zero = odom(0.0, 0.0, "odom");
        zero.pose.pose.orientation = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
        assert!(pose_from_odometry(&zero, "odom").is_err());
    }

    #[test]
    fn ranges_read_as_echoes() {
        let r = |range: f32| Range {
            min_range: 0.02,
            max_range: 3.0,
            range,
            ..Range::default()
        };
        assert_eq!(echo_from_range(&r(1.25)).unwrap(), Echo::Range(1.25));
        assert_eq!(echo_from_range(&r(f32::INFINITY)).unwrap(), Echo::NoEcho);
        assert_eq!(echo_from_range(&r(4.0)).unwrap(), Echo::NoEcho);
        assert_eq!(
            echo_from_range(&r(f32::NEG_INFINITY)).unwrap(),
            Echo::Range(f64::from(0.02f32))
        );
        assert!(echo_from_range(&r(f32::NAN)).is_err());
    }

    #[test]
    fn a_scan_fills_the_ring_sectors() {
        let ring = RingParams::default();
        // A scan of 360 rays, 1° apart from −180°, all at 2 m but a 0.9 m
        // echo dead ahead.
        let mut ranges = vec![2.0f32; 360];
        ranges[180] = 0.9;
        let scan = LaserScan {
            angle_min: -std::f32::consts::PI,
            angle_increment: std::f32::consts::PI / 180.0,
            range_min: 0.05,
            range_max: 5.0,
            ranges,
            ..LaserScan::default()
        };
        let mut out = Vec::new();
        echoes_from_scan(&scan, &ring, None, &mut out).unwrap();
        assert_eq!(out.len(), ring.count);
        let ahead = (0.9f32 as f64 - ring.mount_radius_m).max(0.0);
        assert_eq!(out[0], Echo::Range(ahead));
        let behind = ring.count / 2;
        assert_eq!(out[behind], Echo::Range(2.0 - ring.mount_radius_m));
        assert_eq!(out[1], Echo::Range(2.0 - ring.mount_radius_m), "15° left");
        // The same scan from a frame turned 180° and 0.5 m behind the VCP:
        // its 0.9 m ray now points back, ending 1.4 m behind the VCP.
        let mount = Transform2::new(-0.5, 0.0, std::f64::consts::PI);
        echoes_from_scan(&scan, &ring, Some(&mount), &mut out).unwrap();
        let Echo::Range(r) = out[behind] else {
            panic!("{:?}", out[behind]);
        };
        assert!(
            (r - (0.5 + 0.9f32 as f64 - ring.mount_radius_m)).abs() < 1e-9,
            "{r}"
        );
    }

    #[test]
    fn paths_are_validated() {
        let ps = |pts: &[(f64, f64)]| Path {
            header: Header {
                frame_id: "odom".into(),
                ..Header::default()
            },
            poses: pts
                .iter()
                .map(|&(x, y)| PoseStamped {
                    header: Header::default(),
                    pose: pose_msg(x, y, 0.0),
                })
                .collect(),
        };
        let p = path_from_msg(&ps(&[(0.0, 0.0), (5.0, 0.0), (10.0, 1.0)]), "odom").unwrap();
        assert!(p.length_m() > 9.0);
        assert_eq!(
            path_from_msg(&ps(&[(0.0, 0.0)]), "odom").unwrap_err().field,
            "poses"
        );
        assert_eq!(
            path_from_msg(&ps(&[(0.0, 0.0), (f64::NAN, 1.0)]), "odom")
                .unwrap_err()
                .field,
            "poses[1].pose.position.x"
        );
        assert!(path_from_msg(&ps(&[(0.0, 0.0), (0.0, 0.0), (0.0, 0.0)]), "odom").is_err());
        let back = path_msg(&p, "odom", 0.05);
        assert_eq!(back.header.frame_id, "odom");
        let last = back.poses.last().unwrap().pose.position;
        let end = p.position(p.length_m());
        assert!((last.x - end.x).abs() < 1e-12 && (last.y - end.y).abs() < 1e-12);
    }

    #[test]
    fn twists_round_trip_the_command() {
        let c = Command {
            v_mps: 0.4,
            omega_radps: -0.2,
        };
        assert_eq!(command_from_twist(&twist(c)).unwrap(), c);
        let mut t = twist(c);
        t.angular.z = f64::INFINITY;
        assert_eq!(command_from_twist(&t).unwrap_err().field, "angular.z");
    }
}
