//! Least-squares fit of a guide path to a recorded polyline (walk-through
//! programming, section 3.4, Fig. 3.5).
//!
//! The chair is driven in Free Mode while its positions `A₁ … A_N` are
//! recorded; a smooth B-spline with fewer control points is fitted to them,
//! the designer then edits the control points by hand.

use crate::bspline::{check_finite, validate_points};
use crate::{BSpline, GuidePath, PathError, Vec2};
use nalgebra::{DMatrix, DVector};

/// How to fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Number of control points of the fitted spline, `2 ≤ n ≤` number of
    /// distinct recorded points.
    pub control_points: usize,
    /// Weight `μ ≥ 0` of the smoothing term: the fit minimises
    /// `Σ_k |C(t_k) − A_k|² + μ Σ_i |P_{i−1} − 2P_i + P_{i+1}|²`.
    /// 0 is a plain least-squares fit; larger values straighten the path.
    pub smoothing: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            control_points: 12,
            smoothing: 0.0,
        }
    }
}

/// A fitted path and how well it matches the recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The fitted guide path.
    pub path: GuidePath,
    /// Root-mean-square distance from the recorded points to `C(t_k)`, metres.
    pub rms_error_m: f64,
    /// Largest such distance, metres.
    pub max_error_m: f64,
}

/// The most control points a fit may have: its dense least-squares system
/// takes memory and time that grow with their square and cube.
pub const MAX_CONTROL_POINTS: usize = 2_000;

/// Fits a clamped B-spline with `options.control_points` control points to
/// the recorded `points` (metres).
///
/// The recording's consecutive duplicates (the chair standing still) are
/// dropped first. Parameters `t_k` are by chord length; the first and last
/// control points are pinned to the first and last recorded points (the
/// curve passes through them, thesis note 15); the interior ones solve the normal
/// equations `(NᵀN + μ DᵀD) P = Nᵀ A` by Cholesky.
///
/// Errors: a non-finite point (named), fewer than 2 distinct points, fewer
/// distinct points than control points, a negative or non-finite `μ`.
pub fn fit_polyline(points: &[Vec2], options: &FitOptions) -> Result<Fit, PathError> {
    check_finite(points)?;
    check_smoothing(options.smoothing)?;
    let pts = distinct_points(points);
    let m = pts.len();
    let n = options.control_points;
    check_control_points(m, n)?;
    let t = chord_parameters(&pts);

    let (first, last) = (pts[0], pts[m - 1]);
    let mut ctrl = vec![first; n];
    ctrl[n - 1] = last;
    if n > 2 {
        let mut normal = NormalEquations::new(n, first, last);
        normal.add_data(&pts, &t)?;
        // Smoothing: second differences over all control points.
        let mu = options.smoothing;
        if mu > 0.0 {
            normal.add_smoothing(mu);
        }
        let solution = normal.solve()?;
        for i in 0..n - 2 {
            ctrl[i + 1] = Vec2::new(solution[(i, 0)], solution[(i, 1)]);
        }
    }
    validate_points(&ctrl).map_err(|e| PathError::Fit(format!("the fitted control points are degenerate ({e}); use fewer control points or more smoothing")))?;
    let path = GuidePath::new(&ctrl)?;
    let (rms_error_m, max_error_m) = fit_errors(&path, &pts, &t);
    Ok(Fit {
        path,
        rms_error_m,
        max_error_m,
    })
}

/// Refuses a smoothing weight `μ` that is negative or not finite.
fn check_smoothing(mu: f64) -> Result<(), PathError> {
    if !(mu.is_finite() && mu >= 0.0) {
        return Err(PathError::Fit(format!(
            "smoothing must be a finite number ≥ 0, got {mu}"
        )));
    }
    Ok(())
}

/// The recording without its consecutive duplicates (points closer than
/// 1 µm to the last one kept: the chair standing still).
fn distinct_points(points: &[Vec2]) -> Vec<Vec2> {
    let mut pts: Vec<Vec2> = Vec::with_capacity(points.len());
    for p in points {
        if pts.last().is_none_or(|q: &Vec2| (p - q).norm() >= 1e-6) {
            pts.push(*p);
        }
    }
    pts
}

