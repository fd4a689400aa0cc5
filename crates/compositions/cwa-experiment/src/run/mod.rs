//! Running a study: the protocol file, one trial on the shared control
//! cycle with its metrics and end rule, all trials in parallel with
//! byte-identical files, a run's parts and their joining, and sweeps.

pub mod checkpoint;
pub mod merge;
pub mod metrics;
pub mod protocol;
pub mod runner;
pub mod seeds;
pub mod shard;
pub mod sweep;
pub mod trial;
