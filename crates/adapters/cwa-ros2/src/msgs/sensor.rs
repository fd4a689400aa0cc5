//! `sensor_msgs`.

use super::Header;
use serde::{Deserialize, Serialize};

/// `sensor_msgs/Joy`: `std_msgs/Header header`, `float32[] axes`,
/// `int32[] buttons`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Joy {
    /// Stamp and frame.
    pub header: Header,
    /// Axes, each in [−1, 1].
    pub axes: Vec<f32>,
    /// Buttons, 1 pressed.
    pub buttons: Vec<i32>,
}

/// `sensor_msgs/Range` (Iron, Jazzy and later): `std_msgs/Header header`,
/// `uint8 radiation_type`, `float32 field_of_view`, `min_range`,
/// `max_range`, `range`, `variance` (rad, m, m², 0 = unknown).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Range {
    /// Stamp and the sensor's frame.
    pub header: Header,
    /// 0 ultrasound, 1 infrared.
    pub radiation_type: u8,
    /// The beam's full width, rad.
    pub field_of_view: f32,
    /// m.
    pub min_range: f32,
    /// m.
    pub max_range: f32,
    /// m; `+∞` nothing in range.
    pub range: f32,
    /// m² (0: unknown).
    pub variance: f32,
}

/// `sensor_msgs/Range` as Humble defines it: no `variance` (added in 2023,
/// ros2/common_interfaces#181).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RangeHumble {
    /// Stamp and the sensor's frame.
    pub header: Header,
    /// 0 ultrasound, 1 infrared.
    pub radiation_type: u8,
    /// rad.
    pub field_of_view: f32,
    /// m.
    pub min_range: f32,
    /// m.
    pub max_range: f32,
    /// m.
    pub range: f32,
}

impl From<RangeHumble> for Range {
    fn from(r: RangeHumble) -> Self {
        Self {
            header: r.header,
            radiation_type: r.radiation_type,
            field_of_view: r.field_of_view,
            min_range: r.min_range,
            max_range: r.max_range,
            range: r.range,
            variance: 0.0,
        }
    }
}

impl From<Range> for RangeHumble {
    fn from(r: Range) -> Self {
        Self {
            header: r.header,
            radiation_type: r.radiation_type,
            field_of_view: r.field_of_view,
            min_range: r.min_range,
            max_range: r.max_range,
            range: r.range,
        }
    }
}

/// `sensor_msgs/LaserScan`: `std_msgs/Header header`, `float32 angle_min,
/// angle_max, angle_increment, time_increment, scan_time, range_min,
/// range_max`, `float32[] ranges`, `float32[] intensities`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LaserScan {
    /// Stamp and the scanner's frame.
    pub header: Header,
    /// rad.
    pub angle_min: f32,
    /// rad.
    pub angle_max: f32,
    /// rad.
    pub angle_increment: f32,
    /// s.
    pub time_increment: f32,
    /// s.
    pub scan_time: f32,
    /// m.
    pub range_min: f32,
    /// m.
    pub range_max: f32,
    /// m.
    pub ranges: Vec<f32>,
    /// Device units.
    pub intensities: Vec<f32>,
}
