//! The one tick every loop runs: the live loop on its clock, the
//! simulation and the virtual studies step by step, and the replay on the
//! recorded inputs.
//!
//! A tick is clock-free: it takes what the loop gathered (its clock's
//! reading, the driver's latest frame, odometry, the sonar, whether the
//! base's inputs are stale, whether the session is ending) and applies
//! every safety rule through the [`Supervisor`] before it steps the
//! [`Cycle`]:
//!
//! - stale input, no driver, the switch-on inhibit, a latched fault
//!   (the supervisor's rules);
//! - stale odometry: the chair is brought to rest, and moves on only
//!   through neutral, however short the gap (the resume window is for the
//!   driver's link alone: a link that jitters is ordinary, odometry that
//!   stops means the chair no longer knows where it is);
//! - a session that ends: the chair is brought to rest;
//! - a cycle that ended in an emergency stop, odometry that could not be
//!   read, a base that refused its command: a fault, latched until neutral
//!   (and a ring that reports more readings than a recording holds, where
//!   the loop records, or a range that is not a finite number: the cycle
//!   runs without them, and the loop takes the fault, [`Tick::fault`];
//!   the loop's body round the tick is [`crate::drive`]).
//!
//! Changes asked from outside ([`Change`]) are applied between two ticks
//! ([`Tick::apply`]), with the answer for the one who asked.

use crate::cycle::{Cycle, CycleInput};
use crate::error::RuntimeError;
use crate::ports::{Base, Change, SonarRanges};
use crate::report::CycleReport;
use crate::supervisor::{Decision, Safety, StickFrame, Supervisor};
use cwa_control::{Pose2, StickInput};
use cwa_world::Echo;

/// What a tick takes.
#[derive(Debug, Clone, Copy)]
pub struct TickInput<'a> {
    /// The loop's clock, ns (the driver's frame is aged by it).
    pub now_ns: u64,
    /// The driver's latest frame (`None`: nobody drives).
    pub frame: Option<StickFrame>,
    /// The chair's pose, world frame (`None`: odometry failed, a fault).
    pub pose: Option<Pose2>,
    /// The base's own inputs are stale.
    pub base_stale: bool,
    /// The ring's readings (`None`: no sonar).
    pub echoes: Option<&'a [Echo]>,
    /// The session is ending: bring the chair to rest.
    pub stop_asked: bool,
}

/// What a tick gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ticked {
    /// The tick's number from 0.
    pub cycle: u64,
    /// Nominal time `cycle · dt`, s.
    pub t_s: f64,
    /// The pose the cycle used (NaN when odometry failed).
    pub pose: Pose2,
    /// The supervisor's decision (the stick applied, the soft stop).
    pub decision: Decision,
    /// The safety state (a fault when the cycle stopped in an emergency).
    pub safety: Safety,
    /// The cycle's report.
    pub report: CycleReport,
    /// The sonar readings the cycle used, as recorded (`None`: readings a
    /// record cannot hold, [`SonarRanges::of`]; the cycle ran without
    /// sonar, and the loop takes the fault, [`Tick::fault`]).
    pub sonar: Option<SonarRanges>,
}

/// The tick: the cycle, the supervisor, the step length and the count.
#[derive(Debug, Clone)]
pub struct Tick {
    cycle: Cycle,
    supervisor: Supervisor,
    dt_s: f64,
    k: u64,
}

impl Tick {
    /// A tick of `cycle` every `dt_s` seconds, input older than `stale_ms`
    /// being stale (a live session: the driver's first frames must pass
    /// neutral).
    pub fn new(cycle: Cycle, stale_ms: f64, dt_s: f64) -> Self {
        Self {
            cycle,
            supervisor: Supervisor::new(stale_ms),
            dt_s,
            k: 0,
        }
    }

