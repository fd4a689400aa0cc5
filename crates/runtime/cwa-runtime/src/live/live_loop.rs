//! The real-time loop: the one [`Tick`] at a fixed rate on its own thread,
//! with absolute deadlines on the monotonic clock.
//!
//! Each period: apply at most one change asked from outside (and answer
//! it), run the one body round the tick ([`crate::drive::cycle`]: read
//! odometry and sonar, the driver's latest frame from the input slot
//! (never waiting), tick, take the faults, send the command to the base),
//! publish the state and the sonar into their slots, and hand a record to
//! the recorder's wait-free queue (never waking it).
//! Nothing is allocated per cycle. The loop adds only the clock, the
//! threads and the slots to what every other loop runs.

use super::clock::{monotonic_ns, Ticker};
use super::queue::RecordSender;
use super::record::Record;
use super::request::Request;
use super::slot::Slot;
use super::state::LiveState;
use super::stats::PeriodStats;
use super::usage::ThreadUsage;
use crate::cycle::Cycle;
use crate::drive::{self, Clock, Driven};
use crate::error::RuntimeError;
use crate::ports::{Base, Change, Sensors, SonarRanges};
use crate::supervisor::{Safety, StickFrame};
use crate::tick::{Tick, Ticked};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::Arc;

/// The input slot: the driver's latest frame (`None`: nobody drives). It
/// has one writer at a time: the seat (`Driver`, beside it in `live::seat`)
/// writes under its lock.
pub type InputSlot = Slot<Option<StickFrame>>;

/// The loop's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveConfig {
    /// Cycles per second, in [1, 1000].
    pub rate_hz: f64,
    /// Input older than this stops the chair, ms.
    pub stale_ms: f64,
    /// A stale gap of the driver's frames no longer than this only slows
    /// the chair, which drives on when they return; a longer one wants the
    /// stick at neutral again, s, in [0, 2] (0: every stale gap does).
    pub resume_window_s: f64,
    /// Stop after this many cycles (`None`: until asked to stop).
    pub max_cycles: Option<u64>,
}

impl LiveConfig {
    /// Checks the rate and the staleness limit, naming the flag.
    pub fn validate(&self) -> Result<(), RuntimeError> {
        if !(self.rate_hz.is_finite() && (1.0..=1000.0).contains(&self.rate_hz)) {
            return Err(RuntimeError::Loop {
                flag: "--rate-hz",
                message: format!("must be in [1, 1000], got {}", self.rate_hz),
            });
        }
        if !(self.stale_ms.is_finite() && self.stale_ms > 0.0 && self.stale_ms <= 10_000.0) {
            return Err(RuntimeError::Loop {
                flag: "--stale-ms",
                message: format!("must be in (0, 10000], got {}", self.stale_ms),
            });
        }
        let w = self.resume_window_s;
        if !(w.is_finite() && (0.0..=crate::MAX_RESUME_WINDOW_S).contains(&w)) {
            return Err(RuntimeError::Loop {
                flag: "--resume-window-s",
                message: format!("must be in [0, {}] s, got {w}", crate::MAX_RESUME_WINDOW_S),
            });
        }
        Ok(())
    }
}

/// Everything the loop shares with the outside.
#[derive(Debug, Default)]
pub struct Shared {
    /// The driver's latest frame (written by the link's seat).
    pub input: InputSlot,
    /// The loop's state (read by the link and the web side; `None` until
    /// the first cycle).
    pub state: Slot<Option<LiveState>>,
    /// Set to stop the loop (SIGINT, SIGTERM, `--duration-s`).
    pub stop: AtomicBool,
    /// Set to send the joystick no force (the GUI's force-feedback
    /// switch); the force is still computed, shown and recorded.
    pub feedback_off: AtomicBool,
    /// The sonar ranges of the latest cycle (for the GUI's rays).
    pub sonar: Slot<SonarRanges>,
    /// Restarts applied.
    pub restarts: AtomicU64,
    /// Why the session's recording stopped before the session, once it
    /// has (set by the recorder, shown in `/state` and on the page; the
    /// loop itself never reads it).
    pub recording_stopped: std::sync::OnceLock<String>,
}

