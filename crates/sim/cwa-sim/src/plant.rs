//! The simulated chair and ring: the one plant that `cwa sim`, the virtual
//! studies, the replay and `cwa serve` drive, behind the tick's ports
//! [`Base`] and [`Sensors`] ([`cwa_runtime::ports`]).
//!
//! The base drives its two wheels at the rim speeds it is sent, each
//! clamped to the chair's wheel limit, as a differential drive:
//! `v = (v_L + v_R)/2`, `ω = (v_R − v_L)/w` with the track width `w`, plus
//! the scenario's seeded curvature disturbance `δω = n·|v|`,
//! `n ~ N(0, σ²)`; the pose is integrated exactly over the step
//! ([`crate::unicycle::integrate`]). In a world with obstacles the chair
//! stops at contact, as a real chair against a wall does: a step that
//! would take the footprint from clear into an obstacle is not taken (the
//! contact is reported). A chair that starts in contact may move.

use crate::error::SimError;
use crate::unicycle::integrate;
use cwa_control::{Command, Pose2, WheelSpeeds};
use cwa_runtime::{Base, BaseError, Sensors};
use cwa_scenario::Scenario;
use cwa_world::{Echo, Footprint, RingParams, UltrasonicRing, World, WorldError};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::sync::Arc;

/// The seeded curvature disturbance of `[disturbance]`.
#[derive(Debug, Clone)]
struct Disturbance {
    rng: ChaCha8Rng,
    normal: Normal<f64>,
}

/// The simulated drive base.
#[derive(Debug, Clone)]
pub struct SimBase {
    pose: Pose2,
    track_m: f64,
    wheel_max_mps: f64,
    obstacles: Option<(Arc<World>, Footprint)>,
    disturbance: Option<Disturbance>,
    contact: bool,
    /// Whether the footprint at `pose` is in an obstacle (`None`: not yet
    /// known), so that a step asks the world once, for the new pose.
    pose_collides: Option<bool>,
}

/// Bisection steps of a step that ends in an obstacle: the chair ends
/// within 2⁻²⁰ of the step from the obstacle (10 nm for a 1 cm step).
const CONTACT_BISECTIONS: u32 = 20;

impl SimBase {
    /// The base of `scenario`: its start, track width, wheel limit, world,
    /// footprint and disturbance.
    pub fn of(scenario: &Scenario) -> Self {
        let d = scenario.disturbance();
        let disturbance = (d.curvature_sigma_per_m > 0.0)
            .then(|| Normal::new(0.0, d.curvature_sigma_per_m).ok())
            .flatten()
            .map(|normal| Disturbance {
                rng: ChaCha8Rng::seed_from_u64(d.seed),
                normal,
            });
        let world = scenario.world();
        Self {
            pose: scenario.start(),
            track_m: scenario.geometry().track_width_m,
            wheel_max_mps: scenario.limits().wheel_max_mps,
            obstacles: (!world.is_empty()).then(|| (Arc::new(world.clone()), scenario.footprint())),
            disturbance,
            contact: false,
            pose_collides: None,
        }
    }

    /// The pose part of the way through a step that ends in an obstacle:
    /// the largest clear fraction of the step, by bisection (to a
    /// millionth of the step; the chair ends against the obstacle).
    fn up_to_contact(&self, command: Command, dt_s: f64) -> Pose2 {
        let (mut clear, mut blocked) = (0.0, 1.0);
        for _ in 0..CONTACT_BISECTIONS {
            let mid = 0.5 * (clear + blocked);
            if self.collides(integrate(self.pose, command, mid * dt_s)) {
                blocked = mid;
            } else {
                clear = mid;
            }
        }
        integrate(self.pose, command, clear * dt_s)
    }

    fn collides(&self, pose: Pose2) -> bool {
        self.obstacles
            .as_ref()
            .is_some_and(|(w, f)| w.in_contact(f, pose.position_in_world(), pose.heading_rad))
    }
}

impl Base for SimBase {
    fn apply(
        &mut self,
        _command: Command,
        wheels: WheelSpeeds,
        dt_s: f64,
    ) -> Result<(), BaseError> {
        let clamp = |v: f64| v.clamp(-self.wheel_max_mps, self.wheel_max_mps);
        let (left, right) = (clamp(wheels.left_mps), clamp(wheels.right_mps));
        let v = 0.5 * (left + right);
        let mut omega = (right - left) / self.track_m;
        if let Some(d) = self.disturbance.as_mut() {
            omega += d.normal.sample(&mut d.rng) * v.abs();
        }
        let next = integrate(
            self.pose,
            Command {
                v_mps: v,
                omega_radps: omega,
            },
            dt_s,
        );
        if !next.is_finite() {
            return Err(BaseError::NotFinite("simulated pose"));
        }
        let command = Command {
            v_mps: v,
            omega_radps: omega,
        };
        if self.obstacles.is_none() {
            self.pose = next;
            return Ok(());
        }
        let here = match self.pose_collides {
            Some(c) => c,
            None => self.collides(self.pose),
        };
        let there = self.collides(next);
        self.contact = !here && there;
        if self.contact {
            // The pose a clear fraction of the step: not in the obstacle.
            self.pose = self.up_to_contact(command, dt_s);
            self.pose_collides = Some(false);
        } else {
            self.pose = next;
            self.pose_collides = Some(there);
        }
        Ok(())
    }

