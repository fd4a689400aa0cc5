//! Analysis: statistics and t-tests, the bootstrap, figures, `report.md`,
//! and the thesis side by side (its numbers, its findings, `thesis.md`).

pub mod against_thesis;
pub mod analyze;
pub mod bootstrap;
pub mod figures;
pub mod finding_list;
pub mod finding_stat;
pub mod findings;
pub mod report;
pub mod stats;
pub mod thesis_data;
