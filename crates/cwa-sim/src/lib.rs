//! Fixed-step kinematic simulator of the Collaborative Wheelchair Assistant.
//!
//! A [`Scenario`] (TOML file, see [`scenario`]) gives the guide path, the
//! start pose, the chair, the controller preset and mode, and a scripted
//! stick. [`run`] steps the controller and integrates the unicycle exactly
//! ([`unicycle::integrate`]) at a fixed `dt_s`; the result is a [`Trace`]
//! and a [`Summary`], written by [`write_outputs`] as `trace.csv`,
//! `summary.json` and `trajectory.png`. Runs are deterministic: the same
//! scenario gives a bit-identical trace.
#![warn(missing_docs)]

mod error;
pub mod files;
pub mod input;
mod output;
pub mod plot;
mod run;
pub mod scenario;
mod summary;
mod trace;
pub mod unicycle;

pub use error::SimError;
pub use output::{write_outputs, Outputs};
pub use run::{run, RunResult};
pub use scenario::{load_path_file, save_path_file, Expectations, Scenario};
pub use summary::Summary;
pub use trace::{SensorLog, Trace, TraceRow, TRACE_HEADER};
