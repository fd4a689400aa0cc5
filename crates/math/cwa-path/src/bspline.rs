//! Clamped B-splines with uniform interior knots (reading thesis note 15).

use crate::{PathError, Vec2};

/// Position and its first three derivatives with respect to the knot
/// parameter `u ∈ [0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derivs {
    /// `C(u)` in metres.
    pub c: Vec2,
    /// `dC/du`.
    pub d1: Vec2,
    /// `d²C/du²`.
    pub d2: Vec2,
    /// `d³C/du³`.
    pub d3: Vec2,
}

/// A clamped B-spline of degree `p = min(3, n − 1)` through `n ≥ 2` control
/// points, on the knot vector
/// `[0, …, 0, 1/(n−p), 2/(n−p), …, 1, …, 1]` (`p + 1` zeros and ones).
///
/// The curve starts at the first control point, ends at the last, and
/// approximates the others (section 3.4: the designer drags them to edit the
/// path). With 2 points it is the segment between them, with 3 a parabola.
///
/// Evaluation uses de Boor's algorithm on the curve and on its hodographs
/// (derivative curves, control points `Q_i = p (P_{i+1} − P_i) / (u_{i+p+1} − u_{i+1})`),
/// so one query costs `O(p²)` whatever `n` is: the span of a uniform knot
/// vector is found by one multiplication.
#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    degree: usize,
    knots: Vec<f64>,
    /// Control points of the curve and of its derivatives: `levels[k]` is the
    /// k-th hodograph (degree `p − k`), empty when `k > p`.
    levels: [Vec<Vec2>; 4],
    /// Each span's polynomial in its local parameter `t = (u − u_j)·spans ∈
    /// [0, 1]`: `C = a₀ + a₁t + a₂t² + a₃t³`, from de Boor's exact values and
    /// derivatives at the span's start (a Taylor expansion, exact for a
    /// cubic). Evaluation is then Horner's rule, a few multiply–adds.
    poly: Vec<[Vec2; 4]>,
}

impl BSpline {
    /// Builds the clamped spline; validates the points.
    ///
    /// Errors: fewer than 2 points, a non-finite coordinate, or two
    /// consecutive points closer than 1 µm (each error names the point).
    pub fn new(control_points: &[Vec2]) -> Result<Self, PathError> {
        validate_points(control_points)?;
        let n = control_points.len();
        let degree = (n - 1).min(3);
        let spans = n - degree;
        let mut knots = Vec::with_capacity(n + degree + 1);
        knots.extend(std::iter::repeat_n(0.0, degree + 1));
        knots.extend((1..spans).map(|i| i as f64 / spans as f64));
        knots.extend(std::iter::repeat_n(1.0, degree + 1));

        let mut levels: [Vec<Vec2>; 4] = Default::default();
        levels[0] = control_points.to_vec();
        for k in 1..=degree {
            let prev = &levels[k - 1];
            let p = (degree - (k - 1)) as f64;
            // Knots of level k-1 are knots[k-1 .. len-(k-1)].
            let off = k - 1;
            let q: Vec<Vec2> = (0..prev.len() - 1)
                .map(|i| {
                    let du = knots[off + i + (degree - off) + 1] - knots[off + i + 1];
                    (prev[i + 1] - prev[i]) * (p / du)
                })
                .collect();
            levels[k] = q;
        }
        let mut spline = Self {
            degree,
            knots,
            levels,
            poly: Vec::new(),
        };
        let h = 1.0 / spans as f64;
        spline.poly = (0..spans)
            .map(|j| {
                let (u0, k) = (j as f64 * h, degree + j);
                let mut a = [Vec2::zeros(); 4];
                let mut scale = 1.0;
                for (level, slot) in a.iter_mut().enumerate().take(degree + 1) {
                    // dᵏC/dtᵏ / k! = dᵏC/duᵏ · hᵏ / k!
                    *slot = spline.de_boor(level, k, u0) * scale;
                    scale *= h / (level + 1) as f64;
                }
                a
            })
            .collect();
        Ok(spline)
    }

    /// The degree `p = min(3, n − 1)`.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// The full knot vector (length `n + p + 1`).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The control points in metres.
    pub fn control_points(&self) -> &[Vec2] {
        &self.levels[0]
    }

