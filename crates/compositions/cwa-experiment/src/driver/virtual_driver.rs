//! The virtual driver: a seeded model of a user at the joystick, for
//! piloting a protocol in silico. **It is a model for piloting, not a claim
//! about people**: its parameters are plausible magnitudes (or fitted to
//! recorded people, [`crate::driver::fit`]), and the thesis's findings are only as
//! present in its trials as its assumptions put them there (see
//! docs/STUDIES.md and the side-by-side table `thesis.md`).
//!
//! A driver is two parts, and only the first knows the condition:
//! 1. its **senses** ([`Senses`], [`crate::driver::percept`]): every cycle they
//!    follow the chair (dead reckoning, the stick's force), and every
//!    [`PERCEPTION_PERIOD_S`] = 50 ms they make a [`Percept`];
//! 2. its **mind** ([`Mind`]): each percept reaches the policy
//!    ([`crate::driver::policy::policy`]) `reaction_time_s` after it was taken (a
//!    delay line), and the policy decides the intended stick; every cycle
//!    the hand aims at that intent plus motor noise (an Ornstein–Uhlenbeck
//!    process per axis, SD `motor_noise · full stick`, time constant
//!    `motor_noise_tau_s`, scaled by `exp(−learning·(k − 1))` in the
//!    subject's `k`-th trial of the session) plus the
//!    hand's yield `compliance · F` to the force it feels now; the stick
//!    follows that aim through the hand's lag [`HAND_TAU_S`] and is clipped
//!    to full stick. An intent of exactly `[0, 0]` lets go: the stick reads
//!    neutral.

use crate::driver::percept::{Cue, Motion, ObstacleCue, PathObstacle, Percept, Senses};
use crate::driver::policy::{policy, Knowledge, PolicyState};
use crate::driver::population::{SubjectParams, TrialErrors};
use crate::run::protocol::{Condition, Intent};
use cwa_control::{ChairLimits, EpcParams, Mode, Pose2, StickInput};
use cwa_path::GuidePath;
use cwa_sim::{Driver, Observation};
use cwa_world::{Footprint, ForceCurveParams, World};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::collections::VecDeque;
use std::sync::Arc;

pub use crate::driver::percept::PERCEPTION_PERIOD_S;

/// Time constant of the hand and stick, s: the stick follows what the hand
/// aims at through a first-order lag (it cannot jump).
pub const HAND_TAU_S: f64 = 0.15;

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
    /// The mode of the trial (the driver does not use it: the chair's
    /// answer to the stick is what it perceives).
    pub mode: Mode,
    /// The obstacle force's curve (the driver learnt it in practice).
    pub force_curve: ForceCurveParams,
    /// Where the chair starts.
    pub start: Pose2,
    /// The cycle's length, s.
    pub dt_s: f64,
}

impl Setting {
    /// What the subject is told before the trial: the route, the obstacle's
    /// place and the start's gap to it with the memory errors of `errors`
    /// (SD `memory_sd_m` along the path, half that across it), and its own
    /// models' errors. The same in every condition.
    pub fn knowledge(
        &self,
        intent: Intent,
        subject: &SubjectParams,
        errors: &TrialErrors,
    ) -> Knowledge {
        let sd = subject.memory_sd_m;
        let obstacle_told = self
            .obstacle
            .and_then(|i| PathObstacle::of(&self.world, &self.path, i))
            .map(|o| ObstacleCue {
                s: Cue {
                    value: o.s_m + errors.memory_along_m,
                    sd,
                },
                e: Cue {
                    value: o.e_m + errors.memory_across_m,
                    sd: 0.5 * sd,
                },
                r_m: o.r_m,
            });
        let gap_told = self
            .obstacle
            .and_then(|i| {
                self.world.distance_to(
                    &self.footprint,
                    self.start.position_in_world(),
                    self.start.heading_rad,
                    i,
                )
            })
            .map_or(Cue::NONE, |g| Cue {
                value: g + errors.memory_along_m,
                sd,
            });
        Knowledge {
            path: self.path.clone(),
            intent,
            params: self.params,
            limits: self.limits,
            footprint: self.footprint,
            force_curve: self.force_curve,
            obstacle_told,
            gap_told,
            braking_scale: errors.braking_scale,
            calibration_scale: errors.calibration_scale,
        }
    }
}

/// The mind of a virtual driver: delay line, policy and hand (see the
/// module docs). It has no condition: it acts on percepts.
#[derive(Debug, Clone)]
pub struct Mind {
    knowledge: Knowledge,
    subject: SubjectParams,
    state: PolicyState,
    pending: VecDeque<Percept>,
    rng: ChaCha8Rng,
    noise: [f64; 2],
    noise_sd: f64,
    noise_decay: f64,
    intent_now: [f64; 2],
    hand: [f64; 2],
    hand_gain: f64,
}

