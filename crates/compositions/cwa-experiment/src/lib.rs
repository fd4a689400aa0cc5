//! The CWA's user studies as runnable protocols (sections 3.8, 5.5 and
//! 6.2 of the thesis).
//!
//! - [`protocol`]: a study's protocol file (scenario, conditions, trials,
//!   order, end rule, target, measured obstacle);
//! - [`population`], [`percept`], [`policy`] and [`virtual_driver`]:
//!   seeded virtual subjects that pilot a protocol in silico (the
//!   condition makes the percept, one policy acts on it): a model for
//!   piloting, not a claim about people;
//! - [`metrics`]: the trial metrics, defined precisely, computed from a
//!   trace row by row;
//! - [`trial`] and [`run`]: one trial on the shared control cycle, and all
//!   of them in parallel with byte-identical files whatever the threads;
//! - [`trials_table`], [`scene_file`] and [`run_files`]: `trials.csv`,
//!   `scene.json` and the names of a run's files;
//! - [`stats`]: `stats.csv`, `ttests.csv` (MATLAB's `ttest2`,
//!   `cwa_study::stats`); [`figures`] and [`report`]: the figures and
//!   `report.md`; [`analyze`]: all of them from a run's folder;
//! - [`traces_file`]: `traces.parquet`, every trial's trace, one row group
//!   per trial;
//! - [`shard`] and [`merge`]: a run's parts (`--shard K/N`) and their
//!   joining into one run's files, byte for byte;
//! - [`sweep`]: a parameter study (β) over the virtual drivers;
//! - [`fit`] and [`recordings`]: drivers identified from recorded trials
//!   (least squares on the stick), for `run --population`;
//! - [`thesis_data`], [`findings`] (listed in [`finding_list`]),
//!   [`finding_stat`], [`bootstrap`] and
//!   [`against_thesis`]: the thesis's numbers (Tables 5.1–5.4, section
//!   3.8), its findings, and a run measured against them (`thesis.md`).

pub mod against_thesis;
pub mod analyze;
pub mod bootstrap;
mod error;
pub mod figures;
pub mod filing;
pub mod finding_list;
pub mod finding_stat;
pub mod findings;
pub mod fit;
pub mod merge;
pub mod metrics;
pub mod percept;
pub mod policy;
pub mod population;
pub mod protocol;
pub mod recordings;
pub mod report;
pub mod run;
pub mod run_files;
pub mod scene_file;
pub mod seeds;
pub mod shard;
pub mod stats;
pub mod sweep;
pub mod thesis_data;
pub mod traces_file;
pub mod trial;
pub mod trial_traces;
pub mod trials_table;
pub mod virtual_driver;

pub use error::ExperimentError;
pub use protocol::Protocol;
