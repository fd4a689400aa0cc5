//! `diagnostic_msgs`.

use super::Header;
use serde::{Deserialize, Serialize};

/// `DiagnosticStatus` levels (`byte`).
pub mod level {
    /// OK.
    pub const OK: u8 = 0;
    /// WARN.
    pub const WARN: u8 = 1;
    /// ERROR.
    pub const ERROR: u8 = 2;
    /// STALE.
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/KeyValue`: `string key`, `string value`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `diagnostic_msgs/DiagnosticStatus`: `byte level`, `string name`,
/// `string message`, `string hardware_id`, `KeyValue[] values`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// [`level`].
    pub level: u8,
    /// Component.
    pub name: String,
    /// Summary.
    pub message: String,
    /// Hardware.
    pub hardware_id: String,
    /// Values.
    pub values: Vec<KeyValue>,
}

/// `diagnostic_msgs/DiagnosticArray`: `std_msgs/Header header`,
/// `DiagnosticStatus[] status`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Stamp.
    pub header: Header,
    /// The components.
    pub status: Vec<DiagnosticStatus>,
}
