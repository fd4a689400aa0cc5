//! The statistics the thesis reports on its user studies (sections 3.8
//! and 5.5), with MATLAB's semantics: sample summaries and the two-sample
//! t-test `ttest2` ([`stats`]), and the two-sample F-test for variances
//! `vartest2` ([`vartest`]). The protocols, virtual drivers and metrics
//! are in `cwa-experiment`, which builds on them.
// The maths floor: no unsafe code, and no I/O, clock or thread
// (`clippy.toml`'s disallowed methods; ARCHITECTURE.md).
#![forbid(unsafe_code)]

pub mod stats;
pub mod vartest;
