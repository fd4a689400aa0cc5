//! Who holds the stick in a simulated run: a script, or a closed-loop
//! driver that reacts to what it perceives (the virtual drivers of the
//! user studies, `cwa-experiment`).

use crate::input::StickScript;
use cwa_control::{Pose2, StickInput};
use cwa_runtime::CycleReport;

/// What a driver may perceive before the cycle at `t_s`: the chair's true
/// pose and the previous cycle's report (its command and the feedback
/// force, `None` before the first cycle). A driver model decides what of
/// this it really perceives (with what error); the simulator hands it the
/// ground truth.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Time of the coming cycle, s.
    pub t_s: f64,
    /// The chair's pose, world frame.
    pub pose: Pose2,
    /// The previous cycle's report.
    pub last: Option<&'a CycleReport>,
}

/// The hand on the stick: one stick value per cycle, in the controller's
/// units (see [`cwa_world::feedback::stick_from_device`]).
pub trait Driver {
    /// The stick for the cycle at `obs.t_s`.
    fn stick(&mut self, obs: &Observation<'_>) -> StickInput;
}

impl Driver for StickScript {
    /// The script's value at `t_s`; the script does not look.
    fn stick(&mut self, obs: &Observation<'_>) -> StickInput {
        self.at(obs.t_s)
    }
}
