//! What a virtual driver perceives ([`Percept`]), and the condition's
//! senses that make it ([`Senses`]): **the only place a condition enters
//! the driver**. The policy ([`crate::driver::policy`]) sees percepts, never the
//! condition.
//!
//! Every condition gives the same kinds of cue; a condition without a sense
//! gives that cue with an infinite SD (no information) or a zero force:
//! Every cycle they follow the chair; every [`PERCEPTION_PERIOD_S`] they
//! make a percept ([`Senses::step`]).
//!
//! - *own motion* (every condition): the felt speed, and the distance
//!   travelled by dead reckoning (the chair's motion integrated with the
//!   trial's scale errors `odometry_scale`, `turn_scale`);
//! - *vision*: the true pose (SD `vision_sd_m`), the gap from the front
//!   border to the task's obstacle and the obstacle's place with the
//!   trial's seen biases (SD `vision_sd_m`), the clearance to the nearest
//!   obstacle; *without vision*: the dead-reckoned pose (SD
//!   `odometry_sd ×` distance travelled), no seen gap or obstacle (SD ∞),
//!   and the clearance from the believed pose to the room as remembered;
//! - *force feedback*: the force on the stick `F_FB` as the hand feels it,
//!   through the stick's own dynamics (a first-order lag of
//!   [`STICK_FORCE_TAU_S`]) and scaled by the trial's force error
//!   `force_scale`; *without it*, zero.

use crate::driver::population::{SubjectParams, TrialErrors};
use crate::run::protocol::Condition;
use cwa_control::{wrap_angle, Pose2};
use cwa_path::{GuidePath, Vec2};
use cwa_sim::Observation;
use cwa_world::{Footprint, World};
use std::sync::Arc;

/// How often the driver perceives, s.
pub const PERCEPTION_PERIOD_S: f64 = 0.05;

/// Time constant of the force-feedback stick's motor: the force at the
/// hand follows the commanded `F_FB` through this first-order lag, s.
pub const STICK_FORCE_TAU_S: f64 = 0.05;

/// A measured quantity and the SD the subject gives it (∞: no
/// information).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cue {
    /// The value.
    pub value: f64,
    /// Its SD, same unit (∞ when the sense is absent).
    pub sd: f64,
}

impl Cue {
    /// No information.
    pub const NONE: Cue = Cue {
        value: 0.0,
        sd: f64::INFINITY,
    };

    /// The precision-weighted fusion of cues, `x̂ = Σ x_i/σ_i² / Σ 1/σ_i²`,
    /// `σ̂ = (Σ 1/σ_i²)^(−1/2)` (the optimal combination of independent
    /// Gaussian cues); [`Cue::NONE`] if no cue informs. A cue with SD 0
    /// decides alone.
    pub fn fuse(cues: &[Cue]) -> Cue {
        if let Some(exact) = cues.iter().find(|c| c.sd == 0.0 && c.value.is_finite()) {
            return *exact;
        }
        let (mut w, mut wx) = (0.0, 0.0);
        for c in cues {
            if c.sd.is_finite() && c.sd > 0.0 && c.value.is_finite() {
                let wi = 1.0 / (c.sd * c.sd);
                w += wi;
                wx += wi * c.value;
            }
        }
        if w > 0.0 {
            Cue {
                value: wx / w,
                sd: w.sqrt().recip(),
            }
        } else {
            Cue::NONE
        }
    }
}

/// The obstacle as a subject places it, in path coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleCue {
    /// Arc length of its centre, m.
    pub s: Cue,
    /// Lateral offset of its centre (positive left), m.
    pub e: Cue,
    /// Radius of its bounding circle, m.
    pub r_m: f64,
}

