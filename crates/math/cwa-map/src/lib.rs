//! Occupancy maps for the CWA: ROS's `map_server` format read into a grid
//! of cells in the map frame.
//!
//! * [`MapMeta`]: the YAML file (`image`, `resolution`, `origin`,
//!   `negate`, `occupied_thresh`, `free_thresh`, `mode`), checked by field;
//! * [`grid_from_image`]: a PGM or PNG image's pixels as occupancy values,
//!   as Nav2's map server reads them (the image's top row is the grid's
//!   last: y up);
//! * [`OccupancyGrid`]: the values row-major from the origin, as
//!   `nav_msgs/OccupancyGrid` holds them, with the cell ↔ map-frame
//!   conversions and the occupied cells merged into rectangles
//!   ([`OccupancyGrid::occupied_rectangles`]) for the world's obstacles;
//! * [`Map::from_yaml_and_image`]: the map built from its files' contents.
//!
//! No I/O and no clock (the maths floor): the files are read above it
//! (`cwa_scenario::map_file`, bounded in size).
//!
//! Frame: `map` (REP 105), x and y in metres, yaw counter-clockwise.
// The maths floor: no unsafe code, and no I/O, clock or thread
// (`clippy.toml`'s disallowed methods; ARCHITECTURE.md).
#![forbid(unsafe_code)]

mod error;
mod grid;
mod image_cells;
mod map;
mod meta;

pub use error::MapError;
pub use grid::{Cell, CellRect, MapOrigin, OccupancyGrid, MAX_CELLS, OCCUPIED_AT_LEAST};
pub use image_cells::{grid_from_image, MAX_SIDE_PX};
pub use map::Map;
pub use meta::{MapMeta, MapMode};
