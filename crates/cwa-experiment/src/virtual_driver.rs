//! The virtual driver: a seeded model of a user at the joystick, for
//! piloting a protocol in silico. **It is a model for piloting, not a claim
//! about people**: its parameters are plausible magnitudes, not fitted to
//! the thesis's subjects, and the thesis's findings are only as present in
//! its trials as its assumptions put them there (see docs/STUDIES.md).
//!
//! Every cycle the driver:
//! 1. **perceives** (every `PERCEPTION_PERIOD_S` = 50 ms): its pose and
//!    the obstacle it is about, with the condition's senses:
//!    - *vision*: the true pose, and the obstacle's position with a
//!      per-trial bias of SD `vision_sd_m` (along and across the path);
//!    - *no vision*: a dead-reckoned pose (the chair's motion integrated
//!      with per-trial scale errors `odometry_scale`, `turn_scale` from the
//!      known start), and the obstacle where it remembers it: the true
//!      position plus a per-trial bias of SD `memory_sd_m` along the path
//!      (half across it);
//!    - *force feedback*: the feedback force `F_FB` of the last cycle on
//!      the stick (section 5.4; none without it);
//! 2. **decides** an intended stick from its intent (see below);
//! 3. **acts** with its reaction time: the intent reaches the stick
//!    `reaction_time_s` later (a delay line);
//! 4. **moves the stick**: while the hand is on it, the hand aims at the
//!    delayed intent plus motor noise (an Ornstein–Uhlenbeck process per
//!    axis, SD `motor_noise · full stick`, time constant
//!    `motor_noise_tau_s`, scaled by `exp(−learning·(trial − 1))`) plus,
//!    with force feedback, the hand's yield `compliance · F_FB`; the stick
//!    follows that aim through the hand's lag `HAND_TAU_S` = 0.15 s and is
//!    clipped to full stick. A released stick reads exactly neutral.
//!
//! Intents ([`Intent`]):
//! Without vision every intent drives at `blind_speed_factor` times the
//! preferred speed.
//! - **follow-path** (lab task): forward at `preferred_speed`. In the
//!   guided modes that is all (the controller steers). In Free Mode the
//!   driver steers itself by pure pursuit of the route at `lookahead_m`:
//!   turn rate `ω = 2 v sin α / L` for the angle `α` to the look-ahead point,
//!   as a sideways stick `f_y = ω (f_y,max − dead band) / ω_max`, the
//!   look-ahead shortened to `max(0.4 m, L·k_c)` near obstacles (`k_c`
//!   below) for a tighter line; it slows
//!   by `max(0.3, 1 − caution_per_rad·|α|)` for the turn and by
//!   `clamp(c / 0.6 m, 0.25, 1)` for the seen clearance `c` to the nearest
//!   obstacle (it alone keeps the chair off the furniture). These two
//!   slow-downs are assumptions of the model; they are why Free Mode takes
//!   longer in silico.
//! - **stop-at-line** (Case 1): forward until a cue says stop, then let go
//!   (the chair brakes at its deceleration limit). The stopping estimate is
//!   `b = braking_scale · (v²/(2 a_max) + v·reaction_time_s)`. The cues:
//!   with vision, the seen gap `g` to the wall less `b` reaches
//!   `stop_gap_m` (and the driver slows as it nears, by
//!   `clamp(g / 1.5 m, 0.3, 1)`); with force feedback, the felt `|F_FB|`
//!   reaches `stop_force_n`; with neither, the remembered gap less the
//!   dead-reckoned distance, less `b`, reaches `stop_gap_m`. Blind with
//!   force feedback, the driver trusts the force to stop and only slows to
//!   half speed when its dead reckoning says the wall is within 1 m.
//! - **pass-obstacle** (Case 2, Elastic Mode): forward, and from
//!   `avoid_lead_m` before the perceived obstacle until its far side has
//!   passed the chair's rear, an aimed lateral offset on the side away from
//!   it, `e* = e_o ∓ (r_o + w/2 + clearance_aim_m)` (none when the obstacle
//!   is already clear), pushed with the subject's calibration of the
//!   spring, `f_y = calibration_scale · P e*/β` (eq. 3.24's steady offset
//!   `β|F_y|/P` inverted), plus `lateral_gain_per_m · (e* − ê)`. Then it
//!   lets go and the Elastic Mode brings the chair back to the path. With
//!   force feedback it also reacts to what it feels beyond the restoring
//!   force it expects for its own offset: `f_y += ff_reaction · (F_FB,y −
//!   F̂_pe,y)`, `F̂_pe = −P ê n` in the chair frame (the obstacle pushes it
//!   away), from `avoid_lead_m` before the obstacle until 1 m past the
//!   chair's rear (the obstacle it was told about; elsewhere, in the
//!   doorway, it only yields).