    fn odometry(&mut self) -> Result<Pose2, BaseError> {
        Ok(self.pose)
    }

    fn reset_pose(&mut self, pose: Pose2) -> Result<(), BaseError> {
        if !pose.is_finite() {
            return Err(BaseError::NotFinite("pose"));
        }
        self.pose = pose;
        self.contact = false;
        self.pose_collides = None;
        Ok(())
    }

    fn contact(&self) -> bool {
        self.contact
    }

    /// Whether the footprint at the current pose touches or overlaps an
    /// obstacle, as the last step asked the world ([`World::in_contact`]),
    /// or, after a step stopped at contact ([`Base::contact`]), `false`
    /// (the pose the bisection found clear). `None` before the first step,
    /// after [`Base::reset_pose`], or with no obstacles: ask the world.
    fn touching(&self) -> Option<bool> {
        self.pose_collides
    }
}

/// A simulated ring of sensors in a simulated world.
#[derive(Debug, Clone)]
pub struct SimSensors {
    ring: UltrasonicRing,
    world: Arc<World>,
    updated: bool,
}

impl SimSensors {
    /// The ring `params` in `world`.
    pub fn new(params: RingParams, world: World) -> Result<Self, WorldError> {
        let mut ring = UltrasonicRing::new(params)?;
        // Scans allocate nothing in the loop.
        ring.reserve_for(&world);
        Ok(Self {
            ring,
            world: Arc::new(world),
            updated: false,
        })
    }

    /// The ring of `scenario` in its world.
    pub fn of(scenario: &Scenario) -> Result<Self, SimError> {
        Self::new(scenario.sensors(), scenario.world().clone())
            .map_err(|e| cwa_scenario::ScenarioError::part(scenario.name(), "sensors", e).into())
    }

    /// The readings of the last read (`None`: no world, so no sonar).
    pub fn readings(&self) -> Option<&[Echo]> {
        (!self.world.is_empty()).then(|| self.ring.readings())
    }
}

impl Sensors for SimSensors {
    fn read(&mut self, t_s: f64, pose: Pose2) -> Option<&[Echo]> {
        if self.world.is_empty() {
            self.updated = false;
            return None;
        }
        self.updated =
            self.ring
                .update(t_s, &self.world, pose.position_in_world(), pose.heading_rad);
        Some(self.ring.readings())
    }

    /// Whether the last read brought new readings (the ring updates at its
    /// own rate and holds its readings between updates).
    fn updated(&self) -> bool {
        self.updated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(extra: &str) -> Scenario {
        Scenario::parse(
            &format!(
                "name = \"t\"\n[path]\ncontrol_points = [[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]]\n[start]\nx_m = 0.0\ny_m = 0.0\n{extra}"
            ),
            "t",
            None,
        )
        .unwrap()
    }

    #[test]
    fn the_wheels_drive_it_and_their_limit_holds() {
        let sc = scenario("");
        let mut b = SimBase::of(&sc);
        let g = sc.geometry();
        // 0.5 m/s straight: the wheels' mean.
        let w = g.wheel_speeds(0.5, 0.0);
        b.apply(Command::default(), w, 1.0).unwrap();
        assert!((b.odometry().unwrap().x_m - 0.5).abs() < 1e-12);
        // A spin asking 2 m/s of each wheel: clamped to the wheel limit.
        let mut b = SimBase::of(&sc);
        let w = g.wheel_speeds(0.0, 4.0 / g.track_width_m);
        b.apply(Command::default(), w, 0.1).unwrap();
        let wmax = sc.limits().wheel_max_mps;
        let want = 2.0 * wmax / g.track_width_m * 0.1;
        assert!((b.odometry().unwrap().heading_rad - want).abs() < 1e-12);
    }

    #[test]
    fn it_stops_at_a_wall() {
        let sc = scenario(
            "[world]\nobstacles = [{ name = \"wall\", shape = \"rectangle\", x_m = 2.0, y_m = 0.0, length_m = 0.2, width_m = 4.0 }]\n",
        );
        let mut b = SimBase::of(&sc);
        let w = sc.geometry().wheel_speeds(1.0, 0.0);
        let mut blocked_at = None;
        for k in 0..400 {
            b.apply(Command::default(), w, 0.01).unwrap();
            if b.contact() && blocked_at.is_none() {
                blocked_at = Some(k);
            }
        }
        assert!(blocked_at.is_some(), "it reached the wall");
        let p = b.odometry().unwrap();
        let f = sc.footprint();
        let front = p.x_m + f.offset_m + 0.5 * f.length_m;
        assert!(
            front <= 1.9 + 1e-9 && front > 1.87,
            "stopped at the wall's face: {front}"
        );
    }
}
