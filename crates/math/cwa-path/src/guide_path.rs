//! The guide path: a B-spline re-parameterised by arc length.

use crate::arc_length::ArcLengthTable;
use crate::bspline::{BSpline, Derivs};
use crate::{cross, PathError, Vec2};

/// What the path is at one arc length: the quantities the EPC needs
/// (section 3.5.2: `R_d`, `T_d`, `k_d`; Samson's `c_c`, `g_c`, eq. 3.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// Arc length from the start, `s ∈ [0, L]`, metres.
    pub s_m: f64,
    /// Knot parameter `u ∈ [0, 1]` of this point (a hint for later queries).
    pub u: f64,
    /// Position `R_d` in the world frame, metres.
    pub position_in_world: Vec2,
    /// Unit tangent `T_d` in the direction of increasing `s`.
    pub tangent_in_world: Vec2,
    /// Signed curvature `κ_d` in 1/m, positive when the path turns left
    /// (counter-clockwise): `κ = (C' × C'') / |C'|³`.
    pub curvature_per_m: f64,
    /// `dκ_d/ds` in 1/m² (Samson's `g_c`, eq. 3.6):
    /// `dκ/ds = [(C' × C''') / |C'|³ − 3 (C' × C'')(C'·C'') / |C'|⁵] / |C'|`.
    pub dcurvature_per_m2: f64,
}

impl PathSample {
    /// The unit normal `N_d = rot90(T_d)`, pointing to the path's left.
    #[inline]
    pub fn normal_in_world(&self) -> Vec2 {
        crate::rot90(self.tangent_in_world)
    }

    /// Signed lateral offset of `point` from this path point along the left
    /// normal, metres (positive to the left of the path's forward direction).
    #[inline]
    pub fn lateral_offset_m(&self, point: Vec2) -> f64 {
        (point - self.position_in_world).dot(&self.normal_in_world())
    }
}

/// A guide path: clamped B-spline (thesis note 15) with an arc-length table.
///
/// Construction validates the control points (≥ 2, finite, no consecutive
/// repeats), the length (> 1 µm) and the absence of cusps (the speed `|C'(u)|`
/// never falls below `1e-6 · L`), so every query has a well-defined tangent.
#[derive(Debug, Clone, PartialEq)]
pub struct GuidePath {
    spline: BSpline,
    table: ArcLengthTable,
}

impl GuidePath {
    /// Builds a guide path through `control_points` (metres, world frame).
    pub fn new(control_points: &[Vec2]) -> Result<Self, PathError> {
        let spline = BSpline::new(control_points)?;
        let table = ArcLengthTable::new(&spline);
        let length = table.length();
        if length.is_nan() || length <= 1e-6 {
            return Err(PathError::ZeroLength);
        }
        if !length.is_finite() {
            return Err(PathError::ZeroLength);
        }
        // Cusps and zero-speed points, analytically ([`BSpline::min_speed`]):
        // the mean speed over u ∈ [0, 1] is the length.
        let (speed, u) = spline.min_speed();
        if speed.is_nan() || speed < 1e-5 * length {
            let at = spline.eval(u, 0).c;
            let near_index = control_points
                .iter()
                .enumerate()
                .min_by(|a, b| (a.1 - at).norm().total_cmp(&(b.1 - at).norm()))
                .map_or(0, |(i, _)| i);
            return Err(PathError::Cusp { near_index });
        }
        Ok(Self { spline, table })
    }

    /// Builds a path from `[x, y]` pairs.
    pub fn from_xy(points: &[[f64; 2]]) -> Result<Self, PathError> {
        let v: Vec<Vec2> = points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        Self::new(&v)
    }

    /// The underlying B-spline.
    pub fn spline(&self) -> &BSpline {
        &self.spline
    }

    /// The control points, metres.
    pub fn control_points(&self) -> &[Vec2] {
        self.spline.control_points()
    }

    /// Total length `L` in metres.
    pub fn length_m(&self) -> f64 {
        self.table.length()
    }

