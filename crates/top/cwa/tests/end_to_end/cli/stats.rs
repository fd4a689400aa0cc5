//! `cwa stats ttest2`: MATLAB's two-sample t-test.

use super::temp_dir;
use crate::support::{cwa, Run};

/// `cwa stats ttest2`, MATLAB's ttest2, on raw
/// samples from a list and from a file, and on summaries; the p-values are
/// SciPy 1.17.1's (`scipy.stats.ttest_ind`, `ttest_ind_from_stats`).
#[test]
fn stats_ttest2_prints_t_df_p_and_h() {
    let dir = temp_dir("ttest2");
    let file = dir.join("b.txt");
    std::fs::write(&file, "2\n4\n6\n\n8\n10\n12\n14\n").unwrap();
    let stdout = cwa()
        .args(["stats", "ttest2", "--a", "1,2,3,4,5", "--b"])
        .arg(&file)
        .args(["--vartype", "unequal", "--tail", "left", "--json"])
        .ok();
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(
        (v["t"].as_f64().unwrap() + 2.809757434745082).abs() < 1e-12,
        "{v}"
    );
    assert!(
        (v["df"].as_f64().unwrap() - 8.037105751391467).abs() < 1e-9,
        "{v}"
    );
    assert!(
        (v["p"].as_f64().unwrap() - 0.01137362763983546).abs() < 1e-9,
        "{v}"
    );
    assert_eq!(v["h"], 1);
    let text = cwa()
        .args([
            "stats",
            "ttest2",
            "--summary-a",
            "5.2,1.1,12",
            "--summary-b",
            "4.4,1.6,15",
        ])
        .args(["--vartype", "unequal"])
        .ok();
    assert!(
        text.contains("p = 0.13749808405") && text.contains("h = 0"),
        "{text}"
    );
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "1\n2\nthree\n").unwrap();
    let err = cwa()
        .args(["stats", "ttest2", "--a"])
        .arg(&bad)
        .args(["--b", "1,2,3"])
        .fails();
    assert!(err.contains("bad.txt:3"), "{err}");
}

/// The pooled two-sample t statistic and its degrees of freedom, by hand:
/// `t = (x̄ − ȳ) / (s_p √(1/n + 1/m))`, `s_p² = ((n−1)s_x² + (m−1)s_y²)/(n+m−2)`.
fn pooled_t(a: &[f64], b: &[f64]) -> (f64, f64) {
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let ss = |x: &[f64]| x.iter().map(|v| (v - mean(x)).powi(2)).sum::<f64>();
    let (n, m) = (a.len() as f64, b.len() as f64);
    let sp2 = (ss(a) + ss(b)) / (n + m - 2.0);
    (
        (mean(a) - mean(b)) / (sp2 * (1.0 / n + 1.0 / m)).sqrt(),
        n + m - 2.0,
    )
}

/// A sample list that begins with a negative number is a value, not a flag,
/// in every form (`--a -1.2,3.4`, `--a=-1.2,3.4`, `--summary-a -2.5,…`).
/// With two values a side the pooled test has 2 degrees of freedom, where
/// Student's t has a closed form: `P(|T| > t) = 1 − t/√(t² + 2)`, and the
/// left tail `P(T < t) = ½ + t/(2√(t² + 2))`.
#[test]
fn negative_samples_are_taken_as_written() {
    let (a, b) = ([-1.2, 3.4], [0.5, 2.0]);
    let (t, df) = pooled_t(&a, &b);
    assert_eq!(df, 2.0);
    let both = 1.0 - t.abs() / (t * t + 2.0).sqrt();
    let left = 0.5 + t / (2.0 * (t * t + 2.0).sqrt());
    let json = |args: &[&str]| -> serde_json::Value {
        let stdout = cwa()
            .args(["stats", "ttest2"])
            .args(args)
            .arg("--json")
            .ok();
        serde_json::from_str(&stdout).unwrap()
    };
    for args in [
        &["--a", "-1.2,3.4", "--b", "0.5,2"][..],
        &["--a=-1.2,3.4", "--b=0.5,2"],
        &["--b", "0.5,2", "--a", "-1.2,3.4"],
    ] {
        let v = json(args);
        assert!(
            (v["t"].as_f64().unwrap() - t).abs() < 1e-12,
            "{args:?}: {v}"
        );
        assert!(
            (v["p"].as_f64().unwrap() - both).abs() < 1e-9,
            "{args:?}: {v}"
        );
    }
    let v = json(&["--a", "-1.2,3.4", "--b", "0.5,2", "--tail", "left"]);
    assert!((v["p"].as_f64().unwrap() - left).abs() < 1e-9, "{v}");
    // Both samples negative, and a summary with a negative mean: a = (−3, −2),
    // b = (−1.5, 0.5) have means −2.5 and −0.5, SDs √0.5 and √2.
    let (t2, _) = pooled_t(&[-3.0, -2.0], &[-1.5, 0.5]);
    let p2 = 1.0 - t2.abs() / (t2 * t2 + 2.0).sqrt();
    for args in [
        &["--a", "-3,-2", "--b", "-1.5,0.5"][..],
        &[
            "--summary-a",
            "-2.5,0.7071067811865476,2",
            "--summary-b",
            "-0.5,1.4142135623730951,2",
        ],
    ] {
        let v = json(args);
        assert!(
            (v["t"].as_f64().unwrap() - t2).abs() < 1e-9,
            "{args:?}: {v}"
        );
        assert!(
            (v["p"].as_f64().unwrap() - p2).abs() < 1e-9,
            "{args:?}: {v}"
        );
    }
    // A negative alpha reaches the test's own check, which names it.
    let err = cwa()
        .args([
            "stats", "ttest2", "--a", "-1,2", "--b", "0,1", "--alpha", "-0.05",
        ])
        .fails();
    assert!(err.contains("alpha") && err.contains("-0.05"), "{err}");
}
