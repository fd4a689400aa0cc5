//! Guide paths planned on an occupancy map, for the Elastic Path
//! Controller to follow (the path the thesis's designer draws by hand,
//! section 3.4, made from a map instead).
//!
//! * [`DistanceField`]: the exact Euclidean distance from every vertex of
//!   the grid to the blocked cells (occupied, unknown and everything
//!   outside the map), by Felzenszwalb and Huttenlocher's transform;
//! * [`plan`]: a hybrid A* over (x, y, heading) with forward arcs of
//!   curvature at most `κ_max` and straights, the chair's oriented
//!   rectangle checked against the distance field, a heuristic that is the
//!   larger of a grid distance and the Dubins length, and a Dubins curve to
//!   the goal pose once it is near; then a cubic B-spline fitted to the
//!   search's path ([`cwa_path::fit`]) and checked against the map's
//!   cells, not the search's field, every centimetre of arc: curvature
//!   `|κ_d| ≤ κ_max` and the footprint's exact distance to every blocked
//!   cell's square `≥ margin` ([`check_path`]);
//! * [`PlanParams`] and the typed refusal [`PlanError`].
//!
//! Frames: poses and paths are in the map frame (REP 105, metres, yaw
//! counter-clockwise); the search runs in the grid's own frame (the map's
//! rotated by the origin's yaw), where cells are axis-aligned squares.
//! No I/O and no clock: the budget is a count of expansions.
// The maths floor: no unsafe code, and no I/O, clock or thread
// (`clippy.toml`'s disallowed methods; ARCHITECTURE.md).
#![forbid(unsafe_code)]

mod check;
mod distance_field;
mod dubins;
mod error;
mod footprint_geometry;
mod grid_heuristic;
mod params;
mod plan;
mod pose;
mod probe;
mod search;

pub use check::{check_path, PathCheck, CHECK_STEP_M, CLEARANCE_WINDOW_M};
pub use distance_field::DistanceField;
pub use dubins::dubins_length_m;
pub use error::PlanError;
pub use footprint_geometry::{rect_square_distance_m, Rect};
pub use params::PlanParams;
pub use plan::{plan, Planned, FIT_SPACINGS_M, MAX_PLAN_CELLS, MIN_PLAN_M};
pub use pose::PlanPose;
