//! The trial metrics (sections 3.8.5 and 5.5), computed row by row from a
//! trial's trace, and the end rule that stops a trial.
//!
//! A trial starts at its first row (a virtual driver), or at the first row
//! whose stick is off neutral (a person, `cwa experiment serve`). Over the
//! rows `k = 0 … K` of a trial (the trace's rows, one per cycle
//! of length `dt`, stick `(f_x, f_y)` in the controller's units, N):
//!
//! - **travel time** `travel_time_s`: `t_m − t_0`, where `t_m` is the last
//!   row at which the chair moved (`|v| > 1 mm/s`), or the row at which the
//!   target was reached when that ends the trial (`[end] on_target`);
//!   0 if it never moved;
//! - **parallel joystick move** `parallel_move` (3.8.5): the accumulated
//!   variation of the forward stick, `Σ_k |f_x,k − f_x,k−1|`, with
//!   `f_x,−1 = 0` (the stick starts at neutral), N;
//! - **normal joystick move** `normal_move`: the same for the sideways
//!   stick, `Σ_k |f_y,k − f_y,k−1|`, N;
//! - **shortest distance** `min_distance_m`: `min_k d_k`, with `d_k` the
//!   distance from the footprint rectangle to the protocol's measured
//!   obstacle (`[measure] obstacle`; the nearest obstacle if none is named).
//!   In a head-on approach to a wall (Case 1) this is the distance from the
//!   front border to the wall (Table 5.1); round a bin (Case 2), from the
//!   footprint to the bin (Table 5.2). 0 on contact;
//! - **collided**: the footprint touched or overlapped any obstacle at some
//!   row (the trace's `collided` column, the simulator's ground truth);
//! - **target unreached**: the target was never reached: the front border
//!   never crossed the line (`cross_line`, Case 1), the VCP never passed
//!   between the line's end points (`pass_line`, the doorway of Case 2), or
//!   never came within the radius of the point (`reach`);
//! - **oscillations** (Table 5.3): the number of times the chair settles on
//!   a side of the path, counted with hysteresis: with the band `h`
//!   (`[measure] oscillation_band_m`, default 0.05 m), the side becomes
//!   +1 when the lateral error `e > h`, −1 when `e < −h`, and each change
//!   of side (the first included) is one oscillation. One detour round an
//!   obstacle counts 1; an overshoot across the path on the way back, 2;
//! - **danger time** `danger_time_s`: `dt ·` the number of rows in the
//!   danger state (an echo inside the security region, Fig. 5.10);
//! - **outcome**: `collision` if collided, else `target-unreached` if the
//!   target was never reached, else `success` (5.5.2, 5.5.3).

use crate::protocol::{EndRule, Target};
use cwa_path::Vec2;
use cwa_sim::TraceRow;
use cwa_world::{Footprint, World};
use serde::Serialize;
use std::sync::Arc;

/// Faster than this counts as moving, m/s.
pub const MOVING_MPS: f64 = 1e-3;

/// A trial's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// Target reached without a collision.
    Success,
    /// No collision, target never reached.
    TargetUnreached,
    /// The chair touched an obstacle.
    Collision,
}

impl Outcome {
    /// The CSV word.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Success => "success",
            Self::TargetUnreached => "target-unreached",
            Self::Collision => "collision",
        }
    }

    /// Parses the CSV word.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "success" => Some(Self::Success),
            "target-unreached" => Some(Self::TargetUnreached),
            "collision" => Some(Self::Collision),
            _ => None,
        }
    }
}

/// The metrics of one trial (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrialMetrics {
    /// s.
    pub travel_time_s: f64,
    /// N.
    pub parallel_move: f64,
    /// N.
    pub normal_move: f64,
    /// m (+∞ in an empty world).
    pub min_distance_m: f64,
    /// Any contact.
    pub collided: bool,
    /// Target never reached.
    pub target_unreached: bool,
    /// Side changes beyond the band.
    pub oscillations: u32,
    /// s.
    pub danger_time_s: f64,
    /// The outcome.
    pub outcome: Outcome,
}

/// What the monitor measures against: the world, the footprint, the
/// target, the measured obstacle and the end rule.
#[derive(Debug, Clone)]
pub struct MonitorSpec {
    /// The world of the trial.
    pub world: Arc<World>,
    /// The chair's footprint.
    pub footprint: Footprint,
    /// The target.
    pub target: Target,
    /// Index of the measured obstacle in the world (`None`: nearest).
    pub obstacle: Option<usize>,
    /// Oscillation band, m.
    pub band_m: f64,
    /// The cycle's length, s.
    pub dt_s: f64,
    /// What ends the trial.
    pub end: EndRule,
    /// The trial starts at the first row with a stick off neutral (a
    /// person's trial, `cwa experiment serve`: the session runs before they
    /// touch the stick); earlier rows are not measured. `false`: it starts
    /// at the first row (a virtual driver's trial).
    pub start_on_stick: bool,
}

/// Computes the metrics row by row and says when the end rule is met.
#[derive(Debug, Clone)]
pub struct Monitor {
    spec: MonitorSpec,
    t0_s: Option<f64>,
    last_fx: f64,
    last_fy: f64,
    last_position: Option<Vec2>,
    parallel: f64,
    normal: f64,
    min_d: f64,
    collided: bool,
    reached: bool,
    side: i8,
    oscillations: u32,
    danger_rows: u64,
    moved: bool,
    rest_since_s: Option<f64>,
    t_moving_s: f64,
    done: bool,
    end_t_s: Option<f64>,
    rows: u64,
}

