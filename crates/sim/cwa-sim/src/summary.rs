//! The summary of a run (`summary.json`).

use crate::trace::{Trace, TraceRow};
use serde::{Deserialize, Serialize};

/// What a run came to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub name: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Distance driven by the reference point, m (`Σ |v| dt`).
    pub distance_m: f64,
    /// Distance driven backwards, m.
    pub backward_distance_m: f64,
    /// Lateral error at the end, m (signed).
    pub final_lateral_error_m: f64,
    /// Largest |lateral error|, m.
    pub max_abs_lateral_error_m: f64,
    /// Steps spent in the singular region.
    pub singular_steps: u64,
    /// Entries into the singular region: steps inside it whose previous
    /// step was outside (a run that starts inside counts one).
    pub singular_entries: u64,
    /// Steps with the turn rate saturated.
    pub saturated_steps: u64,
    /// Steps with the approach/lateral-demand limit active.
    pub limited_steps: u64,
    /// Steps whose stick was refused (read as neutral: a controlled stop).
    pub invalid_steps: u64,
    /// Emergency stops: steps whose pose or step was refused, or whose
    /// command was not finite (zero command at once, not ramped).
    pub emergency_stops: u64,
    /// Steps where the per-wheel limit scaled the command down.
    pub wheel_limited_steps: u64,
    /// Resets of the desired point to the nearest path point (4.3.3).
    pub resets: u64,
    /// Whether the chair reached the path's end: the desired point within
    /// 5 cm of it with the chair near it (`‖R − R_d‖` within the reach
    /// tolerance, `max(1 m, 1.5 l_max)`).
    pub reached_end: bool,
    /// Final desired arc length, m.
    pub final_s_d_m: f64,
    /// Path length, m.
    pub path_length_m: f64,
    /// Steps simulated.
    pub steps: u64,
    /// Smallest footprint–obstacle clearance, m (`null` with no obstacles).
    pub min_clearance_m: Option<f64>,
    /// Whether the footprint ever touched an obstacle.
    pub collided: bool,
    /// When it first did, s.
    pub first_collision_t_s: Option<f64>,
    /// Front border to the target line at the end, m (negative: crossed).
    pub final_front_to_target_m: Option<f64>,
    /// Steps in danger: an echo inside the security region (Fig. 5.10).
    pub danger_steps: u64,
    /// When the chair was first in danger, s.
    pub first_danger_t_s: Option<f64>,
}

/// Builds a [`Summary`] row by row, in constant memory (for streamed runs).
#[derive(Debug, Clone)]
pub struct SummaryBuilder {
    s: Summary,
    dt_s: f64,
    reach_tolerance_m: f64,
    was_singular: bool,
    last_front: Option<f64>,
}

impl SummaryBuilder {
    /// A builder for a run on a path of `path_length_m`, step `dt_s`; the
    /// end counts as reached with the chair within `reach_tolerance_m` of
    /// the path there.
    pub fn new(name: &str, dt_s: f64, path_length_m: f64, reach_tolerance_m: f64) -> Self {
        Self {
            s: Summary {
                name: name.to_string(),
                duration_s: 0.0,
                distance_m: 0.0,
                backward_distance_m: 0.0,
                final_lateral_error_m: 0.0,
                max_abs_lateral_error_m: 0.0,
                singular_steps: 0,
                singular_entries: 0,
                saturated_steps: 0,
                limited_steps: 0,
                invalid_steps: 0,
                emergency_stops: 0,
                wheel_limited_steps: 0,
                resets: 0,
                reached_end: false,
                final_s_d_m: 0.0,
                path_length_m,
                steps: 0,
                min_clearance_m: None,
                collided: false,
                first_collision_t_s: None,
                final_front_to_target_m: None,
                danger_steps: 0,
                first_danger_t_s: None,
            },
            dt_s,
            reach_tolerance_m,
            was_singular: false,
            last_front: None,
        }
    }

    /// Adds one row.
    pub fn push(&mut self, r: &TraceRow) {
        let s = &mut self.s;
        let dt = self.dt_s;
        s.steps += 1;
        s.duration_s = s.steps as f64 * dt;
        s.distance_m += r.v_mps.abs() * dt;
        if r.v_mps < 0.0 {
            s.backward_distance_m += -r.v_mps * dt;
        }
        s.final_lateral_error_m = r.lateral_error_m;
        s.final_s_d_m = r.s_d_m;
        s.max_abs_lateral_error_m = s.max_abs_lateral_error_m.max(r.lateral_error_m.abs());
        s.singular_steps += u64::from(r.singular);
        s.singular_entries += u64::from(r.singular && !self.was_singular);
        self.was_singular = r.singular;
        s.saturated_steps += u64::from(r.saturated);
        s.limited_steps += u64::from(r.limited);
        s.invalid_steps += u64::from(r.status == cwa_control::Status::InvalidStick);
        s.emergency_stops += u64::from(r.status.is_emergency_stop());
        s.wheel_limited_steps += u64::from(r.wheel_limited);
        s.resets += u64::from(r.reset);
        if r.min_clearance_m.is_finite() {
            s.min_clearance_m = Some(
                s.min_clearance_m
                    .map_or(r.min_clearance_m, |m: f64| m.min(r.min_clearance_m)),
            );
        }
        if r.collided && !s.collided {
            s.collided = true;
            s.first_collision_t_s = Some(r.t_s);
        }
        s.danger_steps += u64::from(r.danger);
        if r.danger && s.first_danger_t_s.is_none() {
            s.first_danger_t_s = Some(r.t_s);
        }
        if r.s_d_m >= s.path_length_m - 0.05 && r.error_norm_m <= self.reach_tolerance_m {
            s.reached_end = true;
        }
        self.last_front = r
            .front_to_target_m
            .is_finite()
            .then_some(r.front_to_target_m);
    }

    /// The summary of the rows pushed.
    pub fn finish(mut self) -> Summary {
        self.s.final_front_to_target_m = self.last_front;
        self.s
    }
}

impl Summary {
    /// Summarises `trace` of a run on a path of `path_length_m`, step
    /// `dt_s`, with the end's reach tolerance (see [`SummaryBuilder`]).
    pub fn of(
        name: &str,
        trace: &Trace,
        dt_s: f64,
        path_length_m: f64,
        reach_tolerance_m: f64,
    ) -> Self {
        let mut b = SummaryBuilder::new(name, dt_s, path_length_m, reach_tolerance_m);
        for r in &trace.rows {
            b.push(r);
        }
        b.finish()
    }
}
