//! Sensors against analytic distances, collisions on hand-made poses, and
//! named errors for bad obstacles.

use cwa_path::Vec2;
use cwa_world::{Echo, Footprint, ObstacleSpec, RingParams, UltrasonicRing, World};
use proptest::prelude::*;

fn circle(name: &str, x: f64, y: f64, r: f64) -> ObstacleSpec {
    ObstacleSpec::Circle {
        name: Some(name.into()),
        x_m: x,
        y_m: y,
        radius_m: r,
    }
}

fn wall(x: f64) -> ObstacleSpec {
    ObstacleSpec::Rectangle {
        name: Some("wall".into()),
        x_m: x,
        y_m: 0.0,
        length_m: 0.2,
        width_m: 20.0,
        angle_deg: 0.0,
    }
}

fn narrow_ring() -> UltrasonicRing {
    // One ray per beam so the reading is the ray distance exactly.
    UltrasonicRing::new(RingParams {
        rays_per_beam: 1,
        beam_width_deg: 0.0,
        max_range_m: 10.0,
        ..RingParams::default()
    })
    .unwrap()
}

proptest! {
    /// Each sensor's range to a circle equals the analytic ray–circle distance.
    #[test]
    fn ranges_to_a_circle_match_the_analytic_distance(
        cx in -3.0f64..3.0, cy in -3.0f64..3.0, r in 0.1f64..1.0, heading in -3.1f64..3.1,
    ) {
        prop_assume!((cx * cx + cy * cy).sqrt() > r + 0.4);
        let world = World::new(&[circle("c", cx, cy, r)], &[]).unwrap();
        let mut ring = narrow_ring();
        ring.scan(&world, Vec2::zeros(), heading);
        for (i, e) in ring.readings().iter().enumerate() {
            let a = heading + ring.sensor_angle_rad(i);
            let dir = Vec2::new(a.cos(), a.sin());
            let o = dir * ring.params().mount_radius_m;
            // Ray o + t·dir against |p − c| = r.
            let oc = o - Vec2::new(cx, cy);
            let b = oc.dot(&dir);
            let disc = b * b - (oc.norm_squared() - r * r);
            let want = if disc >= 0.0 && -b - disc.sqrt() >= 0.0 { Some(-b - disc.sqrt()) } else { None };
            let want = want.filter(|&t| t <= 10.0);
            match (e, want) {
                (Echo::Range(got), Some(w)) => prop_assert!((got - w.max(0.05)).abs() < 1e-9, "sensor {i}: {got} vs {w}"),
                (Echo::NoEcho, None) => {}
                (got, w) => prop_assert!(false, "sensor {}: {:?} vs {:?}", i, got, w),
            }
        }
    }
}

#[test]
fn ranges_to_a_wall_at_many_poses() {
    let world = World::new(&[wall(5.0)], &[]).unwrap();
    let mut ring = narrow_ring();
    for k in 0..50 {
        let x = -2.0 + k as f64 * 0.1;
        let heading = -0.5 + k as f64 * 0.02;
        ring.scan(&world, Vec2::new(x, 0.3), heading);
        for (i, e) in ring.readings().iter().enumerate() {
            let a = heading + ring.sensor_angle_rad(i);
            let (c, s) = (a.cos(), a.sin());
            let ox = x + 0.35 * c;
            let want = if c > 1e-9 { Some((4.9 - ox) / c) } else { None }.filter(|&t| t <= 10.0);
            match (e.range_m(), want) {
                (Some(got), Some(w)) => {
                    assert!((got - w).abs() < 1e-9, "x={x} sensor {i}: {got} vs {w}")
                }
                (None, None) => {}
                (g, w) => panic!("x={x} sensor {i}: {g:?} vs {w:?} (s={s})"),
            }
        }
    }
}

#[test]
fn dropouts_are_no_echo_never_zero_and_noise_is_seeded() {
    let world = World::new(&[wall(1.5)], &[]).unwrap();
    let params = RingParams {
        dropout_probability: 0.5,
        noise_sigma_m: 0.02,
        seed: 42,
        ..RingParams::default()
    };
    let mut a = UltrasonicRing::new(params).unwrap();
    let mut b = UltrasonicRing::new(params).unwrap();
    let mut dropped = 0;
    for _ in 0..40 {
        let ra = a.scan(&world, Vec2::zeros(), 0.0).to_vec();
        let rb = b.scan(&world, Vec2::zeros(), 0.0).to_vec();
        assert_eq!(ra, rb, "same seed, same readings");
        dropped += usize::from(ra[0] == Echo::NoEcho);
        for e in &ra {
            if let Echo::Range(r) = e {
                assert!(*r >= 0.05, "never 0 m");
            }
        }
    }
    assert!(
        (10..=30).contains(&dropped),
        "about half the forward readings dropped: {dropped}"
    );
}

