//! The files of a run are byte-identical whatever the threads,
//! and `analyze` writes statistics that agree with an independent
//! computation from `trials.csv`.

use cwa_experiment::analysis::analyze::analyze_dir;
use cwa_experiment::run::runner::{run_into, RunOptions};
use cwa_experiment::run::sweep::{sweep, SweepParam};
use cwa_experiment::Protocol;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn protocol(name: &str) -> Protocol {
    Protocol::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../examples/protocols")
            .join(name),
    )
    .unwrap()
}

/// A fresh folder for `name` (removed when its guard drops, so a
/// failing test leaks nothing) and the path the test uses.
fn temp(name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let d = tempfile::Builder::new()
        .prefix(&format!("cwa-exp-{name}-"))
        .tempdir()
        .unwrap();
    let p = d.path().join("out");
    (d, p)
}

fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for sub in [dir.to_path_buf(), dir.join("trials")] {
        let Ok(entries) = std::fs::read_dir(&sub) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_file() {
                out.insert(
                    p.strip_prefix(dir).unwrap().display().to_string(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

fn run_with(p: &Protocol, dir: &Path, threads: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let opts = RunOptions {
        subjects: 2,
        seed: 42,
        params: None,
        trace_every: cwa_experiment::run::runner::TRACE_EVERY,
    };
    pool.install(|| run_into(dir, p, "case2-obstacle.toml", &opts, true, &|| {}))
        .unwrap();
}

#[test]
fn the_same_seed_gives_the_same_bytes_whatever_the_threads() {
    let p = protocol("case2-obstacle.toml");
    let ((_a_guard, a), (_b_guard, b)) = (temp("jobs1"), temp("jobs2"));
    run_with(&p, &a, 1);
    run_with(&p, &b, 2);
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        [
            "manifest.json",
            "scene.json",
            "traces.parquet",
            "trials.csv"
        ],
        "one file of traces, no per-trial CSVs"
    );
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (k, v) in &fa {
        assert!(v == &fb[k], "{k} differs between 1 and 2 threads");
    }
    // Another seed gives other trials.
    let (_c_guard, c) = temp("seed");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let opts = RunOptions {
        subjects: 2,
        seed: 43,
        params: None,
        trace_every: cwa_experiment::run::runner::TRACE_EVERY,
    };
    pool.install(|| run_into(&c, &p, "case2-obstacle.toml", &opts, false, &|| {}))
        .unwrap();
    assert_ne!(
        fa["trials.csv"],
        std::fs::read(c.join("trials.csv")).unwrap()
    );
    let manifest: serde_json::Value = serde_json::from_slice(&fa["manifest.json"]).unwrap();
    assert_eq!(manifest["seed"], 42);
    assert_eq!(manifest["driver_parameters"].as_array().unwrap().len(), 2);
    assert!(manifest["program"].as_str().unwrap().starts_with("cwa "));
}

#[test]
fn analyze_agrees_with_a_computation_from_trials_csv() {
    let p = protocol("case1-wall.toml");
    let (_dir_guard, dir) = temp("analyze");
    let opts = RunOptions {
        subjects: 3,
        seed: 5,
        params: None,
        trace_every: cwa_experiment::run::runner::TRACE_EVERY,
    };
    run_into(&dir, &p, "case1-wall.toml", &opts, true, &|| {}).unwrap();
    let written = analyze_dir(&dir).unwrap();
    // Independently: the min_distance_m column (index 8) per condition.
    let text = std::fs::read_to_string(dir.join("trials.csv")).unwrap();
    let mut by: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        by.entry(f[1].to_string())
            .or_default()
            .push(f[8].parse().unwrap());
    }
    let stats = std::fs::read_to_string(dir.join("stats.csv")).unwrap();
    for (c, v) in &by {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let line = stats
            .lines()
            .find(|l| l.starts_with(&format!("min_distance_m,{c},")))
            .unwrap();
        let f: Vec<f64> = line
            .split(',')
            .skip(2)
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(f[0], n);
        assert!(
            (f[1] - mean).abs() < 1e-12 && (f[2] - sd).abs() < 1e-12,
            "{line}"
        );
    }
    let ttests = std::fs::read_to_string(dir.join("ttests.csv")).unwrap();
    assert!(ttests.starts_with("metric,condition_a,condition_b,tail,variance,t,df,p\n"));
    // 9 metrics × 6 pairs × 3 tails × 2 variances.
    assert_eq!(ttests.lines().count(), 1 + 9 * 6 * 6);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in [
        "| Ty1 |",
        "Shortest distance, m (Tables 5.1, 5.2)",
        "vartest2",
        "![trajectories-Ty1.png](trajectories-Ty1.png)",
        "![normplot-min_distance_m.png](normplot-min_distance_m.png)",
        "![joystick-move.png](joystick-move.png)",
        "not a claim about people",
    ] {
        assert!(report.contains(needle), "report.md lacks {needle:?}");
    }
    for f in &written.figures {
        let bytes = std::fs::read(dir.join(f)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 5000, "{f}");
    }
    assert_eq!(written.figures.len(), 4 + 2);
    // A damaged trials.csv is refused with its line.
    std::fs::write(dir.join("trials.csv"), text.replacen(",success", ",won", 1)).unwrap();
    let e = analyze_dir(&dir).unwrap_err().to_string();
    assert!(e.contains("trials.csv:") && e.contains("outcome"), "{e}");
}

#[test]
fn a_beta_sweep_shows_the_elastic_mode_needs_beta_to_pass_the_bin() {
    // With β = 0 the Elastic Mode cannot leave the path (l_max = 0,
    // eq. 3.24), and the path runs past the bin too close: every trial
    // collides. With the chair's β the drivers can move aside.
    let p = protocol("case2-obstacle.toml");
    let beta = p.scenario.params().elastic.beta;
    let points = sweep(&p, SweepParam::Beta, &[0.0, beta], 2, 1, &|| {}).unwrap();
    let rate = |v: f64, c: &str| {
        points
            .iter()
            .find(|q| q.value == v && q.condition == c)
            .unwrap()
            .collision_rate
    };
    for c in ["Ty1", "Ty2", "Ty3", "Ty4"] {
        assert_eq!(rate(0.0, c), 1.0, "{c} at β = 0");
        assert!(rate(beta, c) < 1.0, "{c} at β = {beta}");
    }
    let e = sweep(&p, SweepParam::Beta, &[-1.0], 1, 1, &|| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("beta = -1"), "{e}");
}

#[test]
fn traces_parquet_holds_each_trials_rows_and_agrees_with_its_metrics() {
    use cwa_experiment::files::traces_file::{ColumnValues, TracesReader, TracesWriter};
    // Case 1: the wall is the only obstacle, so the trace's clearance to
    // the world is the distance to the measured obstacle.
    let p = protocol("case1-wall.toml");
    let (_dir_guard, dir) = temp("parquet");
    // Every cycle kept (the default keeps every 5th: checked below).
    let opts = RunOptions {
        subjects: 1,
        seed: 9,
        params: None,
        trace_every: 1,
    };
    let out = run_into(&dir, &p, "case1-wall.toml", &opts, true, &|| {}).unwrap();
    let file = dir.join("traces.parquet");
    let r = TracesReader::open(&file).unwrap();
    assert_eq!(r.row_groups(), out.trials.len());
    for (i, t) in out.trials.iter().enumerate() {
        let (key, cols) = r.trial(i).unwrap();
        assert_eq!(
            (key.subject, key.trial),
            (t.planned.subject, t.planned.trial),
            "row group {i} in plan order"
        );
        assert_eq!(
            key.condition,
            p.conditions()[t.planned.condition].name,
            "row group {i}"
        );
        let col = |name: &str| match &cols.iter().find(|(n, _)| n == name).unwrap().1 {
            ColumnValues::F64(v) => v.clone(),
            other => panic!("{name}: {other:?}"),
        };
        let clearance = col("min_clearance_m");
        assert_eq!(clearance.len() as u64, t.cycles, "rows of row group {i}");
        let min = clearance.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            (min - t.metrics.min_distance_m).abs() < 1e-9,
            "row group {i}: min clearance {min} vs min_distance_m {}",
            t.metrics.min_distance_m
        );
        let time = col("t_s");
        assert!(time.windows(2).all(|w| w[1] > w[0]), "t_s rises");
    }
    // Rewritten from its row groups, the file has the same bytes.
    let copy = dir.join("copy.parquet");
    let mut w = TracesWriter::create(&copy).unwrap();
    for i in 0..r.row_groups() {
        w.append_row_group(&r.row_group(i)).unwrap();
    }
    w.finish().unwrap();
    assert!(
        std::fs::read(&copy).unwrap() == std::fs::read(&file).unwrap(),
        "the rewritten file differs"
    );
    // The default keeps cycles 0, k, 2k, … and the last: the same trials
    // and metrics, a k-th of the rows.
    let k = u64::from(cwa_experiment::run::runner::TRACE_EVERY);
    let thin = dir.join("thin");
    let opts5 = RunOptions {
        trace_every: cwa_experiment::run::runner::TRACE_EVERY,
        ..opts
    };
    let out5 = run_into(&thin, &p, "case1-wall.toml", &opts5, true, &|| {}).unwrap();
    let r5 = TracesReader::open(&thin.join("traces.parquet")).unwrap();
    for (i, (a, b)) in out.trials.iter().zip(&out5.trials).enumerate() {
        assert_eq!(a.metrics, b.metrics, "trial {i}: the same metrics");
        let (_, cols) = r5.trial(i).unwrap();
        let t = match &cols.iter().find(|(n, _)| n == "t_s").unwrap().1 {
            ColumnValues::F64(v) => v.clone(),
            other => panic!("t_s: {other:?}"),
        };
        let n = a.cycles;
        let expect = (n - 1) / k + 1 + u64::from((n - 1) % k != 0);
        assert_eq!(t.len() as u64, expect, "trial {i}: rows of {n} cycles");
        assert!((t[1] - t[0] - 0.01 * k as f64).abs() < 1e-9, "every k-th");
    }
}

#[test]
fn merged_parts_are_byte_identical_to_one_run_and_other_runs_are_refused() {
    use cwa_experiment::run::merge::merge_parts;
    use cwa_experiment::run::runner::{run_part_into, Shard};
    let p = protocol("case1-wall.toml");
    let (_dir_guard, dir) = temp("shards");
    let opts = RunOptions {
        subjects: 2,
        seed: 11,
        params: None,
        trace_every: cwa_experiment::run::runner::TRACE_EVERY,
    };
    let whole = dir.join("whole");
    run_into(&whole, &p, "case1-wall.toml", &opts, true, &|| {}).unwrap();
    // Three parts of 40 trials (13, 13, 14), given out of order.
    let parts: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let d = dir.join(format!("part{k}"));
            run_part_into(
                &d,
                &p,
                "case1-wall.toml",
                &opts,
                Shard { k, n: 3 },
                true,
                &|| {},
            )
            .unwrap();
            d
        })
        .collect();
    let merged = dir.join("merged");
    let given = [parts[2].clone(), parts[0].clone(), parts[1].clone()];
    assert_eq!(merge_parts(&merged, &given).unwrap(), 40);
    let (a, b) = (files(&whole), files(&merged));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same files"
    );
    for (name, bytes) in &a {
        assert!(b[name] == *bytes, "{name} differs");
    }
    // A part of another seed, a missing part, a part given twice.
    let other = dir.join("other");
    let o = RunOptions { seed: 12, ..opts };
    run_part_into(
        &other,
        &p,
        "case1-wall.toml",
        &o,
        Shard { k: 3, n: 3 },
        true,
        &|| {},
    )
    .unwrap();
    let e = merge_parts(&dir.join("x"), &[parts[0].clone(), parts[1].clone(), other])
        .unwrap_err()
        .to_string();
    assert!(e.contains("another run") && e.contains("seed"), "{e}");
    let e = merge_parts(&dir.join("y"), &parts[..2])
        .unwrap_err()
        .to_string();
    assert!(e.contains("2 parts given of 3"), "{e}");
    let e = merge_parts(
        &dir.join("z"),
        &[parts[0].clone(), parts[0].clone(), parts[1].clone()],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("missing or given twice"), "{e}");
    // A part whose traces are not Parquet: refused, naming it, and no
    // half-written file is left.
    std::fs::write(parts[1].join("traces.parquet"), b"not parquet").unwrap();
    let bad_out = dir.join("w");
    let e = merge_parts(&bad_out, &parts).unwrap_err().to_string();
    assert!(e.contains("part2") && e.contains("traces.parquet"), "{e}");
    assert!(!bad_out.join("traces.parquet.partial").exists());
    assert!(!bad_out.join("traces.parquet").exists());
}
