//! `cwa compare`: the report, its figures, and `--strict`.

use super::temp_dir;
use crate::support::{cwa, Run};

#[test]
fn compare_writes_a_report_with_figures() {
    let dir = temp_dir("compare");
    let stdout = cwa().args(["compare", "fig4-3", "--out"]).arg(&dir).ok();
    assert!(
        stdout.contains("fig4-3 (thesis): 4 of 4 claims hold") && stdout.contains("REPORT.md"),
        "{stdout}"
    );
    assert!(
        dir.join("REPORT.md").exists()
            && dir.join("fig4-3-thesis.png").exists()
            && dir.join("fig4-3-chair.png").exists()
    );
    let f = dir.join("c.toml");
    std::fs::write(&f, "comparison = \"samson\"\nsettings = [\"chair\"]\n").unwrap();
    cwa()
        .arg("compare")
        .arg("--file")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("o"))
        .ok();
    std::fs::write(&f, "comparison = \"fig9\"\n").unwrap();
    let err = cwa().arg("compare").arg("--file").arg(&f).fails();
    assert!(err.contains("fig9"), "{err}");
}

/// `--strict` gates on the claims: eq. 3.26 with the thesis's formulation
/// is about 2 % off on arcs (docs/COMPARISONS.md), so the thesis setting of
/// `eq3-26` has a claim that does not hold. By default the run reports it
/// and exits 0; with `--strict` it prints the same report, then exits 1
/// naming that claim. Every claim of `fig4-3` holds, so it passes strict.
#[test]
fn compare_strict_exits_1_naming_the_claims_that_do_not_hold() {
    let dir = temp_dir("strict");
    let run = |name: &str, strict: bool| {
        let mut c = cwa();
        c.args(["compare", name, "--settings", "thesis", "--out"])
            .arg(&dir)
            .args(strict.then_some("--strict"));
        c
    };
    let stdout = run("eq3-26", false).ok();
    // The claims that do not hold, as the report lists them.
    let failing: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("  does not hold: "))
        .map(|l| l.split(" (").next().unwrap())
        .collect();
    assert!(!failing.is_empty(), "{stdout}");
    let strict = run("eq3-26", true).exits(1);
    assert_eq!(strict.stdout, stdout, "the same report");
    let err = strict.stderr;
    assert!(
        err.contains(&format!("{} of 4 claims do not hold", failing.len())),
        "{err}"
    );
    for claim in failing {
        assert!(
            err.contains(&format!("eq3-26 (thesis): {claim}")),
            "{claim}: {err}"
        );
    }
    run("fig4-3", true).ok();
}
