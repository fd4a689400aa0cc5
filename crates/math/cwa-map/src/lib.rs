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
//! * [`load_map`]: the files read (the crate's only I/O, bounded in size).
//!
//! Frame: `map` (REP 105), x and y in metres, yaw counter-clockwise.
#![warn(missing_docs)]

mod error;
mod grid;
mod image_cells;
mod load;
mod meta;

pub use error::MapError;
pub use grid::{Cell, CellRect, MapOrigin, OccupancyGrid, MAX_CELLS, OCCUPIED_AT_LEAST};
pub use image_cells::{grid_from_image, MAX_SIDE_PX};
pub use load::{load_map, LoadedMap};
pub use meta::{MapMeta, MapMode};
