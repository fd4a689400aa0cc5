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
//!   footprint to the bin (Table 5.2). It is the footprint's distance
//!   whether or not it touches (the simulated chair stops at the touching
//!   pose, so a contact gives a distance near 0, never a negative one);
//!   the contact is its own column;
//! - **collided**: the footprint touched or overlapped any obstacle at some
//!   row (the trace's `collided` column, the simulator's ground truth);
//! - **contact**: it touched the measured obstacle: a collided row with
//!   the footprint within [`CONTACT_M`] of it;
//! - **target unreached**: no collision, and the target was never reached:
//!   the front border never crossed the line (`cross_line`, Case 1), the
//!   VCP never passed between the line's end points (`pass_line`, the
//!   doorway of Case 2), or never came within the radius of the point
//!   (`reach`). A trial is exactly one of collided, target unreached and
//!   success, in every table;
//! - **oscillations** (Table 5.3): the number of reversals of the lateral
//!   error's direction of motion, each counted once the error `e` has come
//!   back by more than the band `h` (`[measure] oscillation_band_m`,
//!   default 0.05 m) from its last extreme: with `e_ext` the running
//!   extreme and `dir` the direction (+1 rising, −1 falling, 0 before the
//!   first move beyond `h` from the start), a rising `dir` reverses when
//!   `e < e_ext − h`, a falling one when `e > e_ext + h`. Each turning
//!   point of the path the chair drives (a swing to a side and back) counts
//!   one: one smooth detour round an obstacle, back to the path, counts 1;
//!   with an overshoot across the path on the way back, 2;
//!   a wobble smaller than `h` counts nothing;
//! - **danger time** `danger_time_s`: `dt ·` the number of rows in the
//!   danger state (an echo inside the security region, Fig. 5.10);
//! - **outcome**: `collision` if collided, else `target-unreached` if the
//!   target was never reached, else `success` (5.5.2, 5.5.3).

use crate::run::protocol::{EndRule, Target};
use cwa_path::Vec2;
use cwa_sim::TraceRow;
use cwa_world::{Footprint, World};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Faster than this counts as moving, m/s.
pub const MOVING_MPS: f64 = 1e-3;

/// A collided row with the footprint this near the measured obstacle is a
/// contact with it, m.
pub const CONTACT_M: f64 = 5e-3;

