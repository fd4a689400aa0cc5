//! The summary of a run (`summary.json`).

use crate::trace::Trace;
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
    /// Steps whose input was rejected (stop commanded).
    pub invalid_steps: u64,
    /// Resets of the desired point to the nearest path point (4.3.3).
    pub resets: u64,
    /// Whether the desired point reached the path's end (within 5 cm).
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

impl Summary {
    /// Summarises `trace` of a run on a path of `path_length_m`, step `dt_s`.
    pub fn of(name: &str, trace: &Trace, dt_s: f64, path_length_m: f64) -> Self {
        let rows = &trace.rows;
        let mut s = Summary {
            name: name.to_string(),
            duration_s: rows.len() as f64 * dt_s,
            distance_m: 0.0,
            backward_distance_m: 0.0,
            final_lateral_error_m: rows.last().map_or(0.0, |r| r.lateral_error_m),
            max_abs_lateral_error_m: 0.0,
            singular_steps: 0,
            singular_entries: 0,
            saturated_steps: 0,
            limited_steps: 0,
            invalid_steps: 0,
            resets: 0,
            reached_end: false,
            final_s_d_m: rows.last().map_or(0.0, |r| r.s_d_m),
            path_length_m,
            steps: rows.len() as u64,
            min_clearance_m: None,
            collided: false,
            first_collision_t_s: None,
            final_front_to_target_m: rows
                .last()
                .map(|r| r.front_to_target_m)
                .filter(|v| v.is_finite()),
            danger_steps: 0,
            first_danger_t_s: None,
        };
        let mut was_singular = false;
        for r in rows {
            s.singular_entries += u64::from(r.singular && !was_singular);
            was_singular = r.singular;
            s.danger_steps += u64::from(r.danger);
            if r.danger && s.first_danger_t_s.is_none() {
                s.first_danger_t_s = Some(r.t_s);
            }
            s.distance_m += r.v_mps.abs() * dt_s;
            if r.v_mps < 0.0 {
                s.backward_distance_m += -r.v_mps * dt_s;
            }
            s.max_abs_lateral_error_m = s.max_abs_lateral_error_m.max(r.lateral_error_m.abs());
            s.singular_steps += u64::from(r.singular);
            s.saturated_steps += u64::from(r.saturated);
            s.limited_steps += u64::from(r.limited);
            s.invalid_steps += u64::from(r.status == "invalid");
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
            if r.s_d_m >= path_length_m - 0.05 {
                s.reached_end = true;
            }
        }
        s
    }
}
