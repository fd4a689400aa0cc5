//! One controller step, including the local nearest-point tracking, on
//! guide paths of 10, 1 000 and 100 000 control points.
//!
//! Run: `cargo bench -p cwa-control --bench controller_step -- --quick`.
//! Target (issue 2): median ≤ 1 µs per step and at most 2× from 10 to
//! 100 000 points.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use cwa_control::{preset, Controller, Mode, Pose2, StickInput};
use cwa_path::{GuidePath, Vec2};
use std::hint::black_box;
use std::sync::Arc;

/// A winding path of `n` control points 1 m apart.
fn path(n: usize) -> GuidePath {
    let pts: Vec<Vec2> = (0..n)
        .map(|i| Vec2::new(i as f64, 1.5 * (i as f64 * 0.15).sin()))
        .collect();
    GuidePath::new(&pts).expect("valid bench path")
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("controller_step");
    for n in [10usize, 1_000, 100_000] {
        let path = path(n);
        // Poses 0.3 m left of the path, 1 cm apart, over a stretch in the
        // middle, driven forth and back so the tracker always moves locally.
        let s0 = 0.4 * path.length_m();
        let stretch = (0.2 * path.length_m()).min(4.0);
        let k = 400usize;
        let mut poses: Vec<Pose2> = (0..k)
            .map(|i| {
                let p = path.sample(s0 + stretch * i as f64 / k as f64);
                let q = p.position_in_world + p.normal_in_world() * 0.3;
                Pose2::new(
                    q.x,
                    q.y,
                    p.tangent_in_world.y.atan2(p.tangent_in_world.x) + 0.1,
                )
            })
            .collect();
        let back: Vec<Pose2> = poses.iter().rev().copied().collect();
        poses.extend(back);
        let pre = preset("chair").expect("preset");
        let mut ctl = Controller::new(Arc::new(path), pre.epc, pre.limits, Mode::Elastic, poses[0])
            .expect("controller");
        let stick = StickInput::new(6.0, 3.0);
        let mut i = 0usize;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                i = (i + 1) % poses.len();
                black_box(ctl.step(black_box(poses[i]), stick, 0.01))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
