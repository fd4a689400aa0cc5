//! The messages' CDR encodings against their IDL definitions
//! (ros2/common_interfaces): field order, types, alignment, lengths. Each
//! expected byte string is written out by hand from the `.msg` file (CDR
//! little-endian, alignment from the payload's start, strings with their
//! NUL, sequences with a u32 length, fixed arrays without), and each
//! message decodes back to itself.

use byteorder::LittleEndian;
use cwa_ros2::msgs::diagnostic::{DiagnosticArray, DiagnosticStatus, KeyValue};
use cwa_ros2::msgs::geometry::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, Vector3,
};
use cwa_ros2::msgs::nav::{Odometry, Path};
use cwa_ros2::msgs::sensor::{Joy, Range, RangeHumble};
use cwa_ros2::msgs::{Cov36, Header, Time};
use serde::de::DeserializeOwned;
use serde::Serialize;

fn enc<T: Serialize>(m: &T) -> Vec<u8> {
    cdr_encoding::to_vec::<T, LittleEndian>(m).unwrap()
}

fn round_trip<T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug>(m: &T) -> Vec<u8> {
    let b = enc(m);
    let (back, used) = cdr_encoding::from_bytes::<T, LittleEndian>(&b).unwrap();
    assert_eq!(&back, m);
    assert_eq!(used, b.len());
    b
}

fn f64s(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn header(sec: i32, nanosec: u32, frame: &str) -> Header {
    Header {
        stamp: Time { sec, nanosec },
        frame_id: frame.into(),
    }
}

#[test]
fn twist_is_six_doubles() {
    // geometry_msgs/Twist: Vector3 linear, Vector3 angular (float64 x, y, z).
    let t = Twist {
        linear: Vector3 {
            x: 0.5,
            y: 0.0,
            z: 0.0,
        },
        angular: Vector3 {
            x: 0.0,
            y: 0.0,
            z: -0.25,
        },
    };
    assert_eq!(round_trip(&t), f64s(&[0.5, 0.0, 0.0, 0.0, 0.0, -0.25]));
}

#[test]
fn joy_header_string_and_sequences() {
    // std_msgs/Header {Time {int32 sec, uint32 nanosec}, string frame_id},
    // float32[] axes, int32[] buttons.
    let j = Joy {
        header: header(1, 2, "ab"),
        axes: vec![0.5, -1.0],
        buttons: vec![1],
    };
    let mut want = vec![1, 0, 0, 0, 2, 0, 0, 0]; // sec, nanosec
    want.extend([3, 0, 0, 0, b'a', b'b', 0]); // "ab" with its NUL: 15 bytes
    want.push(0); // align the u32 length to 4
    want.extend([2, 0, 0, 0]);
    want.extend(0.5f32.to_le_bytes());
    want.extend((-1.0f32).to_le_bytes());
    want.extend([1, 0, 0, 0, 1, 0, 0, 0]); // one button, pressed
    assert_eq!(round_trip(&j), want);
}

#[test]
fn range_with_and_without_variance() {
    // sensor_msgs/Range: Header, uint8 radiation_type, float32
    // field_of_view, min_range, max_range, range (, float32 variance:
    // Iron and later).
    let r = Range {
        header: header(0, 0, "s"),
        radiation_type: 0,
        field_of_view: 0.25,
        min_range: 0.05,
        max_range: 3.0,
        range: f32::INFINITY,
        variance: 0.0,
    };
    let mut want = vec![0; 8];
    want.extend([2, 0, 0, 0, b's', 0]); // 14 bytes
    want.push(0); // radiation_type at 14
    want.push(0); // align the floats to 16
    for v in [0.25f32, 0.05, 3.0, f32::INFINITY] {
        want.extend(v.to_le_bytes());
    }
    let humble = RangeHumble::from(r.clone());
    assert_eq!(round_trip(&humble), want, "Humble: 32 bytes");
    want.extend(0.0f32.to_le_bytes());
    assert_eq!(round_trip(&r), want, "Jazzy: 36 bytes");
}

#[test]
fn odometry_aligns_the_doubles_after_the_strings() {
    // nav_msgs/Odometry: Header, string child_frame_id,
    // PoseWithCovariance {Pose {Point, Quaternion}, float64[36]},
    // TwistWithCovariance {Twist, float64[36]}.
    let mut cov = [0.0; 36];
    cov[0] = 0.01;
    cov[35] = 0.02;
    let o = Odometry {
        header: header(7, 8, "odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point {
                    x: 1.0,
                    y: 2.0,
                    z: 0.0,
                },
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.5f64.sin(),
                    w: 0.5f64.cos(),
                },
            },
            covariance: Cov36(cov),
        },
        twist: Default::default(),
    };
    let b = round_trip(&o);
    // 8 (stamp) + 4 + 5 ("odom\0") = 17, pad to 20, 4 + 10 ("base_link\0")
    // = 34, pad to 40: the position's x.
    assert_eq!(&b[8..12], &5u32.to_le_bytes());
    assert_eq!(&b[20..24], &10u32.to_le_bytes());
    assert_eq!(&b[24..34], b"base_link\0");
    assert_eq!(&b[34..40], &[0; 6]);
    assert_eq!(&b[40..56], &f64s(&[1.0, 2.0])[..]);
    // 7 doubles of pose, then the covariance's first and last.
    assert_eq!(&b[96..104], &0.01f64.to_le_bytes());
    assert_eq!(&b[96 + 35 * 8..96 + 36 * 8], &0.02f64.to_le_bytes());
    // Twist (6 doubles) and its covariance (36): 720 bytes in all.
    assert_eq!(b.len(), 40 + 56 + 288 + 48 + 288);
    assert!((o.pose.pose.orientation.yaw_rad() - 1.0).abs() < 1e-12);
}

