//! Fixed-step kinematic simulator of the Collaborative Wheelchair Assistant.
//!
//! A [`cwa_scenario::Scenario`] (its TOML file, see [`cwa_scenario`]) gives the guide path, the
//! start pose, the chair, the controller preset and mode, and a scripted
//! stick. [`run_streaming`] steps the runtime's one control cycle
//! ([`cwa_runtime::Cycle`]) round a simulated chair and ring and integrates
//! the unicycle exactly ([`unicycle::integrate`]) at a fixed `dt_s`,
//! handing each [`TraceRow`] to a sink; [`simulate_into`] streams them to
//! `trace.csv` with `summary.json` and `trajectory.png`, in bounded memory;
//! [`run`] keeps a short run in memory; [`run_driven`] puts a closed-loop
//! [`Driver`] on the stick instead of the script (the virtual drivers of
//! `cwa-experiment`). Runs are deterministic: the same scenario gives a
//! bit-identical trace.

pub mod driver;
mod error;
mod expectations;
/// Scripted stick input: the runtime's keyframes (one type for every script).
pub mod input {
    pub use cwa_runtime::script::{value_at, Interpolation, Keyframe, StickScript};
}
pub mod live;
mod output;
pub mod plant;
pub mod plot;
pub mod recording;
mod run;
mod summary;
mod trace;
pub mod trace_reader;
mod trail;
pub mod unicycle;

pub use driver::{Driver, Observation};
pub use error::SimError;
pub use output::{simulate_into, Outputs};
pub use run::{
    run, run_driven, run_driven_on, run_streaming, GroundTruth, NullSink, RunResult, StreamOutcome,
    TraceSink, MAX_IN_MEMORY_STEPS,
};
pub use summary::{Summary, SummaryBuilder};
pub use trace::{SensorLog, Trace, TraceRow, TRACE_HEADER};
pub use trail::Trail;
