//! Dubins curves: the shortest forward path between two poses with
//! curvature at most `1/ρ` (Dubins 1957), one of six words of three
//! segments (arcs L, R of radius ρ and straights S), by the closed forms
//! of Shkel and Lumelsky (2001). Every candidate's end is integrated and
//! compared with the goal, so a word that does not reach it is dropped.

use crate::pose::PlanPose;
use std::f64::consts::TAU;

/// A segment's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Seg {
    /// A left (counter-clockwise) arc.
    L,
    /// A straight.
    S,
    /// A right arc.
    R,
}

/// A Dubins path: three segments and their lengths in units of ρ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Dubins {
    pub(crate) start: PlanPose,
    pub(crate) radius_m: f64,
    pub(crate) segs: [(Seg, f64); 3],
}

fn m2pi(a: f64) -> f64 {
    a.rem_euclid(TAU)
}

/// The pose `len` (units of ρ) along `seg` from `p`.
pub(crate) fn step(p: &PlanPose, seg: Seg, len: f64, radius_m: f64) -> PlanPose {
    let (s0, c0) = p.yaw_rad.sin_cos();
    match seg {
        Seg::S => PlanPose {
            x_m: p.x_m + radius_m * len * c0,
            y_m: p.y_m + radius_m * len * s0,
            yaw_rad: p.yaw_rad,
        },
        Seg::L => {
            let (s1, c1) = (p.yaw_rad + len).sin_cos();
            PlanPose {
                x_m: p.x_m + radius_m * (s1 - s0),
                y_m: p.y_m + radius_m * (c0 - c1),
                yaw_rad: p.yaw_rad + len,
            }
        }
        Seg::R => {
            let (s1, c1) = (p.yaw_rad - len).sin_cos();
            PlanPose {
                x_m: p.x_m + radius_m * (s0 - s1),
                y_m: p.y_m + radius_m * (c1 - c0),
                yaw_rad: p.yaw_rad - len,
            }
        }
    }
}

impl Dubins {
    /// Length, m.
    pub(crate) fn length_m(&self) -> f64 {
        self.radius_m * self.segs.iter().map(|s| s.1).sum::<f64>()
    }

    /// The pose at arc length `s_m` (clamped).
    pub(crate) fn at(&self, s_m: f64) -> PlanPose {
        let mut left = (s_m / self.radius_m).max(0.0);
        let mut p = self.start;
        for &(seg, len) in &self.segs {
            let l = left.min(len);
            p = step(&p, seg, l, self.radius_m);
            left -= l;
            if left <= 0.0 {
                break;
            }
        }
        p
    }

    /// The shortest Dubins path from `a` to `b` with radius `radius_m`, or
    /// `None` when no word reaches `b` (not for finite poses and ρ > 0).
    pub(crate) fn shortest(a: &PlanPose, b: &PlanPose, radius_m: f64) -> Option<Self> {
        let dx = (b.x_m - a.x_m) / radius_m;
        let dy = (b.y_m - a.y_m) / radius_m;
        let d = dx.hypot(dy);
        let th = if d > 0.0 { dy.atan2(dx) } else { 0.0 };
        let al = m2pi(a.yaw_rad - th);
        let be = m2pi(b.yaw_rad - th);
        let (sa, ca) = al.sin_cos();
        let (sb, cb) = be.sin_cos();
        let cab = (al - be).cos();
        let mut best: Option<Self> = None;
        let mut consider = |segs: [(Seg, f64); 3]| {
            if segs.iter().any(|s| !(s.1.is_finite() && s.1 >= 0.0)) {
                return;
            }
            let c = Self {
                start: *a,
                radius_m,
                segs,
            };
            let e = c.at(c.length_m());
            let heading_err = crate::pose::wrap(e.yaw_rad - b.yaw_rad).abs();
            if (e.x_m - b.x_m).hypot(e.y_m - b.y_m) > 1e-6 * radius_m.max(1.0) || heading_err > 1e-6
            {
                return;
            }
            if best.as_ref().is_none_or(|o| c.length_m() < o.length_m()) {
                best = Some(c);
            }
        };
        // LSL
        let p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb);
        if p2 >= -1e-9 {
            let tmp = (cb - ca).atan2(d + sa - sb);
            consider([
                (Seg::L, m2pi(tmp - al)),
                (Seg::S, p2.max(0.0).sqrt()),
                (Seg::L, m2pi(be - tmp)),
            ]);
        }
        // RSR
        let p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa);
        if p2 >= -1e-9 {
            let tmp = (ca - cb).atan2(d - sa + sb);
            consider([
                (Seg::R, m2pi(al - tmp)),
                (Seg::S, p2.max(0.0).sqrt()),
                (Seg::R, m2pi(tmp - be)),
            ]);
        }
        // LSR
        let p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb);
        if p2 >= -1e-9 {
            let p = p2.max(0.0).sqrt();
            let tmp = (-ca - cb).atan2(d + sa + sb) - (-2.0f64).atan2(p);
            consider([
                (Seg::L, m2pi(tmp - al)),
                (Seg::S, p),
                (Seg::R, m2pi(tmp - be)),
            ]);
        }
        // RSL
        let p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb);
        if p2 >= -1e-9 {
            let p = p2.max(0.0).sqrt();
            let tmp = (ca + cb).atan2(d - sa - sb) - 2.0f64.atan2(p);
            consider([
                (Seg::R, m2pi(al - tmp)),
                (Seg::S, p),
                (Seg::L, m2pi(be - tmp)),
            ]);
        }
        // RLR
        let c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0;
        if c.abs() <= 1.0 + 1e-9 {
            let p = m2pi(TAU - c.clamp(-1.0, 1.0).acos());
            let t = m2pi(al - (ca - cb).atan2(d - sa + sb) + p / 2.0);
            consider([(Seg::R, t), (Seg::L, p), (Seg::R, m2pi(al - be - t + p))]);
        }
        // LRL
        let c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0;
        if c.abs() <= 1.0 + 1e-9 {
            let p = m2pi(TAU - c.clamp(-1.0, 1.0).acos());
            let t = m2pi(-al - (ca - cb).atan2(d + sa - sb) + p / 2.0);
            consider([(Seg::L, t), (Seg::R, p), (Seg::L, m2pi(be - al - t + p))]);
        }
        best
    }
}