/// Checks `n` control points against `m` distinct recorded points:
/// `2 ≤ m`, `2 ≤ n ≤ m` and `n ≤` [`MAX_CONTROL_POINTS`].
fn check_control_points(m: usize, n: usize) -> Result<(), PathError> {
    if m < 2 {
        return Err(PathError::Fit(format!(
            "need at least 2 distinct recorded points, got {m}"
        )));
    }
    if n < 2 || n > m {
        return Err(PathError::Fit(format!(
            "control_points must be between 2 and the {m} distinct recorded points, got {n}"
        )));
    }
    if n > MAX_CONTROL_POINTS {
        return Err(PathError::Fit(format!(
            "control_points: at most {MAX_CONTROL_POINTS} (the fit's dense system grows with their square), got {n}"
        )));
    }
    Ok(())
}

/// Chord-length parameters: `t_0 = 0`, `t_k = t_{k−1} + |A_k − A_{k−1}|`,
/// all divided by the total length so that `t_{N−1} = 1`. `pts` holds at
/// least 2 distinct points.
fn chord_parameters(pts: &[Vec2]) -> Vec<f64> {
    let m = pts.len();
    let mut t = Vec::with_capacity(m);
    t.push(0.0);
    for k in 1..m {
        let prev = t[k - 1];
        t.push(prev + (pts[k] - pts[k - 1]).norm());
    }
    let total = t[m - 1];
    t.iter_mut().for_each(|v| *v /= total);
    t
}

/// The normal equations `(NᵀN + μ DᵀD) P = Nᵀ A` for the `n − 2` interior
/// control points, the pinned first and last ones moved to the right-hand
/// side.
struct NormalEquations {
    /// Number of control points, pinned ends included (`n > 2`).
    n: usize,
    /// The pinned first control point.
    first: Vec2,
    /// The pinned last control point.
    last: Vec2,
    /// `NᵀN + μ DᵀD`, `(n − 2) × (n − 2)`.
    ata: DMatrix<f64>,
    /// `Nᵀ A` less the pinned points' share, `(n − 2) × 2` (x, y).
    atb: DMatrix<f64>,
}

impl NormalEquations {
    /// Empty equations for `n > 2` control points pinned at `first` and
    /// `last`.
    fn new(n: usize, first: Vec2, last: Vec2) -> Self {
        let unknowns = n - 2;
        Self {
            n,
            first,
            last,
            ata: DMatrix::<f64>::zeros(unknowns, unknowns),
            atb: DMatrix::<f64>::zeros(unknowns, 2),
        }
    }

    /// Whether control point `i` is pinned (the first or the last).
    fn pinned(&self, i: usize) -> bool {
        i == 0 || i == self.n - 1
    }

    /// Adds the data term `NᵀN`, `Nᵀ A` for the recorded points `pts` at
    /// parameters `t`: row `k` of `N` holds the basis functions `N_i(t_k)`.
    fn add_data(&mut self, pts: &[Vec2], t: &[f64]) -> Result<(), PathError> {
        // Knot structure only: any n distinct points give the same basis.
        let dummy: Vec<Vec2> = (0..self.n).map(|i| Vec2::new(i as f64, 0.0)).collect();
        let basis_spline = BSpline::new(&dummy)?;
        let p = basis_spline.degree();
        for k in 0..pts.len() {
            let (span, b) = basis_spline.basis(t[k]);
            self.add_sample(pts[k], span - p, &b[..=p]);
        }
        Ok(())
    }

    /// Adds one recorded point `a` whose nonzero basis functions `b` belong
    /// to the control points from `offset` on: the pinned points' share is
    /// taken off `a` first, then `b bᵀ` and `b (a − pinned)` are added.
    fn add_sample(&mut self, a: Vec2, offset: usize, b: &[f64]) {
        let mut rhs = a;
        for (j, bj) in b.iter().enumerate() {
            let i = offset + j;
            if i == 0 {
                rhs -= self.first * *bj;
            } else if i == self.n - 1 {
                rhs -= self.last * *bj;
            }
        }
        for (j, bj) in b.iter().enumerate() {
            let i = offset + j;
            if self.pinned(i) {
                continue;
            }
            for (jj, bjj) in b.iter().enumerate() {
                let ii = offset + jj;
                if self.pinned(ii) {
                    continue;
                }
                self.ata[(i - 1, ii - 1)] += bj * bjj;
            }
            self.atb[(i - 1, 0)] += bj * rhs.x;
            self.atb[(i - 1, 1)] += bj * rhs.y;
        }
    }

