//! Planning: the checks of the ends, the search, the fit and the check
//! after the fit, refitting denser a bounded number of times.

use crate::check::{check_with_field, footprint_clearance_m, to_grid, PathCheck};
use crate::distance_field::DistanceField;
use crate::error::{param, PlanError};
use crate::grid_heuristic::GridHeuristic;
use crate::params::PlanParams;
use crate::pose::PlanPose;
use crate::probe::Probe;
use crate::search::{Found, Search};
use cwa_map::OccupancyGrid;
use cwa_path::fit::MAX_CONTROL_POINTS;
use cwa_path::{BSpline, GuidePath, Vec2};
use cwa_world::Footprint;
use nalgebra::{DMatrix, DVector};

/// The search's arcs bend at this fraction of `κ_max` (radius
/// `1 / (0.75 κ_max)`): the fitted spline's curvature overshoots an
/// arc's where it meets a straight.
pub const SEARCH_KAPPA_FRACTION: f64 = 0.75;

/// Control-point spacings of the fits tried in turn, m: denser each time
/// the check fails.
pub const FIT_SPACINGS_M: [f64; 5] = [0.45, 0.3, 0.2, 0.13, 0.08];

/// Length of the straight leads out of the start and into the goal, m.
pub const LEAD_M: f64 = 0.2;

/// Poses every [`crate::search::TRACE_STEP_M`] along the straight of
/// `len_m` from `p` (not `p` itself), empty unless the footprint keeps
/// the search's distance at each.
fn lead(field: &DistanceField, probe: &Probe, p: &PlanPose, len_m: f64) -> Vec<PlanPose> {
    let n = (len_m / crate::search::TRACE_STEP_M).ceil() as usize;
    let (s, c) = p.yaw_rad.sin_cos();
    let poses: Vec<PlanPose> = (1..=n)
        .map(|k| {
            let d = len_m * k as f64 / n as f64;
            PlanPose {
                x_m: p.x_m + d * c,
                y_m: p.y_m + d * s,
                yaw_rad: p.yaw_rad,
            }
        })
        .collect();
    if poses.iter().all(|q| probe.clear(field, q)) {
        poses
    } else {
        Vec::new()
    }
}

/// The most cells a map planned on may hold (2²⁴, e.g. 4096 × 4096: 200 m
/// square at 5 cm); larger maps are refused before anything is allocated.
pub const MAX_PLAN_CELLS: usize = 1 << 24;

/// The least distance from start to goal planned, m (a guide path needs
/// room for its straight leads and a turn).
pub const MIN_PLAN_M: f64 = 0.5;

/// A planned guide path and what was checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    /// The guide path (map frame).
    pub path: GuidePath,
    /// Its check against the map, every centimetre.
    pub check: PathCheck,
    /// Poses the search expanded.
    pub expansions: usize,
    /// Fits tried (1 when the first held).
    pub fits: usize,
}

fn finite_pose(p: &PlanPose, f: &str) -> Result<(), PlanError> {
    if p.is_finite() {
        Ok(())
    } else {
        Err(param(f, format!("is not finite: {p:?}")))
    }
}

/// Plans a forward guide path on `grid` for a chair of `footprint` from
/// `start` to `goal` (map frame; heading included), keeping
/// `params.margin_m` from every occupied or unknown cell and the map's
/// outside, curvature `|κ_d| ≤ params.kappa_max_per_m` (1/m).
///
/// Order: the parameters; the footprint's exact clearance at the start
/// and the goal; the hybrid A* (module `search`) with the margin plus
/// `search_slack_m`, arcs of radius `1 / (0.75 κ_max)`; a least-squares
/// cubic B-spline through its poses with its end tangents the start's
/// and goal's headings (`fit_with_headings`, on `cwa_path`'s basis); the check every 1 cm against
/// the map's cells ([`crate::check_path`]); refits with denser control
/// points ([`FIT_SPACINGS_M`]) while it fails, then a refusal saying where.
pub fn plan(
    grid: &OccupancyGrid,
    footprint: &Footprint,
    start: &PlanPose,
    goal: &PlanPose,
    params: &PlanParams,
) -> Result<Planned, PlanError> {
    check_request(grid, footprint, start, goal, params)?;
    let field = DistanceField::new(grid);
    let (sg, gg) = (to_grid(grid, start), to_grid(grid, goal));
    let margin = params.margin_m;
    check_ends(grid, &field, footprint, (start, &sg), (goal, &gg), margin)?;
    let r = grid.resolution_m();
    // The VCP's cell centre is within r/√2 of it, the rectangle's centre
    // |offset| from it: the disc there is the inscribed one, shrunk so.
    let free_radius = (0.5 * footprint.width_m + margin
        - footprint.offset_m.abs()
        - r * std::f64::consts::FRAC_1_SQRT_2)
        .max(0.0);
    let heuristic = GridHeuristic::new(
        &field,
        grid.width(),
        grid.height(),
        [gg.x_m, gg.y_m],
        free_radius,
    );
    let probe = Probe::new(footprint, margin + params.search_slack_m);
    // Straight leads at both ends, where they are clear: a clamped
    // spline's curvature at an end follows the last three control points,
    // and overshoots an arc ending there.
    let rho = 1.0 / (SEARCH_KAPPA_FRACTION * params.kappa_max_per_m);
    let lead_out = lead(&field, &probe, &sg, LEAD_M);
    let back = PlanPose {
        yaw_rad: gg.yaw_rad + std::f64::consts::PI,
        ..gg
    };
    let lead_in = lead(&field, &probe, &back, LEAD_M);
    let from = lead_out.last().copied().unwrap_or(sg);
    let to = lead_in.last().map_or(gg, |p| PlanPose {
        yaw_rad: gg.yaw_rad,
        ..*p
    });
    let search = Search {
        field: &field,
        heuristic: &heuristic,
        probe: &probe,
        width: grid.width(),
        height: grid.height(),
        start: from,
        goal: to,
        radius_m: rho,
        heading_bins: params.heading_bins,
        max_expansions: params.max_expansions,
    };
    let (poses, expansions) = match search.run() {
        Found::Path(p, n) => {
            let mut all = vec![sg];
            all.extend(lead_out.iter().copied());
            all.extend(p.into_iter().skip(1));
            all.extend(lead_in.iter().rev().skip(1).map(|q| PlanPose {
                yaw_rad: gg.yaw_rad,
                ..*q
            }));
            all.push(gg);
            (all, n)
        }
        Found::NoWay(n) => {
            return Err(PlanError::NoWayThrough {
                expansions: n,
                margin_m: margin,
                kappa_max_per_m: params.kappa_max_per_m,
            })
        }
        Found::Budget(n) => return Err(PlanError::BudgetExhausted { expansions: n }),
    };
    let mut planned = fit_and_check(grid, &field, footprint, start, goal, &poses, params)?;
    planned.expansions = expansions;
    Ok(planned)
}

