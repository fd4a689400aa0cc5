//! No code. This crate only asks for features of crates that both the
//! default build and the build with every feature compile, so that the two
//! resolve them alike and share their artifacts (the pattern of
//! `cargo hakari`'s workspace-hack crates). Its `Cargo.toml` says which and
//! why.
