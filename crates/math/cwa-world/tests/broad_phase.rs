//! The broad phase answers exactly as asking every obstacle in index order:
//! clearance (distance and the least index reaching it, ties included),
//! contact, the first ray hit and the sensor ring's readings, on worlds of
//! thousands of random circles, rectangles and polygons, some of them
//! duplicated so that equal distances occur.

use cwa_path::Vec2;
use cwa_world::{
    Echo, Footprint, ObstacleSpec, RingParams, UltrasonicRing, World, CONTACT_TOLERANCE_M,
};
use parry2d_f64::math::Vector;
use parry2d_f64::query::Ray;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_obstacle(rng: &mut ChaCha8Rng, side_m: f64) -> ObstacleSpec {
    let (x, y) = (
        rng.random_range(-side_m..side_m),
        rng.random_range(-side_m..side_m),
    );
    match rng.random_range(0..3) {
        0 => ObstacleSpec::Circle {
            name: None,
            x_m: x,
            y_m: y,
            radius_m: rng.random_range(0.02..0.3),
        },
        1 => ObstacleSpec::Rectangle {
            name: None,
            x_m: x,
            y_m: y,
            // Now and then a long wall among the small cells.
            length_m: if rng.random_bool(0.02) {
                rng.random_range(2.0..20.0)
            } else {
                rng.random_range(0.05..0.5)
            },
            width_m: rng.random_range(0.05..0.5),
            angle_deg: rng.random_range(-180.0..180.0),
        },
        _ => {
            let r = rng.random_range(0.05..0.4);
            let a0 = rng.random_range(0.0..6.0);
            ObstacleSpec::Polygon {
                name: None,
                points: (0..5)
                    .map(|k| {
                        let a = a0 + k as f64 * std::f64::consts::TAU / 5.0;
                        [x + r * a.cos(), y + r * a.sin()]
                    })
                    .collect(),
            }
        }
    }
}

/// `count` random obstacles over a square of half side `side_m`, about a
/// tenth of them copied to random places in the list (equal distances).
fn random_world(rng: &mut ChaCha8Rng, count: usize, side_m: f64) -> (World, Vec<ObstacleSpec>) {
    let mut specs: Vec<ObstacleSpec> = (0..count).map(|_| random_obstacle(rng, side_m)).collect();
    for _ in 0..count / 10 {
        let from = rng.random_range(0..specs.len());
        let to = rng.random_range(0..=specs.len());
        let copy = specs[from].clone();
        specs.insert(to, copy);
    }
    (World::new(&specs, &[]).unwrap(), specs)
}

fn brute_ray(world: &World, origin: Vec2, dir: Vec2, max_m: f64) -> Option<f64> {
    let ray = Ray::new(Vector::new(origin.x, origin.y), Vector::new(dir.x, dir.y));
    world
        .obstacles()
        .iter()
        .filter_map(|o| o.shape.cast_ray(&o.pose, &ray, max_m, true))
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))))
}

#[test]
fn queries_on_thousands_of_obstacles_agree_with_asking_every_obstacle() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let fp = Footprint::default();
    let (mut ties, mut contacts, mut hits) = (0, 0, 0);
    for (count, side_m) in [(3000, 20.0), (2000, 8.0), (1000, 40.0), (40, 3.0)] {
        let (world, specs) = random_world(&mut rng, count, side_m);
        for _ in 0..30 {
            let p = Vec2::new(
                rng.random_range(-side_m..side_m),
                rng.random_range(-side_m..side_m),
            );
            let h = rng.random_range(-3.2..3.2);
            let exact: Vec<f64> = (0..specs.len())
                .map(|i| world.distance_to(&fp, p, h, i).unwrap())
                .collect();
            let min = exact.iter().copied().fold(f64::INFINITY, f64::min);
            let first = exact.iter().position(|&d| d == min);
            ties += usize::from(exact.iter().filter(|&&d| d == min).count() > 1);
            let c = world.clearance(&fp, p, h);
            assert_eq!((c.min_m, c.nearest), (min, first), "pose {p:?} {h}");
            assert_eq!(c.collided, min <= CONTACT_TOLERANCE_M);
            let touching = min <= CONTACT_TOLERANCE_M;
            contacts += usize::from(touching);
            assert_eq!(world.in_contact(&fp, p, h), touching, "pose {p:?} {h}");
            for _ in 0..20 {
                let a: f64 = rng.random_range(-3.2..3.2);
                // Now and then along an axis (a slab the ray runs parallel to).
                let dir = match rng.random_range(0..8) {
                    0 => Vec2::new(1.0, 0.0),
                    1 => Vec2::new(0.0, -1.0),
                    _ => Vec2::new(a.cos(), a.sin()),
                };
                let max_m = rng.random_range(0.5..12.0);
                let want = brute_ray(&world, p, dir, max_m);
                hits += usize::from(want.is_some());
                assert_eq!(world.ray_cast(p, dir, max_m), want, "ray {p:?} {dir:?}");
            }
        }
    }
    assert!(
        ties > 0 && contacts > 0 && hits > 0,
        "the worlds exercise ties ({ties}), contact ({contacts}) and hits ({hits})"
    );
}

