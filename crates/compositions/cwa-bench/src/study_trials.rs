//! `cwa bench experiment`: the user-study runner's throughput. Case 2 of
//! section 5.5.3 (the built-in `case2-obstacle` protocol) with virtual
//! drivers and the 24-sensor ring, at 100 Hz: first every trial held for
//! the full 60 s (the early ends switched off: 6 000 cycles a trial), on
//! all cores and on one, then the protocol as written (trials end when
//! its end rule says).

use crate::{Context, Result};
use cwa_experiment::run::protocol::ScenarioSource;
use cwa_experiment::run::runner::{run_protocol, RunOptions};
use cwa_experiment::Protocol;
use std::time::Instant;

/// The runner's goal on one core (one thread), cycles a second: 1.5 M, a
/// cycle in 0.67 µs.
const ONE_CORE_GOAL_CPS: f64 = 1.5e6;

const PROTOCOL: &str = include_str!("../../../../examples/protocols/case2-obstacle.toml");

fn protocol() -> Result<Protocol> {
    Ok(Protocol::parse_with(
        PROTOCOL,
        "examples/protocols/case2-obstacle.toml",
        &|_| {
            Ok(ScenarioSource {
                text: cwa_session::LAB.to_string(),
                label: "examples/scenarios/08_obstacle_before_doorway.toml".into(),
                dir: None,
            })
        },
    )?)
}

struct Round {
    trials: usize,
    cycles: u64,
    wall_s: f64,
}

fn round(p: &Protocol, subjects: u32, threads: usize) -> Result<Round> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting the worker threads")?;
    let opts = RunOptions {
        subjects,
        seed: 1,
        params: None,
        trace_every: cwa_experiment::run::runner::TRACE_EVERY,
    };
    let started = Instant::now();
    let out = pool.install(|| run_protocol(p, &opts, None, &|| {}))?;
    let wall_s = started.elapsed().as_secs_f64();
    Ok(Round {
        trials: out.trials.len(),
        cycles: out.trials.iter().map(|t| t.cycles).sum(),
        wall_s,
    })
}

/// Runs the rounds of the module docs for `trials` trials (rounded up to
/// whole subjects of 20 trials) and prints a table.
pub fn bench_experiment(trials: u32) -> Result<()> {
    if !(20..=100_000).contains(&trials) {
        flag!("--trials", "must be in [20, 100000], got {trials}");
    }
    let written = protocol()?;
    let per_subject = written.plan_for(1).len() as u32;
    let subjects = trials.div_ceil(per_subject);
    let mut full = written.clone();
    full.file.end.on_collision = false;
    full.file.end.at_rest_s = None;
    full.file.end.on_target = false;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    say!(
        "\nuser-study trials: Case 2 (case2-obstacle), virtual drivers, 24 sonars at 10 Hz, 100 Hz cycles, {} trials ({subjects} subjects × {per_subject}), seed 1",
        subjects * per_subject
    );
    say!("| round | threads | trials | cycles | wall (s) | cycles/s | µs/cycle (one thread's share) |");
    say!("|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    for (name, p, threads) in [
        ("every trial 60 s", &full, cores),
        ("every trial 60 s", &full, 1),
        ("as written (end rules)", &written, cores),
    ] {
        let r = round(p, subjects, threads)?;
        say!(
            "| {name} | {threads} | {} | {} | {:.2} | {:.0} | {:.3} |",
            r.trials,
            r.cycles,
            r.wall_s,
            r.cycles as f64 / r.wall_s,
            r.wall_s * 1e6 * threads as f64 / r.cycles.max(1) as f64
        );
        rows.push(r);
    }
    if let [all, one, _] = rows.as_slice() {
        let per_core = one.cycles as f64 / one.wall_s;
        say!(
            "one core: {:.2} M cycles/s ({:.3} µs a cycle) against the goal of {:.1} M ({:.3} µs): {}",
            per_core / 1e6,
            1e6 / per_core,
            ONE_CORE_GOAL_CPS / 1e6,
            1e6 / ONE_CORE_GOAL_CPS,
            if per_core >= ONE_CORE_GOAL_CPS {
                "met".to_string()
            } else {
                format!("{:.2}× short", ONE_CORE_GOAL_CPS / per_core)
            }
        );
        say!(
            "speed-up on {cores} threads over 1: {:.2}×; target: 1 000 trials of 60 s in ≤ 5 s: {:.2} s for {} trials",
            one.wall_s / all.wall_s,
            all.wall_s,
            all.trials
        );
    }
    files_rounds(&written, subjects)
}

/// The bytes of the files directly in `dir`.
fn bytes_in(dir: &std::path::Path) -> Result<u64> {
    let mut n = 0;
    for e in std::fs::read_dir(dir).context("listing the run's folder")? {
        let m = e.context("listing the run's folder")?.metadata()?;
        if m.is_file() {
            n += m.len();
        }
    }
    Ok(n)
}

/// The default `cwa experiment run` (its files written: `traces.parquet`,
/// `trials.csv`, `manifest.json`, `scene.json`) beside `--no-traces`, on
/// every core, into a temporary folder removed afterwards.
fn files_rounds(p: &Protocol, subjects: u32) -> Result<()> {
    let opts = RunOptions {
        subjects,
        seed: 1,
        params: None,
        trace_every: cwa_experiment::run::runner::TRACE_EVERY,
    };
    say!(
        "
`cwa experiment run` with its files, as written (end rules), every core"
    );
    say!("| run | trials | cycles | wall (s) | on disk (bytes) | cycles/s |");
    say!("|---|---|---|---|---|---|");
    for (name, traces) in [
        ("with traces (traces.parquet)", true),
        ("--no-traces", false),
    ] {
        let dir_guard = tempfile::Builder::new()
            .prefix("cwa-bench-experiment-")
            .tempdir()
            .unwrap();
        let dir = dir_guard.path().join("out");
        let started = Instant::now();
        let out = cwa_experiment::run::runner::run_into(
            &dir,
            p,
            "case2-obstacle.toml",
            &opts,
            traces,
            &|| {},
        )?;
        let wall_s = started.elapsed().as_secs_f64();
        let bytes = bytes_in(&dir)?;
        let cycles: u64 = out.trials.iter().map(|t| t.cycles).sum();
        say!(
            "| {name} | {} | {cycles} | {wall_s:.2} | {bytes} | {:.0} |",
            out.trials.len(),
            cycles as f64 / wall_s
        );
    }
    Ok(())
}
