//! The live system's loop (issue 10): the one [`crate::Cycle`] in real time
//! behind [`Base`] and [`Sensors`] traits, exchanging data with the network
//! side through lock-free slots.

mod base;
mod live_loop;
mod slot;
mod stats;

pub use base::{Base, NoSensors, Sensors};
pub use live_loop::{
    bare_loop, clear_stick, monotonic_ns, pin_to_cpu, try_realtime, write_stick, write_stick_frame,
    InputSlot, LiveConfig, LiveLoop, LiveState, LoopOutcome, Record, Request, Restarted, Shared,
    SonarRanges, MAX_RECORDED_SENSORS, SONAR_LEN, STATE_LEN,
};
pub use slot::Slot;
pub use stats::PeriodStats;
