//! The study runner's integration tests in one binary: one link and one
//! copy of the generic code they instantiate.

mod against_thesis;
mod fit_identification;
mod study_files;
mod study_findings;
mod thesis_fixture;
