//! Every scenario in examples/scenarios/ runs and meets its [expect] table.

use cwa_scenario::Scenario;
use cwa_sim::run;
use std::path::Path;

#[test]
fn every_example_scenario_meets_its_expectations() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "the five runs of section 3.7.2 at least");
    for f in files {
        let sc = Scenario::load(&f).unwrap_or_else(|e| panic!("{e}"));
        let expect = *sc
            .expect()
            .unwrap_or_else(|| panic!("{} has no [expect] table", f.display()));
        let result = run(&sc).unwrap();
        let failures = result.summary.failures(&expect);
        assert!(failures.is_empty(), "{}: {failures:?}", f.display());
        assert!(result
            .trace
            .rows
            .iter()
            .all(|r| r.v_mps.is_finite() && r.omega_radps.is_finite()));
        // With the exit guard, at most one entry into the singular
        // region per start and per reversal of the push.
        let allowed = 1
            + reversals(result.trace.rows.iter().map(|r| r.fx))
            + reversals(result.trace.rows.iter().map(|r| r.fy));
        assert!(
            result.summary.singular_entries <= allowed,
            "{}: {} entries, {allowed} allowed",
            f.display(),
            result.summary.singular_entries
        );
    }
}

/// Sign changes of a stick axis over a run (zeros in between skipped).
fn reversals(values: impl Iterator<Item = f64>) -> u64 {
    let mut last = 0.0f64;
    let mut n = 0;
    for v in values {
        if v != 0.0 {
            if last != 0.0 && v.signum() != last.signum() {
                n += 1;
            }
            last = v;
        }
    }
    n
}

#[test]
fn same_scenario_same_trace_bit_for_bit() {
    let f = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../examples/scenarios/03_obstacle_deviation.toml");
    let a = run(&Scenario::load(&f).unwrap()).unwrap().trace.to_csv();
    let b = run(&Scenario::load(&f).unwrap()).unwrap().trace.to_csv();
    assert_eq!(a, b);
    assert!(a.lines().count() > 1000);
}
