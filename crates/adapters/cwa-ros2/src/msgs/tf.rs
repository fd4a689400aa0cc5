//! `tf2_msgs`.

use super::geometry::TransformStamped;
use serde::{Deserialize, Serialize};

/// `tf2_msgs/TFMessage`: `geometry_msgs/TransformStamped[] transforms`
/// (the type of `/tf` and `/tf_static`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}
