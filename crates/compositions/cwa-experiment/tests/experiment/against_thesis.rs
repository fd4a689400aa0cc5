//! Verdicts on trials made in memory: a finding that clearly holds, one
//! that clearly fails, and one that is undefined; the bootstrap interval
//! against the plain statistic computed here.

use cwa_experiment::analysis::against_thesis::{judge, thesis_csv, thesis_md, Verdict};
use cwa_experiment::analysis::finding_list::findings_of;
use cwa_experiment::analysis::findings::Finding;
use cwa_experiment::analysis::thesis_data::ThesisData;
use cwa_experiment::files::trials_table::TrialRow;
use cwa_experiment::run::metrics::Outcome;

/// A Case 2 trial with `oscillations` and shortest distance `d_m`.
fn trial(condition: &str, subject: u32, trial: u32, oscillations: f64, d_m: f64) -> TrialRow {
    TrialRow {
        protocol: "case2-obstacle".into(),
        condition: condition.into(),
        subject,
        trial,
        seed: 1,
        values: [30.0, 2.0, 1.0, d_m, 0.0, 0.0, 0.0, oscillations, 0.0],
        outcome: Outcome::Success,
        cycles: 3000,
    }
}

/// 6 subjects × 5 trials in Ty2 and Ty4: oscillations `ty2 + k % 2` and
/// `ty4 + k % 2` (k the trial), the distance spread `sd2` and `sd4`.
fn run(ty2: f64, ty4: f64, sd2: f64, sd4: f64) -> Vec<TrialRow> {
    let mut rows = Vec::new();
    for s in 1..=6 {
        for k in 1..=5u32 {
            let wiggle = f64::from(k % 2);
            let spread = f64::from(k) - 3.0 + 0.1 * f64::from(s);
            rows.push(trial("Ty2", s, k, ty2 + wiggle, 0.5 + sd2 * spread));
            rows.push(trial("Ty4", s, k, ty4 + wiggle, 0.5 + sd4 * spread));
        }
    }
    rows
}

fn finding(id: &str) -> Finding {
    let data = ThesisData::load().unwrap();
    findings_of(&data, "case2-obstacle")
        .unwrap()
        .into_iter()
        .find(|f| f.id == id)
        .unwrap()
}

fn verdict(id: &str, rows: &[TrialRow]) -> Verdict {
    let refs: Vec<&TrialRow> = rows.iter().collect();
    judge(&finding(id), &refs, 500)
}

/// Mean of `metric` index `i` in `condition`, computed here.
fn mean(rows: &[TrialRow], condition: &str, i: usize) -> f64 {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r.condition == condition)
        .map(|r| r.values[i])
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn fewer_oscillations_with_both_feedbacks_holds_and_more_does_not() {
    let good = run(3.0, 1.0, 0.1, 0.1);
    let v = verdict("case2-osc-ty4-ty2", &good);
    let m = v.model.as_ref().unwrap();
    let plain = mean(&good, "Ty4", 7) - mean(&good, "Ty2", 7);
    assert!((m.statistic - plain).abs() < 1e-12 && plain == -2.0);
    assert!(m.ci.lo <= plain && plain <= m.ci.hi, "{:?}", m.ci);
    assert!(m.p.unwrap() < 1e-6 && v.holds());

    let bad = run(1.0, 3.0, 0.1, 0.1);
    let v = verdict("case2-osc-ty4-ty2", &bad);
    let m = v.model.as_ref().unwrap();
    let plain = mean(&bad, "Ty4", 7) - mean(&bad, "Ty2", 7);
    assert!(m.ci.lo <= plain && plain <= m.ci.hi && plain == 2.0);
    assert!(m.p.unwrap() > 0.99 && !v.holds());
}

#[test]
fn the_sd_finding_follows_the_spread() {
    // Ty2 spread a fifth of Ty4's: "SD Ty2 ≈ SD Ty4" fails (two-tailed F).
    let rows = run(3.0, 3.0, 0.02, 0.1);
    let v = verdict("case2-sd-ty2-ty4", &rows);
    let m = v.model.as_ref().unwrap();
    assert!(m.statistic < 0.25 && m.p.unwrap() < 0.05 && !v.holds());
    // The same spread: it holds, and the interval brackets the ratio.
    let rows = run(3.0, 3.0, 0.1, 0.1);
    let v = verdict("case2-sd-ty2-ty4", &rows);
    let m = v.model.as_ref().unwrap();
    assert!((m.statistic - 1.0).abs() < 1e-12 && v.holds());
    assert!(m.ci.lo <= 1.0 && 1.0 <= m.ci.hi, "{:?}", m.ci);
}

#[test]
fn a_missing_condition_is_undefined_and_does_not_hold() {
    let rows = run(3.0, 1.0, 0.1, 0.1);
    // No Ty3 trials: Table 5.4's Ty2 = Ty3 cannot be measured.
    let v = verdict("case2-osc-ty2-ty3", &rows);
    let why = v.model.as_ref().unwrap_err();
    assert!(why.contains("Ty3"), "{why}");
    assert!(!v.holds());
    let md = thesis_md(
        "case2-obstacle",
        6,
        &[v.clone(), verdict("case2-osc-ty4-ty2", &rows)],
    );
    assert!(md.contains("undefined (no trials in Ty3)"), "{md}");
    assert!(
        md.contains("| **does not hold** |") && md.contains("| **holds** |"),
        "{md}"
    );
    assert!(md.contains("\n1 of 2 findings hold.\n"), "{md}");
    assert!(md.contains("- `case2-osc-ty2-ty3`"), "{md}");
    let csv = thesis_csv(&[v]);
    assert!(
        csv.lines()
            .nth(1)
            .unwrap()
            .ends_with(",false,no trials in Ty3"),
        "{csv}"
    );
}
