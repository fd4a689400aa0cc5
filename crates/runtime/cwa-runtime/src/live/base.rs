//! The chair's base and its sonar, behind traits: the simulated chair and
//! ring are the built-in implementations (`cwa_sim::live`), so a real motor
//! driver or sensor board is one more implementation.

use cwa_control::{Command, Pose2, WheelSpeeds};
use cwa_world::Echo;
use thiserror::Error;

/// Why a base refused.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BaseError {
    /// The base cannot be told a pose (a robot whose odometry is its own).
    #[error("this base cannot set its pose")]
    CannotSetPose,
    /// A pose or command that is not finite.
    #[error("the {0} is not finite")]
    NotFinite(&'static str),
    /// No odometry has come yet.
    #[error("no odometry yet")]
    NoOdometry,
    /// The base's own transport failed (a robot's publisher).
    #[error("the base's {what} failed: {reason}")]
    Transport {
        /// What failed.
        what: &'static str,
        /// The transport's reason.
        reason: String,
    },
}

/// The drive base: wheel speeds out, odometry in.
pub trait Base {
    /// Applies one cycle's command for `dt_s` seconds: a base drives its
    /// wheels at `wheels` (the simulated one too, with their limits and
    /// the track width); `command` is the same motion as a body velocity,
    /// for bases that take one (ROS 2's `cmd_vel`). An error is a fault:
    /// the loop commands an emergency stop.
    fn apply(&mut self, command: Command, wheels: WheelSpeeds, dt_s: f64) -> Result<(), BaseError>;

    /// The chair's pose now (odometry), world frame. An error is a fault.
    fn odometry(&mut self) -> Result<Pose2, BaseError>;

    /// Declares the chair to be at `pose` (the GUI's initial pose, with the
    /// chair at rest): a real base resets its odometry there, a simulated
    /// one moves its chair. By default a base cannot, and says so.
    fn reset_pose(&mut self, _pose: Pose2) -> Result<(), BaseError> {
        Err(BaseError::CannotSetPose)
    }

    /// Whether the base's own inputs are stale (a robot's odometry that
    /// has stopped arriving, `cwa ros2`): while they are, the loop brings
    /// the chair to rest at the deceleration limit, as for a stale stick
    /// (safety `stale`). Default: never.
    fn stale(&mut self) -> bool {
        false
    }

    /// Whether the chair stands against an obstacle: its last step was
    /// stopped by contact (a simulated base knows; a real one may not).
    /// Default: never.
    fn contact(&self) -> bool {
        false
    }
}

/// The sonar ring: the latest reading of each sensor.
pub trait Sensors {
    /// The readings at time `t_s` (held between updates); `pose` is the
    /// odometry, for a simulated ring that ray-casts its world. `None`: no
    /// sonar.
    fn read(&mut self, t_s: f64, pose: Pose2) -> Option<&[Echo]>;
}

/// No sonar at all.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoSensors;

impl Sensors for NoSensors {
    fn read(&mut self, _t_s: f64, _pose: Pose2) -> Option<&[Echo]> {
        None
    }
}