    /// The path at arc length `s_m` (clamped to `[0, L]`).
    /// Cost O(log N) for the grid search plus a few evaluations.
    pub fn sample(&self, s_m: f64) -> PathSample {
        let s = if s_m.is_nan() { 0.0 } else { s_m };
        let u = self.table.u_of_s(&self.spline, s);
        self.sample_at_param_with_s(u, s.clamp(0.0, self.length_m()))
    }

    /// Position `R_d(s)`, metres.
    pub fn position(&self, s_m: f64) -> Vec2 {
        self.sample(s_m).position_in_world
    }

    /// Unit tangent `T_d(s)`.
    pub fn tangent(&self, s_m: f64) -> Vec2 {
        self.sample(s_m).tangent_in_world
    }

    /// Signed curvature `κ_d(s)`, 1/m.
    pub fn curvature(&self, s_m: f64) -> f64 {
        self.sample(s_m).curvature_per_m
    }

    /// The path at knot parameter `u ∈ [0, 1]`; O(1).
    pub fn sample_at_param(&self, u: f64) -> PathSample {
        self.sample_and_derivs_at_param(u).0
    }

    /// [`GuidePath::sample_at_param`] and the curve's derivatives at the
    /// (clamped) `u` it was computed from, `C`, `C'`, `C''`, `C'''`: the
    /// values `GuidePath::derivs(u, 3)` gives, bit for bit, without a second
    /// evaluation (the tracker's next step starts from them).
    pub(crate) fn sample_and_derivs_at_param(&self, u: f64) -> (PathSample, Derivs) {
        let u = u.clamp(0.0, 1.0);
        let s = self.table.s_of_u(&self.spline, u);
        self.sample_at_param_with_s_and_derivs(u, s)
    }

    /// The path `ds_m` metres of arc on from `from` (negative: back), in
    /// O(1): a step in the knot parameter from `from.u` and two Newton
    /// corrections on `s(u)` (more for long steps). Clamped to `[0, L]`. Used to integrate the
    /// desired point (Brent's planner, Fig. 3.9).
    pub fn advance(&self, from: &PathSample, ds_m: f64) -> PathSample {
        let target =
            (from.s_m + if ds_m.is_finite() { ds_m } else { 0.0 }).clamp(0.0, self.length_m());
        if target <= 0.0 {
            return self.sample_at_param(0.0);
        }
        if target >= self.length_m() {
            return self.sample_at_param(1.0);
        }
        let mut u = from.u;
        for _ in 0..6 {
            let s = self.table.s_of_u(&self.spline, u);
            let speed = self.speed(u).max(1e-12);
            let du = (target - s) / speed;
            u = (u + du).clamp(0.0, 1.0);
            if (du * speed).abs() < 1e-12 {
                break;
            }
        }
        self.sample_at_param(u)
    }

    #[inline]
    pub(crate) fn derivs(&self, u: f64, order: usize) -> Derivs {
        self.spline.eval(u, order)
    }

    #[inline]
    pub(crate) fn speed(&self, u: f64) -> f64 {
        self.spline.derivative(u, 1).norm()
    }

    pub(crate) fn table(&self) -> &ArcLengthTable {
        &self.table
    }

    fn sample_at_param_with_s(&self, u: f64, s_m: f64) -> PathSample {
        self.sample_at_param_with_s_and_derivs(u, s_m).0
    }

    /// The sample at `u` with arc length `s_m`, and the derivatives it was
    /// computed from.
    #[inline]
    fn sample_at_param_with_s_and_derivs(&self, u: f64, s_m: f64) -> (PathSample, Derivs) {
        let d = self.spline.eval(u, 3);
        let speed = d.d1.norm();
        let tangent = d.d1 / speed;
        let c12 = cross(d.d1, d.d2);
        let c13 = cross(d.d1, d.d3);
        let s3 = speed * speed * speed;
        let curvature = c12 / s3;
        let dk_du = c13 / s3 - 3.0 * c12 * d.d1.dot(&d.d2) / (s3 * speed * speed);
        let sample = PathSample {
            s_m,
            u,
            position_in_world: d.c,
            tangent_in_world: tangent,
            curvature_per_m: curvature,
            dcurvature_per_m2: dk_du / speed,
        };
        (sample, d)
    }
}
