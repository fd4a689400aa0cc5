//! Nearest point: global search, local tracking, U-turns and loops (thesis note 9).

use cwa_path::builder::{straight, u_turn, PathBuilder};
use cwa_path::{GuidePath, PathTracker, Vec2};
use proptest::prelude::*;
use std::f64::consts::PI;

#[test]
fn global_nearest_on_a_straight() {
    let p = straight(10.0).unwrap();
    let n = p.nearest_global(Vec2::new(3.3, 0.7));
    assert!((n.s_m - 3.3).abs() < 1e-6, "{}", n.s_m);
    assert!((n.lateral_offset_m(Vec2::new(3.3, 0.7)) - 0.7).abs() < 1e-6);
    // Beyond the end: the end point.
    let e = p.nearest_global(Vec2::new(12.0, 0.0));
    assert!((e.s_m - 10.0).abs() < 1e-9);
}

#[test]
fn global_nearest_picks_the_right_leg_of_a_u_turn() {
    let p = u_turn(10.0, 1.0).unwrap(); // legs at y = 0 and y ≈ 2
    let low = p.nearest_global(Vec2::new(5.0, 0.9));
    let high = p.nearest_global(Vec2::new(5.0, 1.1));
    assert!(low.position_in_world.y < 0.1, "{:?}", low.position_in_world);
    assert!(
        high.position_in_world.y > 1.9,
        "{:?}",
        high.position_in_world
    );
}

#[test]
fn tracker_does_not_jump_to_the_other_leg_of_a_u_turn() {
    let p = u_turn(10.0, 1.0).unwrap();
    let mut tr = PathTracker::at_nearest(&p, Vec2::new(0.0, 0.0));
    // Drive along y = 1.2 (closer to the upper leg!) from x = 0 to 8 while
    // the tracker follows the lower leg.
    let mut last_s = 0.0;
    for k in 0..=800 {
        let x = k as f64 * 0.01;
        let sample = tr.track(&p, Vec2::new(x, 1.2), 0.01, 0.5);
        assert!(
            sample.position_in_world.y < 0.05,
            "jumped at x={x}: {:?}",
            sample.position_in_world
        );
        assert!(sample.s_m >= last_s - 1e-9);
        last_s = sample.s_m;
    }
    assert!((last_s - 8.0).abs() < 0.01, "{last_s}");
    // The global search would have jumped.
    assert!(p.nearest_global(Vec2::new(8.0, 1.2)).position_in_world.y > 1.9);
}

#[test]
fn tracker_follows_a_loop_that_crosses_itself() {
    // A figure with a full loop: straight, 360° left turn, straight on.
    let p = PathBuilder::new()
        .straight(5.0)
        .left_turn(2.0, 2.0 * PI)
        .straight(5.0)
        .build()
        .unwrap();
    let mut tr = PathTracker::at_nearest(&p, Vec2::new(0.0, 0.0));
    let l = p.length_m();
    let mut s = 0.0;
    while s < l {
        s += 0.02;
        let target = p.sample(s);
        let got = tr.track(
            &p,
            target.position_in_world + target.normal_in_world() * 0.3,
            0.02,
            0.5,
        );
        assert!(
            (got.s_m - s.min(l)).abs() < 0.02,
            "at s={s} got {}",
            got.s_m
        );
    }
}

fn random_path() -> impl Strategy<Value = GuidePath> {
    prop::collection::vec((-0.6f64..0.6, 1.0f64..3.0), 3..12).prop_filter_map(
        "valid path",
        |steps| {
            let mut pts = vec![Vec2::new(0.0, 0.0)];
            let mut h: f64 = 0.0;
            for (dh, len) in steps {
                h += dh;
                let last = pts[pts.len() - 1];
                pts.push(last + Vec2::new(h.cos(), h.sin()) * len);
            }
            GuidePath::new(&pts).ok()
        },
    )
}

proptest! {
    #[test]
    fn projection_is_idempotent(path in random_path(), frac in 0.05f64..0.95, off in -0.5f64..0.5) {
        let base = path.sample(frac * path.length_m());
        let point = base.position_in_world + base.normal_in_world() * off;
        let once = path.nearest_global(point);
        let twice = path.nearest_global(once.position_in_world);
        prop_assert!((once.s_m - twice.s_m).abs() < 1e-6, "{} vs {}", once.s_m, twice.s_m);
        let mut tr = PathTracker::new(once);
        let again = tr.track(&path, point, 0.0, 0.5);
        prop_assert!((again.s_m - once.s_m).abs() < 1e-6);
    }

    #[test]
    fn s_and_u_round_trip(path in random_path(), frac in 0.0f64..1.0) {
        let s = frac * path.length_m();
        let sample = path.sample(s);
        prop_assert!((sample.s_m - s).abs() < 1e-9);
        let back = path.sample_at_param(sample.u);
        prop_assert!((back.s_m - s).abs() < 1e-9, "{} vs {}", back.s_m, s);
        prop_assert!((sample.tangent_in_world.norm() - 1.0).abs() < 1e-12);
    }
}

