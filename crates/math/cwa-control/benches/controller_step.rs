//! One controller step on guide paths of 10, 1 000 and 100 000 control
//! points: the median step (local nearest-point tracking), the worst case
//! (a desired-point reset every step, the windowed search), and beside it
//! the whole-path search a reset used to call.
//!
//! Run: `cargo bench -p cwa-control --bench controller_step -- --quick`.
//! Targets: median step ≤ 0.3 µs, a reset step ≤ 20 µs, both
//! independent of the path's size.
#![allow(
    missing_docs,
    reason = "criterion's `criterion_group!` makes an undocumented public function"
)]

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

/// The worst case: the integrated desired point reset at every step
/// (`reset_every_n = 1`), each reset a windowed nearest-point search.
fn bench_reset(c: &mut Criterion) {
    let mut group = c.benchmark_group("reset_step");
    for n in [10usize, 1_000, 100_000] {
        let path = path(n);
        let s0 = 0.5 * path.length_m();
        let p = path.sample(s0);
        let q = p.position_in_world + p.normal_in_world() * 0.3;
        let pose = Pose2::new(
            q.x,
            q.y,
            p.tangent_in_world.y.atan2(p.tangent_in_world.x) + 0.1,
        );
        let pre = preset("chair-nonlinear").expect("preset");
        let mut epc = pre.epc;
        epc.desired_point.reset_every_n = Some(1);
        let mut ctl = Controller::new(Arc::new(path.clone()), epc, pre.limits, Mode::Elastic, pose)
            .expect("controller");
        let stick = StickInput::new(6.0, 3.0);
        group.bench_with_input(BenchmarkId::new("windowed", n), &n, |b, _| {
            b.iter(|| black_box(ctl.step(black_box(pose), stick, 0.01)))
        });
        // The whole-path search, side by side (what a reset called before).
        group.bench_with_input(BenchmarkId::new("whole-path search", n), &n, |b, _| {
            b.iter(|| black_box(path.nearest_global(black_box(q))))
        });
    }
    group.finish();
}

criterion_group!(benches, bench, bench_reset);
criterion_main!(benches);
