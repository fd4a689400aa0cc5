//! The chair's footprint as an oriented rectangle, and its exact distance
//! to an axis-aligned cell square.

use crate::pose::PlanPose;
use cwa_world::Footprint;

/// An oriented rectangle: centre, unit axis along its length, half-sides.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Centre, m.
    pub centre: [f64; 2],
    /// `(cos θ, sin θ)` of its length axis.
    pub axis: [f64; 2],
    /// Half the length, m.
    pub half_length_m: f64,
    /// Half the width, m.
    pub half_width_m: f64,
}

impl Rect {
    /// The footprint at `pose`: centre `p + offset·(cos θ, sin θ)`.
    pub fn of_footprint(footprint: &Footprint, pose: &PlanPose) -> Self {
        let (s, c) = pose.yaw_rad.sin_cos();
        Self {
            centre: [
                pose.x_m + footprint.offset_m * c,
                pose.y_m + footprint.offset_m * s,
            ],
            axis: [c, s],
            half_length_m: 0.5 * footprint.length_m,
            half_width_m: 0.5 * footprint.width_m,
        }
    }

    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let [c, s] = self.axis;
        let (a, b) = (self.half_length_m, self.half_width_m);
        let [x, y] = self.centre;
        [(a, b), (-a, b), (-a, -b), (a, -b)].map(|(u, v)| [x + u * c - v * s, y + u * s + v * c])
    }

    /// Half-extents of the axis-aligned box round it, m.
    pub fn half_extents(&self) -> [f64; 2] {
        let (c, s) = (self.axis[0].abs(), self.axis[1].abs());
        let (a, b) = (self.half_length_m, self.half_width_m);
        [a * c + b * s, a * s + b * c]
    }

    /// Distance from `p` to the rectangle (0 inside), m: in its frame,
    /// `hypot(max(|u| − a, 0), max(|v| − b, 0))`.
    pub fn distance_to_point(&self, p: [f64; 2]) -> f64 {
        let (dx, dy) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        let [c, s] = self.axis;
        let u = c * dx + s * dy;
        let v = -s * dx + c * dy;
        let eu = (u.abs() - self.half_length_m).max(0.0);
        let ev = (v.abs() - self.half_width_m).max(0.0);
        eu.hypot(ev)
    }
}

/// The exact distance between `rect` and the square `[x0, x0 + side] ×
/// [y0, y0 + side]` (m; 0 when they overlap, by the separating-axis test on
/// the four edge normals). Between two disjoint convex polygons the
/// nearest points include a vertex of one of them, so the distance is the
/// least of the eight vertex-to-polygon distances.
pub fn rect_square_distance_m(rect: &Rect, x0: f64, y0: f64, side: f64) -> f64 {
    let sq = [
        [x0, y0],
        [x0 + side, y0],
        [x0 + side, y0 + side],
        [x0, y0 + side],
    ];
    let rc = rect.corners();
    if overlap(rect, &rc, x0, y0, side, &sq) {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for p in &sq {
        best = best.min(rect.distance_to_point(*p));
    }
    for p in &rc {
        let dx = (x0 - p[0]).max(p[0] - x0 - side).max(0.0);
        let dy = (y0 - p[1]).max(p[1] - y0 - side).max(0.0);
        best = best.min(dx.hypot(dy));
    }
    best
}

fn overlap(
    rect: &Rect,
    rc: &[[f64; 2]; 4],
    x0: f64,
    y0: f64,
    side: f64,
    sq: &[[f64; 2]; 4],
) -> bool {
    let [c, s] = rect.axis;
    let span = |pts: &[[f64; 2]; 4], n: [f64; 2]| {
        pts.iter()
            .map(|p| p[0] * n[0] + p[1] * n[1])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
                (lo.min(d), hi.max(d))
            })
    };
    let (rx, ry) = (span(rc, [1.0, 0.0]), span(rc, [0.0, 1.0]));
    if rx.1 <= x0 || rx.0 >= x0 + side || ry.1 <= y0 || ry.0 >= y0 + side {
        return false;
    }
    for n in [[c, s], [-s, c]] {
        let (a, b) = (span(rc, n), span(sq, n));
        if a.1 <= b.0 || b.1 <= a.0 {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x: f64, y: f64, deg: f64) -> Rect {
        Rect::of_footprint(&Footprint::default(), &PlanPose::from_deg(x, y, deg))
    }

    #[test]
    fn an_axis_aligned_rectangle_is_its_gap_from_the_square() {
        // 1.1 × 0.65 at the origin: the square 0.1 beyond its front edge.
        let r = rect(0.0, 0.0, 0.0);
        assert!((rect_square_distance_m(&r, 0.65, -0.05, 0.05) - 0.1).abs() < 1e-12);
        // Diagonal from the front-left corner (0.55, 0.325) by (0.03, 0.04).
        let d = rect_square_distance_m(&r, 0.58, 0.365, 0.05);
        assert!((d - 0.05).abs() < 1e-12, "{d}");
        assert_eq!(rect_square_distance_m(&r, 0.5, 0.3, 0.05), 0.0);
    }

    #[test]
    fn a_turned_rectangle_matches_a_dense_sampling_of_both_boundaries() {
        let r = rect(1.0, 2.0, 33.0);
        for (x0, y0) in [(1.7, 2.4), (0.2, 2.5), (1.6, 1.4), (1.2, 2.7)] {
            let side = 0.05;
            let mut best = f64::INFINITY;
            let n = 400;
            let c = r.corners();
            for e in 0..4 {
                let (p, q) = (c[e], c[(e + 1) % 4]);
                for k in 0..=n {
                    let t = k as f64 / n as f64;
                    let a = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
                    for m in 0..=n {
                        let u = m as f64 / n as f64 * side;
                        for b in [
                            [x0 + u, y0],
                            [x0 + u, y0 + side],
                            [x0, y0 + u],
                            [x0 + side, y0 + u],
                        ] {
                            best = best.min((a[0] - b[0]).hypot(a[1] - b[1]));
                        }
                    }
                }
            }
            let got = rect_square_distance_m(&r, x0, y0, side);
            assert!((got - best).abs() < 2e-3, "({x0}, {y0}): {got} vs {best}");
        }
    }
}
