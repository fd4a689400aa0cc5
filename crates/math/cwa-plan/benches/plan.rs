//! Planning time on the example ward at 5 cm: from the corridor through
//! the 0.8 m door to beside the bed (search, fit and the 1 cm check).
//! `cargo bench -p cwa-plan --bench plan`; p50 and p99 of single plans
//! are printed after criterion's estimate.
#![allow(
    missing_docs,
    reason = "criterion's `criterion_group!` makes an undocumented public function"
)]

use criterion::{criterion_group, criterion_main, Criterion};
use cwa_plan::{plan, PlanParams, PlanPose};
use cwa_world::Footprint;
use std::time::Instant;

#[allow(
    clippy::disallowed_methods,
    reason = "a benchmark times the plans; planning itself reads no clock"
)]
fn ward(c: &mut Criterion) {
    // The example ward, its files compiled in (the maths floor reads none).
    let map = match cwa_map::Map::from_yaml_and_image(
        include_str!("../../../../examples/maps/ward.yaml"),
        "ward.yaml",
        include_bytes!("../../../../examples/maps/ward.pgm"),
        "ward.pgm",
    ) {
        Ok(map) => map,
        Err(e) => {
            eprintln!("the ward map: {e}");
            return;
        }
    };
    let (fp, params) = (Footprint::default(), PlanParams::default());
    let (a, b) = (
        PlanPose::from_deg(1.5, 1.2, 0.0),
        PlanPose::from_deg(9.5, 4.4, 0.0),
    );
    c.bench_function("plan ward corridor to bed", |bch| {
        bch.iter(|| plan(&map.grid, &fp, &a, &b, &params).is_ok())
    });
    let mut ms: Vec<f64> = (0..100)
        .map(|_| {
            let t = Instant::now();
            let ok = plan(&map.grid, &fp, &a, &b, &params).is_ok();
            assert!(ok, "the ward plan failed");
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    println!(
        "ward plan over 100 runs: p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        ms[49], ms[98], ms[99]
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = ward
}
criterion_main!(benches);