/// A trial's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    /// Contact with the measured obstacle.
    pub contact: bool,
    /// No collision, and the target never reached.
    pub target_unreached: bool,
    /// Reversals of the lateral error beyond the band.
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
    contact: bool,
    reached: bool,
    swing: Option<(f64, i8)>,
    e_start: Option<f64>,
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
            contact: false,
            reached: false,
            swing: None,
            e_start: None,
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
            // The exact distance only when it could be a new minimum or a
            // contact (its lower bound says otherwise cheaply).
            Some(i)
                if !row.collided
                    && s.world
                        .distance_lower_bound(&s.footprint, position, row.heading_rad, i)
                        .is_some_and(|lb| lb >= self.min_d) =>
            {
                f64::INFINITY
            }
            Some(i) => s
                .world
                .distance_to(&s.footprint, position, row.heading_rad, i)
                .unwrap_or(f64::INFINITY),
            None if row.min_clearance_m.is_finite() => row.min_clearance_m,
            None => f64::INFINITY,
        };
        if d.is_finite() {
            self.min_d = self.min_d.min(d);
        }
        let hit = row.collided;
        self.collided |= hit;
        self.contact |= hit && d <= CONTACT_M;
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
            self.swing(e);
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
        let (end, dt) = (self.spec.end, self.spec.dt_s);
        let elapsed = row.t_s - t0;
        let mut done = elapsed + 0.5 * dt >= end.max_duration_s;
        done |= end.on_collision && hit;
        if let (Some(rest), Some(since)) = (end.at_rest_s, self.rest_since_s) {
            done |= row.t_s - since + 0.5 * dt >= rest;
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

    /// Counts a reversal of the lateral error `e` beyond the band (see the
    /// module docs).
    fn swing(&mut self, e: f64) {
        let h = self.spec.band_m;
        let e0 = *self.e_start.get_or_insert(e);
        match self.swing {
            None => {
                if (e - e0).abs() > h {
                    self.swing = Some((e, if e > e0 { 1 } else { -1 }));
                }
            }
            Some((ext, dir)) => {
                if dir > 0 && e > ext || dir < 0 && e < ext {
                    self.swing = Some((e, dir));
                } else if dir > 0 && e < ext - h || dir < 0 && e > ext + h {
                    self.oscillations += 1;
                    self.swing = Some((e, -dir));
                }
            }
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

    /// Whether [`Monitor::push`] reads the rows' `min_clearance_m`: only
    /// with no measured obstacle (the distance measured is then the
    /// clearance to the nearest; otherwise it asks the world for the one
    /// obstacle's), and until the end rule fires.
    pub fn needs_clearance(&self) -> bool {
        self.spec.obstacle.is_none() && !self.done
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
            contact: self.contact,
            target_unreached: !self.reached && !self.collided,
            oscillations: self.oscillations,
            danger_time_s: self.danger_rows as f64 * self.spec.dt_s,
            outcome,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::protocol::Reach;
    use cwa_control::{Mode, Status};
    use cwa_world::{LineSpec, ObstacleSpec};

    /// A row at `t` with the chair at `(x, y)` heading +x, speed `v`,
    /// stick `(fx, fy)`, lateral error `e`.
    fn row(t: f64, x: f64, y: f64, v: f64, fx: f64, fy: f64, e: f64) -> TraceRow {
        TraceRow {
            t_s: t,
            x_m: x,
            y_m: y,
            heading_rad: 0.0,
            v_mps: v,
            omega_radps: 0.0,
            left_mps: v,
            right_mps: v,
            velocity_ratio: 1.0,
            wheel_limited: false,
            s_d_m: x,
            lateral_error_m: e,
            error_norm_m: e.abs(),
            lambda: 0.0,
            fx,
            fy,
            mode: Mode::Elastic,
            singular: false,
            saturated: false,
            limited: false,
            delta_theta_rad: 0.0,
            curvature_per_m: 0.0,
            status: Status::Ok,
            reset: false,
            min_clearance_m: f64::NAN,
            collided: false,
            f_ob_in_chair: [0.0, 0.0],
            f_fb_in_chair: [0.0, 0.0],
            front_to_target_m: f64::NAN,
            singular_case: 0,
            danger: false,
        }
    }

    fn world() -> Arc<World> {
        let obstacles: Vec<ObstacleSpec> = toml::from_str::<toml::Table>(
            r#"o = [{ name = "bin", shape = "circle", x_m = 5.0, y_m = 1.0, radius_m = 0.25 }]"#,
        )
        .ok()
        .and_then(|t| t.get("o").cloned())
        .and_then(|v| v.try_into().ok())
        .unwrap();
        let lines = vec![
            LineSpec {
                name: "line".into(),
                from: [3.0, -1.0],
                to: [3.0, 1.0],
            },
            LineSpec {
                name: "door".into(),
                from: [6.0, -0.4],
                to: [6.0, 0.4],
            },
        ];
        Arc::new(World::new(&obstacles, &lines).unwrap())
    }

    fn spec(target: Target, end: EndRule) -> MonitorSpec {
        MonitorSpec {
            world: world(),
            footprint: Footprint::default(),
            target,
            obstacle: Some(0),
            band_m: 0.05,
            dt_s: 0.1,
            end,
            start_on_stick: false,
        }
    }

    const LONG: EndRule = EndRule {
        max_duration_s: 100.0,
        on_collision: true,
        at_rest_s: None,
        on_target: false,
    };

    #[test]
    fn joystick_move_is_the_accumulated_variation_from_neutral() {
        let mut m = Monitor::new(spec(Target::CrossLine("line".into()), LONG));
        // fx: 0 → 2 → 5 → 5 → 1: |2| + |3| + 0 + |4| = 9; fy: 0 → −1 → 1 → 1 → 0: 1 + 2 + 0 + 1 = 4.
        for (k, (fx, fy)) in [(2.0, -1.0), (5.0, 1.0), (5.0, 1.0), (1.0, 0.0)]
            .into_iter()
            .enumerate()
        {
            m.push(&row(0.1 * k as f64, 0.0, 0.0, 0.5, fx, fy, 0.0));
        }
        let r = m.metrics();
        assert!((r.parallel_move - 9.0).abs() < 1e-12, "{}", r.parallel_move);
        assert!((r.normal_move - 4.0).abs() < 1e-12, "{}", r.normal_move);
    }

    #[test]
    fn shortest_distance_is_footprint_to_the_measured_obstacle() {
        // The footprint (1.1 × 0.65 m about the VCP) at (5, 0) heading +x:
        // its left side is at y = 0.325; the bin's edge at y = 1 − 0.25.
        let mut m = Monitor::new(spec(Target::CrossLine("line".into()), LONG));
        m.push(&row(0.0, 0.0, 0.0, 0.5, 5.0, 0.0, 0.0));
        m.push(&row(0.1, 5.0, 0.0, 0.5, 5.0, 0.0, 0.0));
        m.push(&row(0.2, 9.0, 0.0, 0.5, 5.0, 0.0, 0.0));
        let d = m.metrics().min_distance_m;
        assert!((d - (0.75 - 0.325)).abs() < 1e-9, "{d}");
    }

    #[test]
    fn oscillations_count_reversals_beyond_the_band() {
        let count = |e: &[f64]| {
            let mut m = Monitor::new(spec(Target::CrossLine("line".into()), LONG));
            for (k, e) in e.iter().enumerate() {
                m.push(&row(0.1 * k as f64, 0.0, 0.0, 0.5, 5.0, 0.0, *e));
            }
            m.metrics().oscillations
        };
        // A wobble inside the band (±0.05 about the start) counts nothing.
        assert_eq!(count(&[0.0, 0.03, -0.04, 0.02, 0.0]), 0);
        // One smooth detour to the right and back: one turning point.
        assert_eq!(count(&[0.0, -0.2, -0.5, -0.6, -0.4, -0.1, 0.0]), 1);
        // Back across the path to +0.1 and onto it again: one more.
        assert_eq!(count(&[0.0, -0.5, -0.6, -0.2, 0.1, 0.04, 0.0]), 2);
        // A reversal smaller than the band does not count.
        assert_eq!(count(&[0.0, -0.3, -0.27, -0.4, -0.1]), 1);
    }

    #[test]
    fn the_front_border_crossing_the_line_is_the_target() {
        // The front border is 0.55 m ahead of the VCP; the line at x = 3.
        let mut m = Monitor::new(spec(Target::CrossLine("line".into()), LONG));
        m.push(&row(0.0, 2.4, 0.0, 0.5, 5.0, 0.0, 0.0));
        assert!(m.metrics().target_unreached, "front at 2.95 m");
        m.push(&row(0.1, 2.46, 0.0, 0.5, 5.0, 0.0, 0.0));
        let r = m.metrics();
        assert!(
            !r.target_unreached && r.outcome == Outcome::Success,
            "front at 3.01 m"
        );
    }

    #[test]
    fn passing_between_the_door_posts_is_the_target_and_beside_them_is_not() {
        let mut m = Monitor::new(spec(Target::PassLine("door".into()), LONG));
        m.push(&row(0.0, 5.9, 0.6, 0.5, 5.0, 0.0, 0.0));
        m.push(&row(0.1, 6.1, 0.6, 0.5, 5.0, 0.0, 0.0));
        assert!(
            m.metrics().target_unreached,
            "crossed x = 6 at y = 0.6, beside the door"
        );
        m.push(&row(0.2, 6.1, 0.0, 0.5, 5.0, 0.0, 0.0));
        m.push(&row(0.3, 5.9, 0.0, 0.5, 5.0, 0.0, 0.0));
        assert!(
            !m.metrics().target_unreached,
            "crossed at y = 0 (either way)"
        );
    }

    #[test]
    fn a_collision_is_the_outcome_and_ends_the_trial() {
        let mut m = Monitor::new(spec(Target::CrossLine("line".into()), LONG));
        m.push(&row(0.0, 2.0, 0.0, 0.5, 5.0, 0.0, 0.0));
        // The front (VCP + 0.55 m) crosses the line at x = 3 as it hits.
        let mut hit = row(0.1, 2.5, 0.0, 0.5, 5.0, 0.0, 0.0);
        hit.collided = true;
        m.push(&hit);
        assert!(m.done());
        m.push(&row(0.2, 9.0, 0.0, 0.5, 9.0, 0.0, 0.0));
        let r = m.metrics();
        assert_eq!(r.outcome, Outcome::Collision);
        assert!(r.collided && !r.target_unreached);
        assert!(!r.contact, "the hit row is 0.75 − 0.325 m from the bin");
        assert_eq!(m.rows(), 2, "rows after the end are not measured");
        assert!((r.parallel_move - 5.0).abs() < 1e-12);
    }

    #[test]
    fn at_rest_ends_the_trial_and_travel_time_is_the_last_motion() {
        let end = EndRule {
            at_rest_s: Some(0.5),
            ..LONG
        };
        let mut m = Monitor::new(spec(Target::CrossLine("line".into()), end));
        // Standing before moving does not count; moving 0.1–1.0 s; at rest
        // from 1.1 s: the rule fires at 1.6 s (0.5 s at rest).
        let mut k = 0;
        let mut t = || {
            k += 1;
            0.1 * (k - 1) as f64
        };
        m.push(&row(t(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0));
        for _ in 0..10 {
            m.push(&row(t(), 0.0, 0.0, 0.4, 5.0, 0.0, 0.0));
        }
        while !m.done() {
            let tt = t();
            assert!(tt < 2.0, "the at-rest rule did not fire");
            m.push(&row(tt, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0));
        }
        assert!(
            (m.end_t_s().unwrap() - 1.6).abs() < 1e-9,
            "{:?}",
            m.end_t_s()
        );
        assert!((m.metrics().travel_time_s - 1.0).abs() < 1e-9);
    }

    #[test]
    fn reaching_the_point_ends_the_trial_when_asked() {
        let end = EndRule {
            on_target: true,
            ..LONG
        };
        let target = Target::Reach(Reach {
            x_m: 2.0,
            y_m: 0.0,
            radius_m: 0.5,
        });
        let mut m = Monitor::new(spec(target, end));
        for k in 0..30 {
            m.push(&row(
                0.1 * k as f64,
                0.1 * k as f64,
                0.0,
                1.0,
                5.0,
                0.0,
                0.0,
            ));
        }
        // x = 1.5 at k = 15.
        assert!(m.done() && !m.metrics().target_unreached);
        assert!((m.metrics().travel_time_s - 1.5).abs() < 1e-9);
        assert_eq!(m.rows(), 16);
    }

    #[test]
    fn danger_time_and_the_duration_limit() {
        let end = EndRule {
            max_duration_s: 1.0,
            ..LONG
        };
        let mut m = Monitor::new(spec(Target::CrossLine("line".into()), end));
        for k in 0..20 {
            let mut r = row(0.1 * k as f64, 0.0, 0.0, 0.5, 5.0, 0.0, 0.0);
            r.danger = k % 2 == 0;
            m.push(&r);
        }
        // Rows 0..=10 (t ≤ 1.0 s) are taken; 6 of them are in danger.
        assert_eq!(m.rows(), 11);
        assert!((m.metrics().danger_time_s - 0.6).abs() < 1e-9);
    }

    #[test]
    fn a_persons_trial_starts_with_the_first_touch_of_the_stick() {
        let mut s = spec(Target::CrossLine("line".into()), LONG);
        s.start_on_stick = true;
        let mut m = Monitor::new(s);
        for k in 0..5 {
            m.push(&row(0.1 * k as f64, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0));
        }
        assert!(!m.started() && m.rows() == 0);
        m.push(&row(0.5, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0));
        m.push(&row(0.6, 0.0, 0.0, 0.3, 2.0, 0.0, 0.0));
        m.push(&row(0.7, 0.0, 0.0, 0.3, 2.0, 0.0, 0.0));
        assert!(m.started() && m.rows() == 3);
        assert!((m.metrics().travel_time_s - 0.2).abs() < 1e-9, "from 0.5 s");
    }
}