#[test]
fn collision_on_hand_made_poses() {
    let fp = Footprint {
        length_m: 1.0,
        width_m: 0.6,
        offset_m: 0.0,
    };
    let world = World::new(&[wall(2.0)], &[]).unwrap();
    // Wall's near face at x = 1.9; the footprint's front at x + 0.5.
    let apart = world.clearance(&fp, Vec2::new(1.399, 0.0), 0.0);
    assert!(
        !apart.collided && (apart.min_m - 0.001).abs() < 1e-9,
        "{apart:?}"
    );
    let touching = world.clearance(&fp, Vec2::new(1.4, 0.0), 0.0);
    assert!(
        touching.collided && touching.min_m.abs() < 1e-9,
        "{touching:?}"
    );
    let overlapping = world.clearance(&fp, Vec2::new(1.6, 0.0), 0.0);
    assert!(overlapping.collided && overlapping.min_m == 0.0);
    assert_eq!(
        overlapping
            .nearest
            .map(|i| world.obstacles()[i].name.as_str()),
        Some("wall")
    );
    // Rotated 90°: the width now faces the wall.
    let turned = world.clearance(&fp, Vec2::new(1.5, 0.0), std::f64::consts::FRAC_PI_2);
    assert!(!turned.collided && (turned.min_m - 0.1).abs() < 1e-9);
    // A circle 1 mm from the side.
    let w = World::new(&[circle("bin", 0.0, 0.6, 0.299)], &[]).unwrap();
    let c = w.clearance(&fp, Vec2::zeros(), 0.0);
    assert!(!c.collided && (c.min_m - 0.001).abs() < 1e-9, "{c:?}");
    // A rotated rectangle and a polygon.
    let w = World::new(
        &[
            ObstacleSpec::Rectangle {
                name: Some("box".into()),
                x_m: 3.0,
                y_m: 0.0,
                length_m: 1.0,
                width_m: 1.0,
                angle_deg: 45.0,
            },
            ObstacleSpec::Polygon {
                name: Some("table".into()),
                points: vec![[0.0, 3.0], [1.0, 3.0], [0.5, 4.0]],
            },
        ],
        &[],
    )
    .unwrap();
    let c = w.clearance(&fp, Vec2::zeros(), 0.0);
    assert_eq!(
        c.nearest.map(|i| w.obstacles()[i].name.as_str()),
        Some("box")
    );
    assert!(
        (c.min_m - (3.0 - 0.5f64.sqrt() - 0.5)).abs() < 1e-9,
        "{c:?}"
    );
}

#[test]
fn front_border_to_a_target_line() {
    let world = World::new(
        &[],
        &[cwa_world::LineSpec {
            name: "target".into(),
            from: [3.0, -2.0],
            to: [3.0, 2.0],
        }],
    )
    .unwrap();
    let fp = Footprint::default();
    let d = world
        .front_to_line(&fp, Vec2::new(1.0, 0.0), 0.0, "target")
        .unwrap();
    assert!((d - (2.0 - 0.55)).abs() < 1e-12);
    let crossed = world
        .front_to_line(&fp, Vec2::new(2.6, 0.0), 0.0, "target")
        .unwrap();
    assert!((crossed + 0.15).abs() < 1e-12, "{crossed}");
    // The whole chair past the line: still crossed, by the full distance.
    let past = world
        .front_to_line(&fp, Vec2::new(4.0, 0.0), 0.0, "target")
        .unwrap();
    assert!((past + 1.55).abs() < 1e-12, "{past}");
    // Facing back towards the line from beyond it: the line is ahead again.
    let back = world
        .front_to_line(&fp, Vec2::new(5.0, 0.0), std::f64::consts::PI, "target")
        .unwrap();
    assert!((back - (2.0 - 0.55)).abs() < 1e-9, "{back}");
    assert!(world
        .front_to_line(&fp, Vec2::zeros(), 0.0, "nope")
        .is_none());
}

