//! The search's grid heuristic: the 2-D distance to the goal over the
//! cells where a disc of the chair's half-width plus the margin fits
//! (Dijkstra, 8-connected), scaled so that it never exceeds the length of
//! a continuous path.

use crate::distance_field::DistanceField;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The largest ratio of an 8-connected grid path's length to the
/// straight line's (`√(4 − 2√2)`, at 22.5°).
const OCTILE_OVER_EUCLID: f64 = 1.082_392_200_292_394;

/// Distances to the goal by cell, m (`INFINITY`: not reachable).
pub(crate) struct GridHeuristic {
    w: usize,
    h: usize,
    r: f64,
    dist_m: Vec<f64>,
}

impl GridHeuristic {
    /// Dijkstra from the goal's cell over the cells whose centre is at
    /// least `free_radius_m` from every blocked cell (by the field).
    pub(crate) fn new(
        field: &DistanceField,
        w: usize,
        h: usize,
        goal: [f64; 2],
        free_radius_m: f64,
    ) -> Self {
        let r = field.resolution_m();
        let mut dist_m = vec![f64::INFINITY; w * h];
        let free: Vec<bool> = (0..w * h)
            .map(|k| {
                let (i, j) = (k % w, k / w);
                field.at([(i as f64 + 0.5) * r, (j as f64 + 0.5) * r]) >= free_radius_m
            })
            .collect();
        let (gi, gj) = ((goal[0] / r).floor(), (goal[1] / r).floor());
        let mut heap = BinaryHeap::new();
        if gi >= 0.0 && gj >= 0.0 && (gi as usize) < w && (gj as usize) < h {
            let k = gj as usize * w + gi as usize;
            dist_m[k] = 0.0;
            heap.push(Reverse((0u64, k)));
        }
        let diag = r * std::f64::consts::SQRT_2;
        while let Some(Reverse((bits, k))) = heap.pop() {
            let d = f64::from_bits(bits);
            if d > dist_m[k] {
                continue;
            }
            let (i, j) = ((k % w) as isize, (k / w) as isize);
            for (di, dj) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                let (ni, nj) = (i + di, j + dj);
                if ni < 0 || nj < 0 || ni >= w as isize || nj >= h as isize {
                    continue;
                }
                let nk = nj as usize * w + ni as usize;
                if !free[nk] {
                    continue;
                }
                let nd = d + if di != 0 && dj != 0 { diag } else { r };
                if nd < dist_m[nk] {
                    dist_m[nk] = nd;
                    // Non-negative floats order as their bits.
                    heap.push(Reverse((nd.to_bits(), nk)));
                }
            }
        }
        Self { w, h, r, dist_m }
    }

    /// A lower bound of a path's length from `p` (grid frame, m) to the
    /// goal: the grid distance over `√(4 − 2√2)`, less a cell's diagonal
    /// (the point and the goal are each within half of it of their
    /// cells' centres); `INFINITY` outside or not reachable.
    pub(crate) fn at(&self, p: [f64; 2]) -> f64 {
        let (fi, fj) = (p[0] / self.r, p[1] / self.r);
        if !(fi >= 0.0 && fj >= 0.0 && fi < self.w as f64 && fj < self.h as f64) {
            return f64::INFINITY;
        }
        let d = self.dist_m[fj as usize * self.w + fi as usize];
        (d / OCTILE_OVER_EUCLID - self.r * std::f64::consts::SQRT_2).max(0.0)
    }
}
