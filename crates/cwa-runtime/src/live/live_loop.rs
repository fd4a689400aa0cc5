//! The real-time loop: the one [`Cycle`] at a fixed rate on its own
//! thread, with absolute deadlines on the monotonic clock.
//!
//! Each period: read the driver's latest stick from the input slot (never
//! waiting), let the [`Supervisor`] decide what applies, read odometry and
//! sonar, step the cycle with the nominal `dt = 1/rate`, send the command to
//! the base, publish the state into the state slot, and hand a record to
//! the recorder without blocking. Nothing is allocated per cycle.

use super::base::{Base, Sensors};
use super::slot::Slot;
use super::stats::PeriodStats;
use crate::supervisor::{Safety, StickFrame, Supervisor};
use crate::{Cycle, CycleInput, CycleReport};
use cwa_control::{Command, EpcParams, Mode, Pose2, StickInput};
use cwa_world::Echo;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::Arc;

/// The input slot's layout: `[present, fx, fy, received_ns, session,
/// seq + 1, neutrals]` (0 in the sixth place: the frame had no sequence
/// number; the last, the session's neutral frames so far). The slot has
/// one writer at a time: the link's seat (`cwa_link::session::Driver`)
/// writes under its lock.
pub type InputSlot = Slot<7>;

/// Writes the driver's stick into the input slot (a single writer's
/// side: tests, benchmarks).
pub fn write_stick(slot: &InputSlot, stick: StickInput, received_ns: u64, session: u64) {
    write_stick_frame(slot, stick, received_ns, session, None, 0);
}

/// Writes the driver's latest frame: its stick, when it arrived, the
/// driver's session, the link's frame number `seq` (the loop's state then
/// tells which frame its command was computed from,
/// [`LiveState::frame_seq`]) and the count of neutral frames the session
/// has sent ([`crate::supervisor::StickFrame::neutrals`]).
pub fn write_stick_frame(
    slot: &InputSlot,
    stick: StickInput,
    received_ns: u64,
    session: u64,
    seq: Option<u64>,
    neutrals: u64,
) {
    slot.write(&[
        1.0,
        stick.fx,
        stick.fy,
        received_ns as f64,
        session as f64,
        seq.map_or(0.0, |q| q as f64 + 1.0),
        neutrals as f64,
    ]);
}

/// Marks that nobody drives (the link's side, on disconnect).
pub fn clear_stick(slot: &InputSlot) {
    slot.write(&[0.0; 7]);
}

/// A request from outside, applied between two cycles. Passed by value
/// (no `Box`): taking one frees nothing in the loop, but for a restart on
/// a new path, an operator's act at rest, which drops the old path.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Request {
    /// Switch mode.
    Mode(Mode),
    /// Replace the parameters (validated by the cycle).
    Params(EpcParams),
    /// A speed limit, m/s.
    SpeedLimit(f64),
    /// Start again from `pose` on `path` (or the same path): the base is
    /// told its pose and the controller starts afresh. Applied only with
    /// the chair at rest; [`Shared::restarts`] counts those applied.
    Restart {
        /// The new guide path, if any.
        path: Option<Arc<cwa_path::GuidePath>>,
        /// The pose, world frame.
        pose: Pose2,
    },
}

/// The sonar slot's width: `[count, r_0 … r_63]`, NaN for no echo.
pub const SONAR_LEN: usize = MAX_RECORDED_SENSORS + 1;

/// The most sonar readings a cycle records. A ring that reports more is a
/// fault: the loop stops the chair rather than record part of it.
pub const MAX_RECORDED_SENSORS: usize = 64;

/// One cycle's sonar readings as recorded, by value (nothing allocated):
/// `ranges_m[i]` for `i < count`, NaN where sensor `i` had no echo.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SonarRanges {
    /// Readings held (0: no sonar).
    pub count: usize,
    /// The ranges, m.
    pub ranges_m: [f64; MAX_RECORDED_SENSORS],
}

impl SonarRanges {
    /// The readings of `echoes`; `None` if there are more than
    /// [`MAX_RECORDED_SENSORS`].
    pub fn of(echoes: Option<&[Echo]>) -> Option<Self> {
        let e = echoes.unwrap_or(&[]);
        if e.len() > MAX_RECORDED_SENSORS {
            return None;
        }
        let mut ranges_m = [f64::NAN; MAX_RECORDED_SENSORS];
        for (r, echo) in ranges_m.iter_mut().zip(e) {
            *r = echo.range_m().unwrap_or(f64::NAN);
        }
        Some(Self {
            count: e.len(),
            ranges_m,
        })
    }

