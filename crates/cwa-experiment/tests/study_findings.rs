//! In silico, the direction of the thesis's findings, with the
//! virtual drivers (20 subjects, seed 1). These check the model and the
//! pipeline, not people: the model's assumptions put the findings there
//! (see the `virtual_driver` docs and the README).

use cwa_experiment::metrics::Outcome;
use cwa_experiment::run::{run_protocol, RunOptions, RunOutput};
use cwa_experiment::Protocol;
use cwa_study::stats::{ttest2, Summary, Tail, VarType};
use std::path::Path;

fn run(name: &str, subjects: u32) -> (Protocol, RunOutput) {
    let p = Protocol::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/protocols")
            .join(name),
    )
    .unwrap();
    let out = run_protocol(
        &p,
        &RunOptions {
            subjects,
            seed: 1,
            params: None,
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
    f: impl Fn(&cwa_experiment::metrics::TrialMetrics) -> f64,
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

fn ty2_beats_ty1(name: &str) {
    let (p, out) = run(name, 20);
    let collisions = |c| {
        values(&p, &out, c, |m| {
            f64::from(u8::from(m.outcome == Outcome::Collision))
        })
        .iter()
        .sum::<f64>()
    };
    let d1 = values(&p, &out, "Ty1", |m| m.min_distance_m);
    let d2 = values(&p, &out, "Ty2", |m| m.min_distance_m);
    assert_eq!((d1.len(), d2.len()), (100, 100));
    let (c1, c2) = (collisions("Ty1"), collisions("Ty2"));
    eprintln!(
        "{name}: collisions Ty1 {c1}, Ty2 {c2}; SD of the shortest distance Ty1 {:.4}, Ty2 {:.4}",
        sd(&d1),
        sd(&d2)
    );
    assert!(
        c2 < c1,
        "{name}: Ty2 should collide less than Ty1 ({c2} vs {c1})"
    );
    assert!(
        sd(&d2) < sd(&d1),
        "{name}: the SD of the shortest distance should be smaller in Ty2"
    );
}

#[test]
fn case1_force_feedback_alone_beats_neither() {
    ty2_beats_ty1("case1-wall.toml");
}

#[test]
fn case2_force_feedback_alone_beats_neither() {
    ty2_beats_ty1("case2-obstacle.toml");
}

#[test]
fn lab_task_cm_and_em_are_faster_than_fm() {
    let (p, out) = run("lab-task.toml", 10);
    let t = |c| values(&p, &out, c, |m| m.travel_time_s);
    let fm = Summary::of(&t("FM"), "FM").unwrap();
    for c in ["CM", "EM"] {
        let s = Summary::of(&t(c), "guided").unwrap();
        let test = ttest2(s, fm, Tail::Left, VarType::Equal, 0.05).unwrap();
        eprintln!(
            "lab task: {c} {:.2} s vs FM {:.2} s, p = {:.2e}",
            s.mean, fm.mean, test.p
        );
        assert!(
            s.mean < fm.mean && test.h == 1,
            "{c} should be faster than FM"
        );
    }
}
