//! Arc-length table of a B-spline: `s(u)` and its inverse `u(s)`.

use crate::BSpline;

/// 5-point Gauss–Legendre nodes on [−1, 1].
const GL_X: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683,
    0.0,
    0.538_469_310_105_683,
    0.906_179_845_938_664,
];
/// 5-point Gauss–Legendre weights.
const GL_W: [f64; 5] = [
    0.236_926_885_056_189,
    0.478_628_670_499_366,
    0.568_888_888_888_889,
    0.478_628_670_499_366,
    0.236_926_885_056_189,
];

/// Cumulative arc length on a uniform grid `u_j = j / N` of the knot
/// parameter, `s_j = ∫₀^{u_j} |C'(u)| du`, each cell integrated with
/// 5-point Gauss–Legendre. `N` is a multiple of the span count, so every cell
/// lies inside one polynomial piece and the grid cell of `u` is found in O(1).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ArcLengthTable {
    cells: usize,
    s: Vec<f64>,
}

impl ArcLengthTable {
    /// Builds the table with at least 4 cells per span and at least 64 cells.
    pub(crate) fn new(spline: &BSpline) -> Self {
        let spans = spline.spans();
        let per_span = 4.max(64usize.div_ceil(spans));
        let cells = spans * per_span;
        let mut s = Vec::with_capacity(cells + 1);
        s.push(0.0);
        let mut acc = 0.0;
        for j in 0..cells {
            let a = j as f64 / cells as f64;
            let b = (j + 1) as f64 / cells as f64;
            acc += integrate_speed(spline, a, b);
            s.push(acc);
        }
        Self { cells, s }
    }

    /// Total length `L` in metres.
    pub(crate) fn length(&self) -> f64 {
        self.s[self.cells]
    }

    /// Number of grid cells `N`.
    pub(crate) fn cells(&self) -> usize {
        self.cells
    }

    /// The grid cell holding arc length `s` (clamped), O(log N), no
    /// allocation.
    pub(crate) fn cell_of_s(&self, s: f64) -> usize {
        let s = if s.is_nan() {
            0.0
        } else {
            s.clamp(0.0, self.length())
        };
        self.s
            .partition_point(|&v| v <= s)
            .saturating_sub(1)
            .min(self.cells - 1)
    }

    /// `u_j`.
    pub(crate) fn u_at(&self, j: usize) -> f64 {
        j as f64 / self.cells as f64
    }

    /// `s(u)` in metres, O(1): the grid value plus one quadrature.
    pub(crate) fn s_of_u(&self, spline: &BSpline, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        let j = ((u * self.cells as f64) as usize).min(self.cells - 1);
        let uj = self.u_at(j);
        self.s[j] + integrate_speed(spline, uj, u)
    }

    /// `u(s)` for `s ∈ [0, L]` (clamped): binary search of the grid, then
    /// Newton on `s(u) − s = 0` with `ds/du = |C'(u)|`. Accurate to ~1e-12 m.
    pub(crate) fn u_of_s(&self, spline: &BSpline, s: f64) -> f64 {
        let s = s.clamp(0.0, self.length());
        let j = match self.s.binary_search_by(|v| v.total_cmp(&s)) {
            Ok(j) => return self.u_at(j),
            Err(i) => i.saturating_sub(1).min(self.cells - 1),
        };
        let (s0, s1) = (self.s[j], self.s[j + 1]);
        let (u0, u1) = (self.u_at(j), self.u_at(j + 1));
        let mut u = if s1 > s0 {
            u0 + (s - s0) / (s1 - s0) * (u1 - u0)
        } else {
            u0
        };
        for _ in 0..4 {
            let f = s0 + integrate_speed(spline, u0, u) - s;
            let speed = spline.derivative(u, 1).norm();
            if speed <= 0.0 {
                break;
            }
            let step = f / speed;
            u = (u - step).clamp(u0, u1);
            if step.abs() < 1e-15 {
                break;
            }
        }
        u
    }
}

/// `∫_a^b |C'(u)| du` by 5-point Gauss–Legendre (exact enough inside one
/// polynomial piece of a short cell).
#[inline]
pub(crate) fn integrate_speed(spline: &BSpline, a: f64, b: f64) -> f64 {
    if b == a {
        return 0.0;
    }
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let mut acc = 0.0;
    for i in 0..5 {
        acc += GL_W[i] * spline.derivative(mid + half * GL_X[i], 1).norm();
    }
    acc * half
}
