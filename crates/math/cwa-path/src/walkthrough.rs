//! Walk-through programming (section 3.4, Fig. 3.5): a driven trail
//! becomes a guide path's control points, and a deviation driven in
//! Elastic Mode renews an existing path.
//!
//! The thesis's method takes recorded positions as control points; they
//! are thinned by distance first ([`thin_by_distance`]), so that the
//! designer gets a few points to edit. A least-squares fit
//! ([`crate::fit::fit_polyline`]) is the alternative.

use crate::{GuidePath, PathError, Vec2};

/// The most control points walk-through programming makes (thinned or
/// sampled along the path).
pub const MAX_POINTS: usize = 100_000;

/// The points of `trail` at least `every_m` apart, walking along it: the
/// first point, then each point whose distance from the last kept one is
/// `≥ every_m`, and the last point (replacing the last kept one if that is
/// nearer than `every_m / 2`, so that the ends are kept and no two kept
/// points crowd). Non-finite points are an error naming their index;
/// `every_m` must be positive and finite.
pub fn thin_by_distance(trail: &[Vec2], every_m: f64) -> Result<Vec<Vec2>, PathError> {
    if !(every_m.is_finite() && every_m > 0.0) {
        return Err(PathError::Fit(format!(
            "every_m must be positive and finite, got {every_m}"
        )));
    }
    for (index, p) in trail.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(PathError::NonFinite {
                index,
                x: p.x,
                y: p.y,
            });
        }
    }
    let Some((&first, rest)) = trail.split_first() else {
        return Ok(Vec::new());
    };
    let mut kept = vec![first];
    for &p in rest {
        if let Some(&last) = kept.last() {
            if (p - last).norm() >= every_m {
                kept.push(p);
            }
        }
    }
    if let Some(&end) = trail.last() {
        let n = kept.len();
        if n >= 2 && (kept[n - 1] - end).norm() < 0.5 * every_m {
            kept[n - 1] = end;
        } else if kept[n - 1] != end {
            kept.push(end);
        }
    }
    kept.dedup();
    Ok(kept)
}