#[test]
fn ring_readings_on_thousands_of_obstacles_agree_with_asking_every_obstacle() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let params = RingParams {
        count: 36,
        spacing_deg: 10.0,
        rays_per_beam: 7,
        beam_width_deg: 20.0,
        ..RingParams::default()
    };
    let mut ring = UltrasonicRing::new(params).unwrap();
    let half = 0.5 * params.beam_width_deg.to_radians();
    let unit = |a: f64| Vec2::new(a.cos(), a.sin());
    let mut echoes = 0;
    for (count, side_m) in [(3000, 20.0), (500, 6.0)] {
        let (world, _) = random_world(&mut rng, count, side_m);
        for _ in 0..6 {
            let p = Vec2::new(
                rng.random_range(-side_m..side_m),
                rng.random_range(-side_m..side_m),
            );
            let h: f64 = rng.random_range(-3.2..3.2);
            let got = ring.scan(&world, p, h).to_vec();
            // The same rays, written out, each asked of every obstacle.
            let (sh, ch) = h.sin_cos();
            let turn = |u: Vec2| Vec2::new(ch * u.x - sh * u.y, sh * u.x + ch * u.y);
            for (i, e) in got.iter().enumerate() {
                let a = (i as f64 * params.spacing_deg).to_radians();
                let mount = p + turn(unit(a)) * params.mount_radius_m;
                let best = (0..params.rays_per_beam)
                    .filter_map(|k| {
                        let off = -half + 2.0 * half * k as f64 / (params.rays_per_beam - 1) as f64;
                        brute_ray(&world, mount, turn(unit(a + off)), params.max_range_m)
                    })
                    .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))));
                let want = match best {
                    Some(r) => Echo::Range(r.max(params.min_range_m)),
                    None => Echo::NoEcho,
                };
                echoes += usize::from(want != Echo::NoEcho);
                assert_eq!(*e, want, "sensor {i} at {p:?} {h}");
            }
        }
    }
    assert!(echoes > 0, "some sensors see something");
}

#[test]
fn a_world_of_twenty_thousand_rectangles_is_built_and_asked() {
    // A ward map's occupied cells as row runs: 20 000 thin rectangles.
    let specs: Vec<ObstacleSpec> = (0..20_000)
        .map(|k| ObstacleSpec::Rectangle {
            name: None,
            x_m: (k % 200) as f64 * 0.2,
            y_m: (k / 200) as f64 * 0.4,
            length_m: 0.15,
            width_m: 0.05,
            angle_deg: 0.0,
        })
        .collect();
    let world = World::new(&specs, &[]).unwrap();
    assert_eq!(world.obstacles().len(), 20_000);
    // Between rows 10 and 11 (y = 4.0 and 4.4): the gap to either is 0.2 − 0.025 − 0.025.
    let fp = Footprint {
        length_m: 0.1,
        width_m: 0.1,
        offset_m: 0.0,
    };
    let c = world.clearance(&fp, Vec2::new(10.0, 4.2), 0.0);
    assert!((c.min_m - 0.125).abs() < 1e-9, "{c:?}");
    let up = world.ray_cast(Vec2::new(10.0, 4.2), Vec2::new(0.0, 1.0), 5.0);
    assert!((up.unwrap() - 0.175).abs() < 1e-9, "{up:?}");
}

#[test]
fn the_most_obstacles_a_disc_meets_bounds_a_direct_count() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (world, _) = random_world(&mut rng, 2000, 15.0);
    let radius_m = 3.35;
    let bound = world.most_obstacles_within(radius_m);
    let mut near = Vec::new();
    let mut seen = 0;
    for _ in 0..200 {
        let c = Vec2::new(rng.random_range(-16.0..16.0), rng.random_range(-16.0..16.0));
        world.obstacles_near(c, radius_m, &mut near);
        seen = seen.max(near.len());
    }
    assert!(seen > 0 && seen <= bound, "seen {seen}, bound {bound}");
    assert!(bound < 2000, "a bound that says something: {bound}");
}