/// What the driver perceives at one instant (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Percept {
    /// Time, s.
    pub t_s: f64,
    /// Where the subject believes the chair is.
    pub pose_est: Pose2,
    /// The SD of that belief, m.
    pub pose_sd_m: f64,
    /// Felt forward speed, m/s.
    pub speed_mps: f64,
    /// Distance travelled as the subject reckons it, m.
    pub odometer_m: f64,
    /// The force felt at the hand, chair frame, N.
    pub force_in_hand: [f64; 2],
    /// The seen gap from the front border to the task's obstacle, m.
    pub gap_seen: Cue,
    /// The task's obstacle as seen (SD ∞ without vision).
    pub obstacle_seen: Option<ObstacleCue>,
    /// The clearance from the footprint to the nearest obstacle, as seen
    /// or (without vision) as the room is remembered, m.
    pub clearance_m: f64,
}

/// What the chair did in the last cycle, as the senses take it: its
/// commanded speed and turn rate and the force on the stick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Forward speed, m/s.
    pub v_mps: f64,
    /// Turn rate, rad/s.
    pub omega_radps: f64,
    /// The feedback force on the stick, chair frame, N.
    pub f_fb_in_chair: [f64; 2],
}

impl Motion {
    /// The motion of the simulator's last cycle (none before the first).
    pub fn of(obs: &Observation<'_>) -> Option<Self> {
        obs.last.map(|r| Self {
            v_mps: r.step.command.v_mps,
            omega_radps: r.step.command.omega_radps,
            f_fb_in_chair: r.f_fb_in_chair,
        })
    }
}

/// The true geometry of the task's obstacle in path coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathObstacle {
    /// Arc length of its centre, m.
    pub s_m: f64,
    /// Lateral offset of its centre, m.
    pub e_m: f64,
    /// Radius of its bounding circle, m.
    pub r_m: f64,
}

impl PathObstacle {
    /// Obstacle `index` of `world` placed on `path`: its outline's centroid
    /// `c`, the largest distance of a vertex from it, and `c`'s nearest
    /// point on the path.
    pub fn of(world: &World, path: &GuidePath, index: usize) -> Option<Self> {
        let outline = world.outlines().get(index)?;
        let n = outline.len().max(1) as f64;
        let c = outline
            .iter()
            .fold(Vec2::zeros(), |a, p| a + Vec2::new(p[0], p[1]))
            / n;
        let r = outline
            .iter()
            .map(|p| (Vec2::new(p[0], p[1]) - c).norm())
            .fold(0.0, f64::max);
        let near = path.nearest_global(c);
        Some(Self {
            s_m: near.s_m,
            e_m: near.lateral_offset_m(c),
            r_m: r,
        })
    }
}

/// The condition's senses for one trial: they turn the simulator's
/// observation into a [`Percept`].
#[derive(Debug, Clone)]
pub struct Senses {
    vision: bool,
    force_feedback: bool,
    vision_sd_m: f64,
    odometry_sd: f64,
    errors: TrialErrors,
    world: Arc<World>,
    footprint: Footprint,
    obstacle: Option<(usize, PathObstacle)>,
    dt_s: f64,
    dead_reckoned: Pose2,
    odometer_m: f64,
    force: [f64; 2],
    force_gain: f64,
    next_perception_s: f64,
}

fn finite_or(v: f64, or: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        or
    }
}

