//! The live system's loop: the one body round the [`crate::Tick`]
//! ([`crate::drive`]) in real time, on its ports ([`crate::Base`],
//! [`crate::Sensors`]), exchanging data with the network side through
//! lock-free slots of typed values and a wait-free record queue. Only
//! what needs the clock is here: the deadlines, SCHED_FIFO, locked
//! memory, the slots, the queue and the requests with their answers.

mod clock;
mod live_loop;
mod queue;
mod record;
mod request;
mod seat;
mod slot;
mod state;
mod stats;
mod usage;

pub use clock::{bare_loop, lock_memory, monotonic_ns, pin_to_cpu, try_realtime};
pub use live_loop::{InputSlot, LiveConfig, LiveLoop, LoopOutcome, Shared};
pub use queue::{queue, QueueReceiver, QueueSender, RecordReceiver, RecordSender, RECORDER_POLL};
pub use record::Record;
pub use request::{Answer, Request};
pub use seat::Driver;
pub use slot::Slot;
pub use state::LiveState;
pub use stats::PeriodStats;
pub use usage::ThreadUsage;

use crate::supervisor::StickFrame;
use cwa_control::StickInput;

/// Writes the driver's stick into the input slot, arrived at
/// `received_ns` under `session` (a single writer's side: tests,
/// benchmarks; the link writes through its seat).
pub fn write_stick(slot: &InputSlot, stick: StickInput, received_ns: u64, session: u64) {
    slot.write(Some(StickFrame {
        stick,
        received_ns,
        session,
        neutrals: 0,
        seq: None,
    }));
}
