//! Requests to the loop from outside (the GUI, ROS 2), applied between two
//! cycles, each with the way back for its answer: a request the loop
//! refuses (parameters out of range, a restart while the chair moves)
//! reaches the caller with its reason.

use crate::error::RuntimeError;
use crate::ports::Change;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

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
