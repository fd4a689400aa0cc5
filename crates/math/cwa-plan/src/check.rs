//! The check after the fit: the guide path against the map's cells (not
//! the search's field), every centimetre of arc.

use crate::distance_field::{blocked, DistanceField};
use crate::footprint_geometry::{rect_square_distance_m, Rect};
use crate::pose::PlanPose;
use cwa_map::OccupancyGrid;
use cwa_path::GuidePath;
use cwa_world::Footprint;

/// Arc length between two checked samples, m.
pub const CHECK_STEP_M: f64 = 0.01;

/// How far beyond the footprint the clearance is measured, m: a
/// clearance reported as this much is "at least this much".
pub const CLEARANCE_WINDOW_M: f64 = 0.2;

/// What the check found along a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathCheck {
    /// The path's length, m.
    pub length_m: f64,
    /// The footprint's least distance to a blocked cell's square over
    /// the samples, m (at most [`CLEARANCE_WINDOW_M`]).
    pub min_clearance_m: f64,
    /// Where (map frame, m) and at which arc length (m) it is least.
    pub min_clearance_at: [f64; 3],
    /// The largest `|κ_d|` over the samples, 1/m.
    pub max_kappa_per_m: f64,
    /// Where (map frame, m) and at which arc length (m) it is largest.
    pub max_kappa_at: [f64; 3],
    /// Samples checked (one every [`CHECK_STEP_M`] or less, both ends).
    pub samples: usize,
}

impl PathCheck {
    /// Whether the path keeps `margin_m` and `kappa_max_per_m` everywhere.
    pub fn holds(&self, margin_m: f64, kappa_max_per_m: f64) -> bool {
        self.min_clearance_m >= margin_m && self.max_kappa_per_m <= kappa_max_per_m
    }
}

/// The footprint's exact distance at `pose` (grid frame) to every blocked
/// cell's square within [`CLEARANCE_WINDOW_M`] of it (the outside counts as
/// blocked), capped at the window, m. The field only skips the scan where
/// its value shows nothing blocked is within the window.
pub(crate) fn footprint_clearance_m(
    grid: &OccupancyGrid,
    field: &DistanceField,
    footprint: &Footprint,
    pose: &PlanPose,
) -> f64 {
    let rect = Rect::of_footprint(footprint, pose);
    let reach = rect.half_length_m.hypot(rect.half_width_m);
    // Bilinear may overstate by r²/(4d): 1 cm more is far above it here.
    if field.at(rect.centre) >= reach + CLEARANCE_WINDOW_M + 0.01 {
        return CLEARANCE_WINDOW_M;
    }
    let r = grid.resolution_m();
    let [ex, ey] = rect.half_extents();
    let w = CLEARANCE_WINDOW_M;
    let lo_i = ((rect.centre[0] - ex - w) / r).floor() as isize;
    let hi_i = ((rect.centre[0] + ex + w) / r).floor() as isize;
    let lo_j = ((rect.centre[1] - ey - w) / r).floor() as isize;
    let hi_j = ((rect.centre[1] + ey + w) / r).floor() as isize;
    let mut best = w;
    for j in lo_j..=hi_j {
        for i in lo_i..=hi_i {
            if !blocked(grid, i, j) {
                continue;
            }
            let d = rect_square_distance_m(&rect, i as f64 * r, j as f64 * r, r);
            if d < best {
                best = d;
                if best == 0.0 {
                    return 0.0;
                }
            }
        }
    }
    best
}

/// A map-frame pose in the grid's frame.
pub(crate) fn to_grid(grid: &OccupancyGrid, p: &PlanPose) -> PlanPose {
    let g = grid.map_to_grid([p.x_m, p.y_m]);
    PlanPose {
        x_m: g[0],
        y_m: g[1],
        yaw_rad: p.yaw_rad - grid.origin().yaw_rad,
    }
}

pub(crate) fn check_with_field(
    grid: &OccupancyGrid,
    field: &DistanceField,
    footprint: &Footprint,
    path: &GuidePath,
) -> PathCheck {
    let length_m = path.length_m();
    let n = ((length_m / CHECK_STEP_M).ceil() as usize).max(1);
    let mut out = PathCheck {
        length_m,
        min_clearance_m: f64::INFINITY,
        min_clearance_at: [0.0; 3],
        max_kappa_per_m: 0.0,
        max_kappa_at: [0.0; 3],
        samples: n + 1,
    };
    let mut sample = path.sample(0.0);
    for k in 0..=n {
        let s = length_m * k as f64 / n as f64;
        sample = if k == 0 {
            sample
        } else {
            path.advance(&sample, s - sample.s_m)
        };
        let p = sample.position_in_world;
        let t = sample.tangent_in_world;
        let kappa = sample.curvature_per_m.abs();
        // A non-finite curvature fails the check.
        let kappa = if kappa.is_finite() {
            kappa
        } else {
            f64::INFINITY
        };
        if kappa > out.max_kappa_per_m {
            out.max_kappa_per_m = kappa;
            out.max_kappa_at = [p.x, p.y, s];
        }
        let pose = PlanPose {
            x_m: p.x,
            y_m: p.y,
            yaw_rad: t.y.atan2(t.x),
        };
        let c = footprint_clearance_m(grid, field, footprint, &to_grid(grid, &pose));
        if c < out.min_clearance_m {
            out.min_clearance_m = c;
            out.min_clearance_at = [p.x, p.y, s];
        }
    }
    out
}

/// Checks `path` (map frame) on `grid` every [`CHECK_STEP_M`] of arc:
/// `|κ_d(s)|` (1/m) and the exact distance from the footprint's rectangle
/// at `(R_d(s), T_d(s))` to every occupied or unknown cell's square and
/// the map's outside (m). Compare with [`PathCheck::holds`].
pub fn check_path(grid: &OccupancyGrid, footprint: &Footprint, path: &GuidePath) -> PathCheck {
    let field = DistanceField::new(grid);
    check_with_field(grid, &field, footprint, path)
}
