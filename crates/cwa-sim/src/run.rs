//! The fixed-step simulation loop.

use crate::scenario::Scenario;
use crate::summary::Summary;
use crate::trace::SensorLog;
use crate::trace::{Trace, TraceRow};
use crate::unicycle::integrate;
use cwa_control::{Controller, Status};
use cwa_path::Vec2;
use cwa_world::feedback::{feedback_force, path_error_force_in_chair, F_MAX};
use cwa_world::{in_danger, obstacle_force_in_chair, UltrasonicRing};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::sync::Arc;

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Every step.
    pub trace: Trace,
    /// The summary.
    pub summary: Summary,
    /// Sensor readings, when `[sim] sensors_csv = true`.
    pub sensors: Option<SensorLog>,
}

/// Runs `scenario`: at each step `t = k·dt` the stick script is read, the
/// controller computes the command from the current pose, and the unicycle
/// is integrated exactly over `dt`, with the `[disturbance]` curvature
/// added. Deterministic: the same scenario (and seed) gives a bit-identical
/// trace.
pub fn run(scenario: &Scenario) -> RunResult {
    let dt = scenario.sim.dt_s;
    let steps = (scenario.sim.duration_s / dt).round() as u64;
    let path = Arc::new(scenario.path.clone());
    let mut controller = match Controller::new(
        path.clone(),
        scenario.params,
        scenario.limits,
        scenario.mode,
        scenario.start,
    ) {
        Ok(c) => c,
        // Scenario validation already checked these; an empty run is the
        // safe answer if it ever fails.
        Err(_) => {
            return RunResult {
                trace: Trace::default(),
                summary: Summary::of(&scenario.name, &Trace::default(), dt, path.length_m()),
                sensors: None,
            }
        }
    };
    let mut pose = scenario.start;
    let with_world = !scenario.world.is_empty();
    let mut ring = UltrasonicRing::new(scenario.sensors).ok();
    let mut sensor_log = (with_world && scenario.sim.sensors_csv).then(SensorLog::default);
    let sigma = scenario.disturbance.curvature_sigma_per_m;
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.disturbance.seed);
    let noise = Normal::new(0.0, sigma.max(0.0)).ok();
    let mut trace = Trace {
        rows: Vec::with_capacity(steps as usize),
    };
    for k in 0..steps {
        let t = k as f64 * dt;
        let stick = scenario.input.at(t);
        let rep = controller.step(pose, stick, dt);
        let status = match rep.status {
            Status::Ok => "ok",
            Status::EndOfPath => "end",
            Status::InvalidInput(_) => "invalid",
        };
        // The world: clearance, sensors, obstacle and feedback force. The
        // feedback force is only recorded (felt), never fed to the chair.
        let position = pose.position_in_world();
        let (clearance, f_ob, danger) = match (with_world, ring.as_mut()) {
            (true, Some(ring)) => {
                let c = scenario
                    .world
                    .clearance(&scenario.footprint, position, pose.heading_rad);
                if ring.update(t, &scenario.world, position, pose.heading_rad) {
                    if let Some(log) = sensor_log.as_mut() {
                        log.rows
                            .push((t, ring.readings().iter().map(|e| e.range_m()).collect()));
                    }
                }
                let nearest = ring.nearest();
                (
                    Some(c),
                    obstacle_force_in_chair(nearest, &scenario.obstacle_force),
                    in_danger(nearest.map(|n| n.0), scenario.obstacle_force.r_s_m),
                )
            }
            _ => (None, Vec2::zeros(), false),
        };
        let l = position - rep.desired_position_in_world;
        let f_pe = path_error_force_in_chair(l, pose.heading_rad, scenario.params.p);
        let f_fb = feedback_force(f_pe, f_ob, F_MAX);
        let front = scenario
            .target_line
            .as_deref()
            .and_then(|name| {
                scenario
                    .world
                    .front_to_line(&scenario.footprint, position, pose.heading_rad, name)
            })
            .unwrap_or(f64::NAN);
        trace.rows.push(TraceRow {
            t_s: t,
            x_m: pose.x_m,
            y_m: pose.y_m,
            heading_rad: pose.heading_rad,
            v_mps: rep.command.v_mps,
            omega_radps: rep.command.omega_radps,
            s_d_m: rep.s_d_m,
            lateral_error_m: rep.lateral_error_m,
            lambda: rep.lambda,
            fx: stick.fx,
            fy: stick.fy,
            mode: rep.mode,
            singular: rep.singular,
            saturated: rep.saturated,
            limited: rep.limited,
            delta_theta_rad: rep.delta_theta_rad,
            curvature_per_m: rep.curvature_per_m,
            status,
            reset: rep.reset,
            min_clearance_m: clearance.as_ref().map_or(f64::NAN, |c| c.min_m),
            collided: clearance.as_ref().is_some_and(|c| c.collided),
            f_ob_in_chair: [f_ob.x, f_ob.y],
            f_fb_in_chair: [f_fb.x, f_fb.y],
            front_to_target_m: front,
            singular_case: rep.singular_case.map_or(0, |c| c.number()),
            danger,
        });
        if scenario.sim.stop_at_end && rep.status == Status::EndOfPath && rep.command.v_mps == 0.0 {
            break;
        }
        let mut actual = rep.command;
        if sigma > 0.0 {
            if let Some(n) = noise {
                actual.omega_radps += n.sample(&mut rng) * rep.command.v_mps.abs();
            }
        }
        pose = integrate(pose, actual, dt);
    }
    let summary = Summary::of(&scenario.name, &trace, dt, path.length_m());
    RunResult {
        trace,
        summary,
        sensors: sensor_log,
    }
}
