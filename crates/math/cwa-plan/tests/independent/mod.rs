//! An independent check of a planned path against the map's cells: plain
//! segment geometry (the footprint's four edges against each blocked
//! cell's four edges, and containment), and the curvature from three
//! positions (Menger), not the planner's own checker or `κ_d`.

use cwa_map::{Cell, OccupancyGrid};
use cwa_path::GuidePath;

type P = [f64; 2];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}
fn cross(a: P, b: P) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn dot(a: P, b: P) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn point_segment(p: P, a: P, b: P) -> f64 {
    let ab = sub(b, a);
    let t = (dot(sub(p, a), ab) / dot(ab, ab)).clamp(0.0, 1.0);
    let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
    (p[0] - q[0]).hypot(p[1] - q[1])
}

fn segments_cross(a: P, b: P, c: P, d: P) -> bool {
    let d1 = cross(sub(b, a), sub(c, a));
    let d2 = cross(sub(b, a), sub(d, a));
    let d3 = cross(sub(d, c), sub(a, c));
    let d4 = cross(sub(d, c), sub(b, c));
    d1 * d2 <= 0.0 && d3 * d4 <= 0.0
}

fn inside(p: P, poly: &[P; 4]) -> bool {
    // Convex, counter-clockwise.
    (0..4).all(|k| cross(sub(poly[(k + 1) % 4], poly[k]), sub(p, poly[k])) >= 0.0)
}

/// Distance between two convex quadrilaterals (counter-clockwise), 0 when
/// they touch or overlap.
pub fn quad_distance(a: &[P; 4], b: &[P; 4]) -> f64 {
    if a.iter().any(|p| inside(*p, b)) || b.iter().any(|p| inside(*p, a)) {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for i in 0..4 {
        let (p, q) = (a[i], a[(i + 1) % 4]);
        for j in 0..4 {
            let (r, s) = (b[j], b[(j + 1) % 4]);
            if segments_cross(p, q, r, s) {
                return 0.0;
            }
            best = best
                .min(point_segment(p, r, s))
                .min(point_segment(q, r, s))
                .min(point_segment(r, p, q))
                .min(point_segment(s, p, q));
        }
    }
    best
}

/// The footprint's corners at a pose (map frame, grid yaw 0 assumed by
/// the callers' maps).
pub fn footprint(x: f64, y: f64, yaw: f64, length: f64, width: f64, offset: f64) -> [P; 4] {
    let (s, c) = yaw.sin_cos();
    let (cx, cy) = (x + offset * c, y + offset * s);
    let (a, b) = (length / 2.0, width / 2.0);
    [(a, b), (-a, b), (-a, -b), (a, -b)].map(|(u, v)| [cx + u * c - v * s, cy + u * s + v * c])
}

/// What the independent check found.
#[derive(Debug)]
pub struct Found {
    pub min_clearance_m: f64,
    pub max_kappa_per_m: f64,
    pub at_worst_clearance: P,
}

/// Walks `path` every 1 cm: the footprint's distance to every blocked
/// cell (occupied, unknown, outside) within 0.3 m of its box, and the
/// Menger curvature of the positions 5 mm either side.
pub fn check(
    grid: &OccupancyGrid,
    path: &GuidePath,
    length: f64,
    width: f64,
    offset: f64,
) -> Found {
    assert_eq!(grid.origin().yaw_rad, 0.0, "the test maps are not rotated");
    let r = grid.resolution_m();
    let (ox, oy) = (grid.origin().x_m, grid.origin().y_m);
    let total = path.length_m();
    let n = (total / 0.01).ceil() as usize;
    let mut out = Found {
        min_clearance_m: f64::INFINITY,
        max_kappa_per_m: 0.0,
        at_worst_clearance: [0.0; 2],
    };
    for k in 0..=n {
        let s = total * k as f64 / n as f64;
        let h = 0.005;
        let p = path.position(s);
        let (a, b) = (
            path.position((s - h).max(0.0)),
            path.position((s + h).min(total)),
        );
        let yaw = (b.y - a.y).atan2(b.x - a.x);
        if s > h && s + h < total {
            let (pa, pb, ab) = ((p - a).norm(), (b - p).norm(), (b - a).norm());
            let area2 = ((p.x - a.x) * (b.y - a.y) - (p.y - a.y) * (b.x - a.x)).abs();
            out.max_kappa_per_m = out.max_kappa_per_m.max(2.0 * area2 / (pa * pb * ab));
        }
        let fp = footprint(p.x, p.y, yaw, length, width, offset);
        let (lo_x, hi_x) = fp.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |m, q| {
            (m.0.min(q[0]), m.1.max(q[0]))
        });
        let (lo_y, hi_y) = fp.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |m, q| {
            (m.0.min(q[1]), m.1.max(q[1]))
        });
        let w = 0.3;
        let (i0, i1) = (
            ((lo_x - w - ox) / r).floor() as i64,
            ((hi_x + w - ox) / r).floor() as i64,
        );
        let (j0, j1) = (
            ((lo_y - w - oy) / r).floor() as i64,
            ((hi_y + w - oy) / r).floor() as i64,
        );
        for j in j0..=j1 {
            for i in i0..=i1 {
                let free = i >= 0
                    && j >= 0
                    && (i as usize) < grid.width()
                    && (j as usize) < grid.height()
                    && grid.cell(i as usize, j as usize) == Cell::Free;
                if free {
                    continue;
                }
                let (x0, y0) = (ox + i as f64 * r, oy + j as f64 * r);
                let sq = [[x0, y0], [x0 + r, y0], [x0 + r, y0 + r], [x0, y0 + r]];
                let d = quad_distance(&fp, &sq);
                if d < out.min_clearance_m {
                    out.min_clearance_m = d;
                    out.at_worst_clearance = [p.x, p.y];
                }
            }
        }
    }
    out
}
