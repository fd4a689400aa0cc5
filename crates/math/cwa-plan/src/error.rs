//! Why a plan is refused: what and where.

use thiserror::Error;

/// A plan that cannot be made. Positions are in the map frame, m.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlanError {
    /// A parameter out of range (the field named).
    #[error("{field}: {message}")]
    Param {
        /// The field, e.g. `margin_m`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The chair's footprint at the start overlaps a blocked cell.
    #[error("the start ({x_m:.2}, {y_m:.2}) is occupied: the footprint there overlaps an occupied or unknown cell")]
    StartOccupied {
        /// x of the start, m.
        x_m: f64,
        /// y of the start, m.
        y_m: f64,
    },
    /// The footprint at the start is nearer a blocked cell than the margin.
    #[error("the start ({x_m:.2}, {y_m:.2}) is too close: the footprint is {clearance_m:.3} m from an occupied or unknown cell, less than the margin {margin_m:.3} m")]
    StartTooClose {
        /// x of the start, m.
        x_m: f64,
        /// y of the start, m.
        y_m: f64,
        /// The footprint's clearance there, m.
        clearance_m: f64,
        /// The margin asked, m.
        margin_m: f64,
    },
    /// The chair's footprint at the goal overlaps a blocked cell.
    #[error("the goal ({x_m:.2}, {y_m:.2}) is occupied: the footprint there overlaps an occupied or unknown cell")]
    GoalOccupied {
        /// x of the goal, m.
        x_m: f64,
        /// y of the goal, m.
        y_m: f64,
    },
    /// The footprint at the goal is nearer a blocked cell than the margin.
    #[error("the goal ({x_m:.2}, {y_m:.2}) is too close: the footprint is {clearance_m:.3} m from an occupied or unknown cell, less than the margin {margin_m:.3} m")]
    GoalTooClose {
        /// x of the goal, m.
        x_m: f64,
        /// y of the goal, m.
        y_m: f64,
        /// The footprint's clearance there, m.
        clearance_m: f64,
        /// The margin asked, m.
        margin_m: f64,
    },
    /// The search took every pose it can reach from the start without
    /// reaching the goal. (The search is resolution-complete only: its
    /// poses are deduplicated by cell and heading bin and its arcs have one
    /// radius, so a way it misses may still exist; another curvature bound
    /// or margin may find it.)
    #[error("no way found: with the margin {margin_m:.3} m (and the search's slack) and curvature at most {kappa_max_per_m:.2} /m, none of the {expansions} poses the search reaches from the start (by cell and heading bin) reaches the goal (0: no passage as wide as the chair and twice the margin joins them)")]
    NoWayThrough {
        /// Poses expanded.
        expansions: usize,
        /// The margin, m.
        margin_m: f64,
        /// The curvature bound, 1/m.
        kappa_max_per_m: f64,
    },
    /// The map is too large to plan on (the planner's distance field and
    /// heuristic take 16 bytes a cell).
    #[error("the map's {cells} cells are more than the {max} planned on: crop the map round the start and goal")]
    MapTooLarge {
        /// The map's cells.
        cells: usize,
        /// The most planned on.
        max: usize,
    },
    /// The start or goal lies outside the map.
    #[error("the {which} ({x_m:.2}, {y_m:.2}) is outside the map")]
    OutsideMap {
        /// `start` or `goal`.
        which: &'static str,
        /// x, m.
        x_m: f64,
        /// y, m.
        y_m: f64,
    },
    /// The goal is so near the start that there is nothing to plan.
    #[error("the goal is {distance_m:.3} m from the start, nearer than {min_m:.2} m: there is no path to plan")]
    GoalAtStart {
        /// Start to goal, m.
        distance_m: f64,
        /// The least distance planned, m.
        min_m: f64,
    },
    /// The search's budget ran out before the goal was reached.
    #[error(
        "budget exhausted: {expansions} poses expanded (max_expansions) without reaching the goal"
    )]
    BudgetExhausted {
        /// Poses expanded.
        expansions: usize,
    },
    /// The fitted path turns more sharply than `κ_max` somewhere, after
    /// every refit.
    #[error("the curvature bound {kappa_max_per_m:.2} /m cannot be met near ({x_m:.2}, {y_m:.2}): the fitted path turns at {kappa_per_m:.2} /m there after {fits} fits")]
    CurvatureUnmet {
        /// Where, x, m.
        x_m: f64,
        /// Where, y, m.
        y_m: f64,
        /// The fitted path's |κ| there, 1/m.
        kappa_per_m: f64,
        /// The bound, 1/m.
        kappa_max_per_m: f64,
        /// Fits tried.
        fits: usize,
    },
    /// The fitted path's footprint comes nearer a blocked cell than the
    /// margin somewhere, after every refit.
    #[error("the margin {margin_m:.3} m cannot be kept near ({x_m:.2}, {y_m:.2}): the fitted path's footprint is {clearance_m:.3} m from a blocked cell there after {fits} fits")]
    ClearanceUnmet {
        /// Where, x, m.
        x_m: f64,
        /// Where, y, m.
        y_m: f64,
        /// The clearance there, m.
        clearance_m: f64,
        /// The margin, m.
        margin_m: f64,
        /// Fits tried.
        fits: usize,
    },
}

pub(crate) fn param(field: &str, message: impl Into<String>) -> PlanError {
    PlanError::Param {
        field: field.into(),
        message: message.into(),
    }
}
