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
