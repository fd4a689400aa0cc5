//! The simulator's integration tests in one binary: one link and one
//! copy of the generic code they instantiate, where a binary a file built
//! and linked the same dependencies sixteen times. (`bad_inputs` and
//! `live_loop` stay binaries of their own: each counts its allocations
//! with a global allocator of its own.)

mod backing;
mod clearance_on_demand;
#[allow(dead_code)]
mod common;
mod fuzz;
mod golden;
mod path_files;
mod preset_files;
mod properties;
mod resets;
mod scenarios;
mod singular;
mod steady_state;
mod work_limit;
mod world;