/// Renews `path` with a deviation driven from it (Fig. 3.5c–d): the path
/// up to the point nearest the deviation's first sample, the deviation,
/// and the path on from the point nearest its last sample, all thinned to
/// `every_m`. The result is a list of control points (validate it with
/// [`GuidePath::new`]). A deviation that ends before it starts along the
/// path (driven backwards) is taken in reverse.
pub fn renew(path: &GuidePath, deviation: &[Vec2], every_m: f64) -> Result<Vec<Vec2>, PathError> {
    let dev = thin_by_distance(deviation, every_m)?;
    let (Some(&a), Some(&b)) = (dev.first(), dev.last()) else {
        return Err(PathError::Fit("the deviation has no point".into()));
    };
    let mut s_a = path.nearest_global(a).s_m;
    let mut s_b = path.nearest_global(b).s_m;
    let mut dev = dev;
    if s_b < s_a {
        std::mem::swap(&mut s_a, &mut s_b);
        dev.reverse();
    }
    // The path's parts are sampled every `every_m`: bounded, so that a
    // tiny spacing on a long path is refused rather than filling memory.
    let samples = (path.length_m() / every_m).ceil();
    if samples > MAX_POINTS as f64 {
        return Err(PathError::Fit(format!(
            "every_m = {every_m} m would make {samples:.0} points along the {:.1} m path; at most {MAX_POINTS}",
            path.length_m()
        )));
    }
    let along = |from: f64, to: f64| -> Vec<Vec2> {
        let n = ((to - from) / every_m).floor().max(0.0) as usize;
        (0..n)
            .map(|k| path.position(from + k as f64 * every_m))
            .collect()
    };
    let mut points = along(0.0, s_a - 0.5 * every_m);
    points.extend(dev);
    let tail_from = s_b + every_m;
    let mut tail: Vec<Vec2> = along(tail_from, path.length_m());
    tail.push(path.position(path.length_m()));
    if tail_from < path.length_m() {
        points.extend(tail);
    } else if let Some(&end) = tail.last() {
        if points
            .last()
            .is_none_or(|&p| (p - end).norm() >= 0.5 * every_m)
        {
            points.push(end);
        }
    }
    points.dedup();
    Ok(points)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_tiny_spacing_on_a_long_path_is_refused_not_an_allocation() {
        let path = GuidePath::from_xy(&[[0.0, 0.0], [50.0, 0.0], [100.0, 0.0]]).unwrap();
        let dev = [
            Vec2::new(40.0, 0.5),
            Vec2::new(50.0, 1.0),
            Vec2::new(60.0, 0.5),
        ];
        let e = renew(&path, &dev, 1e-10).unwrap_err().to_string();
        assert!(e.contains("at most 100000"), "{e}");
        assert!(renew(&path, &dev, 0.5).is_ok());
    }

    use super::*;

    #[test]
    fn thinning_keeps_the_ends_and_spaces_the_rest() {
        let trail: Vec<Vec2> = (0..=100).map(|i| Vec2::new(i as f64 * 0.01, 0.0)).collect();
        let kept = thin_by_distance(&trail, 0.295).unwrap();
        // 0, 0.3, 0.6, 0.9, then the end 1.0 replaces 0.9 (0.1 from it,
        // nearer than half the spacing).
        let xs: Vec<f64> = kept.iter().map(|p| (p.x * 100.0).round() / 100.0).collect();
        assert_eq!(xs, vec![0.0, 0.3, 0.6, 1.0]);
        assert!(thin_by_distance(&trail, 0.0).is_err());
        let bad = [Vec2::new(0.0, 0.0), Vec2::new(f64::NAN, 1.0)];
        assert!(matches!(
            thin_by_distance(&bad, 0.5),
            Err(PathError::NonFinite { index: 1, .. })
        ));
        // Standing still is one point.
        assert_eq!(
            thin_by_distance(&[Vec2::new(1.0, 1.0); 5], 0.5)
                .unwrap()
                .len(),
            1
        );
    }

    #[test]
    fn a_deviation_renews_the_middle_of_a_path() {
        let path = GuidePath::new(&[
            Vec2::new(0.0, 0.0),
            Vec2::new(4.0, 0.0),
            Vec2::new(8.0, 0.0),
            Vec2::new(12.0, 0.0),
        ])
        .unwrap();
        // A bump to y = 1 between x = 4 and x = 8, sampled every 5 cm.
        let dev: Vec<Vec2> = (0..=80)
            .map(|i| {
                let x = 4.0 + i as f64 * 0.05;
                Vec2::new(x, (std::f64::consts::PI * (x - 4.0) / 4.0).sin())
            })
            .collect();
        let pts = renew(&path, &dev, 0.5).unwrap();
        let renewed = GuidePath::new(&pts).unwrap();
        // Ends as before; the middle follows the bump (checked against the
        // bump's own formula, sampled densely, not against `renew`).
        assert!((pts[0] - Vec2::new(0.0, 0.0)).norm() < 1e-9);
        assert!((pts[pts.len() - 1] - Vec2::new(12.0, 0.0)).norm() < 1e-9);
        let mid = renewed.nearest_global(Vec2::new(6.0, 1.0));
        assert!(
            (mid.position_in_world - Vec2::new(6.0, 1.0)).norm() < 0.1,
            "{mid:?}"
        );
        let before = renewed.nearest_global(Vec2::new(2.0, 0.0));
        assert!((before.position_in_world - Vec2::new(2.0, 0.0)).norm() < 0.05);
        // Driven backwards: the same ends and the same bump.
        let mut back = dev.clone();
        back.reverse();
        let rev = renew(&path, &back, 0.5).unwrap();
        assert!((rev[0] - Vec2::new(0.0, 0.0)).norm() < 1e-9);
        let rev = GuidePath::new(&rev).unwrap();
        let mid = rev.nearest_global(Vec2::new(6.0, 1.0));
        assert!((mid.position_in_world - Vec2::new(6.0, 1.0)).norm() < 0.1);
    }
}