use crate::population::{SubjectParams, TrialErrors};
use crate::protocol::{Condition, Intent};
use cwa_control::{ChairLimits, EpcParams, Mode, Pose2, StickInput};
use cwa_path::{GuidePath, Vec2};
use cwa_sim::{Driver, Observation};
use cwa_world::{Footprint, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::collections::VecDeque;
use std::sync::Arc;

/// How often the driver perceives and re-decides, s.
pub const PERCEPTION_PERIOD_S: f64 = 0.05;

/// Time constant of the hand and stick, s: the stick follows what the hand
/// aims at through a first-order lag (it cannot jump).
pub const HAND_TAU_S: f64 = 0.15;

/// Below this clearance, m, a driver steering itself in Free Mode slows:
/// its speed is scaled by `clamp(clearance / FREE_CAUTION_CLEARANCE_M,
/// 0.25, 1)`.
pub const FREE_CAUTION_CLEARANCE_M: f64 = 0.6;

/// The obstacle in path coordinates: arc length of its centre, its
/// lateral offset (positive left) and its radius (bounding circle).
#[derive(Debug, Clone, Copy, PartialEq)]
struct PathObstacle {
    s_m: f64,
    e_m: f64,
    r_m: f64,
}

/// What the trial's setting tells the driver.
#[derive(Debug, Clone)]
pub struct Setting {
    /// The guide path (the route the subject knows).
    pub path: Arc<GuidePath>,
    /// The world (ground truth; the driver perceives it with errors).
    pub world: Arc<World>,
    /// The chair's footprint.
    pub footprint: Footprint,
    /// The obstacle the intent is about (index into the world).
    pub obstacle: Option<usize>,
    /// The controller parameters (stick scale, β, P).
    pub params: EpcParams,
    /// The chair's limits (braking, ω_max).
    pub limits: ChairLimits,
    /// The mode of the trial.
    pub mode: Mode,
    /// Where the chair starts.
    pub start: Pose2,
    /// The cycle's length, s.
    pub dt_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Going,
    Stopped,
}

/// A virtual driver for one trial (see the module docs).
#[derive(Debug, Clone)]
pub struct VirtualDriver {
    subject: SubjectParams,
    errors: TrialErrors,
    vision: bool,
    feedback: bool,
    intent: Intent,
    setting: Setting,
    rng: ChaCha8Rng,
    noise: [f64; 2],
    noise_sd: f64,
    noise_decay: f64,
    delay: VecDeque<[f64; 2]>,
    delay_steps: usize,
    intent_now: [f64; 2],
    hand: [f64; 2],
    hand_gain: f64,
    next_perception_s: f64,
    dead_reckoned: Pose2,
    travelled_est_m: f64,
    s_est_m: f64,
    wall_gap0_m: f64,
    obstacle: Option<PathObstacle>,
    phase: Phase,
}

fn wrap(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let r = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if r <= -std::f64::consts::PI {
        r + two_pi
    } else {
        r
    }
}

impl VirtualDriver {
    /// A driver with `subject`'s parameters and this trial's `errors`, in
    /// `condition`, with `intent`, for the trial numbered `trial` (from 1;
    /// practice lowers the motor noise), its noise seeded by `seed`.
    pub fn new(
        subject: SubjectParams,
        errors: TrialErrors,
        condition: &Condition,
        intent: Intent,
        setting: Setting,
        trial: u32,
        seed: u64,
    ) -> Self {
        let full = setting.params.stick.fx_max.max(setting.params.stick.fy_max);
        let noise_sd = subject.motor_noise
            * full
            * (-subject.learning * f64::from(trial.saturating_sub(1))).exp();
        let noise_decay = (-setting.dt_s / subject.motor_noise_tau_s).exp();
        let delay_steps = (subject.reaction_time_s / setting.dt_s).round().max(0.0) as usize;
        let mut delay = VecDeque::with_capacity(delay_steps + 1);
        delay.extend(std::iter::repeat_n([0.0, 0.0], delay_steps));
        let obstacle = setting.obstacle.and_then(|i| {
            let outline = setting.world.outlines().get(i)?;
            let n = outline.len().max(1) as f64;
            let c = outline
                .iter()
                .fold(Vec2::zeros(), |a, p| a + Vec2::new(p[0], p[1]))
                / n;
            let r = outline
                .iter()
                .map(|p| (Vec2::new(p[0], p[1]) - c).norm())
                .fold(0.0, f64::max);
            let near = setting.path.nearest_global(c);
            let (bias_s, bias_e) = if condition.vision {
                (errors.vision_along_m, errors.vision_across_m)
            } else {
                (errors.memory_along_m, errors.memory_across_m)
            };
            Some(PathObstacle {
                s_m: near.s_m + bias_s,
                e_m: near.lateral_offset_m(c) + bias_e,
                r_m: r,
            })
        });
        let wall_gap0_m = setting
            .obstacle
            .and_then(|i| {
                setting.world.distance_to(
                    &setting.footprint,
                    setting.start.position_in_world(),
                    setting.start.heading_rad,
                    i,
                )
            })
            .unwrap_or(f64::INFINITY)
            + errors.memory_along_m;
        let setting_dt = setting.dt_s;
        let s0 = setting
            .path
            .nearest_global(setting.start.position_in_world())
            .s_m;
        Self {
            subject,
            errors,
            vision: condition.vision,
            feedback: condition.force_feedback,
            intent,
            dead_reckoned: setting.start,
            setting,
            rng: ChaCha8Rng::seed_from_u64(seed),
            noise: [0.0, 0.0],
            noise_sd,
            noise_decay,
            delay,
            delay_steps,
            intent_now: [0.0, 0.0],
            hand: [0.0, 0.0],
            hand_gain: 1.0 - (-setting_dt / HAND_TAU_S).exp(),
            next_perception_s: 0.0,
            travelled_est_m: 0.0,
            s_est_m: s0,
            wall_gap0_m,
            obstacle,
            phase: Phase::Going,
        }
    }

    /// The pose the driver believes the chair has.
    fn perceived_pose(&self, truth: Pose2) -> Pose2 {
        if self.vision {
            truth
        } else {
            self.dead_reckoned
        }
    }

    fn dead_reckon(&mut self, obs: &Observation<'_>) {
        let Some(last) = obs.last else { return };
        let (v, w) = (last.step.command.v_mps, last.step.command.omega_radps);
        let dt = self.setting.dt_s;
        let e = &self.errors;
        let p = &mut self.dead_reckoned;
        let th = p.heading_rad + 0.5 * e.turn_scale * w * dt;
        p.x_m += e.odometry_scale * v * dt * th.cos();
        p.y_m += e.odometry_scale * v * dt * th.sin();
        p.heading_rad = wrap(p.heading_rad + e.turn_scale * w * dt);
        self.travelled_est_m += e.odometry_scale * v.abs() * dt;
    }

    fn felt_force(&self, obs: &Observation<'_>) -> [f64; 2] {
        match (self.feedback, obs.last) {
            (true, Some(r)) => r.f_fb_in_chair,
            _ => [0.0, 0.0],
        }
    }

    /// The seen clearance from the footprint to the nearest obstacle, m.
    fn seen_clearance(&self, pose: Pose2) -> f64 {
        let w = &self.setting.world;
        (0..w.obstacles().len())
            .filter_map(|i| {
                w.distance_to(
                    &self.setting.footprint,
                    pose.position_in_world(),
                    pose.heading_rad,
                    i,
                )
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The intended stick from what is perceived now.
    fn decide(&mut self, obs: &Observation<'_>) -> [f64; 2] {
        let p = self.setting.params;
        let full_x = p.stick.fx_max;
        let full_y = p.stick.fy_max;
        let forward = self.subject.preferred_speed
            * full_x
            * if self.vision {
                1.0
            } else {
                self.subject.blind_speed_factor
            };
        let pose = self.perceived_pose(obs.pose);
        let near = self
            .setting
            .path
            .nearest_in_window(pose.position_in_world(), self.s_est_m, 3.0);
        self.s_est_m = near.s_m;
        let e_est = near.lateral_offset_m(pose.position_in_world());
        let v = obs.last.map_or(0.0, |r| r.step.command.v_mps);
        match self.intent {
            Intent::FollowPath => {
                if self.setting.mode != Mode::Free {
                    return [forward, 0.0];
                }
                let clear = self.seen_clearance(obs.pose);
                let careful = (clear / FREE_CAUTION_CLEARANCE_M).clamp(0.25, 1.0);
                let lookahead = (self.subject.lookahead_m * careful).max(0.4);
                let look = self
                    .setting
                    .path
                    .position((near.s_m + lookahead).min(self.setting.path.length_m()));
                let to = look - pose.position_in_world();
                let alpha = wrap(to.y.atan2(to.x) - pose.heading_rad);
                let l = to.norm().max(0.3);
                let v_ref = v.max(0.2);
                let omega = 2.0 * v_ref * alpha.sin() / l;
                let fy = omega / self.setting.limits.omega_max_radps * (full_y - p.stick.deadband);
                let slow = (1.0 - self.subject.caution_per_rad * alpha.abs()).max(0.3);
                [forward * slow * careful, fy.clamp(-full_y, full_y)]
            }
            Intent::StopAtLine => {
                if self.phase == Phase::Stopped {
                    return [0.0, 0.0];
                }
                let a = self.setting.limits.accel_max_mps2.max(1e-3);
                let braking = self.errors.braking_scale
                    * (v * v / (2.0 * a) + v.abs() * self.subject.reaction_time_s);
                let aim = self.subject.stop_gap_m;
                let felt = self.felt_force(obs);
                let felt_n = (felt[0] * felt[0] + felt[1] * felt[1]).sqrt();
                let remembered_gap = self.wall_gap0_m - self.travelled_est_m;
                let mut stop = false;
                let mut speed = forward;
                if self.vision {
                    let seen = self
                        .setting
                        .obstacle
                        .and_then(|i| {
                            self.setting.world.distance_to(
                                &self.setting.footprint,
                                obs.pose.position_in_world(),
                                obs.pose.heading_rad,
                                i,
                            )
                        })
                        .unwrap_or(f64::INFINITY)
                        + self.errors.vision_along_m;
                    stop |= seen - braking <= aim;
                    speed *= (seen / 1.5).clamp(0.3, 1.0);
                } else if !self.feedback {
                    stop |= remembered_gap - braking <= aim;
                } else if remembered_gap <= 1.0 {
                    speed *= 0.5;
                }
                if self.feedback {
                    stop |= felt_n >= self.subject.stop_force_n;
                }
                if stop {
                    self.phase = Phase::Stopped;
                    return [0.0, 0.0];
                }
                [speed, 0.0]
            }
            Intent::PassObstacle => {
                let Some(o) = self.obstacle else {
                    return [forward, 0.0];
                };
                let half_w = 0.5 * self.setting.footprint.width_m;
                let half_l = 0.5 * self.setting.footprint.length_m;
                let margin = o.r_m + half_w + self.subject.clearance_aim_m;
                let active = near.s_m >= o.s_m - self.subject.avoid_lead_m
                    && near.s_m <= o.s_m + o.r_m + half_l + 0.2;
                let e_aim = if o.e_m >= 0.0 {
                    (o.e_m - margin).min(0.0)
                } else {
                    (o.e_m + margin).max(0.0)
                };
                let reaction = if self.feedback {
                    let felt = self.felt_force(obs);
                    let n = near.normal_in_world();
                    let h = obs.pose.heading_rad;
                    let expected_y = -p.gains.p * e_est * (n.y * h.cos() - n.x * h.sin());
                    let near_obstacle = near.s_m >= o.s_m - self.subject.avoid_lead_m
                        && near.s_m <= o.s_m + o.r_m + half_l + 1.0;
                    if near_obstacle {
                        self.subject.ff_reaction * (felt[1] - expected_y)
                    } else {
                        0.0
                    }
                } else {
                    0.0
                };
                if !active || e_aim == 0.0 {
                    return [forward, reaction.clamp(-full_y, full_y)];
                }
                let beta = p.elastic.beta;
                let ff = if beta > 1e-9 {
                    self.errors.calibration_scale * p.gains.p * e_aim / beta
                        + e_aim.signum() * p.stick.deadband
                } else {
                    e_aim.signum() * full_y
                };
                let fy = ff + self.subject.lateral_gain_per_m * (e_aim - e_est) + reaction;
                [forward, fy.clamp(-full_y, full_y)]
            }
        }
    }
}

impl Driver for VirtualDriver {
    fn stick(&mut self, obs: &Observation<'_>) -> StickInput {
        if !self.vision {
            self.dead_reckon(obs);
        }
        if obs.t_s + 1e-12 >= self.next_perception_s {
            self.intent_now = self.decide(obs);
            self.next_perception_s = obs.t_s + PERCEPTION_PERIOD_S;
        }
        let delayed = if self.delay_steps == 0 {
            self.intent_now
        } else {
            self.delay.push_back(self.intent_now);
            self.delay.pop_front().unwrap_or([0.0, 0.0])
        };
        let p = &self.setting.params.stick;
        let hand_on = delayed[0] != 0.0 || delayed[1] != 0.0;
        if !hand_on {
            self.noise = [0.0, 0.0];
            self.hand = [0.0, 0.0];
            return StickInput::new(0.0, 0.0);
        }
        let k = self.noise_decay;
        let q = self.noise_sd * (1.0 - k * k).sqrt();
        for n in &mut self.noise {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            *n = k * *n + q * z;
        }
        let felt = self.felt_force(obs);
        let c = self.subject.compliance;
        let aim = [
            delayed[0] + self.noise[0] + c * felt[0],
            delayed[1] + self.noise[1] + c * felt[1],
        ];
        let clean = |v: f64, m: f64| if v.is_finite() { v.clamp(-m, m) } else { 0.0 };
        let limits = [p.fx_max, p.fy_max];
        for i in 0..2 {
            let h = self.hand[i] + self.hand_gain * (aim[i] - self.hand[i]);
            self.hand[i] = clean(h, limits[i]);
        }
        StickInput::new(self.hand[0], self.hand[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::population::Population;
    use crate::protocol::Protocol;
    use cwa_runtime::CycleReport;
    use proptest::prelude::*;

    fn protocol(name: &str) -> Protocol {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/protocols");
        Protocol::load(&dir.join(name)).unwrap()
    }

    fn driver(p: &Protocol, condition: usize, subject: SubjectParams) -> VirtualDriver {
        let sc = p.scenario_for(condition);
        let world = Arc::new(sc.world().clone());
        let obstacle = p
            .file
            .measure
            .obstacle
            .as_deref()
            .and_then(|n| world.obstacle_index(n));
        let setting = Setting {
            path: Arc::new(sc.path().clone()),
            world,
            footprint: sc.footprint(),
            obstacle,
            params: sc.params(),
            limits: sc.limits(),
            mode: sc.mode(),
            start: sc.start(),
            dt_s: 0.01,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let errors = subject.trial_errors(&mut rng);
        VirtualDriver::new(
            subject,
            errors,
            &p.conditions()[condition],
            p.file.intent,
            setting,
            1,
            9,
        )
    }

    fn mean_subject() -> SubjectParams {
        let mut pop = Population::default();
        macro_rules! fix { ($($f:ident),*) => { $( pop.$f.sd = 0.0; )* } }
        fix!(
            reaction_time_s,
            motor_noise,
            motor_noise_tau_s,
            learning,
            preferred_speed,
            blind_speed_factor,
            compliance,
            vision_sd_m,
            memory_sd_m,
            odometry_sd,
            braking_sd,
            stop_force_n,
            stop_gap_m,
            clearance_aim_m,
            avoid_lead_m,
            ff_reaction,
            lateral_gain_per_m,
            lookahead_m,
            caution_per_rad
        );
        pop.draw(&mut ChaCha8Rng::seed_from_u64(0))
    }

    #[test]
    fn the_hand_moves_a_reaction_time_after_the_intent() {
        let p = protocol("lab-task.toml");
        let mut s = mean_subject();
        s.motor_noise = 0.0;
        let mut d = driver(&p, 1, s); // CM: push forward from the start.
        let delay = (s.reaction_time_s / 0.01).round() as usize;
        let pose = p.scenario.start();
        for k in 0..delay {
            let st = d.stick(&Observation {
                t_s: 0.01 * k as f64,
                pose,
                last: None,
            });
            assert_eq!((st.fx, st.fy), (0.0, 0.0), "cycle {k}: still neutral");
        }
        let first = d.stick(&Observation {
            t_s: 0.01 * delay as f64,
            pose,
            last: None,
        });
        let aim = s.preferred_speed * 10.0;
        // One step of the hand's first-order lag towards the aim.
        let gain = 1.0 - (-0.01 / HAND_TAU_S).exp();
        assert!((first.fx - gain * aim).abs() < 1e-12, "{first:?}");
        let mut last = first.fx;
        for k in 1..200 {
            last = d
                .stick(&Observation {
                    t_s: 0.01 * (delay + k) as f64,
                    pose,
                    last: None,
                })
                .fx;
        }
        assert!(
            (last - aim).abs() < 1e-3,
            "settles at the aim: {last} vs {aim}"
        );
    }

    #[test]
    fn the_felt_force_moves_the_hand_only_with_force_feedback() {
        let p = protocol("case1-wall.toml");
        let mut s = mean_subject();
        s.motor_noise = 0.0;
        let push = |condition: usize| {
            let mut d = driver(&p, condition, s);
            let mut rep: Option<CycleReport> = None;
            let mut fx = 0.0;
            for k in 0..300 {
                let st = d.stick(&Observation {
                    t_s: 0.01 * k as f64,
                    pose: p.scenario.start(),
                    last: rep.as_ref(),
                });
                fx = st.fx;
                // A report with a backward feedback force of 1 N.
                let mut r = cwa_runtime::Cycle::new(
                    cwa_control::Controller::new(
                        Arc::new(p.scenario.path().clone()),
                        p.scenario.params(),
                        p.scenario.limits(),
                        p.scenario.mode(),
                        p.scenario.start(),
                    )
                    .unwrap(),
                    p.scenario.sensors(),
                    p.scenario.obstacle_force(),
                )
                .unwrap()
                .step(&cwa_runtime::CycleInput {
                    pose: p.scenario.start(),
                    stick: st,
                    dt_s: 0.01,
                    echoes: None,
                });
                r.f_fb_in_chair = [-0.2, 0.0];
                rep = Some(r);
            }
            fx
        };
        // Ty3 (vision, no force) and Ty4 (vision and force): the hand yields
        // compliance · 0.2 N in Ty4 only.
        let (no_ff, ff) = (push(2), push(3));
        assert!(
            (no_ff - ff - s.compliance * 0.2).abs() < 1e-6,
            "{no_ff} {ff}"
        );
    }

    proptest! {
        #[test]
        fn the_stick_is_finite_and_within_full_scale_for_any_observation(
            x in -50.0f64..50.0, y in -50.0f64..50.0, h in -10.0f64..10.0,
            v in -5.0f64..5.0, w in -5.0f64..5.0, f in prop::array::uniform2(-1e3f64..1e3),
            nan in 0usize..6, condition in 0usize..4, case in 0usize..3,
        ) {
            let (name, n) = [("lab-task.toml", 3), ("case1-wall.toml", 4), ("case2-obstacle.toml", 4)][case];
            let p = protocol(name);
            let mut d = driver(&p, condition % n, mean_subject());
            let mut vals = [x, y, h, v, w, f[0]];
            if nan < 6 { vals[nan] = f64::NAN; }
            let base = cwa_runtime::Cycle::new(
                cwa_control::Controller::new(
                    Arc::new(p.scenario.path().clone()), p.scenario.params(), p.scenario.limits(),
                    p.scenario.mode(), p.scenario.start()).unwrap(),
                p.scenario.sensors(), p.scenario.obstacle_force()).unwrap()
                .step(&cwa_runtime::CycleInput { pose: p.scenario.start(), stick: StickInput::new(1.0, 0.0), dt_s: 0.01, echoes: None });
            let mut rep = base;
            rep.step.command.v_mps = vals[3];
            rep.step.command.omega_radps = vals[4];
            rep.f_fb_in_chair = [vals[5], f[1]];
            for k in 0..60 {
                let st = d.stick(&Observation {
                    t_s: 0.01 * k as f64,
                    pose: Pose2::new(vals[0], vals[1], vals[2]),
                    last: Some(&rep),
                });
                prop_assert!(st.fx.is_finite() && st.fy.is_finite());
                prop_assert!(st.fx.abs() <= 10.0 && st.fy.abs() <= 10.0);
            }
        }
    }
}
