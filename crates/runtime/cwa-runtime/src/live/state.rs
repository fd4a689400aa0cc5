//! What the loop publishes each cycle for the network side: the state (and
//! the sonar's ranges, [`crate::SonarRanges`]). `Copy` values in lock-free
//! slots (no arrays of numbers with positions to remember).

use crate::supervisor::{Inhibit, LinkGap, Safety};
use cwa_control::{Command, EpcParams, Mode, Pose2, StickInput};

/// The loop's state after a cycle, for `/state`, the link's replies and
/// the GUI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveState {
    /// Nominal time `cycle · dt`, s.
    pub t_s: f64,
    /// Cycle number from 0.
    pub cycle: u64,
    /// Mode.
    pub mode: Mode,
    /// Pose the cycle used, world frame (NaN when odometry failed).
    pub pose: Pose2,
    /// Command.
    pub command: Command,
    /// Wheel rim speeds, m/s: (left, right).
    pub wheels: (f64, f64),
    /// The desired point's arc length, m.
    pub s_d_m: f64,
    /// The desired point, world frame, m.
    pub desired_in_world: [f64; 2],
    /// Lateral error, m.
    pub lateral_error_m: f64,
    /// Elastic coefficient.
    pub lambda: f64,
    /// The stick applied.
    pub stick: StickInput,
    /// Age of the driver's last frame, ms (`None`: nobody drives).
    pub age_ms: Option<f64>,
    /// The last stale gap of the driver's frames in this session (`None`:
    /// none yet, or nobody drives).
    pub link_gap: Option<LinkGap>,
    /// What armed the switch-on inhibit, while it holds the chair
    /// (`None` unless the safety state is [`Safety::Inhibited`]).
    pub inhibit: Option<Inhibit>,
    /// Feedback force, chair frame.
    pub feedback: [f64; 2],
    /// Safety state.
    pub safety: Safety,
    /// Danger state.
    pub danger: bool,
    /// The controller's parameters in effect.
    pub params: EpcParams,
    /// Loop rate, Hz.
    pub rate_hz: f64,
    /// Period p50, p99, max, µs.
    pub period_us: [f64; 3],
    /// Missed deadlines.
    pub overruns: u64,
    /// The link frame the cycle read (its `seq`), if it had one.
    pub frame_seq: Option<u64>,
    /// When the cycle's command was ready, ns on the monotonic clock.
    pub computed_ns: u64,
}