    /// The readings held.
    pub fn as_slice(&self) -> &[f64] {
        &self.ranges_m[..self.count]
    }
}

/// A restart the loop applied before a cycle (see [`Request::Restart`]):
/// recorded, so that a replay restarts at the same cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Restarted {
    /// The new guide path, if the restart brought one.
    pub path: Option<Arc<cwa_path::GuidePath>>,
    /// The pose it restarted from.
    pub pose: Pose2,
}

/// One cycle as recorded: what was applied and what came of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Cycle number from 0.
    pub cycle: u64,
    /// Nominal time `cycle · dt`, s.
    pub t_s: f64,
    /// The pose the cycle used.
    pub pose: Pose2,
    /// The stick the supervisor let through.
    pub applied: StickInput,
    /// The driver's stick as received (before the supervisor).
    pub received: StickInput,
    /// Whether a soft stop was in force.
    pub soft_stop: bool,
    /// The safety state.
    pub safety: Safety,
    /// The cycle's report.
    pub report: CycleReport,
    /// The period that ended at this cycle's start, µs.
    pub period_us: f64,
    /// The sonar readings the cycle used.
    pub sonar: SonarRanges,
    /// A restart applied just before this cycle.
    pub restart: Option<Restarted>,
}

/// The state slot's width (see [`LiveState::to_array`]).
pub const STATE_LEN: usize = 27;

/// The loop's state for `/state` and the link's replies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveState {
    /// Nominal time, s.
    pub t_s: f64,
    /// Cycle number.
    pub cycle: u64,
    /// Mode.
    pub mode: Mode,
    /// Pose.
    pub pose: Pose2,
    /// Command.
    pub command: Command,
    /// Wheel rim speeds, m/s.
    pub wheels: (f64, f64),
    /// Desired point's arc length, m.
    pub s_d_m: f64,
    /// Lateral error, m.
    pub lateral_error_m: f64,
    /// Elastic coefficient.
    pub lambda: f64,
    /// Applied stick.
    pub stick: StickInput,
    /// Age of the driver's last frame, ms (NaN: none).
    pub age_ms: f64,
    /// Feedback force, chair frame.
    pub feedback: [f64; 2],
    /// Safety state.
    pub safety: Safety,
    /// Danger state.
    pub danger: bool,
    /// Loop rate, Hz.
    pub rate_hz: f64,
    /// Period p50, p99, max, µs.
    pub period_us: [f64; 3],
    /// Missed deadlines.
    pub overruns: u64,
    /// The link frame the cycle read (its `seq`), if it had one.
    pub frame_seq: Option<u64>,
    /// When the cycle's command was ready, ns on the monotonic clock
    /// ([`monotonic_ns`]).
    pub computed_ns: u64,
}

fn mode_index(m: Mode) -> f64 {
    match m {
        Mode::Free => 0.0,
        Mode::Constrained => 1.0,
        Mode::Elastic => 2.0,
        Mode::Auto => 3.0,
    }
}

fn safety_index(s: Safety) -> f64 {
    match s {
        Safety::Ok => 0.0,
        Safety::NoClient => 1.0,
        Safety::Stale => 2.0,
        Safety::Inhibited => 3.0,
        Safety::Fault => 4.0,
    }
}

impl LiveState {
    /// The state as the slot's numbers.
    pub fn to_array(&self) -> [f64; STATE_LEN] {
        [
            self.t_s,
            self.cycle as f64,
            mode_index(self.mode),
            self.pose.x_m,
            self.pose.y_m,
            self.pose.heading_rad,
            self.command.v_mps,
            self.command.omega_radps,
            self.wheels.0,
            self.wheels.1,
            self.s_d_m,
            self.lateral_error_m,
            self.lambda,
            self.stick.fx,
            self.stick.fy,
            self.age_ms,
            self.feedback[0],
            self.feedback[1],
            safety_index(self.safety),
            f64::from(u8::from(self.danger)),
            self.rate_hz,
            self.period_us[0],
            self.period_us[1],
            self.period_us[2],
            self.overruns as f64,
            self.frame_seq.map_or(0.0, |q| q as f64 + 1.0),
            self.computed_ns as f64,
        ]
    }

