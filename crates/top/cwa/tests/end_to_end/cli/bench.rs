//! `cwa bench`: every benchmark runs to its end and prints its rows.

use crate::support::{cwa, Run};

/// `cwa bench` runs both benchmarks to the end and prints each
/// figure beside its floor (the figures themselves are for the README, not
/// checked here: these machines are noisy).
#[test]
fn bench_prints_each_figure_beside_its_floor() {
    let text = cwa()
        .args(["bench", "all", "--seconds", "1", "--frames", "200"])
        .ok();
    for row in [
        "| 100 Hz | bare |",
        "| 100 Hz | live |",
        "| 1000 Hz | bare |",
        "| 1000 Hz | live |",
        "| bare TCP echo (round trip) |",
        "| link: stick frame → feedback reply |",
        "Nagle stalls",
    ] {
        assert!(text.contains(row), "{row} missing in:\n{text}");
    }
    assert_eq!(
        text.matches("| 1000 Hz | live |").count(),
        2,
        "idle and loaded"
    );
    let err = cwa().args(["bench", "sideways"]).fails();
    assert!(
        err.contains("expected loop, latency, all, experiment or flood"),
        "{err}"
    );
}

#[test]
fn bench_experiment_prints_its_rounds() {
    let text = cwa().args(["bench", "experiment", "--trials", "20"]).ok();
    assert!(
        text.contains("| every trial 60 s | 1 | 20 | 120000 |"),
        "{text}"
    );
    assert!(
        text.contains("as written (end rules)") && text.contains("speed-up on"),
        "{text}"
    );
}
