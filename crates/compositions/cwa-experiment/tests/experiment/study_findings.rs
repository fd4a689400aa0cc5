//! Properties of the virtual drivers' trials that follow from the model's
//! construction (not the thesis's findings: whether those hold is what
//! `cwa experiment analyze --against-thesis` reports).

use cwa_experiment::run::metrics::Outcome;
use cwa_experiment::run::runner::{run_protocol, RunOptions, RunOutput};
use cwa_experiment::Protocol;
use std::path::Path;

fn run(name: &str, subjects: u32) -> (Protocol, RunOutput) {
    let p = Protocol::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../examples/protocols")
            .join(name),
    )
    .unwrap();
    let out = run_protocol(
        &p,
        &RunOptions {
            subjects,
            seed: 1,
            params: None,
            trace_every: cwa_experiment::run::runner::TRACE_EVERY,
        },
        None,
        &|| {},
    )
    .unwrap();
    (p, out)
}

fn values(
    p: &Protocol,
    out: &RunOutput,
    condition: &str,
    f: impl Fn(&cwa_experiment::run::metrics::TrialMetrics) -> f64,
) -> Vec<f64> {
    let i = p
        .conditions()
        .iter()
        .position(|c| c.name == condition)
        .unwrap();
    out.trials
        .iter()
        .filter(|t| t.planned.condition == i)
        .map(|t| f(&t.metrics))
        .collect()
}

/// The sample SD with n − 1, computed here from its definition.
fn sd(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

#[test]
fn seeing_the_wall_narrows_where_the_chair_stops() {
    // A property of the model, not a finding of the thesis: a seen gap
    // (SD vision_sd_m ≈ 5 cm) is far more precise than a remembered one
    // (memory_sd_m ≈ 35 cm) less dead reckoning, so with vision the
    // shortest distance to the wall varies less, with or without force.
    let (p, out) = run("case1-wall.toml", 10);
    for (blind, seeing) in [("Ty1", "Ty3"), ("Ty2", "Ty4")] {
        let b = sd(&values(&p, &out, blind, |m| m.min_distance_m));
        let s = sd(&values(&p, &out, seeing, |m| m.min_distance_m));
        assert!(s < 0.5 * b, "{seeing} SD {s:.3} vs {blind} SD {b:.3}");
    }
}

#[test]
fn a_trial_is_exactly_one_of_collided_unreached_and_success() {
    let (_, out) = run("case2-obstacle.toml", 4);
    for t in &out.trials {
        let m = t.metrics;
        let n = [
            m.collided,
            m.target_unreached,
            m.outcome == Outcome::Success,
        ]
        .iter()
        .filter(|x| **x)
        .count();
        assert_eq!(n, 1, "{m:?}");
        assert_eq!(m.collided, m.outcome == Outcome::Collision);
        assert!(m.contact <= m.collided, "a contact is a collision");
    }
}
