//! The search's footprint check: points round the chair's rectangle
//! against the distance field.

use crate::distance_field::DistanceField;
use crate::pose::PlanPose;
use cwa_world::Footprint;

/// The most spacing of the points round the rectangle, m.
const SPACING_M: f64 = 0.025;

/// The rectangle's outline as points in the chair's frame (VCP at the
/// origin, x forward).
pub(crate) struct Probe {
    points: Vec<[f64; 2]>,
    offset_m: f64,
    half_width_m: f64,
    reach_m: f64,
    need_m: f64,
}

impl Probe {
    /// Points every ≤ 2.5 cm round the footprint; `need_m` the distance
    /// each must keep (the margin and the search's slack). Between two
    /// points `h` apart each `≥ need` from everything blocked, the outline
    /// keeps `√(need² − h²/4)` (≥ need − 1.3 mm at 6 cm).
    pub(crate) fn new(footprint: &Footprint, need_m: f64) -> Self {
        let (a, b) = (0.5 * footprint.length_m, 0.5 * footprint.width_m);
        let mut points = Vec::new();
        let corners = [(a, b), (-a, b), (-a, -b), (a, -b)];
        for e in 0..4 {
            let (p, q) = (corners[e], corners[(e + 1) % 4]);
            let len = (q.0 - p.0).hypot(q.1 - p.1);
            let n = (len / SPACING_M).ceil().max(1.0) as usize;
            for k in 0..n {
                let t = k as f64 / n as f64;
                points.push([
                    footprint.offset_m + p.0 + t * (q.0 - p.0),
                    p.1 + t * (q.1 - p.1),
                ]);
            }
        }
        Self {
            points,
            offset_m: footprint.offset_m,
            half_width_m: b,
            reach_m: a.hypot(b),
            need_m,
        }
    }

    /// Whether the footprint at `pose` (grid frame) keeps the distance.
    pub(crate) fn clear(&self, field: &DistanceField, pose: &PlanPose) -> bool {
        let (s, c) = pose.yaw_rad.sin_cos();
        let centre = [pose.x_m + self.offset_m * c, pose.y_m + self.offset_m * s];
        let dc = field.at(centre);
        if dc >= self.reach_m + self.need_m + 0.01 {
            return true;
        }
        // The disc of the half-width round the centre lies in the rectangle.
        if dc < self.half_width_m + self.need_m - 0.01 {
            return false;
        }
        self.points.iter().all(|p| {
            let q = [
                pose.x_m + c * p[0] - s * p[1],
                pose.y_m + s * p[0] + c * p[1],
            ];
            field.at(q) >= self.need_m
        })
    }
}