#[test]
fn bad_obstacles_are_named() {
    let cases = vec![
        (circle("bin", 0.0, 0.0, -1.0), "bin"),
        (circle("bin", f64::NAN, 0.0, 1.0), "bin"),
        (
            ObstacleSpec::Rectangle {
                name: None,
                x_m: 0.0,
                y_m: 0.0,
                length_m: 0.0,
                width_m: 1.0,
                angle_deg: 0.0,
            },
            "#0",
        ),
        (
            ObstacleSpec::Polygon {
                name: Some("flat".into()),
                points: vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
            },
            "flat",
        ),
        (
            ObstacleSpec::Polygon {
                name: Some("two".into()),
                points: vec![[0.0, 0.0], [1.0, 0.0]],
            },
            "two",
        ),
        (
            ObstacleSpec::Polygon {
                name: Some("star".into()),
                points: vec![[0.0, 0.0], [2.0, 0.0], [1.0, 0.3], [2.0, 2.0], [0.0, 2.0]],
            },
            "star",
        ),
    ];
    for (o, name) in cases {
        let e = World::new(&[o], &[]).unwrap_err().to_string();
        assert!(e.contains(&format!("obstacle {name}")), "{e}");
    }
}

/// Convexity is decided exactly: a pentagram turns left at every
/// vertex but twice round, and is refused; convex shapes in either
/// orientation, with a collinear vertex, are accepted.
#[test]
fn a_pentagram_is_not_convex() {
    let star: Vec<[f64; 2]> = (0..5)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_2 + k as f64 * 4.0 * std::f64::consts::PI / 5.0;
            [a.cos(), a.sin()]
        })
        .collect();
    let pentagon: Vec<[f64; 2]> = (0..5)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_2 + k as f64 * 2.0 * std::f64::consts::PI / 5.0;
            [a.cos(), a.sin()]
        })
        .collect();
    let poly = |points: Vec<[f64; 2]>| ObstacleSpec::Polygon {
        name: Some("p".into()),
        points,
    };
    let e = World::new(&[poly(star)], &[]).unwrap_err().to_string();
    assert!(e.contains("not convex"), "{e}");
    let mut cw = pentagon.clone();
    cw.reverse();
    for ok in [
        pentagon,
        cw,
        vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]],
    ] {
        World::new(&[poly(ok.clone())], &[]).unwrap_or_else(|e| panic!("{ok:?}: {e}"));
    }
    // Backtracking along an edge is not convex either.
    let spike = vec![[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
    assert!(World::new(&[poly(spike)], &[]).is_err());
}

proptest! {
    /// The culled queries (bounding circles) give what asking every
    /// obstacle exactly gives: clearance, contact and the first ray hit.
    #[test]
    fn culled_queries_agree_with_asking_every_obstacle(
        obs in prop::collection::vec((-4.0f64..4.0, -4.0f64..4.0, 0.05f64..1.5, 0.05f64..1.5, -3.2f64..3.2, any::<bool>()), 1..6),
        x in -4.0f64..4.0, y in -4.0f64..4.0, h in -3.2f64..3.2, a in -3.2f64..3.2,
    ) {
        let specs: Vec<ObstacleSpec> = obs
            .iter()
            .enumerate()
            .map(|(i, &(ox, oy, l, w, ang, round))| {
                if round {
                    circle(&format!("o{i}"), ox, oy, 0.5 * l)
                } else {
                    ObstacleSpec::Rectangle {
                        name: Some(format!("o{i}")),
                        x_m: ox,
                        y_m: oy,
                        length_m: l,
                        width_m: w,
                        angle_deg: ang.to_degrees(),
                    }
                }
            })
            .collect();
        let world = World::new(&specs, &[]).unwrap();
        let fp = Footprint::default();
        let p = Vec2::new(x, y);
        let exact: Vec<f64> = (0..specs.len())
            .map(|i| world.distance_to(&fp, p, h, i).unwrap())
            .collect();
        let min = exact.iter().copied().fold(f64::INFINITY, f64::min);
        let c = world.clearance(&fp, p, h);
        prop_assert_eq!(c.min_m, min);
        prop_assert_eq!(world.in_contact(&fp, p, h), min <= cwa_world::CONTACT_TOLERANCE_M);
        for (i, d) in exact.iter().enumerate() {
            let lb = world.distance_lower_bound(&fp, p, h, i).unwrap();
            prop_assert!(lb <= *d + 1e-12, "obstacle {}: bound {} above {}", i, lb, d);
        }
        let dir = Vec2::new(a.cos(), a.sin());
        let ray = parry2d_f64::query::Ray::new(
            parry2d_f64::math::Vector::new(x, y),
            parry2d_f64::math::Vector::new(dir.x, dir.y),
        );
        let want = world
            .obstacles()
            .iter()
            .filter_map(|o| o.shape.cast_ray(&o.pose, &ray, 6.0, true))
            .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))));
        prop_assert_eq!(world.ray_cast(p, dir, 6.0), want);
    }
}
