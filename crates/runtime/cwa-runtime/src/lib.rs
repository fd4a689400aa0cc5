//! The one control cycle of the Collaborative Wheelchair Assistant, the
//! one tick round it that every loop runs ([`Tick`]: the safety rules,
//! then the cycle), and the one loop body round the tick ([`drive`]:
//! gather from the ports, tick, take the faults, apply), on the tick's
//! ports ([`ports`]: [`Base`], [`Sensors`]).
//!
//! [`Cycle::step`] takes the chair's pose, the stick and the sonar ring's
//! readings, and returns the command (body velocity and wheel speeds), the
//! feedback force for the joystick and a report. The simulator calls it at
//! every step; the live loop, replay, the user studies and the ROS 2 node
//! call the same function, so what is simulated is what runs. The cycle
//! keeps no clock: time enters as `dt_s`.
//!
//! The supervisor hooks a live loop needs act between two cycles: a speed
//! limit that can change at run time, a soft stop that ramps at the
//! deceleration limit, parameter changes and a mode change
//! ([`Cycle::set_speed_limit`], [`Cycle::set_soft_stop`],
//! [`Cycle::set_params`], [`Cycle::set_mode`]).
// Unsafe code, only for the real-time loop's system calls and its slot:
// the monotonic clock and absolute sleeps, SCHED_FIFO, locked memory and
// CPU affinity (`live::clock`), the thread's CPU time (`live::usage`,
// getrusage) and the lock-free slot's shared cell (`live::slot`). Each
// block says why it is sound (`// SAFETY:`).
#![allow(unsafe_code)]

mod cycle;
pub mod drive;
mod error;
mod link_gap;
pub mod live;
pub mod ports;
mod report;
pub mod script;
pub mod supervisor;
pub mod tick;

pub use cycle::{Cycle, CycleInput};
pub use error::RuntimeError;
pub use link_gap::{LinkGap, MAX_RESUME_WINDOW_S};
pub use ports::{
    Base, BaseError, Change, NoSensors, ParamPatch, Sensors, SonarRanges, MAX_RECORDED_SENSORS,
};
pub use report::CycleReport;
pub use supervisor::{Decision, Inhibit, Safety, StickFrame, Supervisor};
pub use tick::{Tick, TickInput, Ticked};
