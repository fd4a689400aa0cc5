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
//!   through neutral;
//! - a session that ends: the chair is brought to rest;
//! - a cycle that ended in an emergency stop, odometry that could not be
//!   read, a base that refused its command: a fault, latched until neutral
//!   (and a ring that reports more readings than a recording holds, where
//!   the loop records: [`Tick::fault`]).
//!
//! Changes asked from outside ([`Change`]) are applied between two ticks
//! ([`Tick::apply`]), with the answer for the one who asked.

use crate::cycle::{Cycle, CycleInput};
use crate::error::RuntimeError;
use crate::live::{Base, Change, SonarRanges};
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
    /// The sonar readings the cycle used, as recorded (`None`: more than a
    /// recording holds).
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
    /// fresh).
    pub fn offline_frame(&self, stick: StickInput) -> (u64, StickFrame) {
        let now = self.offline_now_ns();
        (
            now,
            StickFrame {
                stick,
                received_ns: now,
                session: OFFLINE_SESSION,
                neutrals: 0,
                seq: None,
            },
        )
    }

    fn offline_now_ns(&self) -> u64 {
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
            // Stale odometry is a stale gap too: on through neutral.
            self.supervisor.rearm();
            d.stick = StickInput::default();
            d.soft_stop = true;
            if d.safety == Safety::Ok {
                d.safety = Safety::Stale;
            }
        }
        if input.stop_asked {
            d.stick = StickInput::default();
            d.soft_stop = true;
        }
        self.cycle.set_soft_stop(d.soft_stop);
        let pose = input
            .pose
            .unwrap_or(Pose2::new(f64::NAN, f64::NAN, f64::NAN));
        let echoes = input.pose.and(input.echoes);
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
            sonar: SonarRanges::of(echoes),
        }
    }
}

/// The session number of an offline run's one driver.
pub const OFFLINE_SESSION: u64 = 1;