impl Shared {
    /// The latest state, if the loop has published one.
    pub fn latest(&self) -> Option<LiveState> {
        self.state.read().and_then(|(s, _)| s)
    }
}

/// The loop: owns the tick, the base and the sonar.
pub struct LiveLoop<B: Base, S: Sensors> {
    tick: Tick,
    base: B,
    sensors: S,
    config: LiveConfig,
    shared: Arc<Shared>,
    requests: Receiver<Request>,
    records: Option<RecordSender>,
    stats: PeriodStats,
    dropped_records: u64,
    frame: Option<StickFrame>,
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
    /// What the loop's thread asked of the kernel from its first wake-up
    /// to its last: one voluntary switch a period (the sleep) and no page
    /// fault in a healthy run ([`ThreadUsage`]).
    pub usage: ThreadUsage,
}

/// One cycle's inputs and timing, as the loop gathered them.
struct Gathered {
    now_ns: u64,
    period_us: f64,
    stop_asked: bool,
    change: Option<Change>,
}

impl<B: Base, S: Sensors> LiveLoop<B, S> {
    /// A loop of `cycle` at `config`'s rate (its tick's step is the period
    /// `1/rate`, input older than `stale_ms` stale, gaps within
    /// `resume_window_s` driven on), with a validated config (rate in
    /// [1, 1000] Hz, stale time in (0, 10] s, window in [0, 2] s).
    pub fn new(
        cycle: Cycle,
        base: B,
        sensors: S,
        config: LiveConfig,
        shared: Arc<Shared>,
        requests: Receiver<Request>,
        records: Option<RecordSender>,
    ) -> Result<Self, RuntimeError> {
        config.validate()?;
        Ok(Self {
            tick: Tick::new(cycle, config.stale_ms, 1.0 / config.rate_hz)
                .with_resume_window_s(config.resume_window_s),
            base,
            sensors,
            config,
            shared,
            requests,
            records,
            stats: PeriodStats::default(),
            dropped_records: 0,
            frame: None,
        })
    }

    /// Applies at most one waiting change (the others wait for the next
    /// cycles) and answers it; the change applied, if any.
    fn take_change(&mut self) -> Option<Change> {
        let r = self.requests.try_recv().ok()?;
        let answer = self.tick.apply(&r.change, &mut self.base);
        let applied = answer.is_ok();
        if applied && matches!(r.change, Change::Restart { .. }) {
            self.shared.restarts.fetch_add(1, Ordering::Relaxed);
        }
        r.answer(answer);
        applied.then(|| r.change.as_applied(self.tick.cycle().controller().params()))
    }

    /// The driver's latest frame, never waiting: a slot held by the link
    /// this very moment keeps the frame read before.
    fn read_frame(&mut self) -> Option<StickFrame> {
        if let Some((f, _)) = self.shared.input.try_read() {
            self.frame = f;
        }
        self.frame
    }

    /// One cycle after the wait: the body (gather, tick, the faults,
    /// apply), then publish and record.
    fn cycle(&mut self, g: Gathered, quantiles: [f64; 3]) -> Ticked {
        let frame = self.read_frame();
        let d = drive::cycle(
            &mut self.tick,
            &mut self.base,
            &mut self.sensors,
            &mut |_: Option<cwa_control::Pose2>| frame,
            Clock {
                now_ns: g.now_ns,
                stop_asked: g.stop_asked,
            },
        );
        self.publish(&d.ticked, quantiles);
        self.record(&d, &g);
        d.ticked
    }

