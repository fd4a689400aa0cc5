//! `cwa experiment run|analyze|sweep|serve|fit|merge`: the user studies (see the
//! `cwa-experiment` crate).

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use cwa_experiment::run::runner::{plan, RunOptions};
use cwa_experiment::Protocol;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;

/// `cwa experiment …`.
#[derive(Subcommand)]
pub enum ExperimentCommand {
    /// Run a protocol's trials with virtual drivers, in parallel on all cores, and write
    /// DIR/trials.csv, DIR/traces.parquet (every trial's trace), DIR/manifest.json and
    /// DIR/scene.json. The same seed gives byte-identical files whatever --jobs.
    Run(RunArgs),
    /// Analyse a run's directory: DIR/stats.csv (metric,condition,n,mean,sd,min,max),
    /// DIR/ttests.csv (metric,condition_a,condition_b,tail,variance,t,df,p; MATLAB's ttest2),
    /// the figures (trajectory grids, normal-probability plot of the shortest distance,
    /// joystick move per trial) and DIR/report.md, which embeds them.
    Analyze {
        /// The run's directory (the --out of `cwa experiment run`).
        dir: PathBuf,
        /// Also DIR/thesis.md, DIR/thesis.csv: the thesis's findings beside the run's (STUDIES.md).
        #[arg(long = "against-thesis")]
        thesis: bool,
    },
    /// A parameter study: run the protocol's virtual drivers for each value (same subjects
    /// and seeds) and write DIR/sweep.csv and DIR/sweep.png: travel time, joystick effort,
    /// clearance and collisions against the parameter, per condition.
    Sweep(SweepArgs),
    /// A person drives the protocol's trials through `cwa serve` (a joystick on the link, or
    /// the GUI): each trial is a recorded session, measured from its replay and filed in
    /// DIR/trials.csv (trace in DIR/trials/, recording in DIR/sessions/).
    Serve(cwa_session::study::StudyArgs),
    /// Identify drivers from recorded trials (a study folder of `experiment serve` or `run`,
    /// session.mcap files, traces): least squares on the stick (the cwa-experiment crate's
    /// fit module); writes --out (population.toml) for `experiment run --population`.
    Fit {
        /// Study folders, session.mcap files, trace CSVs or traces.parquet files.
        #[arg(required = true)]
        recordings: Vec<PathBuf>,
        /// The protocol the trials were of.
        #[arg(long)]
        protocol: PathBuf,
        /// Where to write the fitted population.
        #[arg(long, default_value = "population.toml")]
        out: PathBuf,
    },
    /// Join the parts of a sharded run (`run --shard K/N`) into the files one run writes
    /// (byte-identical); refuses parts of different runs (protocol, seed, subjects, version).
    Merge {
        /// The parts' folders.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Where to write the run.
        #[arg(long)]
        out: PathBuf,
    },
}

/// `cwa experiment sweep`.
#[derive(Args)]
pub struct SweepArgs {
    /// The protocol file.
    pub protocol: PathBuf,
    /// The parameter: beta (elastic.beta) or p (gains.p).
    #[arg(long, default_value = "beta")]
    pub param: String,
    /// The values, comma-separated (e.g. 0,0.1,0.25,0.5).
    #[arg(long, value_delimiter = ',', required = true)]
    pub values: Vec<f64>,
    /// Virtual subjects per value (default: the protocol's `subjects`).
    #[arg(long)]
    pub subjects: Option<u32>,
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Complete the unfinished sweep in --out (killed, or stopped by Ctrl-C) to the same points.
    #[arg(long)]
    pub resume: bool,
}

/// `cwa experiment run`.
#[derive(Args)]
pub struct RunArgs {
    /// The protocol file (examples/protocols/*.toml).
    pub protocol: PathBuf,
    /// Virtual subjects (default: the protocol's `subjects`).
    #[arg(long)]
    pub subjects: Option<u32>,
    /// The run's seed: every subject's and trial's seed derives from it.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory.
    #[arg(long, default_value = "out/experiment")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Do not write the traces (trials.csv, manifest and scene only).
    #[arg(long)]
    pub no_traces: bool,
    /// Complete the unfinished run in --out (killed, or stopped by Ctrl-C) to the bytes of an uninterrupted one.
    #[arg(long)]
    pub resume: bool,
    /// Run only part K of N of the plan (e.g. 3/8, a batch array job); join the parts with
    /// `experiment merge`. Same seeds: the parts together are the whole run.
    #[arg(long)]
    pub shard: Option<String>,
    /// Keep every K-th cycle of each trial in traces.parquet (and its last); 1 keeps all.
    #[arg(long, default_value_t = cwa_experiment::run::runner::TRACE_EVERY)]
    pub trace_every: u32,
    /// Run the fitted subjects of this file (`experiment fit`) instead of drawing them.
    #[arg(long)]
    pub population: Option<PathBuf>,
}

pub(crate) fn pool(jobs: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(j) = jobs {
        anyhow::ensure!((1..=256).contains(&j), "--jobs: must be 1–256, got {j}");
        b = b.num_threads(j);
    }
    b.build().context("starting the worker threads")
}

pub(crate) fn progress_bar(total: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} trials, {elapsed} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(what.to_string());
    bar
}

