//! The CWA's user studies as runnable protocols (sections 3.8, 5.5 and
//! 6.2 of the thesis).
//!
//! - [`protocol`](crate::run::protocol): a study's protocol file (scenario, conditions, trials,
//!   order, end rule, target, measured obstacle);
//! - [`population`](crate::driver::population), [`percept`](crate::driver::percept), [`policy`](crate::driver::policy) and [`virtual_driver`](crate::driver::virtual_driver):
//!   seeded virtual subjects that pilot a protocol in silico (the
//!   condition makes the percept, one policy acts on it): a model for
//!   piloting, not a claim about people;
//! - [`metrics`](crate::run::metrics): the trial metrics, defined precisely, computed from a
//!   trace row by row;
//! - [`trial`](crate::run::trial) and [`run`](crate::run::runner): one trial on the shared control cycle, and all
//!   of them in parallel with byte-identical files whatever the threads;
//! - [`trials_table`](crate::files::trials_table), [`scene_file`](crate::files::scene_file) and [`run_files`](crate::files::run_files): `trials.csv`,
//!   `scene.json` and the names of a run's files;
//! - [`stats`](crate::analysis::stats): `stats.csv`, `ttests.csv` (MATLAB's `ttest2`,
//!   `cwa_study::stats`); [`figures`](crate::analysis::figures) and [`report`](crate::analysis::report): the figures and
//!   `report.md`; [`analyze`](crate::analysis::analyze): all of them from a run's folder;
//! - [`traces_file`](crate::files::traces_file): `traces.parquet`, every trial's trace, one row group
//!   per trial;
//! - [`shard`](crate::run::shard) and [`merge`](crate::run::merge): a run's parts (`--shard K/N`) and their
//!   joining into one run's files, byte for byte;
//! - [`sweep`](crate::run::sweep): a parameter study (β) over the virtual drivers;
//! - [`fit`](crate::driver::fit) and [`recordings`](crate::driver::recordings): drivers identified from recorded trials
//!   (least squares on the stick), for `run --population`;
//! - [`thesis_data`](crate::analysis::thesis_data), [`findings`](crate::analysis::findings) (listed in [`finding_list`](crate::analysis::finding_list)),
//!   [`finding_stat`](crate::analysis::finding_stat), [`bootstrap`](crate::analysis::bootstrap) and
//!   [`against_thesis`](crate::analysis::against_thesis): the thesis's numbers (Tables 5.1–5.4, section
//!   3.8), its findings, and a run measured against them (`thesis.md`).

pub mod analysis;
pub mod driver;
mod error;
pub mod files;
pub mod run;

pub use error::ExperimentError;
pub use run::protocol::Protocol;
