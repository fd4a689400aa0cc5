//! The chair's base and its sonar, behind traits: the simulated chair and
//! ring are the built-in implementations (`cwa_sim::live`), so a real motor
//! driver or sensor board is one more implementation.

use cwa_control::{Command, Pose2, WheelSpeeds};
use cwa_world::Echo;

/// The drive base: wheel speeds out, odometry in.
pub trait Base {
    /// Applies one cycle's command for `dt_s` seconds (a real base takes
    /// the wheel speeds; a simulated one integrates the body command). An
    /// error is a fault: the loop commands an emergency stop.
    fn apply(&mut self, command: Command, wheels: WheelSpeeds, dt_s: f64) -> Result<(), String>;

    /// The chair's pose now (odometry), world frame. An error is a fault.
    fn odometry(&mut self) -> Result<Pose2, String>;

    /// Declares the chair to be at `pose` (the GUI's initial pose, with the
    /// chair at rest): a real base resets its odometry there, a simulated
    /// one moves its chair. By default a base cannot, and says so.
    fn reset_pose(&mut self, _pose: Pose2) -> Result<(), String> {
        Err("this base cannot set its pose".into())
    }

    /// Whether the base's own inputs are stale (a robot's odometry that
    /// has stopped arriving, `cwa ros2`): while they are, the loop brings
    /// the chair to rest at the deceleration limit, as for a stale stick
    /// (safety `stale`). Default: never.
    fn stale(&mut self) -> bool {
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