#[test]
fn path_and_diagnostics_sequences_of_structs() {
    // nav_msgs/Path: Header, PoseStamped[] poses.
    let p = Path {
        header: header(0, 0, ""),
        poses: vec![PoseStamped {
            header: header(0, 0, ""),
            pose: Pose::default(),
        }],
    };
    let b = round_trip(&p);
    // 8 + 4 + 1 ("\0") = 13, pad to 16, count 1 at 16, the pose's header
    // 20–33, pad to 40, 7 doubles.
    assert_eq!(&b[16..20], &1u32.to_le_bytes());
    assert_eq!(b.len(), 40 + 56);
    assert_eq!(&b[40 + 48..40 + 56], &1.0f64.to_le_bytes(), "w = 1");
    // diagnostic_msgs/DiagnosticArray: Header, DiagnosticStatus[] {byte
    // level, string name, message, hardware_id, KeyValue[] values}.
    let d = DiagnosticArray {
        header: header(0, 0, ""),
        status: vec![DiagnosticStatus {
            level: 1,
            name: "n".into(),
            message: String::new(),
            hardware_id: String::new(),
            values: vec![KeyValue {
                key: "k".into(),
                value: "v".into(),
            }],
        }],
    };
    let b = round_trip(&d);
    let mut want = vec![0; 8];
    want.extend([1, 0, 0, 0, 0, 0, 0, 0]); // "" (13), pad to 16
    want.extend([1, 0, 0, 0]); // one status
    want.extend([1, 0, 0, 0]); // level at 20, pad to 24
    want.extend([2, 0, 0, 0, b'n', 0, 0, 0]); // name (30), pad to 32
    want.extend([1, 0, 0, 0, 0, 0, 0, 0]); // message (37), pad to 40
    want.extend([1, 0, 0, 0, 0, 0, 0, 0]); // hardware_id (45), pad to 48
    want.extend([1, 0, 0, 0]); // one value
    want.extend([2, 0, 0, 0, b'k', 0, 0, 0]); // key (58), pad to 60
    want.extend([2, 0, 0, 0, b'v', 0]); // value
    assert_eq!(b, want);
}

#[test]
fn tf_message_is_a_sequence_of_transform_stamped() {
    // tf2_msgs/TFMessage: geometry_msgs/TransformStamped[] transforms;
    // TransformStamped: Header, string child_frame_id, Transform
    // {Vector3 translation, Quaternion rotation}.
    use cwa_ros2::msgs::geometry::{Transform, TransformStamped};
    use cwa_ros2::msgs::tf::TfMessage;
    let m = TfMessage {
        transforms: vec![TransformStamped {
            header: header(3, 4, "map"),
            child_frame_id: "odom".into(),
            transform: Transform {
                translation: Vector3 {
                    x: 1.5,
                    y: -2.0,
                    z: 0.0,
                },
                rotation: Quaternion::from_yaw(0.0),
            },
        }],
    };
    let mut want = 1u32.to_le_bytes().to_vec();
    want.extend(3i32.to_le_bytes());
    want.extend(4u32.to_le_bytes());
    want.extend(4u32.to_le_bytes());
    want.extend(b"map\0");
    // 20 bytes so far: the child frame's length, "odom\0" to 29, pad to 32.
    want.extend(5u32.to_le_bytes());
    want.extend(b"odom\0");
    want.extend([0; 3]);
    want.extend(f64s(&[1.5, -2.0, 0.0, 0.0, 0.0, 0.0, 1.0]));
    assert_eq!(round_trip(&m), want);
}