impl Senses {
    /// The senses of `condition` for a subject with `subject`'s parameters
    /// and this trial's `errors`, in `world` along `path`, the chair
    /// starting at `start` (known), the task's obstacle `obstacle` (index
    /// in the world), one cycle `dt_s` long.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        condition: &Condition,
        subject: &SubjectParams,
        errors: TrialErrors,
        world: Arc<World>,
        path: Arc<GuidePath>,
        footprint: Footprint,
        obstacle: Option<usize>,
        start: Pose2,
        dt_s: f64,
    ) -> Self {
        let obstacle = obstacle.and_then(|i| Some((i, PathObstacle::of(&world, &path, i)?)));
        Self {
            vision: condition.vision,
            force_feedback: condition.force_feedback,
            vision_sd_m: subject.vision_sd_m,
            odometry_sd: subject.odometry_sd,
            errors,
            world,
            footprint,
            obstacle,
            dt_s,
            dead_reckoned: start,
            odometer_m: 0.0,
            force: [0.0, 0.0],
            force_gain: 1.0 - (-dt_s / STICK_FORCE_TAU_S).exp(),
            next_perception_s: f64::NEG_INFINITY,
        }
    }

    /// Takes one cycle's motion (every cycle; `None` before the first):
    /// dead reckoning and the stick's force lag advance.
    pub fn feel(&mut self, motion: Option<Motion>) {
        let Some(last) = motion else { return };
        let v = finite_or(last.v_mps, 0.0);
        let w = finite_or(last.omega_radps, 0.0);
        let dt = self.dt_s;
        let e = &self.errors;
        let p = &mut self.dead_reckoned;
        let th = p.heading_rad + 0.5 * e.turn_scale * w * dt;
        p.x_m += e.odometry_scale * v * dt * th.cos();
        p.y_m += e.odometry_scale * v * dt * th.sin();
        p.heading_rad = wrap_angle(p.heading_rad + e.turn_scale * w * dt);
        self.odometer_m += e.odometry_scale * v.abs() * dt;
        if self.force_feedback {
            for i in 0..2 {
                let f = finite_or(last.f_fb_in_chair[i], 0.0);
                self.force[i] += self.force_gain * (f - self.force[i]);
            }
        }
    }

    fn clearance(&self, pose: Pose2) -> f64 {
        self.world
            .clearance(&self.footprint, pose.position_in_world(), pose.heading_rad)
            .min_m
    }

    /// One cycle at time `t_s`, the chair truly at `pose` after the last
    /// cycle's `motion`: [`Senses::feel`], and a [`Senses::perceive`] every
    /// [`PERCEPTION_PERIOD_S`] (from the first cycle).
    pub fn step(&mut self, t_s: f64, pose: Pose2, motion: Option<Motion>) -> Option<Percept> {
        self.feel(motion);
        if t_s + 1e-12 < self.next_perception_s {
            return None;
        }
        self.next_perception_s = t_s + PERCEPTION_PERIOD_S;
        Some(self.perceive(t_s, pose, motion))
    }

    /// The percept at time `t_s` with the chair truly at `pose`, the last
    /// cycle's `motion` (call [`Senses::feel`] first for this cycle).
    pub fn perceive(&self, t_s: f64, pose: Pose2, motion: Option<Motion>) -> Percept {
        let truth = Pose2::new(
            finite_or(pose.x_m, 0.0),
            finite_or(pose.y_m, 0.0),
            finite_or(pose.heading_rad, 0.0),
        );
        let e = &self.errors;
        let speed = motion.map_or(0.0, |m| finite_or(m.v_mps, 0.0));
        let (pose_est, pose_sd_m) = if self.vision {
            (truth, self.vision_sd_m)
        } else {
            (self.dead_reckoned, self.odometry_sd * self.odometer_m)
        };
        let (gap_seen, obstacle_seen) = match (self.vision, self.obstacle) {
            (true, Some((i, o))) => {
                let gap = self
                    .world
                    .distance_to(
                        &self.footprint,
                        truth.position_in_world(),
                        truth.heading_rad,
                        i,
                    )
                    .map_or(Cue::NONE, |g| Cue {
                        value: g + e.vision_along_m,
                        sd: self.vision_sd_m,
                    });
                let seen = ObstacleCue {
                    s: Cue {
                        value: o.s_m + e.vision_along_m,
                        sd: self.vision_sd_m,
                    },
                    e: Cue {
                        value: o.e_m + e.vision_across_m,
                        sd: self.vision_sd_m,
                    },
                    r_m: o.r_m,
                };
                (gap, Some(seen))
            }
            _ => (Cue::NONE, None),
        };
        Percept {
            t_s,
            pose_est,
            pose_sd_m,
            speed_mps: speed,
            odometer_m: self.odometer_m,
            force_in_hand: self.force_now(),
            gap_seen,
            obstacle_seen,
            clearance_m: self.clearance(pose_est),
        }
    }

    /// The force felt at the hand now, chair frame, N (zero without force
    /// feedback).
    pub fn force_now(&self) -> [f64; 2] {
        let s = self.errors.force_scale;
        [s * self.force[0], s * self.force[1]]
    }
}