/// The request itself: the parameters, the footprint, finite poses on a
/// map not too large, and a goal not at the start.
fn check_request(
    grid: &OccupancyGrid,
    footprint: &Footprint,
    start: &PlanPose,
    goal: &PlanPose,
    params: &PlanParams,
) -> Result<(), PlanError> {
    params.validate()?;
    footprint
        .validate()
        .map_err(|e| param("footprint", e.to_string()))?;
    finite_pose(start, "from")?;
    finite_pose(goal, "to")?;
    let cells = grid.width() * grid.height();
    if cells > MAX_PLAN_CELLS {
        return Err(PlanError::MapTooLarge {
            cells,
            max: MAX_PLAN_CELLS,
        });
    }
    for (which, p) in [("start", start), ("goal", goal)] {
        if grid.cell_containing([p.x_m, p.y_m]).is_none() {
            return Err(PlanError::OutsideMap {
                which,
                x_m: p.x_m,
                y_m: p.y_m,
            });
        }
    }
    let apart = (goal.x_m - start.x_m).hypot(goal.y_m - start.y_m);
    if apart < MIN_PLAN_M {
        return Err(PlanError::GoalAtStart {
            distance_m: apart,
            min_m: MIN_PLAN_M,
        });
    }
    Ok(())
}

/// The footprint's exact clearance at the start and at the goal (each
/// given as asked and in the grid's frame): not overlapping, and not
/// nearer than the margin.
fn check_ends(
    grid: &OccupancyGrid,
    field: &DistanceField,
    footprint: &Footprint,
    (start, sg): (&PlanPose, &PlanPose),
    (goal, gg): (&PlanPose, &PlanPose),
    margin: f64,
) -> Result<(), PlanError> {
    let c = footprint_clearance_m(grid, field, footprint, sg);
    if c <= 0.0 {
        return Err(PlanError::StartOccupied {
            x_m: start.x_m,
            y_m: start.y_m,
        });
    }
    if c < margin {
        return Err(PlanError::StartTooClose {
            x_m: start.x_m,
            y_m: start.y_m,
            clearance_m: c,
            margin_m: margin,
        });
    }
    let c = footprint_clearance_m(grid, field, footprint, gg);
    if c <= 0.0 {
        return Err(PlanError::GoalOccupied {
            x_m: goal.x_m,
            y_m: goal.y_m,
        });
    }
    if c < margin {
        return Err(PlanError::GoalTooClose {
            x_m: goal.x_m,
            y_m: goal.y_m,
            clearance_m: c,
            margin_m: margin,
        });
    }
    Ok(())
}

