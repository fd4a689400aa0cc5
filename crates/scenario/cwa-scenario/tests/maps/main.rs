//! Maps read from their files and built into a scenario's world, on the
//! example maps (`examples/maps`), in one test binary.

mod map_file;
mod map_world;