    /// The state from the slot's numbers.
    pub fn from_array(a: &[f64; STATE_LEN]) -> Self {
        let mode =
            [Mode::Free, Mode::Constrained, Mode::Elastic, Mode::Auto][(a[2] as usize).min(3)];
        let safety = [
            Safety::Ok,
            Safety::NoClient,
            Safety::Stale,
            Safety::Inhibited,
            Safety::Fault,
        ][(a[18] as usize).min(4)];
        Self {
            t_s: a[0],
            cycle: a[1] as u64,
            mode,
            pose: Pose2::new(a[3], a[4], a[5]),
            command: Command {
                v_mps: a[6],
                omega_radps: a[7],
            },
            wheels: (a[8], a[9]),
            s_d_m: a[10],
            lateral_error_m: a[11],
            lambda: a[12],
            stick: StickInput::new(a[13], a[14]),
            age_ms: a[15],
            feedback: [a[16], a[17]],
            safety,
            danger: a[19] != 0.0,
            rate_hz: a[20],
            period_us: [a[21], a[22], a[23]],
            overruns: a[24] as u64,
            frame_seq: (a[25] >= 1.0).then(|| (a[25] - 1.0) as u64),
            computed_ns: a[26] as u64,
        }
    }
}

/// The loop's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveConfig {
    /// Cycles per second, in [1, 1000].
    pub rate_hz: f64,
    /// Input older than this stops the chair, ms.
    pub stale_ms: f64,
    /// Stop after this many cycles (`None`: until asked to stop).
    pub max_cycles: Option<u64>,
}

/// Everything the loop shares with the outside.
#[derive(Debug, Default)]
pub struct Shared {
    /// The driver's stick (written by the link).
    pub input: InputSlot,
    /// The loop's state (read by the link and the web side).
    pub state: Slot<STATE_LEN>,
    /// Set to stop the loop (SIGINT, SIGTERM, `--duration-s`).
    pub stop: AtomicBool,
    /// Set to send the joystick no force (the GUI's force-feedback
    /// switch); the force is still computed, shown and recorded.
    pub feedback_off: AtomicBool,
    /// The sonar ranges of the latest cycle (for the GUI's rays).
    pub sonar: Slot<SONAR_LEN>,
    /// Restarts applied (see [`Request::Restart`]).
    pub restarts: std::sync::atomic::AtomicU64,
}

/// Nanoseconds on the monotonic clock.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes into the timespec we own.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps until the absolute monotonic time `deadline_ns`.
fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: a plain system call on values we own; EINTR just wakes early
    // and the loop goes round again to the same deadline.
    loop {
        let r = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if r != libc::EINTR {
            break;
        }
    }
}

/// Absolute deadlines `start + k·T` on the monotonic clock, and the period
/// each wake-up ends: the one timing that [`LiveLoop::run`] and its floor
/// [`bare_loop`] share.
struct Ticker {
    start_ns: u64,
    period_ns: u64,
    last_ns: u64,
}

impl Ticker {
    fn new(rate_hz: f64) -> Self {
        let start_ns = monotonic_ns();
        Self {
            start_ns,
            period_ns: (1e9 / rate_hz) as u64,
            last_ns: start_ns,
        }
    }

    /// Sleeps until deadline `k`; returns the time of waking (ns), the
    /// period since the last wake-up (µs), and whether deadline `k` was
    /// missed by more than a period (an overrun).
    fn wait(&mut self, k: u64) -> (u64, f64, bool) {
        let deadline = self.start_ns + k * self.period_ns;
        sleep_until(deadline);
        let now = monotonic_ns();
        let period_us = (now - self.last_ns) as f64 / 1e3;
        self.last_ns = now;
        (now, period_us, now > deadline + self.period_ns)
    }
}

/// The floor a loop's timing is measured against: the same clock, the
/// same absolute-deadline sleep and the same statistics as
/// [`LiveLoop::run`], and no work, for `cycles` periods at `rate_hz`
/// (`stop` ends it early). The caller chooses the thread's priority.
pub fn bare_loop(rate_hz: f64, cycles: u64, stop: &AtomicBool) -> PeriodStats {
    let mut stats = PeriodStats::default();
    if !(rate_hz.is_finite() && (1.0..=1000.0).contains(&rate_hz)) {
        return stats;
    }
    let mut ticker = Ticker::new(rate_hz);
    for k in 0..=cycles {
        let (_, period_us, overrun) = ticker.wait(k);
        if k > 0 {
            stats.record(period_us, overrun);
        }
        if stop.load(Ordering::Relaxed) {
            break;
        }
    }
    stats
}

