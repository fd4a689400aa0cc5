//! The world's queries with 10, 100, 1 000 and 10 000 small obstacles over
//! a 40 m × 40 m ward, the chair among them: one update of a 360-beam ring
//! of 64 rays a beam, the clearance and the contact check.
//!
//! Two layouts. `near`: the same 10 obstacles round the chair (within the
//! ring's 3.35 m reach) in every world, the rest spread over the ward
//! beyond 4 m of it, so the cost can only grow with the size of the world
//! (the target: at most 3× from 10 to 10 000). `uniform`: all spread
//! evenly, so the neighbourhood fills up with the world (10 000 in
//! 1 600 m² is ~200 within reach): the cost follows what is in reach.
//!
//! Run: `cargo bench -p cwa-world --bench broad_phase`.
#![allow(
    missing_docs,
    reason = "criterion's `criterion_group!` makes an undocumented public function"
)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use cwa_path::Vec2;
use cwa_world::{Footprint, ObstacleSpec, RingParams, UltrasonicRing, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Duration;

const HALF_SIDE_M: f64 = 20.0;

fn small(rng: &mut ChaCha8Rng, x_m: f64, y_m: f64) -> ObstacleSpec {
    if rng.random_bool(0.5) {
        ObstacleSpec::Circle {
            name: None,
            x_m,
            y_m,
            radius_m: rng.random_range(0.03..0.1),
        }
    } else {
        ObstacleSpec::Rectangle {
            name: None,
            x_m,
            y_m,
            length_m: 0.1,
            width_m: 0.1,
            angle_deg: 0.0,
        }
    }
}

/// `n` small obstacles; with `near`, 10 of them on a ring 1–3 m round the
/// chair (at the origin) and the others beyond 4 m.
fn world(n: usize, near: bool) -> World {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut specs = Vec::with_capacity(n);
    if near {
        for k in 0..10 {
            let a = k as f64 * 0.628;
            let r = 1.0 + 0.2 * k as f64;
            specs.push(small(&mut rng, r * a.cos(), r * a.sin()));
        }
    }
    while specs.len() < n {
        let (x, y) = (
            rng.random_range(-HALF_SIDE_M..HALF_SIDE_M),
            rng.random_range(-HALF_SIDE_M..HALF_SIDE_M),
        );
        if (near && x.hypot(y) < 4.0) || (!near && x.hypot(y) < 0.8) {
            continue;
        }
        specs.push(small(&mut rng, x, y));
    }
    World::new(&specs, &[]).unwrap_or_else(|e| panic!("bench world: {e}"))
}

fn bench(c: &mut Criterion) {
    let ring_params = RingParams {
        count: 360,
        spacing_deg: 1.0,
        rays_per_beam: 64,
        update_hz: 1000.0,
        ..RingParams::default()
    };
    let fp = Footprint::default();
    for layout in ["near", "uniform"] {
        let mut group = c.benchmark_group(format!("broad_phase_{layout}"));
        group
            .sample_size(20)
            .warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_secs(2));
        for n in [10usize, 100, 1_000, 10_000] {
            let w = world(n, layout == "near");
            let mut ring = UltrasonicRing::new(ring_params).unwrap_or_else(|e| panic!("{e}"));
            let mut h = 0.0f64;
            group.bench_with_input(BenchmarkId::new("ring_update", n), &n, |b, _| {
                b.iter(|| {
                    h += 0.01;
                    black_box(ring.scan(&w, Vec2::new(0.0, 0.0), h).len())
                })
            });
            group.bench_with_input(BenchmarkId::new("clearance", n), &n, |b, _| {
                b.iter(|| {
                    h += 0.01;
                    black_box(w.clearance(&fp, Vec2::new(0.0, 0.0), h))
                })
            });
            group.bench_with_input(BenchmarkId::new("in_contact", n), &n, |b, _| {
                b.iter(|| {
                    h += 0.01;
                    black_box(w.in_contact(&fp, Vec2::new(0.0, 0.0), h))
                })
            });
        }
        group.finish();
    }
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
    let mut group = c.benchmark_group("broad_phase_build");
    group.sample_size(10);
    group.bench_function("20000_rectangles", |b| {
        b.iter(|| black_box(World::new(&specs, &[]).map(|w| w.obstacles().len())))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