impl Mind {
    /// The mind of a subject with parameters `subject` who knows
    /// `knowledge`, in the `trial`-th trial it drives (from 1, counted over
    /// all conditions; practice lowers
    /// the motor noise), cycles `dt_s` long, its motor noise seeded `seed`.
    pub fn new(
        knowledge: Knowledge,
        subject: SubjectParams,
        trial: u32,
        dt_s: f64,
        seed: u64,
    ) -> Self {
        let full = knowledge
            .params
            .stick
            .fx_max
            .max(knowledge.params.stick.fy_max);
        let noise_sd = subject.motor_noise
            * full
            * (-subject.learning * f64::from(trial.saturating_sub(1))).exp();
        let s0 = knowledge
            .path
            .nearest_global(knowledge.path.position(0.0))
            .s_m;
        Self {
            state: PolicyState::new(s0),
            knowledge,
            subject,
            pending: VecDeque::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            noise: [0.0, 0.0],
            noise_sd,
            noise_decay: (-dt_s / subject.motor_noise_tau_s).exp(),
            intent_now: [0.0, 0.0],
            hand: [0.0, 0.0],
            hand_gain: 1.0 - (-dt_s / HAND_TAU_S).exp(),
        }
    }

    /// Starts the policy's memory at arc length `s0_m` (where the chair
    /// starts on the route).
    pub fn start_at(&mut self, s0_m: f64) {
        self.state = PolicyState::new(s0_m);
    }

    /// The intent decided last (before the hand).
    pub fn intent(&self) -> [f64; 2] {
        self.intent_now
    }

    /// One cycle at time `t_s`: `percept`, if one was taken this cycle,
    /// joins the delay line; each percept `reaction_time_s` old is decided
    /// on, in order; the hand moves towards the intent, feeling
    /// `force_now` (chair frame, N). Returns the stick.
    pub fn act(&mut self, t_s: f64, percept: Option<Percept>, force_now: [f64; 2]) -> StickInput {
        if let Some(p) = percept {
            self.pending.push_back(p);
        }
        let due = t_s - self.subject.reaction_time_s + 1e-9;
        while self.pending.front().is_some_and(|p| p.t_s <= due) {
            if let Some(p) = self.pending.pop_front() {
                self.intent_now = policy(&self.knowledge, &self.subject, &p, &mut self.state);
            }
        }
        let delayed = self.intent_now;
        let stick = self.knowledge.params.stick;
        if delayed == [0.0, 0.0] {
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
        let c = self.subject.compliance;
        let limits = [stick.fx_max, stick.fy_max];
        for i in 0..2 {
            let f = if force_now[i].is_finite() {
                force_now[i]
            } else {
                0.0
            };
            let aim = delayed[i] + self.noise[i] + c * f;
            let h = self.hand[i] + self.hand_gain * (aim - self.hand[i]);
            self.hand[i] = if h.is_finite() {
                h.clamp(-limits[i], limits[i])
            } else {
                0.0
            };
        }
        StickInput::new(self.hand[0], self.hand[1])
    }
}

/// A virtual driver for one trial: the condition's senses and a mind (see
/// the module docs).
#[derive(Debug, Clone)]
pub struct VirtualDriver {
    senses: Senses,
    mind: Mind,
}

impl VirtualDriver {
    /// A driver with `subject`'s parameters and this trial's `errors`, in
    /// `condition` (which only makes its senses), with `intent`, for the
    /// `trial`-th trial the subject drives (from 1, over all conditions),
    /// its motor noise seeded by `seed`.
    pub fn new(
        subject: SubjectParams,
        errors: TrialErrors,
        condition: &Condition,
        intent: Intent,
        setting: Setting,
        trial: u32,
        seed: u64,
    ) -> Self {
        let knowledge = setting.knowledge(intent, &subject, &errors);
        let mut mind = Mind::new(knowledge, subject, trial, setting.dt_s, seed);
        mind.start_at(
            setting
                .path
                .nearest_global(setting.start.position_in_world())
                .s_m,
        );
        let senses = Senses::new(
            condition,
            &subject,
            errors,
            setting.world.clone(),
            setting.path.clone(),
            setting.footprint,
            setting.obstacle,
            setting.start,
            setting.dt_s,
        );
        Self { senses, mind }
    }

    /// One cycle at time `t_s`, the chair at `pose` after the last cycle's
    /// `motion`: the senses step, the mind acts. Returns the stick.
    pub fn drive(&mut self, t_s: f64, pose: Pose2, motion: Option<Motion>) -> StickInput {
        let percept = self.senses.step(t_s, pose, motion);
        self.mind.act(t_s, percept, self.senses.force_now())
    }

