//! The standard ROS 2 messages the node uses, field for field as their IDL
//! definitions in ros2/common_interfaces (and rcl_interfaces for
//! `builtin_interfaces/Time`): serde structs whose CDR encoding (the field
//! order and types below) is the wire form every ROS 2 RMW uses. SI units
//! and REP 103 axes: x forward, y left, z up, angles counter-clockwise;
//! poses in the `odom` frame (odometry) or the path's (`map`), velocities
//! and forces in `base_link` (REP 105).

mod cov36;
pub mod diagnostic;
pub mod geometry;
pub mod nav;
pub mod sensor;
pub mod tf;

pub use cov36::Cov36;
use serde::{Deserialize, Serialize};

/// `builtin_interfaces/Time`: `int32 sec`, `uint32 nanosec`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, `< 10⁹`.
    pub nanosec: u32,
}

impl Time {
    /// The wall clock now (ROS time), seconds since the Unix epoch.
    pub fn now() -> Self {
        let d = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Self {
            sec: i32::try_from(d.as_secs()).unwrap_or(i32::MAX),
            nanosec: d.subsec_nanos(),
        }
    }
}

/// `std_msgs/Header`: `builtin_interfaces/Time stamp`, `string frame_id`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// When.
    pub stamp: Time,
    /// The frame (`odom`, `base_link`, …).
    pub frame_id: String,
}

impl Header {
    /// A header stamped now in `frame`.
    pub fn now(frame: &str) -> Self {
        Self {
            stamp: Time::now(),
            frame_id: frame.to_string(),
        }
    }
}