proptest! {
    #[test]
    fn advance_moves_by_arc_length(path in random_path(), frac in 0.0f64..1.0, ds in -3.0f64..3.0) {
        let from = path.sample(frac * path.length_m());
        let to = path.advance(&from, ds);
        let want = (from.s_m + ds).clamp(0.0, path.length_m());
        prop_assert!((to.s_m - want).abs() < 1e-9, "{} vs {}", to.s_m, want);
        prop_assert!((to.position_in_world - path.position(want)).norm() < 1e-8);
    }
}

/// The windowed search of a reset finds the nearest point of its
/// window, checked against a dense search of that stretch of arc (1 mm
/// samples, using only `position`), and never looks outside it.
#[test]
fn the_windowed_search_finds_the_nearest_point_of_its_window() {
    let pts: Vec<Vec2> = (0..60)
        .map(|i| Vec2::new(i as f64, 2.0 * (i as f64 * 0.3).sin()))
        .collect();
    let path = GuidePath::new(&pts).unwrap();
    for k in 0..40 {
        let s0 = 3.0 + k as f64 * 1.37;
        let w = 0.5 + (k % 7) as f64;
        let base = path.sample(s0);
        let q = base.position_in_world
            + base.normal_in_world() * (((k % 5) as f64 - 2.0) * 0.7)
            + Vec2::new(0.3, 0.0);
        let got = path.nearest_in_window(q, s0, w);
        assert!(
            got.s_m >= s0 - w - 1e-6 && got.s_m <= s0 + w + 1e-6,
            "outside the window"
        );
        let (a, b) = ((s0 - w).max(0.0), (s0 + w).min(path.length_m()));
        let n = ((b - a) / 0.001).ceil() as usize;
        let dense = (0..=n)
            .map(|i| (path.position(a + (b - a) * i as f64 / n as f64) - q).norm())
            .fold(f64::INFINITY, f64::min);
        let d = (got.position_in_world - q).norm();
        // Never worse than the dense search; better by at most its sampling
        // error (a 1 mm grid misses a minimum by up to ~(0.5 mm)²/2d).
        assert!(
            d <= dense + 1e-9 && dense - d < 1e-4,
            "k {k}: {d} vs dense {dense}"
        );
    }
}

/// A small deterministic generator (no dependency on the proptest runner).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn a_tracker_that_keeps_its_derivatives_gives_the_bits_of_one_started_afresh() {
    // The reference: a tracker rebuilt from its desired point before every
    // call, which evaluates the curve at the last point anew (no state
    // carried between steps). Both must agree bit for bit, forwards,
    // backwards, with hints, past both ends and after resets.
    let pts: Vec<Vec2> = (0..400)
        .map(|i| Vec2::new(i as f64 * 0.7, 1.5 * (i as f64 * 0.21).sin()))
        .collect();
    let p = GuidePath::new(&pts).unwrap();
    let mut seed = 7u64;
    let start = p.nearest_global(Vec2::new(-1.0, 0.3));
    let mut kept = PathTracker::new(start);
    let mut afresh = start;
    let mut x = -1.0;
    let mut compared = 0;
    for k in 0..20_000 {
        x += if (k / 3000) % 2 == 0 { 0.013 } else { -0.011 };
        let point = Vec2::new(x, 0.3 + lcg(&mut seed) - 0.5);
        let hint = if k % 7 == 0 {
            lcg(&mut seed) - 0.5
        } else {
            0.0
        };
        let window = 0.5 + lcg(&mut seed);
        let a = kept.track(&p, point, hint, window);
        let b = PathTracker::new(afresh).track(&p, point, hint, window);
        for (got, want) in [
            (a.s_m, b.s_m),
            (a.u, b.u),
            (a.position_in_world.x, b.position_in_world.x),
            (a.position_in_world.y, b.position_in_world.y),
            (a.tangent_in_world.x, b.tangent_in_world.x),
            (a.tangent_in_world.y, b.tangent_in_world.y),
            (a.curvature_per_m, b.curvature_per_m),
            (a.dcurvature_per_m2, b.dcurvature_per_m2),
        ] {
            assert_eq!(got.to_bits(), want.to_bits(), "step {k}: {a:?} vs {b:?}");
        }
        compared += 1;
        afresh = b;
        if k % 997 == 0 {
            let r = p.sample(lcg(&mut seed) * p.length_m());
            kept.reset(r);
            afresh = r;
        }
    }
    assert_eq!(compared, 20_000);
}