/// The fits in turn, each checked; the first that holds, or the refusal
/// of the last.
fn fit_and_check(
    grid: &OccupancyGrid,
    field: &DistanceField,
    footprint: &Footprint,
    start: &PlanPose,
    goal: &PlanPose,
    poses_in_grid: &[PlanPose],
    params: &PlanParams,
) -> Result<Planned, PlanError> {
    let points: Vec<Vec2> = poses_in_grid
        .iter()
        .map(|p| {
            let m = grid.grid_to_map([p.x_m, p.y_m]);
            Vec2::new(m[0], m[1])
        })
        .collect();
    let length: f64 = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let mut last: Option<PathCheck> = None;
    let mut fits = 0;
    for spacing in FIT_SPACINGS_M {
        let n = ((length / spacing).ceil() as usize + 1)
            .max(4)
            .min(points.len())
            .min(MAX_CONTROL_POINTS);
        fits += 1;
        let Some(path) = fit_with_headings(&points, n, start, goal) else {
            continue;
        };
        let check = check_with_field(grid, field, footprint, &path);
        if check.holds(params.margin_m, params.kappa_max_per_m) {
            return Ok(Planned {
                path,
                check,
                expansions: 0,
                fits,
            });
        }
        last = Some(check);
    }
    Err(match last {
        Some(c) if c.max_kappa_per_m > params.kappa_max_per_m => PlanError::CurvatureUnmet {
            x_m: c.max_kappa_at[0],
            y_m: c.max_kappa_at[1],
            kappa_per_m: c.max_kappa_per_m,
            kappa_max_per_m: params.kappa_max_per_m,
            fits,
        },
        Some(c) => PlanError::ClearanceUnmet {
            x_m: c.min_clearance_at[0],
            y_m: c.min_clearance_at[1],
            clearance_m: c.min_clearance_m,
            margin_m: params.margin_m,
            fits,
        },
        None => PlanError::CurvatureUnmet {
            x_m: start.x_m,
            y_m: start.y_m,
            kappa_per_m: f64::INFINITY,
            kappa_max_per_m: params.kappa_max_per_m,
            fits,
        },
    })
}

/// A least-squares fit of `n ≥ 4` control points to `points` whose end
/// tangents are the start's and goal's headings: `P₀` and `P_{n−1}` the
/// first and last points, `P₁ = P₀ + a·t₀` and `P_{n−2} = P_{n−1} − b·t₁`
/// (a clamped B-spline's end tangents lie along `P₁ − P₀` and
/// `P_{n−1} − P_{n−2}`), `a`, `b` and the interior points minimising
/// `Σ_k |C(t_k) − A_k|²` at chord-length parameters `t_k`, by the normal
/// equations (Cholesky). `None` when the system is singular, `a` or `b`
/// is not positive, or the path is degenerate.
fn fit_with_headings(
    points: &[Vec2],
    n: usize,
    start: &PlanPose,
    goal: &PlanPose,
) -> Option<GuidePath> {
    let n = n.max(4);
    let m = points.len();
    if m < n {
        return None;
    }
    let mut t = Vec::with_capacity(m);
    t.push(0.0);
    for k in 1..m {
        let prev = t[k - 1];
        t.push(prev + (points[k] - points[k - 1]).norm());
    }
    let total = t[m - 1];
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    t.iter_mut().for_each(|v| *v /= total);
    let dummy: Vec<Vec2> = (0..n).map(|i| Vec2::new(i as f64, 0.0)).collect();
    let basis = BSpline::new(&dummy).ok()?;
    let p = basis.degree();
    let (p0, pn) = (points[0], points[m - 1]);
    let t0 = Vec2::new(start.yaw_rad.cos(), start.yaw_rad.sin());
    let t1 = Vec2::new(goal.yaw_rad.cos(), goal.yaw_rad.sin());
    // Unknowns: a, b, then x, y of P₂ … P_{n−3}.
    let u = 2 + 2 * (n - 4);
    let mut ata = DMatrix::<f64>::zeros(u, u);
    let mut atb = DVector::<f64>::zeros(u);
    let mut row: Vec<(usize, f64)> = Vec::with_capacity(8);
    for k in 0..m {
        let (span, b) = basis.basis(t[k]);
        for axis in 0..2 {
            row.clear();
            let pick = |v: Vec2| if axis == 0 { v.x } else { v.y };
            let mut rhs = pick(points[k]);
            for (j, bj) in b[..=p].iter().enumerate() {
                let i = span - p + j;
                if i == 0 {
                    rhs -= bj * pick(p0);
                } else if i == 1 {
                    rhs -= bj * pick(p0);
                    row.push((0, bj * pick(t0)));
                } else if i == n - 1 {
                    rhs -= bj * pick(pn);
                } else if i == n - 2 {
                    rhs -= bj * pick(pn);
                    row.push((1, -bj * pick(t1)));
                } else {
                    row.push((2 + 2 * (i - 2) + axis, *bj));
                }
            }
            for &(c, v) in &row {
                atb[c] += v * rhs;
                for &(d, w) in &row {
                    ata[(c, d)] += v * w;
                }
            }
        }
    }
    for c in 0..u {
        ata[(c, c)] += 1e-12;
    }
    let z = ata.cholesky()?.solve(&atb);
    let (a, b) = (z[0], z[1]);
    if !(a > 1e-3 && b > 1e-3) {
        return None;
    }
    let mut ctrl = Vec::with_capacity(n);
    ctrl.push(p0);
    ctrl.push(p0 + t0 * a);
    for i in 2..n - 2 {
        ctrl.push(Vec2::new(z[2 + 2 * (i - 2)], z[3 + 2 * (i - 2)]));
    }
    ctrl.push(pn - t1 * b);
    ctrl.push(pn);
    GuidePath::new(&ctrl).ok()
}
