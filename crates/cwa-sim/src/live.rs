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

    fn reset_pose(&mut self, pose: Pose2) -> Result<(), String> {
        if !pose.is_finite() {
            return Err("the pose is not finite".into());
        }
        self.pose = pose;
        Ok(())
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

/// The one control cycle of a scenario: its path, parameters, limits,
/// mode, start, geometry, ring and obstacle force (what every live loop
/// of it runs).
pub fn cycle_for(sc: &crate::Scenario) -> Result<cwa_runtime::Cycle, String> {
    let controller = cwa_control::Controller::new(
        std::sync::Arc::new(sc.path().clone()),
        sc.params(),
        sc.limits(),
        sc.mode(),
        sc.start(),
    )
    .and_then(|c| c.with_geometry(sc.geometry()))
    .map_err(|e| e.to_string())?;
    cwa_runtime::Cycle::new(controller, sc.sensors(), sc.obstacle_force())
        .map_err(|e| e.to_string())
}

/// The live loop of a scenario on the simulated chair and ring, as `cwa
/// serve` runs it: the scenario's path, start, chair, controller, world,
/// sensors and obstacle force (its `[input]` and `[sim]` are not used).
pub fn sim_loop(
    sc: &crate::Scenario,
    config: cwa_runtime::live::LiveConfig,
    shared: std::sync::Arc<cwa_runtime::live::Shared>,
    requests: std::sync::mpsc::Receiver<cwa_runtime::live::Request>,
    records: Option<std::sync::mpsc::SyncSender<cwa_runtime::live::Record>>,
) -> Result<cwa_runtime::live::LiveLoop<SimBase, SimSensors>, String> {
    let max = cwa_runtime::live::MAX_RECORDED_SENSORS;
    if sc.sensors().count > max {
        return Err(format!(
            "{}: sensors.count = {}: a served session records at most {max} sensors",
            sc.name(),
            sc.sensors().count
        ));
    }
    let cycle = cycle_for(sc)?;
    let sensors = SimSensors::new(sc.sensors(), sc.world().clone()).map_err(|e| e.to_string())?;
    cwa_runtime::live::LiveLoop::new(
        cycle,
        SimBase::new(sc.start()),
        sensors,
        config,
        shared,
        requests,
        records,
    )
}
