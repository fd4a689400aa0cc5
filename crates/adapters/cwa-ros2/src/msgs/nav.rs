//! `nav_msgs`.

use super::geometry::{PoseStamped, PoseWithCovariance, TwistWithCovariance};
use super::Header;
use serde::{Deserialize, Serialize};

/// `nav_msgs/Odometry`: `std_msgs/Header header` (the pose's frame,
/// `odom`), `string child_frame_id` (the twist's frame, `base_link`),
/// `PoseWithCovariance pose`, `TwistWithCovariance twist`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and the pose's frame.
    pub header: Header,
    /// The twist's frame.
    pub child_frame_id: String,
    /// Pose in `header.frame_id`.
    pub pose: PoseWithCovariance,
    /// Twist in `child_frame_id`.
    pub twist: TwistWithCovariance,
}

/// `nav_msgs/Path`: `std_msgs/Header header`, `PoseStamped[] poses`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Path {
    /// Stamp and frame.
    pub header: Header,
    /// The poses, in order.
    pub poses: Vec<PoseStamped>,
}

/// `nav_msgs/MapMetaData`: `builtin_interfaces/Time map_load_time`,
/// `float32 resolution` (m a cell), `uint32 width`, `uint32 height`,
/// `geometry_msgs/Pose origin` (cell (0, 0)'s corner in the map frame).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MapMetaData {
    /// When the map was loaded.
    pub map_load_time: super::Time,
    /// Side of a cell, m.
    pub resolution: f32,
    /// Cells along the grid's x.
    pub width: u32,
    /// Cells along the grid's y.
    pub height: u32,
    /// Cell (0, 0)'s lower-left corner in the map frame.
    pub origin: super::geometry::Pose,
}

/// `nav_msgs/OccupancyGrid`: `std_msgs/Header header`, `MapMetaData info`,
/// `int8[] data` (row-major from cell (0, 0); 0…100, −1 unknown), as
/// `map_server` publishes it on `/map` (transient local).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Stamp and the map's frame.
    pub header: Header,
    /// Size, resolution and origin.
    pub info: MapMetaData,
    /// The cells.
    pub data: Vec<i8>,
}
