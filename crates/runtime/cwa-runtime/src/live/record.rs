//! One cycle as recorded: every input the tick took and what came of it,
//! so that a replay runs the same tick on the same inputs.

use crate::ports::{Change, SonarRanges};
use crate::supervisor::{Safety, StickFrame};
use crate::CycleReport;
use cwa_control::{Pose2, StickInput};

/// One recorded cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Cycle number from 0.
    pub cycle: u64,
    /// Nominal time `cycle · dt`, s.
    pub t_s: f64,
    /// The tick's clock reading, ns (what the driver's frame was aged by).
    pub now_ns: u64,
    /// The driver's latest frame as the tick saw it (`None`: nobody drove).
    pub frame: Option<StickFrame>,
    /// The pose the cycle used (NaN when odometry failed).
    pub pose: Pose2,
    /// Whether odometry could be read (a failure is a fault).
    pub pose_read: bool,
    /// The base's own inputs were stale.
    pub base_stale: bool,
    /// The session was ending (the chair brought to rest).
    pub stop_asked: bool,
    /// The sonar's readings could not be recorded (more than a record
    /// holds, or a range that is not a finite number): the cycle ran
    /// without them (a fault from the next cycle).
    pub sonar_failed: bool,
    /// The base refused this cycle's command (a fault from the next cycle).
    pub base_failed: bool,
    /// The chair stood against an obstacle when the cycle began (its last
    /// step was stopped by contact).
    pub contact: bool,
    /// The stick the supervisor let through.
    pub applied: StickInput,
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
    /// A change applied just before this cycle (one a cycle at most).
    pub change: Option<Change>,
}

impl Record {
    /// The driver's stick as received (before the supervisor).
    pub fn received(&self) -> StickInput {
        self.frame.map_or(StickInput::default(), |f| f.stick)
    }
}
