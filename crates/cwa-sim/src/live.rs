//! The simulated chair and ring behind the live loop's [`Base`] and
//! [`Sensors`] traits: `cwa serve` drives them in real time exactly as
//! `cwa sim` does offline (the same unicycle, the same ring, the same
//! world).

use crate::unicycle::integrate;
use cwa_control::{Command, Pose2, WheelSpeeds};
use cwa_runtime::live::{Base, Sensors};
use cwa_world::{Echo, RingParams, UltrasonicRing, World, WorldError};

/// A simulated drive base: the body command integrated exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimBase {
    pose: Pose2,
}

impl SimBase {
    /// A base at `start`.
    pub fn new(start: Pose2) -> Self {
        Self { pose: start }
    }
}

impl Base for SimBase {
    fn apply(&mut self, command: Command, _wheels: WheelSpeeds, dt_s: f64) -> Result<(), String> {
        self.pose = integrate(self.pose, command, dt_s);
        if self.pose.is_finite() {
            Ok(())
        } else {
            Err("the simulated pose is not finite".into())
        }
    }

    fn odometry(&mut self) -> Result<Pose2, String> {
        Ok(self.pose)
    }
}

/// A simulated ring of sensors in a simulated world.
#[derive(Debug, Clone)]
pub struct SimSensors {
    ring: UltrasonicRing,
    world: World,
}

impl SimSensors {
    /// The ring `params` in `world`.
    pub fn new(params: RingParams, world: World) -> Result<Self, WorldError> {
        Ok(Self {
            ring: UltrasonicRing::new(params)?,
            world,
        })
    }
}

impl Sensors for SimSensors {
    fn read(&mut self, t_s: f64, pose: Pose2) -> Option<&[Echo]> {
        if self.world.is_empty() {
            return None;
        }
        self.ring
            .update(t_s, &self.world, pose.position_in_world(), pose.heading_rad);
        Some(self.ring.readings())
    }
}