    fn publish(&mut self, out: &Ticked, quantiles: [f64; 3]) {
        let step = &out.report.step;
        let state = LiveState {
            t_s: out.t_s,
            cycle: out.cycle,
            mode: step.mode,
            pose: out.pose,
            command: step.command,
            wheels: (step.wheels.left_mps, step.wheels.right_mps),
            s_d_m: step.s_d_m,
            desired_in_world: [
                step.desired_position_in_world.x,
                step.desired_position_in_world.y,
            ],
            lateral_error_m: step.lateral_error_m,
            lambda: step.lambda,
            stick: out.decision.stick,
            age_ms: out.decision.age_ms,
            link_gap: out.decision.link_gap,
            inhibit: out
                .decision
                .inhibit
                .filter(|_| out.safety == Safety::Inhibited),
            feedback: out.report.f_fb_in_chair,
            safety: out.safety,
            danger: out.report.danger,
            params: *self.tick.cycle().controller().params(),
            rate_hz: self.config.rate_hz,
            period_us: quantiles,
            overruns: self.stats.overruns(),
            frame_seq: self.frame.and_then(|f| f.seq),
            computed_ns: monotonic_ns(),
        };
        if let Some(s) = &out.sonar {
            self.shared.sonar.try_write(*s);
        }
        self.shared.state.try_write(Some(state));
    }

    fn record(&mut self, d: &Driven, g: &Gathered) {
        let Some(tx) = &mut self.records else {
            return;
        };
        let out = &d.ticked;
        let rec = Record {
            cycle: out.cycle,
            t_s: out.t_s,
            now_ns: g.now_ns,
            frame: d.frame,
            pose: out.pose,
            pose_read: d.pose_read,
            base_stale: d.base_stale,
            stop_asked: g.stop_asked,
            sonar_failed: d.sonar_failed,
            base_failed: d.base_failed,
            contact: d.contact,
            applied: out.decision.stick,
            soft_stop: out.decision.soft_stop,
            safety: out.safety,
            report: out.report,
            period_us: g.period_us,
            sonar: out.sonar.unwrap_or_default(),
            change: g.change.clone(),
        };
        if !tx.try_send(rec) && !tx.is_abandoned() {
            self.dropped_records += 1;
        }
    }

    /// Runs until stopped: `max_cycles` reached or `shared.stop` set. The
    /// chair is brought to rest before it returns: the loop keeps cycling
    /// with a soft stop until the speed is 0 (at most 10 s).
    pub fn run(mut self) -> LoopOutcome {
        let dt = 1.0 / self.config.rate_hz;
        let mut ticker = Ticker::new(self.config.rate_hz);
        let mut k: u64 = 0;
        let mut stopping_cycles = 0u64;
        // The quantiles scan the histogram: once a second, not every cycle.
        let every = (self.config.rate_hz as u64).max(1);
        let mut quantiles = [0.0; 3];
        let mut usage_from = ThreadUsage::default();
        loop {
            let (now_ns, period_us, overrun) = ticker.wait(k);
            if k > 0 {
                self.stats.record(period_us, overrun);
            } else {
                usage_from = ThreadUsage::now();
            }
            if k % every == 0 {
                quantiles = [
                    self.stats.quantile_us(0.5),
                    self.stats.quantile_us(0.99),
                    self.stats.max_us(),
                ];
            }
            let stop_asked = self.shared.stop.load(Ordering::Relaxed)
                || self.config.max_cycles.is_some_and(|m| k >= m);
            let change = self.take_change();
            let out = self.cycle(
                Gathered {
                    now_ns,
                    period_us,
                    stop_asked,
                    change,
                },
                quantiles,
            );
            k += 1;
            if stop_asked {
                stopping_cycles += 1;
                let at_rest = out.report.step.command.v_mps == 0.0;
                if at_rest || stopping_cycles as f64 * dt > 10.0 {
                    break;
                }
            }
        }
        LoopOutcome {
            cycles: k,
            stats: self.stats,
            dropped_records: self.dropped_records,
            usage: ThreadUsage::now().since(&usage_from),
        }
    }
}
