//! Nearest point on the guide path: a global search for starts and resets,
//! and a local tracker for every control step (reading thesis note 9).

use crate::bspline::Derivs;
use crate::{GuidePath, PathSample, Vec2};

/// Newton iterations for the foot point `(C(u) − R)·C'(u) = 0` from `u0`,
/// each step limited to about 0.5 m of arc, `u` kept in `[lo, hi]`.
fn refine(path: &GuidePath, point: Vec2, u0: f64, lo: f64, hi: f64) -> f64 {
    refine_from(path, point, u0, None, lo, hi)
}

/// [`refine`] with the curve's derivatives at a known parameter, `(u, C(u),
/// C'(u), C''(u))`: the first iteration uses them instead of evaluating the
/// curve again when it starts at exactly that `u` (the same bits, one
/// evaluation fewer). Inlined into the tracker, so that they stay in
/// registers.
#[inline]
fn refine_from(
    path: &GuidePath,
    point: Vec2,
    u0: f64,
    known: Option<(f64, Derivs)>,
    lo: f64,
    hi: f64,
) -> f64 {
    let mut u = u0.clamp(lo, hi);
    let mut known = known.filter(|(at, _)| at.to_bits() == u.to_bits());
    for _ in 0..8 {
        let d = match known.take() {
            Some((_, d)) => d,
            None => path.derivs(u, 2),
        };
        let r = d.c - point;
        let g1 = r.dot(&d.d1);
        let speed2 = d.d1.norm_squared();
        let g2 = speed2 + r.dot(&d.d2);
        // Newton where the distance is locally convex, else a gradient step.
        let mut du = if g2 > 0.1 * speed2 {
            -g1 / g2
        } else {
            -g1 / speed2
        };
        let max_du = 0.5 / speed2.sqrt().max(1e-12);
        if !du.is_finite() {
            break; // far beyond the path's scale: keep the last estimate
        }
        du = du.clamp(-max_du, max_du);
        let next = (u + du).clamp(lo, hi);
        let moved = (next - u).abs() * speed2.sqrt();
        u = next;
        if moved < 1e-10 {
            break;
        }
    }
    u
}

impl GuidePath {
    /// The globally nearest point of the path to `point` (metres, world).
    ///
    /// Samples the whole arc-length grid (O(N), N ≥ 4 cells per span), keeps
    /// the local minima of the distance, refines the best four by Newton on
    /// `(C(u) − R)·C'(u) = 0` inside their cells and returns the closest. Use
    /// it at the start and on resets (section 4.3.3), not every step.
    pub fn nearest_global(&self, point: Vec2) -> PathSample {
        let table = self.table();
        let n = table.cells();
        let dist: Vec<f64> = (0..=n)
            .map(|j| (self.derivs(table.u_at(j), 0).c - point).norm_squared())
            .collect();
        let mut candidates: Vec<usize> = (0..=n)
            .filter(|&j| (j == 0 || dist[j] <= dist[j - 1]) && (j == n || dist[j] <= dist[j + 1]))
            .collect();
        candidates.sort_by(|&a, &b| dist[a].total_cmp(&dist[b]));
        let mut best: Option<(f64, f64)> = None;
        for &j in candidates.iter().take(4) {
            let lo = table.u_at(j.saturating_sub(1));
            let hi = table.u_at((j + 1).min(n));
            let u = refine(self, point, table.u_at(j), lo, hi);
            let d = (self.derivs(u, 0).c - point).norm_squared();
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, u));
            }
        }
        let u = best.map_or(0.0, |(_, u)| u);
        self.sample_at_param(u)
    }
}

impl GuidePath {
    /// The nearest point of the path to `point` within `window_m` of arc
    /// either side of `around_s_m`: the grid cells of that stretch sampled,
    /// the best four local minima refined by Newton, the closest returned.
    ///
    /// Allocation-free and bounded: its cost grows with the window (about
    /// 4 cells per span), not with the path. For resets (section 4.3.3),
    /// where the nearest point is near the desired point it replaces; the
    /// whole-path [`GuidePath::nearest_global`] is for the start and for an
    /// explicit request.
    pub fn nearest_in_window(&self, point: Vec2, around_s_m: f64, window_m: f64) -> PathSample {
        let table = self.table();
        let w = if window_m.is_finite() {
            window_m.max(0.0)
        } else {
            0.0
        };
        let j0 = table.cell_of_s(around_s_m - w);
        let j1 = (table.cell_of_s(around_s_m + w) + 1).min(table.cells());
        let d2 = |j: usize| (self.derivs(table.u_at(j), 0).c - point).norm_squared();
        // The four best local minima, kept in a fixed array.
        let mut best: [(f64, usize); 4] = [(f64::INFINITY, j0); 4];
        let (mut prev, mut here) = (f64::INFINITY, d2(j0));
        for j in j0..=j1 {
            let next = if j < j1 { d2(j + 1) } else { f64::INFINITY };
            if here <= prev && here <= next {
                if let Some(slot) = best
                    .iter_mut()
                    .max_by(|a, b| a.0.total_cmp(&b.0))
                    .filter(|slot| here < slot.0)
                {
                    *slot = (here, j);
                }
            }
            prev = here;
            here = next;
        }
        let mut out: Option<(f64, f64)> = None;
        for &(d, j) in &best {
            if !d.is_finite() {
                continue;
            }
            let lo = table.u_at(j.saturating_sub(1).max(j0));
            let hi = table.u_at((j + 1).min(j1));
            let u = refine(self, point, table.u_at(j), lo, hi);
            let d = (self.derivs(u, 0).c - point).norm_squared();
            if out.is_none_or(|(bd, _)| d < bd) {
                out = Some((d, u));
            }
        }
        self.sample_at_param(out.map_or(table.u_at(j0), |(_, u)| u))
    }
}