/// The length of the shortest forward path from `from` to `to` whose
/// curvature is at most `1 / radius_m` (m; the Dubins length, a lower
/// bound of any forward path with that bound, obstacles aside);
/// `f64::INFINITY` for a non-finite pose or a radius not > 0.
pub fn dubins_length_m(from: &PlanPose, to: &PlanPose, radius_m: f64) -> f64 {
    if !(from.is_finite() && to.is_finite() && radius_m.is_finite() && radius_m > 0.0) {
        return f64::INFINITY;
    }
    Dubins::shortest(from, to, radius_m).map_or(f64::INFINITY, |d| d.length_m())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_ahead_goal_is_its_distance() {
        let a = PlanPose::from_deg(0.0, 0.0, 0.0);
        let b = PlanPose::from_deg(3.0, 0.0, 0.0);
        assert!((dubins_length_m(&a, &b, 1.0) - 3.0).abs() < 1e-9);
    }

    #[test]
    fn a_u_turn_is_half_a_circle() {
        let a = PlanPose::from_deg(0.0, 0.0, 0.0);
        let b = PlanPose::from_deg(0.0, 2.0, 180.0);
        assert!((dubins_length_m(&a, &b, 1.0) - std::f64::consts::PI).abs() < 1e-9);
    }

    #[test]
    fn a_quarter_turn_is_a_quarter_circle_and_mirrors_agree() {
        let a = PlanPose::from_deg(0.0, 0.0, 0.0);
        let b = PlanPose::from_deg(1.0, 1.0, 90.0);
        assert!((dubins_length_m(&a, &b, 1.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        // Mirrored in y, the same length; every path reaches its goal and
        // is no shorter than the straight line.
        for (x, y, deg) in [
            (0.5, 0.3, 170.0),
            (-2.0, 1.0, 45.0),
            (4.0, -3.0, -100.0),
            (0.0, 0.0, 180.0),
        ] {
            let b = PlanPose::from_deg(x, y, deg);
            let m = PlanPose::from_deg(x, -y, -deg);
            let (l, lm) = (dubins_length_m(&a, &b, 1.0), dubins_length_m(&a, &m, 1.0));
            assert!((l - lm).abs() < 1e-9, "{l} vs {lm}");
            assert!(l >= x.hypot(y));
            let d = Dubins::shortest(&a, &b, 1.0).unwrap();
            let e = d.at(d.length_m());
            assert!((e.x_m - b.x_m).hypot(e.y_m - b.y_m) < 1e-6);
        }
        assert_eq!(dubins_length_m(&a, &b, 0.0), f64::INFINITY);
    }
}

#[cfg(test)]
mod coverage {
    use super::*;

    #[test]
    fn every_word_is_found_for_a_spread_of_poses() {
        let mut none = 0;
        let mut words = std::collections::BTreeMap::new();
        for i in 0..40 {
            for k in 0..36 {
                let b = PlanPose {
                    x_m: (i as f64 * 0.37).sin() * 3.0,
                    y_m: (i as f64 * 0.91).cos() * 3.0,
                    yaw_rad: (k as f64 * 10.0).to_radians(),
                };
                let a = PlanPose::from_deg(0.0, 0.0, 0.0);
                match Dubins::shortest(&a, &b, 1.0) {
                    None => none += 1,
                    Some(d) => {
                        *words
                            .entry(format!("{:?}", d.segs.map(|s| s.0)))
                            .or_insert(0) += 1
                    }
                }
            }
        }
        assert_eq!(none, 0, "{words:?}");
    }
}
