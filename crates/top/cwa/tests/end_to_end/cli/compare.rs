//! `cwa compare`: the report, its figures, and `--strict`.

use super::temp_dir;
use crate::support::cwa;

#[test]
fn compare_writes_a_report_with_figures() {
    let dir = temp_dir("compare");
    let o = cwa()
        .args(["compare", "fig4-3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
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
    let o = cwa()
        .arg("compare")
        .arg("--file")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(&f, "comparison = \"fig9\"\n").unwrap();
    let o = cwa().arg("compare").arg("--file").arg(&f).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("fig9"), "{err}");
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
        cwa()
            .args(["compare", name, "--settings", "thesis", "--out"])
            .arg(&dir)
            .args(strict.then_some("--strict"))
            .output()
            .unwrap()
    };
    let default = run("eq3-26", false);
    let stdout = String::from_utf8_lossy(&default.stdout).to_string();
    assert!(
        default.status.success(),
        "{}",
        String::from_utf8_lossy(&default.stderr)
    );
    // The claims that do not hold, as the report lists them.
    let failing: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("  does not hold: "))
        .map(|l| l.split(" (").next().unwrap())
        .collect();
    assert!(!failing.is_empty(), "{stdout}");
    let strict = run("eq3-26", true);
    assert_eq!(strict.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&strict.stdout),
        stdout,
        "the same report"
    );
    let err = String::from_utf8_lossy(&strict.stderr);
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
    let passing = run("fig4-3", true);
    assert!(
        passing.status.success(),
        "{}",
        String::from_utf8_lossy(&passing.stderr)
    );
}