    /// Number of knot spans, `n − p` (each is one polynomial piece).
    pub fn spans(&self) -> usize {
        self.levels[0].len() - self.degree
    }

    /// Index of the knot span holding `u` (clamped to `[0, 1]`), in
    /// `[p, n − 1]`. O(1) because the interior knots are uniform.
    #[inline]
    pub fn span(&self, u: f64) -> usize {
        let spans = self.spans();
        let i = (u.clamp(0.0, 1.0) * spans as f64) as usize;
        self.degree + i.min(spans - 1)
    }

    /// The span of `u` (clamped) and the local parameter `t ∈ [0, 1]`.
    #[inline(always)]
    fn local(&self, u: f64) -> (&[Vec2; 4], f64, f64) {
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        let spans = self.poly.len();
        let n = spans as f64;
        let j = ((u * n) as usize).min(spans - 1);
        (&self.poly[j], u * n - j as f64, n)
    }

    /// `C(u)` and its derivatives up to order `order` (≤ 3; higher orders
    /// are returned as zero), `u` clamped to `[0, 1]`: Horner's rule on the
    /// span's polynomial (the same values as de Boor's algorithm, to
    /// rounding). Always inlined: the callers pass `order` as a constant,
    /// and each gets only the derivatives it asks for.
    #[inline(always)]
    pub fn eval(&self, u: f64, order: usize) -> Derivs {
        let (a, t, n) = self.local(u);
        let c = a[0] + (a[1] + (a[2] + a[3] * t) * t) * t;
        if order == 0 {
            return Derivs {
                c,
                d1: Vec2::zeros(),
                d2: Vec2::zeros(),
                d3: Vec2::zeros(),
            };
        }
        let d1 = (a[1] + (a[2] * 2.0 + a[3] * (3.0 * t)) * t) * n;
        let d2 = if order >= 2 {
            (a[2] * 2.0 + a[3] * (6.0 * t)) * (n * n)
        } else {
            Vec2::zeros()
        };
        let d3 = if order >= 3 {
            a[3] * (6.0 * n * n * n)
        } else {
            Vec2::zeros()
        };
        Derivs { c, d1, d2, d3 }
    }

    /// Only the `level`-th derivative `dᵏC/duᵏ` (k ≤ 3) at `u` (clamped);
    /// cheaper than [`Self::eval`] when one derivative is all that is needed
    /// (the arc-length integrand `|C'(u)|`).
    #[inline]
    pub fn derivative(&self, u: f64, level: usize) -> Vec2 {
        let (a, t, n) = self.local(u);
        match level {
            0 => a[0] + (a[1] + (a[2] + a[3] * t) * t) * t,
            1 => (a[1] + (a[2] * 2.0 + a[3] * (3.0 * t)) * t) * n,
            2 => (a[2] * 2.0 + a[3] * (6.0 * t)) * (n * n),
            3 => a[3] * (6.0 * n * n * n),
            _ => Vec2::zeros(),
        }
    }

    /// de Boor's algorithm on hodograph `level` (degree `p − level`, knots
    /// `knots[level .. len − level]`) in curve span `k`.
    #[inline]
    fn de_boor(&self, level: usize, k: usize, u: f64) -> Vec2 {
        let p = self.degree - level;
        let pts = &self.levels[level];
        let t = &self.knots[level..self.knots.len() - level];
        let k = k - level; // span index in this level's knot vector
        let mut d = [Vec2::zeros(); 4];
        for (j, dj) in d.iter_mut().enumerate().take(p + 1) {
            *dj = pts[j + k - p];
        }
        for r in 1..=p {
            for j in (r..=p).rev() {
                let lo = t[j + k - p];
                let hi = t[j + 1 + k - r];
                let denom = hi - lo;
                let alpha = if denom > 0.0 { (u - lo) / denom } else { 0.0 };
                d[j] = d[j - 1] * (1.0 - alpha) + d[j] * alpha;
            }
        }
        d[p]
    }