    /// The same tick with a resume window of `window_s` seconds in
    /// `[0, 2]` ([`Supervisor::with_resume_window_s`]): a stale gap of the
    /// driver's frames no longer than it slows the chair, which drives on
    /// when the frames return.
    pub fn with_resume_window_s(mut self, window_s: f64) -> Self {
        self.supervisor = self.supervisor.with_resume_window_s(window_s);
        self
    }

    /// A tick for an offline run (the simulator, a virtual study): one
    /// driver, session 1, whose stick was at neutral before the run began
    /// (a scripted stick may start deflected); every other rule holds.
    pub fn offline(cycle: Cycle, dt_s: f64) -> Self {
        Self {
            cycle,
            supervisor: Supervisor::ready_for(OFFLINE_SESSION),
            dt_s,
            k: 0,
        }
    }

    /// The frame an offline driver's stick makes at tick `k` (always
    /// fresh), with the offline clock's reading ([`Tick::offline_now_ns`]).
    pub fn offline_frame(&self, stick: StickInput) -> (u64, StickFrame) {
        let now = self.offline_now_ns();
        (now, offline_frame_at(now, stick))
    }

    /// The offline clock at the coming tick `k`: `k·dt`, ns (truncated).
    pub fn offline_now_ns(&self) -> u64 {
        (self.k as f64 * self.dt_s * 1e9) as u64
    }

    /// The cycle (read only).
    pub fn cycle(&self) -> &Cycle {
        &self.cycle
    }

    /// The tick's step, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Ticks run so far.
    pub fn count(&self) -> u64 {
        self.k
    }

    /// Applies `change` between two ticks; a restart tells `base` its new
    /// pose and is refused unless the chair is at rest.
    pub fn apply(&mut self, change: &Change, base: &mut dyn Base) -> Result<(), RuntimeError> {
        match change {
            Change::Mode(m) => {
                self.cycle.set_mode(*m);
                Ok(())
            }
            Change::Params(p) => self.cycle.set_params(*p),
            Change::Patch(d) => {
                let p = d.applied_to(self.cycle.controller().params());
                self.cycle.set_params(p)
            }
            Change::SpeedLimit(v) => self.cycle.set_speed_limit(*v),
            Change::Restart { path, pose } => {
                if self.cycle.controller().speed_mps() != 0.0 {
                    return Err(RuntimeError::Moving);
                }
                base.reset_pose(*pose)?;
                self.cycle.restart(path.clone(), *pose)
            }
        }
    }

    /// A fault from the next tick on, until neutral: the base refused this
    /// tick's command, or the loop could not record its readings.
    pub fn fault(&mut self) {
        self.supervisor.report_fault();
    }

    /// One tick (see the module's docs).
    pub fn step(&mut self, input: &TickInput<'_>) -> Ticked {
        let mut d = self.supervisor.decide(input.now_ns, input.frame);
        if input.base_stale {
            // Stale odometry is a stale gap too, with no resume window: on
            // through neutral.
            self.supervisor.rearm();
            d.stick = StickInput::default();
            d.soft_stop = true;
            if d.safety != Safety::Fault {
                d.safety = Safety::Stale;
            }
            d.inhibit = None;
        }
        if input.stop_asked {
            d.stick = StickInput::default();
            d.soft_stop = true;
        }
        self.cycle.set_soft_stop(d.soft_stop);
        let pose = input
            .pose
            .unwrap_or(Pose2::new(f64::NAN, f64::NAN, f64::NAN));
        // Readings a record cannot hold are not used: the cycle runs as a
        // replay of its record would (the loop takes the fault).
        let sonar = SonarRanges::of(input.pose.and(input.echoes));
        let echoes = input.pose.and(input.echoes).filter(|_| sonar.is_some());
        let report = self.cycle.step(&CycleInput {
            pose,
            stick: d.stick,
            dt_s: self.dt_s,
            echoes,
        });
        let emergency = report.step.status.is_emergency_stop();
        if emergency || input.pose.is_none() {
            self.supervisor.report_fault();
        }
        let k = self.k;
        self.k += 1;
        Ticked {
            cycle: k,
            t_s: k as f64 * self.dt_s,
            pose,
            decision: d,
            safety: if emergency { Safety::Fault } else { d.safety },
            report,
            sonar,
        }
    }
}