/// Asks for real-time priority (SCHED_FIFO) for the calling thread;
/// returns the reason when the process may not have it.
pub fn try_realtime(priority: i32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: sets the scheduling policy of this thread (pid 0).
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// Keeps the calling thread on CPU `cpu` (for a loop on an isolated core,
/// and for side-by-side benchmarks that must see the same core's
/// disturbances); returns the reason when it cannot.
pub fn pin_to_cpu(cpu: usize) -> Result<(), String> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(format!("CPU {cpu} is beyond the set size"));
    }
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes inside
    // it (checked above); sched_setaffinity reads it for this thread.
    let r = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// The loop: owns the cycle, the base and the sonar.
pub struct LiveLoop<B: Base, S: Sensors> {
    cycle: Cycle,
    supervisor: Supervisor,
    base: B,
    sensors: S,
    config: LiveConfig,
    shared: Arc<Shared>,
    requests: Receiver<Request>,
    records: Option<SyncSender<Record>>,
    stats: PeriodStats,
    dropped_records: u64,
}

/// What the loop did, when it stopped.
#[derive(Debug, Clone)]
pub struct LoopOutcome {
    /// Cycles run.
    pub cycles: u64,
    /// Period statistics.
    pub stats: PeriodStats,
    /// Records the recorder could not take in time (0 in a healthy run).
    pub dropped_records: u64,
}

impl<B: Base, S: Sensors> LiveLoop<B, S> {
    /// A loop round `cycle` (validated config: rate in [1, 1000] Hz, stale
    /// time > 0).
    pub fn new(
        cycle: Cycle,
        base: B,
        sensors: S,
        config: LiveConfig,
        shared: Arc<Shared>,
        requests: Receiver<Request>,
        records: Option<SyncSender<Record>>,
    ) -> Result<Self, String> {
        if !(config.rate_hz.is_finite() && (1.0..=1000.0).contains(&config.rate_hz)) {
            return Err(format!(
                "--rate-hz must be in [1, 1000], got {}",
                config.rate_hz
            ));
        }
        if !(config.stale_ms.is_finite() && config.stale_ms > 0.0 && config.stale_ms <= 10_000.0) {
            return Err(format!(
                "--stale-ms must be in (0, 10000], got {}",
                config.stale_ms
            ));
        }
        Ok(Self {
            cycle,
            supervisor: Supervisor::new(config.stale_ms),
            base,
            sensors,
            config,
            shared,
            requests,
            records,
            stats: PeriodStats::default(),
            dropped_records: 0,
        })
    }