    /// Adds the smoothing term `μ DᵀD`, `D` the second differences
    /// `P_{i−1} − 2P_i + P_{i+1}` over all control points (the pinned ones'
    /// share to the right-hand side).
    fn add_smoothing(&mut self, mu: f64) {
        let n = self.n;
        let (first, last) = (self.first, self.last);
        for i in 1..n - 1 {
            let row = [(i - 1, 1.0), (i, -2.0), (i + 1, 1.0)];
            for &(a, wa) in &row {
                if a == 0 || a == n - 1 {
                    continue;
                }
                for &(b, wb) in &row {
                    if b == 0 {
                        self.atb[(a - 1, 0)] -= mu * wa * wb * first.x;
                        self.atb[(a - 1, 1)] -= mu * wa * wb * first.y;
                    } else if b == n - 1 {
                        self.atb[(a - 1, 0)] -= mu * wa * wb * last.x;
                        self.atb[(a - 1, 1)] -= mu * wa * wb * last.y;
                    } else {
                        self.ata[(a - 1, b - 1)] += mu * wa * wb;
                    }
                }
            }
        }
    }

    /// The interior control points, one row each (x, y): by Cholesky, or
    /// by SVD when the matrix is not positive definite.
    fn solve(self) -> Result<DMatrix<f64>, PathError> {
        let Self { ata, atb, .. } = self;
        Ok(match ata.clone().cholesky() {
            Some(ch) => ch.solve(&atb),
            None => ata
                .svd(true, true)
                .solve(&atb, 1e-12)
                .map_err(|e| PathError::Fit(format!("normal equations are singular: {e}")))?,
        })
    }
}

/// The root-mean-square and the largest distance from the recorded points
/// `pts` to the fitted curve at their parameters, `|C(t_k) − A_k|`, m.
fn fit_errors(path: &GuidePath, pts: &[Vec2], t: &[f64]) -> (f64, f64) {
    let m = pts.len();
    let residuals = DVector::from_iterator(
        m,
        pts.iter()
            .zip(t)
            .map(|(p, &tk)| (path.spline().eval(tk, 0).c - p).norm()),
    );
    let rms_error_m = (residuals.norm_squared() / m as f64).sqrt();
    let max_error_m = residuals.max();
    (rms_error_m, max_error_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_a_noisy_arc_closely() {
        // Quarter circle of radius 5 sampled every ~5 cm with a small wobble.
        let pts: Vec<Vec2> = (0..=160)
            .map(|k| {
                let a = k as f64 / 160.0 * std::f64::consts::FRAC_PI_2;
                let wobble = 0.005 * ((k * 7) as f64).sin();
                Vec2::new((5.0 + wobble) * a.sin(), 5.0 - (5.0 + wobble) * a.cos())
            })
            .collect();
        let fit = fit_polyline(
            &pts,
            &FitOptions {
                control_points: 10,
                smoothing: 0.0,
            },
        )
        .unwrap();
        assert!(fit.rms_error_m < 0.01, "rms {}", fit.rms_error_m);
        assert!(fit.max_error_m < 0.03, "max {}", fit.max_error_m);
        assert!((fit.path.length_m() - 5.0 * std::f64::consts::FRAC_PI_2).abs() < 0.05);
    }

    #[test]
    fn smoothing_straightens() {
        let pts: Vec<Vec2> = (0..=100)
            .map(|k| Vec2::new(k as f64 * 0.1, 0.3 * ((k as f64) * 0.6).sin()))
            .collect();
        let loose = fit_polyline(
            &pts,
            &FitOptions {
                control_points: 30,
                smoothing: 0.0,
            },
        )
        .unwrap();
        let stiff = fit_polyline(
            &pts,
            &FitOptions {
                control_points: 30,
                smoothing: 100.0,
            },
        )
        .unwrap();
        assert!(stiff.path.length_m() < loose.path.length_m());
        assert!(stiff.rms_error_m > loose.rms_error_m);
    }

    #[test]
    fn drops_standing_still_and_rejects_bad_requests() {
        let mut pts = vec![Vec2::new(0.0, 0.0); 5];
        pts.push(Vec2::new(1.0, 0.0));
        pts.push(Vec2::new(2.0, 0.0));
        let f = fit_polyline(
            &pts,
            &FitOptions {
                control_points: 2,
                smoothing: 0.0,
            },
        )
        .unwrap();
        assert!((f.path.length_m() - 2.0).abs() < 1e-9);
        assert!(fit_polyline(
            &pts,
            &FitOptions {
                control_points: 4,
                smoothing: 0.0
            }
        )
        .is_err());
        assert!(fit_polyline(
            &pts,
            &FitOptions {
                control_points: 2,
                smoothing: -1.0
            }
        )
        .is_err());
        let bad = vec![Vec2::new(0.0, 0.0), Vec2::new(f64::NAN, 0.0)];
        assert!(matches!(
            fit_polyline(&bad, &FitOptions::default()),
            Err(PathError::NonFinite { index: 1, .. })
        ));
    }
}