/// Whether segments `p0–p1` and `q0–q1` intersect (touching counts).
fn segments_cross(p0: Vec2, p1: Vec2, q0: Vec2, q1: Vec2) -> bool {
    let cross = |o: Vec2, a: Vec2, b: Vec2| (a - o).perp(&(b - o));
    let (d1, d2) = (cross(q0, q1, p0), cross(q0, q1, p1));
    let (d3, d4) = (cross(p0, p1, q0), cross(p0, p1, q1));
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0
}

impl Monitor {
    /// A monitor before the first row.
    pub fn new(spec: MonitorSpec) -> Self {
        Self {
            spec,
            t0_s: None,
            last_fx: 0.0,
            last_fy: 0.0,
            last_position: None,
            parallel: 0.0,
            normal: 0.0,
            min_d: f64::INFINITY,
            collided: false,
            reached: false,
            side: 0,
            oscillations: 0,
            danger_rows: 0,
            moved: false,
            rest_since_s: None,
            t_moving_s: 0.0,
            done: false,
            end_t_s: None,
            rows: 0,
        }
    }

    /// Takes one row (in time order). Rows after the end rule fired are
    /// ignored.
    pub fn push(&mut self, row: &TraceRow) {
        if self.done {
            return;
        }
        if self.spec.start_on_stick
            && self.t0_s.is_none()
            && !(row.fx.is_finite() && row.fy.is_finite() && (row.fx != 0.0 || row.fy != 0.0))
        {
            return;
        }
        self.rows += 1;
        let t0 = *self.t0_s.get_or_insert(row.t_s);
        let s = &self.spec;
        let position = Vec2::new(row.x_m, row.y_m);
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let (fx, fy) = (finite(row.fx), finite(row.fy));
        self.parallel += (fx - self.last_fx).abs();
        self.normal += (fy - self.last_fy).abs();
        self.last_fx = fx;
        self.last_fy = fy;
        let d = match s.obstacle {
            Some(i) => s
                .world
                .distance_to(&s.footprint, position, row.heading_rad, i)
                .unwrap_or(f64::INFINITY),
            None if row.min_clearance_m.is_finite() => row.min_clearance_m,
            None => f64::INFINITY,
        };
        self.min_d = self.min_d.min(d.max(0.0));
        let hit = row.collided;
        self.collided |= hit;
        let reached_now = match &s.target {
            Target::CrossLine(line) => s
                .world
                .front_to_line(&s.footprint, position, row.heading_rad, line)
                .is_some_and(|g| g <= 0.0),
            Target::PassLine(line) => match (self.last_position, s.world.line(line)) {
                (Some(prev), Some((a, b))) => segments_cross(prev, position, a, b),
                _ => false,
            },
            Target::Reach(r) => (position - Vec2::new(r.x_m, r.y_m)).norm() <= r.radius_m,
        };
        self.reached |= reached_now;
        self.last_position = Some(position);
        let e = row.lateral_error_m;
        if e.is_finite() {
            let side = if e > s.band_m {
                1
            } else if e < -s.band_m {
                -1
            } else {
                self.side
            };
            if side != self.side && side != 0 {
                self.oscillations += 1;
            }
            self.side = side;
        }
        if row.danger {
            self.danger_rows += 1;
        }
        let moving = row.v_mps.abs() > MOVING_MPS;
        if moving {
            self.moved = true;
            self.rest_since_s = None;
            self.t_moving_s = row.t_s - t0;
        } else if self.moved && self.rest_since_s.is_none() {
            self.rest_since_s = Some(row.t_s);
        }
        let end = s.end;
        let elapsed = row.t_s - t0;
        let mut done = elapsed + 0.5 * s.dt_s >= end.max_duration_s;
        done |= end.on_collision && hit;
        if let (Some(rest), Some(since)) = (end.at_rest_s, self.rest_since_s) {
            done |= row.t_s - since + 0.5 * s.dt_s >= rest;
        }
        if end.on_target && reached_now {
            done = true;
            self.t_moving_s = elapsed;
        }
        if done {
            self.done = true;
            self.end_t_s = Some(row.t_s);
        }
    }

    /// Whether the trial has started (see [`MonitorSpec::start_on_stick`]).
    pub fn started(&self) -> bool {
        self.t0_s.is_some()
    }

    /// The rows taken (up to the end rule's).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// When the end rule fired (the last row's `t_s`).
    pub fn end_t_s(&self) -> Option<f64> {
        self.end_t_s
    }

    /// Whether the end rule has fired.
    pub fn done(&self) -> bool {
        self.done
    }

    /// The metrics so far.
    pub fn metrics(&self) -> TrialMetrics {
        let outcome = if self.collided {
            Outcome::Collision
        } else if !self.reached {
            Outcome::TargetUnreached
        } else {
            Outcome::Success
        };
        TrialMetrics {
            travel_time_s: self.t_moving_s,
            parallel_move: self.parallel,
            normal_move: self.normal,
            min_distance_m: self.min_d,
            collided: self.collided,
            target_unreached: !self.reached,
            oscillations: self.oscillations,
            danger_time_s: self.danger_rows as f64 * self.spec.dt_s,
            outcome,
        }
    }
}