/// The session number of an offline run's one driver.
pub const OFFLINE_SESSION: u64 = 1;

/// The frame of an offline driver's `stick` at the offline clock's
/// `now_ns` (received that moment: always fresh; session
/// [`OFFLINE_SESSION`]).
pub fn offline_frame_at(now_ns: u64, stick: StickInput) -> StickFrame {
    StickFrame {
        stick,
        received_ns: now_ns,
        session: OFFLINE_SESSION,
        neutrals: 0,
        seq: None,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::ports::BaseError;
    use cwa_control::{preset, Command, Controller, Mode, WheelSpeeds};
    use cwa_world::{ForceCurveParams, RingParams};
    use std::sync::Arc;

    const DT: f64 = 0.01;
    const MS: u64 = 1_000_000;

    /// The chair preset at the start of a straight 50 m path, Elastic
    /// mode, default ring and obstacle force (the runtime's tests).
    pub(crate) fn chair_on_a_line() -> Cycle {
        let pre = preset("chair").unwrap();
        let path = Arc::new(cwa_path::builder::straight(50.0).unwrap());
        let c = Controller::new(
            path,
            pre.epc,
            pre.limits,
            Mode::Elastic,
            Pose2::new(0.0, 0.0, 0.0),
        )
        .unwrap();
        Cycle::new(c, RingParams::default(), ForceCurveParams::default()).unwrap()
    }

    fn tick() -> Tick {
        Tick::new(chair_on_a_line(), 100.0, DT)
    }

    fn frame(fx: f64, at_ns: u64) -> Option<StickFrame> {
        Some(StickFrame {
            stick: StickInput::new(fx, 0.0),
            received_ns: at_ns,
            session: 7,
            neutrals: 2,
            seq: None,
        })
    }

    /// Ticks `n` times at 10 ms with a fresh push `fx` from the pose the
    /// chair would have on a straight line (x = Σ v dt).
    fn drive(t: &mut Tick, x: &mut f64, fx: f64, n: usize, stale: bool) -> Ticked {
        let mut last = None;
        for _ in 0..n {
            let now = (t.count() + 1) * 10 * MS;
            let out = t.step(&TickInput {
                now_ns: now,
                frame: frame(fx, now),
                pose: Some(Pose2::new(*x, 0.0, 0.0)),
                base_stale: stale,
                echoes: None,
                stop_asked: false,
            });
            *x += out.report.step.command.v_mps * DT;
            last = Some(out);
        }
        last.unwrap()
    }

    struct Fixed;
    impl Base for Fixed {
        fn apply(&mut self, _: Command, _: WheelSpeeds, _: f64) -> Result<(), BaseError> {
            Ok(())
        }
        fn odometry(&mut self) -> Result<Pose2, BaseError> {
            Ok(Pose2::default())
        }
        fn reset_pose(&mut self, _: Pose2) -> Result<(), BaseError> {
            Ok(())
        }
    }

    #[test]
    fn a_neutral_then_a_push_drives_and_the_count_and_time_follow_the_ticks() {
        let mut t = tick();
        let mut x = 0.0;
        let rest = drive(&mut t, &mut x, 0.0, 5, false);
        assert_eq!(rest.safety, Safety::Ok);
        let out = drive(&mut t, &mut x, 2.0, 200, false);
        assert!(out.report.step.command.v_mps > 0.1);
        assert_eq!(out.cycle, 204);
        assert!((out.t_s - 2.04).abs() < 1e-12);
        assert_eq!(t.count(), 205);
    }

    #[test]
    fn stale_odometry_brings_the_chair_to_rest_and_then_wants_neutral() {
        let mut t = tick();
        let mut x = 0.0;
        drive(&mut t, &mut x, 0.0, 5, false);
        let moving = drive(&mut t, &mut x, 2.0, 200, false)
            .report
            .step
            .command
            .v_mps;
        assert!(moving > 0.1);
        let stale = drive(&mut t, &mut x, 2.0, 300, true);
        assert_eq!(stale.safety, Safety::Stale);
        assert_eq!(stale.report.step.command.v_mps, 0.0, "at rest");
        assert!(stale.decision.soft_stop);
        // Fresh again but still pushed: inhibited until neutral.
        let after = drive(&mut t, &mut x, 2.0, 20, false);
        assert_eq!(after.safety, Safety::Inhibited);
        assert_eq!(after.report.step.command.v_mps, 0.0);
        drive(&mut t, &mut x, 0.0, 2, false);
        assert_eq!(drive(&mut t, &mut x, 2.0, 2, false).safety, Safety::Ok);
    }

    #[test]
    fn an_ending_session_brings_the_chair_to_rest_at_the_deceleration_limit() {
        let mut t = tick();
        let mut x = 0.0;
        drive(&mut t, &mut x, 0.0, 5, false);
        let v0 = drive(&mut t, &mut x, 2.0, 200, false)
            .report
            .step
            .command
            .v_mps;
        let mut speeds = vec![v0];
        for _ in 0..300 {
            let now = (t.count() + 1) * 10 * MS;
            let out = t.step(&TickInput {
                now_ns: now,
                frame: frame(2.0, now),
                pose: Some(Pose2::new(x, 0.0, 0.0)),
                base_stale: false,
                echoes: None,
                stop_asked: true,
            });
            x += out.report.step.command.v_mps * DT;
            speeds.push(out.report.step.command.v_mps);
        }
        assert_eq!(*speeds.last().unwrap(), 0.0);
        // Gradual: never a jump to zero from speed.
        assert!(speeds.windows(2).all(|w| w[0] - w[1] < 0.5 * v0));
    }

    #[test]
    fn a_failed_odometry_read_is_an_emergency_stop_latched_until_neutral() {
        let mut t = tick();
        let mut x = 0.0;
        drive(&mut t, &mut x, 0.0, 5, false);
        drive(&mut t, &mut x, 2.0, 100, false);
        let now = (t.count() + 1) * 10 * MS;
        let lost = t.step(&TickInput {
            now_ns: now,
            frame: frame(2.0, now),
            pose: None,
            base_stale: false,
            echoes: None,
            stop_asked: false,
        });
        assert_eq!(lost.report.step.command, Command::STOP);
        assert!(lost.pose.x_m.is_nan());
        let next = drive(&mut t, &mut x, 2.0, 10, false);
        assert_eq!(next.safety, Safety::Fault);
        assert_eq!(next.report.step.command.v_mps, 0.0);
        drive(&mut t, &mut x, 0.0, 2, false);
        assert_eq!(drive(&mut t, &mut x, 2.0, 2, false).safety, Safety::Ok);
    }

    #[test]
    fn a_restart_is_refused_while_the_chair_moves_and_taken_at_rest() {
        let mut t = tick();
        let mut x = 0.0;
        drive(&mut t, &mut x, 0.0, 5, false);
        drive(&mut t, &mut x, 2.0, 100, false);
        let restart = Change::Restart {
            path: None,
            pose: Pose2::new(1.0, 0.5, 0.0),
        };
        assert_eq!(t.apply(&restart, &mut Fixed), Err(RuntimeError::Moving));
        drive(&mut t, &mut x, 0.0, 400, false);
        assert_eq!(t.apply(&restart, &mut Fixed), Ok(()));
        // A parameter out of range is refused with the field's name.
        // A parameter out of range is refused with the field's name, and
        // the parameters in effect stay.
        let before = t.cycle().controller().params().elastic.beta;
        let mut p = *t.cycle().controller().params();
        p.elastic.beta = -1.0;
        let e = t.apply(&Change::Params(p), &mut Fixed).unwrap_err();
        assert!(e.to_string().contains("beta"), "{e}");
        assert_eq!(t.cycle().controller().params().elastic.beta, before);
        assert!(before > 0.0);
    }

    /// Two patches of different fields, asked one after the other from a
    /// set read before either (as two clients would), both take effect;
    /// each is recorded as the full set it gave; a patch out of range is
    /// refused naming the field, the set in effect kept.
    #[test]
    fn patches_of_different_fields_both_take_effect() {
        use crate::ParamPatch;
        let mut t = tick();
        let read_before = *t.cycle().controller().params();
        let (beta, speed) = (read_before.elastic.beta * 2.0 + 0.1, 0.37);
        assert_ne!(read_before.auto_speed_mps, speed);
        let a = Change::Patch(ParamPatch {
            beta: Some(beta),
            ..ParamPatch::default()
        });
        let b = Change::Patch(ParamPatch {
            auto_speed_mps: Some(speed),
            ..ParamPatch::default()
        });
        t.apply(&a, &mut Fixed).unwrap();
        let after_a = *t.cycle().controller().params();
        t.apply(&b, &mut Fixed).unwrap();
        let p = *t.cycle().controller().params();
        assert_eq!((p.elastic.beta, p.auto_speed_mps), (beta, speed));
        // Everything else as before.
        let mut expected = read_before;
        expected.elastic.beta = beta;
        expected.auto_speed_mps = speed;
        assert_eq!(p, expected);
        // Recorded as the full sets they gave.
        assert_eq!(a.as_applied(&after_a), Change::Params(after_a));
        assert_eq!(b.as_applied(&p), Change::Params(p));
        // The whole-set change of before, made from the set read before
        // both, would have lost the first patch: not so for patches.
        let mut whole = read_before;
        whole.auto_speed_mps = speed;
        assert_ne!(whole, p, "a whole set read before loses the other field");
        let bad = Change::Patch(ParamPatch {
            beta: Some(-1.0),
            ..ParamPatch::default()
        });
        let e = t.apply(&bad, &mut Fixed).unwrap_err();
        assert!(e.to_string().contains("beta"), "{e}");
        assert_eq!(*t.cycle().controller().params(), p);
    }

    /// Ticks every 10 ms from 0 while the driver's frames (all pushing
    /// `fx`) arrive at `arrivals_ms`; the first frame is neutral. Each
    /// tick's output.
    fn through_a_link(t: &mut Tick, arrivals_ms: &[u64], fx: f64) -> Vec<Ticked> {
        let mut x = 0.0;
        let end = arrivals_ms.last().copied().unwrap_or(0) + 20;
        let mut out = Vec::new();
        while t.count() * 10 <= end {
            let now_ms = t.count() * 10;
            let latest = arrivals_ms.iter().rposition(|&a| a <= now_ms);
            let f = latest.map(|i| StickFrame {
                stick: StickInput::new(if i == 0 { 0.0 } else { fx }, 0.0),
                received_ns: arrivals_ms[i] * MS,
                session: 7,
                neutrals: 1,
                seq: None,
            });
            let o = t.step(&TickInput {
                now_ns: now_ms * MS,
                frame: f,
                pose: Some(Pose2::new(x, 0.0, 0.0)),
                base_stale: false,
                echoes: None,
                stop_asked: false,
            });
            x += o.report.step.command.v_mps * DT;
            out.push(o);
        }
        out
    }

    proptest::proptest! {
        /// Through a link that jitters and stalls (gaps up to 0.7 s), with
        /// a resume window of 0.5 s: while the input is stale the speed
        /// falls at the deceleration limit (never faster, never rising),
        /// `v ≤ max(0, v_s − a·n·dt)` after `n` stale ticks from `v_s`;
        /// once fresh frames return it rises from where it is, never
        /// faster than `v_r + a·n·dt` after `n` ticks from `v_r`; and the
        /// inhibit holds only after a span beyond the window without the
        /// frames flowing (less a tick: a gap is measured to the latest
        /// frame a tick finds).
        #[test]
        fn on_a_jittering_link_the_speed_follows_the_acceleration_limit(
            gaps in proptest::collection::vec(
                proptest::prop_oneof![4 => 5u64..40, 1 => 100u64..700], 2..60),
        ) {
            let a = preset("chair").unwrap().limits.accel_max_mps2;
            let mut t = tick().with_resume_window_s(0.5);
            let mut arrivals = vec![5, 15];
            for g in &gaps {
                arrivals.push(arrivals.last().unwrap() + g);
            }
            let out = through_a_link(&mut t, &arrivals, 3.0);
            // A gap ends when the frames flow again: a tick finds a new
            // frame within the stale time of the one the tick before found
            // (the supervisor sees the latest frame a tick).
            let mut seen: Vec<u64> = Vec::new();
            for c in (0..=arrivals.last().unwrap() + 20).step_by(10) {
                if let Some(&l) = arrivals.iter().rev().find(|&&at| at <= c) {
                    if seen.last() != Some(&l) {
                        seen.push(l);
                    }
                }
            }
            let flows: Vec<u64> = seen
                .iter()
                .enumerate()
                .filter(|(i, &at)| *i == 0 || at - seen[i - 1] <= 100)
                .map(|(_, &at)| at)
                .collect();
            let long_gap_ends: Vec<u64> = flows
                .windows(2)
                .filter(|w| w[1] - w[0] + 10 > 500)
                .map(|w| w[0] + 490)
                .chain(flows.last().map(|&l| l + 490))
                .collect();
            let mut since: Option<(bool, f64, u64)> = None;
            for w in out.windows(2) {
                let (v0, v1) = (w[0].report.step.command.v_mps, w[1].report.step.command.v_mps);
                let stopping = w[1].decision.soft_stop;
                let (n, from) = match since {
                    Some((s, v, k)) if s == stopping => (w[1].cycle - k, v),
                    _ => {
                        since = Some((stopping, v0, w[0].cycle));
                        (1, v0)
                    }
                };
                let eps = 1e-9;
                if stopping {
                    proptest::prop_assert!(v1 <= v0 + eps, "rose while stopping: {} → {}", v0, v1);
                    proptest::prop_assert!(v1 <= (from - a * DT * n as f64).max(0.0) + eps);
                    proptest::prop_assert!(v1 >= v0 - a * DT - eps, "faster than the limit");
                } else {
                    proptest::prop_assert!(v1 <= from + a * DT * n as f64 + eps,
                        "{} ticks after {} m/s: {}", n, from, v1);
                }
                if w[1].safety == Safety::Inhibited {
                    let now_ms = w[1].cycle * 10;
                    proptest::prop_assert!(
                        long_gap_ends.iter().any(|&e| e <= now_ms),
                        "inhibited at {} ms with no gap beyond the window", now_ms
                    );
                }
            }
        }
    }

    #[test]
    fn an_offline_tick_needs_no_neutral_first_and_its_frames_are_fresh() {
        let mut t = tick();
        let cycle = t.cycle().clone();
        t = Tick::offline(cycle, DT);
        for k in 0..100 {
            let (now, f) = t.offline_frame(StickInput::new(2.0, 0.0));
            assert_eq!(now, (k as f64 * DT * 1e9) as u64);
            let out = t.step(&TickInput {
                now_ns: now,
                frame: Some(f),
                pose: Some(Pose2::new(0.0, 0.0, 0.0)),
                base_stale: false,
                echoes: None,
                stop_asked: false,
            });
            assert_eq!(out.safety, Safety::Ok);
        }
    }
}