/// Set by SIGINT or SIGTERM: a run stops between two chunks, its
/// progress kept.
fn stop_flag() -> Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for s in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(s, stop.clone())?;
    }
    Ok(stop)
}

fn run(a: &RunArgs) -> Result<()> {
    let mut protocol = Protocol::load(&a.protocol)?;
    let fitted = match &a.population {
        Some(f) => Some(cwa_experiment::driver::fit::use_population(
            &mut protocol,
            f,
        )?),
        None => None,
    };
    let subjects = a.subjects.or(fitted).unwrap_or(protocol.file.subjects);
    let opts = RunOptions {
        subjects,
        seed: a.seed,
        params: None,
        trace_every: a.trace_every,
    };
    let shard = match &a.shard {
        Some(t) => cwa_experiment::run::runner::Shard::parse(t)?,
        None => cwa_experiment::run::runner::Shard::WHOLE,
    };
    let total = shard.range(plan(&protocol, subjects).len()).len() as u64;
    let bar = progress_bar(total, &protocol.file.name);
    let started = std::time::Instant::now();
    let stop = stop_flag()?;
    let keep = cwa_experiment::run::runner::KeepOptions {
        resume: a.resume,
        stop: Some(&stop),
    };
    let out = pool(a.jobs)?.install(|| {
        cwa_experiment::run::runner::run_part_into_kept(
            &a.out,
            &protocol,
            &a.protocol.display().to_string(),
            &opts,
            shard,
            !a.no_traces,
            &|| bar.inc(1),
            &keep,
        )
    });
    bar.finish_and_clear();
    let out = out?;
    say!(
        "{}: {} trials of {} subjects{} in {:.2} s",
        protocol.file.name,
        out.trials.len(),
        subjects,
        a.shard.as_ref().map_or(String::new(), |_| format!(
            " (part {}/{})",
            shard.k, shard.n
        )),
        started.elapsed().as_secs_f64()
    );
    say!("  trials:   {}", a.out.join("trials.csv").display());
    if !a.no_traces {
        say!("  traces:   {}", a.out.join("traces.parquet").display());
    }
    say!("  manifest: {}", a.out.join("manifest.json").display());
    Ok(())
}

fn analyze(dir: &std::path::Path, against_thesis: bool) -> Result<()> {
    let w = cwa_experiment::analysis::analyze::analyze_dir_with(dir, against_thesis)?;
    say!(
        "{} trials in {} conditions ({})",
        w.analysis.trials.len(),
        w.analysis.conditions.len(),
        w.analysis.conditions.join(", ")
    );
    for (what, f, note) in w.files() {
        say!("  {what:<8} {}{note}", dir.join(f).display());
    }
    Ok(())
}

fn sweep(a: &SweepArgs) -> Result<()> {
    use cwa_experiment::run::sweep::{draw_sweep, sweep_csv, sweep_kept, SweepParam};
    let protocol = Protocol::load(&a.protocol)?;
    let param = SweepParam::parse(&a.param)?;
    let subjects = a.subjects.unwrap_or(protocol.file.subjects);
    let total = plan(&protocol, subjects).len() as u64 * a.values.len() as u64;
    let bar = progress_bar(total, &format!("{} sweep", param.name()));
    let stop = stop_flag()?;
    let keep = cwa_experiment::run::runner::KeepOptions {
        resume: a.resume,
        stop: Some(&stop),
    };
    let tick = || bar.inc(1);
    let kept = Some((a.out.as_path(), &keep));
    let points = pool(a.jobs)?
        .install(|| sweep_kept(&protocol, param, &a.values, subjects, a.seed, &tick, kept));
    bar.finish_and_clear();
    let points = points?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("--out {}", a.out.display()))?;
    cwa_scenario::files::write_atomic(
        &a.out.join("sweep.csv"),
        sweep_csv(param, &points).as_bytes(),
    )?;
    let png = draw_sweep(&a.out, param, &points)?;
    say!(
        "{}",
        cwa_experiment::run::sweep::sweep_table(param, &points)
    );
    say!("  table: {}", a.out.join("sweep.csv").display());
    say!("  plot:  {}", a.out.join(png).display());
    Ok(())
}

/// Runs an `experiment` subcommand.
pub fn experiment(what: &ExperimentCommand) -> Result<()> {
    match what {
        ExperimentCommand::Run(a) => run(a),
        ExperimentCommand::Analyze { dir, thesis } => analyze(dir, *thesis),
        ExperimentCommand::Sweep(a) => sweep(a),
        ExperimentCommand::Merge { parts, out } => {
            let n = cwa_experiment::run::merge::merge_parts(out, parts)?;
            say!(
                "{n} trials of {} parts merged into {}",
                parts.len(),
                out.display()
            );
            Ok(())
        }
        ExperimentCommand::Fit {
            recordings,
            protocol,
            out,
        } => {
            let p = Protocol::load(protocol)?;
            let f = cwa_experiment::driver::fit::fit_into(&p, recordings, out)?;
            say!("{} subjects fitted: {}", f.subject.len(), out.display());
            Ok(())
        }
        ExperimentCommand::Serve(a) => Ok(cwa_session::study::serve_experiment(a)?),
    }
}
