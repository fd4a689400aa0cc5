//! The CWA's user studies (sections 3.8, 5.5 and 6.2 of the thesis). So
//! far: the statistics the thesis reports, with MATLAB's semantics
//! ([`stats`]). Protocols, virtual drivers and metrics build on it
//! (issue 12, in progress).
#![warn(missing_docs)]

pub mod stats;