    /// The `p + 1` non-zero basis functions `N_{k−p,p}(u) … N_{k,p}(u)` at `u`
    /// in span `k = span(u)` (Cox–de Boor recursion; they sum to 1).
    pub fn basis(&self, u: f64) -> (usize, [f64; 4]) {
        let u = u.clamp(0.0, 1.0);
        let k = self.span(u);
        let p = self.degree;
        let t = &self.knots;
        let mut n = [0.0; 4];
        let mut left = [0.0; 4];
        let mut right = [0.0; 4];
        n[0] = 1.0;
        for j in 1..=p {
            left[j] = u - t[k + 1 - j];
            right[j] = t[k + j] - u;
            let mut saved = 0.0;
            for r in 0..j {
                let denom = right[r + 1] + left[j - r];
                let temp = if denom != 0.0 { n[r] / denom } else { 0.0 };
                n[r] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            n[j] = saved;
        }
        (k, n)
    }
}

/// The real roots in `[0, 1]` of `c3 t³ + c2 t² + c1 t + c0`, found
/// exactly up to rounding: the interval is split at the roots of the
/// derivative (a quadratic, in closed form) into monotone pieces, and each
/// piece with a sign change is bisected to machine precision. At most 3.
fn cubic_roots_in_unit(c3: f64, c2: f64, c1: f64, c0: f64) -> ([f64; 3], usize) {
    let f = |t: f64| ((c3 * t + c2) * t + c1) * t + c0;
    // Critical points: 3 c3 t² + 2 c2 t + c1 = 0.
    let (a, b, c) = (3.0 * c3, 2.0 * c2, c1);
    let mut cuts = [0.0f64, 1.0, 1.0, 1.0];
    let mut n_cuts = 1;
    let mut push = |t: f64| {
        if t > 0.0 && t < 1.0 && n_cuts < 3 {
            cuts[n_cuts] = t;
            n_cuts += 1;
        }
    };
    if a != 0.0 {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            if q != 0.0 {
                push(q / a);
                push(c / q);
            } else {
                push(0.0);
            }
        }
    } else if b != 0.0 {
        push(-c / b);
    }
    cuts[n_cuts] = 1.0;
    cuts[..=n_cuts].sort_by(f64::total_cmp);
    let mut roots = [0.0; 3];
    let mut n = 0;
    for w in 0..n_cuts {
        let (mut lo, mut hi) = (cuts[w], cuts[w + 1]);
        let (flo, fhi) = (f(lo), f(hi));
        if flo == 0.0 {
            if n < 3 {
                roots[n] = lo;
                n += 1;
            }
            continue;
        }
        if flo.signum() == fhi.signum() {
            continue;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid).signum() == flo.signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        if n < 3 {
            roots[n] = 0.5 * (lo + hi);
            n += 1;
        }
    }
    (roots, n)
}

impl BSpline {
    /// The smallest speed `|C'(u)|` over the whole curve and where it is,
    /// `(speed, u)`, computed analytically span by span: on a span,
    /// `C'(t) = A + B t + C t²` (degree ≤ 2, its coefficients from three
    /// exact evaluations), so `|C'|²` is a quartic whose extrema are the
    /// roots of `(A + Bt + Ct²)·(B + 2Ct)`, a cubic solved by
    /// `cubic_roots_in_unit` (the derivative's roots in closed form, then bisection on monotone pieces). A zero speed is a cusp: the curve stops and
    /// turns back, and has no tangent there. No sampling: a cusp between
    /// any two grid points is found.
    pub fn min_speed(&self) -> (f64, f64) {
        let spans = self.spans();
        let mut best = (f64::INFINITY, 0.0);
        for j in 0..spans {
            let (u0, u1) = (j as f64 / spans as f64, (j + 1) as f64 / spans as f64);
            let h = u1 - u0;
            // Evaluate inside the span, away from its knots, so every value
            // comes from the same polynomial piece.
            let at = |t: f64| self.derivative((u0 + t * h).clamp(u0, u1), 1);
            let (q0, q1, q2) = (at(0.25), at(0.5), at(0.75));
            // Fit C'(t) = A + B t + C t² exactly through t = ¼, ½, ¾.
            let c = (q0 - q1 * 2.0 + q2) * 8.0;
            let b = (q2 - q0) * 2.0 - c;
            let a = q1 - b * 0.5 - c * 0.25;
            let speed2 = |t: f64| (a + b * t + c * (t * t)).norm_squared();
            let (roots, n) = cubic_roots_in_unit(
                2.0 * c.dot(&c),
                3.0 * b.dot(&c),
                b.dot(&b) + 2.0 * a.dot(&c),
                a.dot(&b),
            );
            for &t in roots[..n].iter().chain([0.0, 1.0].iter()) {
                let v = speed2(t).max(0.0).sqrt();
                if v < best.0 {
                    best = (v, u0 + t * h);
                }
            }
        }
        best
    }
}

