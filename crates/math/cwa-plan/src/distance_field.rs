//! The map's distance field: the exact Euclidean distance from each
//! vertex (cell corner) of the grid to the blocked cells.
//!
//! Blocked: occupied, unknown, and every cell outside the map. A vertex's
//! nearest point of a blocked square is always a corner of that square
//! (clamping integer coordinates into `[i, i + 1]` gives `i` or `i + 1`),
//! so the distance from a vertex to the union of blocked squares is the
//! distance to the nearest *blocked vertex* (a corner of a blocked cell):
//! an exact transform of a binary vertex grid, computed by Felzenszwalb and
//! Huttenlocher's separable lower-envelope algorithm (Theory of
//! Computing 8, 2012), O(vertices).

use cwa_map::{Cell, OccupancyGrid};

/// A stand-in for +∞ in the squared transform (finite: `∞ − ∞` is NaN).
const FAR: f64 = 1e20;

/// Distances from the grid's vertices to the blocked cells, m.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceField {
    /// Vertices along x (`width + 1`).
    nx: usize,
    /// Vertices along y (`height + 1`).
    ny: usize,
    resolution_m: f64,
    /// Row-major from vertex (0, 0), m.
    d_m: Vec<f64>,
}

/// Whether cell `(i, j)` is blocked for planning: not free, or outside.
pub(crate) fn blocked(grid: &OccupancyGrid, i: isize, j: isize) -> bool {
    i < 0 || j < 0 || grid.cell(i as usize, j as usize) != Cell::Free
}

impl DistanceField {
    /// The field of `grid`: vertex `(a, b)` at `(a·r, b·r)` in the grid's
    /// frame holds `min over blocked cells' squares of |v − q|`, m.
    pub fn new(grid: &OccupancyGrid) -> Self {
        let (w, h) = (grid.width(), grid.height());
        let (nx, ny) = (w + 1, h + 1);
        let mut f = vec![FAR; nx * ny];
        for b in 0..ny {
            for a in 0..nx {
                let (ai, bi) = (a as isize, b as isize);
                let any = blocked(grid, ai - 1, bi - 1)
                    || blocked(grid, ai, bi - 1)
                    || blocked(grid, ai - 1, bi)
                    || blocked(grid, ai, bi);
                if any {
                    f[b * nx + a] = 0.0;
                }
            }
        }
        let n = nx.max(ny);
        let mut line = vec![0.0; n];
        let mut out = vec![0.0; n];
        let mut v = vec![0usize; n];
        let mut z = vec![0.0; n + 1];
        // Columns, then rows (the transform is separable).
        for a in 0..nx {
            for b in 0..ny {
                line[b] = f[b * nx + a];
            }
            lower_envelope(&line[..ny], &mut out[..ny], &mut v, &mut z);
            for b in 0..ny {
                f[b * nx + a] = out[b];
            }
        }
        for b in 0..ny {
            line[..nx].copy_from_slice(&f[b * nx..(b + 1) * nx]);
            lower_envelope(&line[..nx], &mut out[..nx], &mut v, &mut z);
            f[b * nx..(b + 1) * nx].copy_from_slice(&out[..nx]);
        }
        let r = grid.resolution_m();
        let d_m = f.iter().map(|&s| s.min(FAR).sqrt() * r).collect();
        Self {
            nx,
            ny,
            resolution_m: r,
            d_m,
        }
    }

    /// The distance at vertex `(a, b)`, m (0 outside).
    pub fn at_vertex(&self, a: usize, b: usize) -> f64 {
        if a < self.nx && b < self.ny {
            self.d_m[b * self.nx + a]
        } else {
            0.0
        }
    }

    /// The distance at a point of the grid's frame, m: bilinear between
    /// the four vertices round it (exact along straight walls, where the
    /// distance is linear; it may overstate by up to `r² / (4d)` near a
    /// corner at distance `d`); 0 outside the grid or for a non-finite
    /// point.
    pub fn at(&self, p_in_grid: [f64; 2]) -> f64 {
        let fx = p_in_grid[0] / self.resolution_m;
        let fy = p_in_grid[1] / self.resolution_m;
        let (mx, my) = ((self.nx - 1) as f64, (self.ny - 1) as f64);
        if !(fx > 0.0 && fy > 0.0 && fx < mx && fy < my) {
            return 0.0;
        }
        let (a, b) = (fx as usize, fy as usize);
        let (tx, ty) = (fx - a as f64, fy - b as f64);
        let k = b * self.nx + a;
        let (d00, d10) = (self.d_m[k], self.d_m[k + 1]);
        let (d01, d11) = (self.d_m[k + self.nx], self.d_m[k + self.nx + 1]);
        let lo = d00 + (d10 - d00) * tx;
        let hi = d01 + (d11 - d01) * tx;
        lo + (hi - lo) * ty
    }

    /// Side of a cell, m.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }
}

/// Felzenszwalb–Huttenlocher: `out[q] = min_p (q − p)² + f[p]`, by the
/// lower envelope of the parabolas rooted at each `p`. `v` and `z` are
/// scratch of at least `f.len()` and `f.len() + 1`.
fn lower_envelope(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let fq = f[q] + (q * q) as f64;
        loop {
            let p = v[k];
            let s = (fq - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola is lower everywhere.
                v[0] = q;
                z[1] = f64::INFINITY;
                break;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
            break;
        }
    }
    k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let d = q as f64 - p as f64;
        *o = d * d + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cwa_map::MapOrigin;

    fn grid(w: usize, h: usize, occupied: &[(usize, usize)]) -> OccupancyGrid {
        let mut data = vec![0i8; w * h];
        for &(i, j) in occupied {
            data[j * w + i] = 100;
        }
        data[(h - 1) * w + 2] = -1;
        let o = MapOrigin {
            x_m: 0.0,
            y_m: 0.0,
            yaw_rad: 0.0,
        };
        OccupancyGrid::new(w, h, 0.1, o, data).unwrap()
    }

    #[test]
    fn vertex_distances_match_brute_force_over_blocked_squares() {
        let g = grid(23, 17, &[(5, 5), (6, 5), (12, 9), (3, 14), (20, 2)]);
        let df = DistanceField::new(&g);
        let r = 0.1;
        for b in 0..=17 {
            for a in 0..=23 {
                let (vx, vy) = (a as f64 * r, b as f64 * r);
                // Brute force: every blocked square, the outside as the ring of cells round the grid.
                let mut best = f64::INFINITY;
                for j in -1..=17isize {
                    for i in -1..=23isize {
                        if !(i < 0 || j < 0 || i >= 23 || j >= 17 || blocked(&g, i, j)) {
                            continue;
                        }
                        let (x0, y0) = (i as f64 * r, j as f64 * r);
                        let dx = (x0 - vx).max(vx - x0 - r).max(0.0);
                        let dy = (y0 - vy).max(vy - y0 - r).max(0.0);
                        best = best.min(dx.hypot(dy));
                    }
                }
                let got = df.at_vertex(a, b);
                assert!((got - best).abs() < 1e-9, "({a}, {b}): {got} vs {best}");
            }
        }
        assert_eq!(df.at([-0.01, 0.5]), 0.0);
        assert_eq!(df.at([f64::NAN, 0.5]), 0.0);
    }
}
