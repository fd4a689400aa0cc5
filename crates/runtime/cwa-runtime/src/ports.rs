//! The tick's ports: what every loop plugs into the one body round the
//! tick ([`crate::drive`]), whatever its clock: the drive base
//! ([`Base`]: wheel speeds out, odometry in) and the sonar ring
//! ([`Sensors`]), the readings as a cycle records them ([`SonarRanges`]),
//! and the changes asked from outside between two ticks ([`Change`]).
//!
//! The simulated chair and ring are the built-in implementations
//! (`cwa_sim::plant`), a robot's are `cwa_ros2::node`'s, a replay's are
//! the recording's (`cwa_sim::recording`); a real motor driver or sensor
//! board is one more implementation. Nothing here keeps a clock: the live
//! loop's deadlines are in [`crate::live`].

use cwa_control::{Command, EpcParams, Mode, Pose2, WheelSpeeds};
use cwa_world::Echo;
use std::sync::Arc;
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
    /// A replayed base doing what the recording says its base did (its
    /// odometry failed, it refused the command).
    #[error("the recording holds the base's {0}")]
    Recorded(&'static str),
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

    /// Whether the footprint at the pose the base would report now
    /// touches or overlaps an obstacle, if the base has asked its world
    /// (a simulated base asks once a step). `None`: not known, the caller
    /// asks the world itself. Default: not known.
    fn touching(&self) -> Option<bool> {
        None
    }
}

/// The sonar ring: the latest reading of each sensor.
pub trait Sensors {
    /// The readings at time `t_s` (held between updates); `pose` is the
    /// odometry, for a simulated ring that ray-casts its world. `None`: no
    /// sonar.
    fn read(&mut self, t_s: f64, pose: Pose2) -> Option<&[Echo]>;

    /// Whether the last read brought new readings (a ring that updates at
    /// its own rate holds its readings between updates). Default: every
    /// read does.
    fn updated(&self) -> bool {
        true
    }
}

/// No sonar at all.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoSensors;

impl Sensors for NoSensors {
    fn read(&mut self, _t_s: f64, _pose: Pose2) -> Option<&[Echo]> {
        None
    }
}

/// The most sonar readings a cycle records. A ring that reports more is a
/// fault: the loop stops the chair rather than record part of it.
pub const MAX_RECORDED_SENSORS: usize = 64;

/// One cycle's sonar readings, by value (nothing allocated):
/// `ranges_m[i]` for `i < count`, NaN where sensor `i` had no echo.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SonarRanges {
    /// Readings held (0: no sonar).
    pub count: usize,
    /// The ranges, m.
    pub ranges_m: [f64; MAX_RECORDED_SENSORS],
}

impl Default for SonarRanges {
    fn default() -> Self {
        Self {
            count: 0,
            ranges_m: [f64::NAN; MAX_RECORDED_SENSORS],
        }
    }
}

impl SonarRanges {
    /// The readings of `echoes`; `None` if a record cannot hold them:
    /// more than [`MAX_RECORDED_SENSORS`], or a range that is not a
    /// finite number (a NaN or infinite [`Echo::Range`]: a faulty sensor,
    /// which a record would show as no echo). A loop that gets `None`
    /// stops the chair: a fault ([`crate::drive`]).
    pub fn of(echoes: Option<&[Echo]>) -> Option<Self> {
        let e = echoes.unwrap_or(&[]);
        if e.len() > MAX_RECORDED_SENSORS
            || e.iter()
                .any(|x| x.range_m().is_some_and(|r| !r.is_finite()))
        {
            return None;
        }
        let mut ranges_m = [f64::NAN; MAX_RECORDED_SENSORS];
        for (r, echo) in ranges_m.iter_mut().zip(e) {
            *r = echo.range_m().unwrap_or(f64::NAN);
        }
        Some(Self {
            count: e.len(),
            ranges_m,
        })
    }

    /// The readings held.
    pub fn as_slice(&self) -> &[f64] {
        &self.ranges_m[..self.count]
    }

    /// The readings as echoes (NaN: no echo).
    pub fn echoes(&self) -> impl Iterator<Item = Echo> + '_ {
        self.as_slice().iter().map(|&r| {
            if r.is_finite() {
                Echo::Range(r)
            } else {
                Echo::NoEcho
            }
        })
    }
}

/// Some of the controller's parameters, to be changed on the set in
/// effect (`None`: unchanged).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ParamPatch {
    /// The elastic coefficient's scale `β` (eq. 3.24), ≥ 0.
    pub beta: Option<f64>,
    /// The forward speed in Auto mode, m/s, in `[0, 10]`.
    pub auto_speed_mps: Option<f64>,
}

impl ParamPatch {
    /// `params` with the given fields replaced (not validated: the cycle
    /// validates what it is given).
    pub fn applied_to(&self, params: &EpcParams) -> EpcParams {
        let mut p = *params;
        if let Some(b) = self.beta {
            p.elastic.beta = b;
        }
        if let Some(v) = self.auto_speed_mps {
            p.auto_speed_mps = v;
        }
        p
    }
}

/// What is asked.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Change {
    /// Switch mode.
    Mode(Mode),
    /// Replace the whole parameter set (validated by the cycle): a preset,
    /// or a recorded change replayed.
    Params(EpcParams),
    /// Change only the fields given, on the set in effect when the loop
    /// applies it (validated as a whole): two patches of different fields
    /// both take effect, whatever their order. Recorded as the full set
    /// it gave ([`Change::as_applied`]).
    Patch(ParamPatch),
    /// A speed limit, m/s.
    SpeedLimit(f64),
    /// Start again from `pose` on `path` (or the same path): the base is
    /// told its pose and the controller starts afresh. Applied only with
    /// the chair at rest.
    Restart {
        /// The new guide path, if any.
        path: Option<Arc<cwa_path::GuidePath>>,
        /// The pose, world frame.
        pose: Pose2,
    },
}

impl Change {
    /// The change as a recording keeps it once applied on `params_after`
    /// (the set in effect after it): a patch as the full set it gave, so
    /// that a replay applies the same set whatever came before it.
    pub fn as_applied(&self, params_after: &EpcParams) -> Change {
        match self {
            Change::Patch(_) => Change::Params(*params_after),
            other => other.clone(),
        }
    }
}