    /// Runs until stopped: `max_cycles` reached or `shared.stop` set. The
    /// chair is brought to rest before it returns: the loop keeps cycling
    /// with a soft stop until the speed is 0 (at most 10 s).
    pub fn run(mut self) -> LoopOutcome {
        let dt = 1.0 / self.config.rate_hz;
        let mut ticker = Ticker::new(self.config.rate_hz);
        let mut k: u64 = 0;
        let mut last_input = None;
        let mut last_seq = None;
        let mut stopping_cycles = 0u64;
        // The quantiles scan the histogram: once a second, not every cycle.
        let every = (self.config.rate_hz as u64).max(1);
        let mut quantiles = [0.0; 3];
        loop {
            let (now, period_us, overrun) = ticker.wait(k);
            if k > 0 {
                self.stats.record(period_us, overrun);
            }
            let stop_asked = self.shared.stop.load(Ordering::Relaxed)
                || self.config.max_cycles.is_some_and(|m| k >= m);
            let mut restarted = None;
            while let Ok(r) = self.requests.try_recv() {
                let _ = match r {
                    Request::Mode(m) => {
                        self.cycle.set_mode(m);
                        Ok(())
                    }
                    Request::Params(p) => self.cycle.set_params(p),
                    Request::SpeedLimit(v) => self.cycle.set_speed_limit(v),
                    Request::Restart { path, pose } => {
                        if self.cycle.controller().speed_mps() == 0.0
                            && self.base.reset_pose(pose).is_ok()
                            && self.cycle.restart(path.clone(), pose).is_ok()
                        {
                            self.shared.restarts.fetch_add(1, Ordering::Relaxed);
                            restarted = Some(Restarted { path, pose });
                        }
                        Ok(())
                    }
                };
            }
            // The driver's stick, never waiting on the link.
            if let Some((a, _)) = self.shared.input.read() {
                last_input = (a[0] != 0.0).then(|| StickFrame {
                    stick: StickInput::new(a[1], a[2]),
                    received_ns: a[3] as u64,
                    session: a[4] as u64,
                    neutrals: a[6] as u64,
                });
                last_seq = (a[0] != 0.0 && a[5] >= 1.0).then(|| (a[5] - 1.0) as u64);
            }
            let mut decision = self.supervisor.decide(now, last_input);
            if self.base.stale() {
                // Stale odometry is a stale gap too: on through neutral.
                self.supervisor.rearm();
                decision.stick = StickInput::default();
                decision.soft_stop = true;
                if decision.safety == Safety::Ok {
                    decision.safety = Safety::Stale;
                }
            }
            if stop_asked {
                decision.stick = StickInput::default();
                decision.soft_stop = true;
            }
            self.cycle.set_soft_stop(decision.soft_stop);
            let t = k as f64 * dt;
            // A failed odometry read is a non-finite pose: the cycle's own
            // input check turns it into an emergency stop.
            let odometry = self.base.odometry().ok();
            let pose = odometry.unwrap_or(Pose2::new(f64::NAN, f64::NAN, f64::NAN));
            let echoes = match odometry {
                Some(p) => self.sensors.read(t, p),
                None => None,
            };
            let sonar = SonarRanges::of(echoes);
            if let Some(r) = &sonar {
                let mut a = [f64::NAN; SONAR_LEN];
                a[0] = r.count as f64;
                a[1..].copy_from_slice(&r.ranges_m);
                self.shared.sonar.write(&a);
            }
            let report = self.cycle.step(&CycleInput {
                pose,
                stick: decision.stick,
                dt_s: dt,
                echoes,
            });
            let step = report.step;
            if step.status.is_emergency_stop() || sonar.is_none() {
                self.supervisor.report_fault();
            }
            if self.base.apply(step.command, step.wheels, dt).is_err() {
                self.supervisor.report_fault();
            }
            let safety = if step.status.is_emergency_stop() {
                Safety::Fault
            } else {
                decision.safety
            };
            let state = LiveState {
                t_s: t,
                cycle: k,
                mode: step.mode,
                pose,
                command: step.command,
                wheels: (step.wheels.left_mps, step.wheels.right_mps),
                s_d_m: step.s_d_m,
                lateral_error_m: step.lateral_error_m,
                lambda: step.lambda,
                stick: decision.stick,
                age_ms: decision.age_ms.unwrap_or(f64::NAN),
                feedback: report.f_fb_in_chair,
                safety,
                danger: report.danger,
                rate_hz: self.config.rate_hz,
                period_us: {
                    if k % every == 0 {
                        quantiles = [
                            self.stats.quantile_us(0.5),
                            self.stats.quantile_us(0.99),
                            self.stats.max_us(),
                        ];
                    }
                    quantiles
                },
                overruns: self.stats.overruns(),
                frame_seq: last_seq,
                computed_ns: monotonic_ns(),
            };
            self.shared.state.write(&state.to_array());
            if let Some(tx) = &self.records {
                let rec = Record {
                    cycle: k,
                    t_s: t,
                    pose,
                    applied: decision.stick,
                    received: last_input.map_or(StickInput::default(), |f| f.stick),
                    soft_stop: decision.soft_stop,
                    safety,
                    report,
                    period_us,
                    sonar: sonar.unwrap_or(SonarRanges {
                        count: 0,
                        ranges_m: [f64::NAN; MAX_RECORDED_SENSORS],
                    }),
                    restart: restarted,
                };
                if let Err(TrySendError::Full(_)) = tx.try_send(rec) {
                    self.dropped_records += 1;
                }
            }
            k += 1;
            if stop_asked {
                stopping_cycles += 1;
                let at_rest = step.command.v_mps == 0.0;
                if at_rest || stopping_cycles as f64 * dt > 10.0 {
                    break;
                }
            }
        }
        LoopOutcome {
            cycles: k,
            stats: self.stats,
            dropped_records: self.dropped_records,
        }
    }
}