/// Checks every point is finite; the error names the first that is not.
pub(crate) fn check_finite(points: &[Vec2]) -> Result<(), PathError> {
    match points
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite()))
    {
        Some(index) => Err(PathError::NonFinite {
            index,
            x: points[index].x,
            y: points[index].y,
        }),
        None => Ok(()),
    }
}

/// Checks count, finiteness and consecutive repeats of control points.
pub(crate) fn validate_points(points: &[Vec2]) -> Result<(), PathError> {
    if points.len() < 2 {
        return Err(PathError::TooFewPoints {
            count: points.len(),
        });
    }
    check_finite(points)?;
    for index in 1..points.len() {
        if (points[index] - points[index - 1]).norm() < 1e-6 {
            return Err(PathError::Repeated {
                index,
                previous: index - 1,
                x: points[index].x,
                y: points[index].y,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[[f64; 2]]) -> Vec<Vec2> {
        v.iter().map(|p| Vec2::new(p[0], p[1])).collect()
    }

    #[test]
    fn clamped_ends_and_degrees() {
        let s = BSpline::new(&pts(&[[0.0, 0.0], [4.0, 0.0], [8.0, 2.0], [12.0, 2.0]])).unwrap();
        assert_eq!(s.degree(), 3);
        assert!((s.eval(0.0, 0).c - Vec2::new(0.0, 0.0)).norm() < 1e-12);
        assert!((s.eval(1.0, 0).c - Vec2::new(12.0, 2.0)).norm() < 1e-12);
        // Bezier end derivative: 3 (P1 - P0).
        assert!((s.eval(0.0, 1).d1 - Vec2::new(12.0, 0.0)).norm() < 1e-12);
        let two = BSpline::new(&pts(&[[0.0, 0.0], [2.0, 0.0]])).unwrap();
        assert_eq!(two.degree(), 1);
        assert!((two.eval(0.5, 3).c - Vec2::new(1.0, 0.0)).norm() < 1e-12);
        assert_eq!(two.eval(0.5, 3).d2, Vec2::zeros());
        let three = BSpline::new(&pts(&[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])).unwrap();
        assert_eq!(three.degree(), 2);
        assert!((three.eval(0.5, 0).c - Vec2::new(1.0, 0.5)).norm() < 1e-12);
    }

    #[test]
    fn basis_sums_to_one_and_matches_de_boor() {
        let p = pts(&[
            [0.0, 0.0],
            [1.0, 2.0],
            [3.0, 1.0],
            [4.0, 4.0],
            [6.0, 0.0],
            [7.0, 1.0],
        ]);
        let s = BSpline::new(&p).unwrap();
        for i in 0..=100 {
            let u = i as f64 / 100.0;
            let (k, n) = s.basis(u);
            let sum: f64 = n.iter().take(4).sum();
            assert!((sum - 1.0).abs() < 1e-12);
            let mut c = Vec2::zeros();
            for (j, nj) in n.iter().enumerate() {
                c += p[k - 3 + j] * *nj;
            }
            assert!((c - s.eval(u, 0).c).norm() < 1e-12, "u = {u}");
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let s = BSpline::new(&pts(&[
            [0.0, 0.0],
            [1.0, 2.0],
            [3.0, 1.0],
            [4.0, 4.0],
            [6.0, 0.0],
        ]))
        .unwrap();
        let h = 1e-6;
        for &u in &[0.1, 0.37, 0.6, 0.9] {
            let d = s.eval(u, 3);
            let fd1 = (s.eval(u + h, 0).c - s.eval(u - h, 0).c) / (2.0 * h);
            let fd2 = (s.eval(u + h, 1).d1 - s.eval(u - h, 1).d1) / (2.0 * h);
            let fd3 = (s.eval(u + h, 2).d2 - s.eval(u - h, 2).d2) / (2.0 * h);
            assert!((d.d1 - fd1).norm() < 1e-5 * (1.0 + d.d1.norm()));
            assert!((d.d2 - fd2).norm() < 1e-4 * (1.0 + d.d2.norm()));
            assert!((d.d3 - fd3).norm() < 1e-3 * (1.0 + d.d3.norm()));
        }
    }

    #[test]
    fn horner_matches_de_boor_on_every_span_and_level() {
        for n in [2usize, 3, 4, 7, 40] {
            let p: Vec<[f64; 2]> = (0..n)
                .map(|i| [i as f64 * 1.3, ((i * 7919) % 13) as f64 * 0.4])
                .collect();
            let s = BSpline::new(&pts(&p)).unwrap();
            for i in 0..=997 {
                let u = i as f64 / 997.0;
                let k = s.span(u);
                let d = s.eval(u, 3);
                for (level, got) in [d.c, d.d1, d.d2, d.d3].into_iter().enumerate() {
                    let want = if level <= s.degree() {
                        s.de_boor(level, k, u)
                    } else {
                        Vec2::zeros()
                    };
                    let scale = 1.0 + want.norm();
                    assert!(
                        (got - want).norm() < 1e-9 * scale,
                        "n {n} u {u} level {level}: {got:?} vs {want:?}"
                    );
                    assert!((s.derivative(u, level) - want).norm() < 1e-9 * scale);
                }
            }
        }
    }

    #[test]
    fn min_speed_finds_a_cusp_between_grid_points() {
        // Three collinear points doubling back: a parabola that stops and
        // turns at u = 0.4 / 0.6 … wherever the hodograph crosses zero.
        let s = BSpline::new(&pts(&[[0.0, 0.0], [1.0, 0.0], [0.3, 0.0]])).unwrap();
        let (v, u) = s.min_speed();
        assert!(v < 1e-12, "{v} at {u}");
        // The hodograph of a quadratic is linear: C'(u) = 2[(P1−P0)(1−u) + (P2−P1)u],
        // zero at u = |P1−P0| / (|P1−P0| + |P2−P1|) = 1/1.7.
        assert!((u - 1.0 / 1.7).abs() < 1e-9, "{u}");
        // A cubic with a cusp strictly inside a span.
        let s = BSpline::new(&pts(&[[0.0, 0.0], [3.0, 1.0], [0.0, 1.0], [3.0, 0.0]])).unwrap();
        let (v, u) = s.min_speed();
        // Symmetric about u = ½, where C'(½) = ¾(−P0 − P1 + P2 + P3) = ¾(0, 0).
        assert!(v < 1e-12 && (u - 0.5).abs() < 1e-9, "{v} at {u}");
        // A smooth curve: the minimum against a dense scan.
        let s = BSpline::new(&pts(&[
            [0.0, 0.0],
            [2.0, 1.0],
            [4.0, -1.0],
            [6.0, 2.0],
            [8.0, 0.0],
        ]))
        .unwrap();
        let (v, _) = s.min_speed();
        let dense = (0..=100_000)
            .map(|i| s.derivative(i as f64 / 100_000.0, 1).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(v <= dense + 1e-12 && dense - v < 1e-6, "{v} vs {dense}");
    }

    #[test]
    fn bad_points_are_named() {
        assert_eq!(
            BSpline::new(&pts(&[[0.0, 0.0]])).unwrap_err(),
            PathError::TooFewPoints { count: 1 }
        );
        match BSpline::new(&pts(&[[0.0, 0.0], [1.0, f64::NAN]])).unwrap_err() {
            PathError::NonFinite { index: 1, .. } => {}
            e => panic!("{e}"),
        }
        match BSpline::new(&pts(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]])).unwrap_err() {
            PathError::Repeated {
                index: 2,
                previous: 1,
                ..
            } => {}
            e => panic!("{e}"),
        }
    }
}