    /// The mind (for checking that it acts on percepts alone).
    pub fn mind_mut(&mut self) -> &mut Mind {
        &mut self.mind
    }
}

impl Driver for VirtualDriver {
    fn stick(&mut self, obs: &Observation<'_>) -> StickInput {
        self.drive(obs.t_s, obs.pose, Motion::of(obs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driver::population::Population;
    use crate::run::protocol::Protocol;
    use proptest::prelude::*;

    fn protocol(name: &str) -> Protocol {
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/protocols");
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
            force_curve: sc.obstacle_force(),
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
            uncertainty_scale_m,
            compliance,
            vision_sd_m,
            memory_sd_m,
            odometry_sd,
            braking_sd,
            force_weber,
            caution_sd,
            stop_gap_m,
            clearance_aim_m,
            avoid_lead_m,
            ff_reaction,
            lateral_gain_per_m,
            lateral_damping_s,
            lookahead_m,
            caution_per_rad
        );
        pop.draw(&mut ChaCha8Rng::seed_from_u64(0))
    }

    #[test]
    fn the_hand_moves_a_reaction_time_after_the_percept() {
        let p = protocol("lab-task.toml");
        let mut s = mean_subject();
        s.motor_noise = 0.0;
        let mut d = driver(&p, 1, s);
        let delay = (s.reaction_time_s / 0.01).round() as usize;
        let pose = p.scenario.start();
        let obs = |k: usize| Observation {
            t_s: 0.01 * k as f64,
            pose,
            last: None,
        };
        for k in 0..delay {
            let st = d.stick(&obs(k));
            assert_eq!((st.fx, st.fy), (0.0, 0.0), "cycle {k}: still neutral");
        }
        let first = d.stick(&obs(delay));
        let intent = d.mind_mut().intent();
        assert!(intent[0] > 1.0, "the first percept says go: {intent:?}");
        // One step of the hand's first-order lag towards the intent.
        let gain = 1.0 - (-0.01 / HAND_TAU_S).exp();
        assert!((first.fx - gain * intent[0]).abs() < 1e-12, "{first:?}");
        let mut last = first;
        for k in 1..300 {
            last = d.stick(&obs(delay + k));
        }
        let intent = d.mind_mut().intent();
        assert!(
            (last.fx - intent[0]).abs() < 1e-3,
            "settles at the intent: {last:?} vs {intent:?}"
        );
    }

    /// A percept of the chair at `(x, y)` feeling `force`.
    fn percept(t_s: f64, x: f64, y: f64, v: f64, force: [f64; 2]) -> Percept {
        Percept {
            t_s,
            pose_est: Pose2::new(x, y, 0.0),
            pose_sd_m: 0.1,
            speed_mps: v,
            odometer_m: x,
            force_in_hand: force,
            gap_seen: Cue::NONE,
            obstacle_seen: None,
            clearance_m: 2.0,
        }
    }

    #[test]
    fn the_hand_yields_to_the_force_felt_now_by_its_compliance() {
        let p = protocol("case2-obstacle.toml");
        let mut s = mean_subject();
        s.motor_noise = 0.0;
        let run = |force: f64| {
            let mut m = driver(&p, 0, s).mind_mut().clone();
            let mut st = StickInput::new(0.0, 0.0);
            for k in 0..400 {
                let t = 0.01 * k as f64;
                let pc = (k % 5 == 0).then(|| percept(t, 0.3, 0.0, 0.3, [0.0, 0.0]));
                st = m.act(t, pc, [force, 0.0]);
            }
            st.fx
        };
        let (free, pushed) = (run(0.0), run(-0.2));
        assert!(
            (free - pushed - s.compliance * 0.2).abs() < 1e-6,
            "{free} {pushed}"
        );
    }

    #[test]
    fn the_policy_takes_no_condition() {
        // The policy's whole signature: knowledge, parameters, percept and
        // memory; a condition cannot reach it.
        let _: fn(&Knowledge, &SubjectParams, &Percept, &mut PolicyState) -> [f64; 2] = policy;
    }

    proptest! {
        #[test]
        fn two_conditions_given_the_same_percepts_give_the_same_sticks(
            case in 0usize..3, a in 0usize..4, b in 0usize..4,
            xs in prop::collection::vec((-1.0f64..15.0, -1.5f64..1.5, -0.5f64..1.2, -3.0f64..3.0, -3.0f64..3.0), 1..40),
        ) {
            let (name, n) = [("lab-task.toml", 3), ("case1-wall.toml", 4), ("case2-obstacle.toml", 4)][case];
            let p = protocol(name);
            let s = mean_subject();
            let mut ma = driver(&p, a % n, s).mind_mut().clone();
            let mut mb = driver(&p, b % n, s).mind_mut().clone();
            for (k, (x, y, v, fx, fy)) in xs.iter().enumerate() {
                let t = 0.05 * k as f64;
                let pc = percept(t, *x, *y, *v, [*fx, *fy]);
                for j in 0..5 {
                    let tt = t + 0.01 * j as f64;
                    let now = if j == 0 { Some(pc) } else { None };
                    let sa = ma.act(tt, now, [*fx, *fy]);
                    let sb = mb.act(tt, now, [*fx, *fy]);
                    prop_assert_eq!((sa.fx, sa.fy), (sb.fx, sb.fy));
                }
            }
        }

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
