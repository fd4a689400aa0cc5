//! Requests to the loop from outside (the GUI, ROS 2), applied between two
//! cycles, each with the way back for its answer: a request the loop
//! refuses (parameters out of range, a restart while the chair moves)
//! reaches the caller with its reason.

use crate::error::RuntimeError;
use cwa_control::{EpcParams, Mode, Pose2};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::Arc;

/// What is asked.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Change {
    /// Switch mode.
    Mode(Mode),
    /// Replace the parameters (validated by the cycle).
    Params(EpcParams),
    /// A speed limit, m/s.
    SpeedLimit(f64),
    /// Start again from `pose` on `path` (or the same path): the base is
    /// told its pose and the controller starts afresh. Applied only with
    /// the chair at rest.
    Restart {
        /// The new guide path, if any.
        path: Option<Arc<cwa_path::GuidePath>>,
        /// The pose, world frame.
        pose: Pose2,
    },
}

/// The answer to a request.
pub type Answer = Result<(), RuntimeError>;

/// A request: the change and where its answer goes.
#[derive(Debug)]
pub struct Request {
    /// The change.
    pub change: Change,
    /// Where the answer goes (the loop never waits on it: one answer fits).
    pub answer: Option<SyncSender<Answer>>,
}

impl Request {
    /// A request whose answer nobody awaits.
    pub fn tell(change: Change) -> Self {
        Self {
            change,
            answer: None,
        }
    }

    /// A request and the receiver of its answer.
    pub fn ask(change: Change) -> (Self, Receiver<Answer>) {
        let (tx, rx) = sync_channel(1);
        (
            Self {
                change,
                answer: Some(tx),
            },
            rx,
        )
    }

    /// Sends the answer (without waiting: the channel holds it).
    pub fn answer(&self, a: Answer) {
        if let Some(tx) = &self.answer {
            let _ = tx.try_send(a);
        }
    }
}