/// Local nearest-point tracking from the previous desired point.
///
/// Each call runs a few Newton steps on the foot-point condition
/// `(C(u) − R)·C'(u) = 0` starting from the last parameter, never moving
/// more than `window_m` of arc. The cost per call is constant (no search over
/// the control points), and because it follows the path continuously it does
/// not jump to another branch of a U-turn or a loop that passes near itself
/// (thesis note 9). The result is the perpendicular projection `l ⟂ T_d` of
/// chapter 3 wherever that exists; past an end it stays at the end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathTracker {
    current: PathSample,
    /// The curve's derivatives at `current.u` when [`PathTracker::track`]
    /// computed them for the sample (the values a new evaluation there
    /// gives, bit for bit): the next call's speed and first Newton step
    /// start from them. `None` after [`PathTracker::new`] and
    /// [`PathTracker::reset`].
    derivs_at_current: Option<Derivs>,
}

impl PathTracker {
    /// Starts tracking at `start` (usually from [`GuidePath::nearest_global`]).
    pub fn new(start: PathSample) -> Self {
        Self {
            current: start,
            derivs_at_current: None,
        }
    }

    /// Starts at the global nearest point of `point`.
    pub fn at_nearest(path: &GuidePath, point: Vec2) -> Self {
        Self::new(path.nearest_global(point))
    }

    /// The current desired point.
    pub fn current(&self) -> &PathSample {
        &self.current
    }

    /// Moves the desired point to the local projection of `point`, searching
    /// at most `window_m` (metres of arc, > 0) from the last one; returns it.
    /// `hint_ds_m` is the expected advance (e.g. `s_d' · ds`), used as the
    /// Newton start.
    pub fn track(
        &mut self,
        path: &GuidePath,
        point: Vec2,
        hint_ds_m: f64,
        window_m: f64,
    ) -> PathSample {
        let window = if window_m.is_finite() && window_m > 0.0 {
            window_m
        } else {
            0.5
        };
        let u0 = self.current.u;
        let known = self.derivs_at_current.map(|d| (u0, d));
        let speed = known
            .map_or_else(|| path.speed(u0), |(_, d)| d.d1.norm())
            .max(1e-12);
        let hint = if hint_ds_m.is_finite() {
            hint_ds_m.clamp(-window, window)
        } else {
            0.0
        };
        let start = (u0 + hint / speed).clamp(0.0, 1.0);
        // Keep within the window around the *previous* point.
        let du_w = window / speed;
        let lo = (u0 - du_w).max(0.0);
        let hi = (u0 + du_w).min(1.0);
        let u = refine_from(path, point, start, known, lo, hi);
        let (sample, derivs) = path.sample_and_derivs_at_param(u);
        self.current = sample;
        self.derivs_at_current = Some(derivs);
        self.current
    }

    /// Replaces the desired point (a reset, section 4.3.3).
    pub fn reset(&mut self, sample: PathSample) {
        self.current = sample;
        self.derivs_at_current = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sample_and_its_derivatives_are_the_bits_of_separate_evaluations() {
        let pts: Vec<Vec2> = (0..50)
            .map(|i| Vec2::new(i as f64, ((i * 7919) % 13) as f64 * 0.3))
            .collect();
        let p = GuidePath::new(&pts).unwrap();
        let us = (0..=5000).map(|i| i as f64 / 5000.0).chain([
            -0.5,
            -0.0,
            1.5,
            0.123_456_789,
            1.0 - f64::EPSILON,
        ]);
        for u in us {
            let (sample, d) = p.sample_and_derivs_at_param(u);
            assert_eq!(sample, p.sample_at_param(u), "u {u}");
            let want = p.derivs(u.clamp(0.0, 1.0), 3);
            for (got, want) in [
                (d.c, want.c),
                (d.d1, want.d1),
                (d.d2, want.d2),
                (d.d3, want.d3),
            ] {
                assert_eq!(got.x.to_bits(), want.x.to_bits(), "u {u}");
                assert_eq!(got.y.to_bits(), want.y.to_bits(), "u {u}");
            }
            // The tracker's speed: |C'| from the kept derivatives is the
            // value the path's own speed query gives.
            let at = u.clamp(0.0, 1.0);
            assert_eq!(d.d1.norm().to_bits(), p.speed(at).to_bits(), "u {u}");
            let second = p.derivs(at, 2);
            assert_eq!((second.c, second.d1, second.d2), (d.c, d.d1, d.d2));
        }
    }
}
