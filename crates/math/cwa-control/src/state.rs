//! What goes into and comes out of one control cycle.

use crate::chair::WheelSpeeds;
use crate::mode::Mode;
use crate::singularity::SingularCase;
use cwa_path::Vec2;
use serde::{Deserialize, Serialize};

/// The chair's pose: reference point (axle midpoint) and heading, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x, metres.
    pub x_m: f64,
    /// y, metres.
    pub y_m: f64,
    /// Heading, radians, counter-clockwise from +x.
    pub heading_rad: f64,
}

impl Pose2 {
    /// Makes a pose.
    pub fn new(x_m: f64, y_m: f64, heading_rad: f64) -> Self {
        Self {
            x_m,
            y_m,
            heading_rad,
        }
    }

    /// The position as a vector.
    pub fn position_in_world(&self) -> Vec2 {
        Vec2::new(self.x_m, self.y_m)
    }

    /// Unit heading vector.
    pub fn heading_in_world(&self) -> Vec2 {
        Vec2::new(self.heading_rad.cos(), self.heading_rad.sin())
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.x_m.is_finite() && self.y_m.is_finite() && self.heading_rad.is_finite()
    }
}

/// The stick (or force sensor) reading in the chair frame (thesis note 11):
/// `fx` forward (speed axis), `fy` to the left (steering axis), in the
/// controller's force units (full scale ±`fx_max`, ±`fy_max`; larger
/// magnitudes are saturated).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StickInput {
    /// Forward component `F_x`.
    pub fx: f64,
    /// Leftward component `F_y`.
    pub fy: f64,
}

impl StickInput {
    /// Makes a stick reading.
    pub fn new(fx: f64, fy: f64) -> Self {
        Self { fx, fy }
    }
}

/// The body command sent to the chair's base.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Command {
    /// Forward speed `v`, m/s (negative backing).
    pub v_mps: f64,
    /// Turn rate `ω`, rad/s, counter-clockwise positive.
    pub omega_radps: f64,
}

impl Command {
    /// The stop command.
    pub const STOP: Command = Command {
        v_mps: 0.0,
        omega_radps: 0.0,
    };
}

/// Which input a cycle refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InvalidInput {
    /// The stick reading was not finite: read as neutral, so the chair
    /// slows at the deceleration limit along the path.
    Stick,
    /// The pose was not finite: emergency stop.
    Pose,
    /// `dt_s` was not in (0, 1] s: emergency stop.
    Dt,
    /// The controller computed a non-finite command (a fault): emergency
    /// stop.
    NonFiniteCommand,
}

/// How the cycle went. `Copy`: a cycle never allocates to report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Normal operation.
    Ok,
    /// The guided chair is at an end of the path and stopped there.
    EndOfPath,
    /// The stick was refused; the chair is brought to rest at the
    /// deceleration limit (a controlled stop).
    InvalidStick,
    /// Emergency stop: zero speed and turn rate at once, not ramped. The
    /// only command that may change the speed faster than the
    /// deceleration limit; named and counted.
    EmergencyStop(InvalidInput),
}

impl Status {
    /// The status word written in traces: `ok`, `end`, `invalid-stick`,
    /// `emergency-stop`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::EndOfPath => "end",
            Status::InvalidStick => "invalid-stick",
            Status::EmergencyStop(_) => "emergency-stop",
        }
    }

    /// Whether this cycle was an emergency stop.
    pub fn is_emergency_stop(&self) -> bool {
        matches!(self, Status::EmergencyStop(_))
    }
}

/// The result of one control cycle: the command and what the controller saw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// The command (always finite).
    pub command: Command,
    /// The command as wheel rim speeds (the chair's geometry).
    pub wheels: WheelSpeeds,
    /// The velocity ratio `K = v_right / v_left` of the command (eq. 3.2),
    /// `None` when the left wheel stands.
    pub velocity_ratio: Option<f64>,
    /// A wheel would have exceeded `wheel_max_mps`: `v` and `ω` were scaled
    /// down together, curvature kept.
    pub wheel_limited: bool,
    /// The mode that produced it.
    pub mode: Mode,
    /// Arc length of the desired point, metres.
    pub s_d_m: f64,
    /// The desired point `R_d` the cycle used, world frame, metres.
    pub desired_position_in_world: Vec2,
    /// Signed lateral error, metres, positive to the left of the path's
    /// forward direction.
    pub lateral_error_m: f64,
    /// Heading relative to the path's forward tangent, `Δθ ∈ (−π, π]`.
    pub delta_theta_rad: f64,
    /// Elastic coefficient λ (0 outside the guided modes' law).
    pub lambda: f64,
    /// Commanded travel curvature, 1/m.
    pub curvature_per_m: f64,
    /// In the singular region (turning on the spot).
    pub singular: bool,
    /// The case of Fig. 3.22 the chair is in, inside the singular region
    /// and, in cases ② and ④ chosen by a held sideways push, while it turns
    /// on to `−F_i` after leaving it (thesis note 22); `None` otherwise, or
    /// with no push.
    pub singular_case: Option<SingularCase>,
    /// The turn rate was saturated at `ω_max`.
    pub saturated: bool,
    /// The approach-angle or lateral-demand limit changed `u`, or the exit
    /// guard bounded the curvature.
    pub limited: bool,
    /// Effective sideways stick value after the dead band.
    pub fy_effective: f64,
    /// The desired point was reset to the nearest path point this cycle
    /// (section 4.3.3).
    pub reset: bool,
    /// Status of the cycle.
    pub status: Status,
}
