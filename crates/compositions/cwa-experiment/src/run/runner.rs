//! Running a protocol's trials for N virtual subjects in parallel
//! (rayon), and the files of a run: `trials.csv`, `traces.parquet`,
//! `manifest.json`, `scene.json`.

use crate::driver::population::{Population, SubjectParams};
use crate::error::{io_err, ExperimentError};
use crate::files::run_files::{trace_name, MANIFEST_JSON, SCENE_JSON, TRACES_PARQUET, TRIALS_CSV};
use crate::files::traces_file::{encode_trial, TracesWriter, TrialKey};
use crate::files::trials_table::{trials_csv_of, TrialRow};
use crate::run::checkpoint::Checkpoint;
use crate::run::protocol::{PlannedTrial, Protocol, ProtocolFile};
use crate::run::seeds::subject_seed;
pub use crate::run::shard::Shard;
use crate::run::trial::{run_trial, TrialBench, TrialResult};
use bytes::Bytes;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

pub use crate::files::scene_file::{scene, SceneFile};
pub use crate::files::trials_table::TRIALS_HEADER;

/// The most subjects a run takes.
pub const MAX_SUBJECTS: u32 = 10_000;

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Virtual subjects, 1–[`MAX_SUBJECTS`].
    pub subjects: u32,
    /// The run's seed.
    pub seed: u64,
    /// Replace the controller parameters (a sweep).
    pub params: Option<cwa_control::EpcParams>,
    /// `traces.parquet` keeps every `trace_every`-th cycle of a trial (and
    /// its last), from its first; 1 keeps them all.
    pub trace_every: u32,
}

/// The default of [`RunOptions::trace_every`]: every 10th cycle, 10 Hz at
/// the studies' 100 Hz (the sonar's rate; the driver perceives at 20 Hz),
/// so that 1 000 trials of Case 2 keep their traces in about 50 MB (every
/// cycle: about 420 MB).
pub const TRACE_EVERY: u32 = 10;

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Every trial, in plan order (subject by subject, each in its order).
    pub trials: Vec<TrialResult>,
    /// Each subject's drawn parameters, subject 1 first.
    pub subjects: Vec<SubjectParams>,
}

/// Each subject's parameters: drawn from the protocol's population with
/// the subject's own seed, or, for a protocol given fitted subjects
/// ([`Protocol::fitted`]), the `k`-th fitted subject for subject `k`
/// (cycling if the run has more subjects than the file).
pub fn draw_subjects(protocol: &Protocol, subjects: u32, seed: u64) -> Vec<SubjectParams> {
    (1..=subjects)
        .map(|s| match protocol.fitted.as_deref() {
            Some(f) if !f.is_empty() => f[(s as usize - 1) % f.len()],
            _ => {
                let mut rng = ChaCha8Rng::seed_from_u64(subject_seed(seed, s));
                protocol.file.driver.draw(&mut rng)
            }
        })
        .collect()
}

/// The whole plan: every subject's trials in order.
pub fn plan(protocol: &Protocol, subjects: u32) -> Vec<PlannedTrial> {
    (1..=subjects).flat_map(|s| protocol.plan_for(s)).collect()
}

/// The file name of a trial's trace inside `trials/`.
pub fn trace_file_name(protocol: &Protocol, t: &PlannedTrial) -> String {
    let c = protocol
        .conditions()
        .get(t.condition)
        .map_or("?", |c| c.name.as_str());
    trace_name(t.subject, c, t.trial)
}

fn check(opts: &RunOptions) -> Result<(), ExperimentError> {
    if !(1..=10_000).contains(&opts.trace_every) {
        return Err(ExperimentError::Parameter {
            name: "--trace-every".into(),
            message: format!("must be 1–10000 cycles, got {}", opts.trace_every),
        });
    }
    if !(1..=MAX_SUBJECTS).contains(&opts.subjects) {
        return Err(ExperimentError::Parameter {
            name: "--subjects".into(),
            message: format!("must be 1–{MAX_SUBJECTS}, got {}", opts.subjects),
        });
    }
    Ok(())
}

/// Trials run at a time per thread of the pool: a chunk of
/// `CHUNK_PER_THREAD × threads` trials runs in parallel, then its traces
/// are appended in plan order, so memory stays bounded by the chunk.
pub const CHUNK_PER_THREAD: usize = 4;

/// Runs every trial on the current rayon pool. `traces`: the
/// `traces.parquet` file to write every trial's trace into
/// ([`crate::files::traces_file`], one row group per trial in plan order), or
/// `None`. Trials run in chunks of [`CHUNK_PER_THREAD`] × threads;
/// `progress` is called once per finished trial, from any thread. The
/// results (and the file's bytes) are in plan order whatever the number
/// of threads, and each trial depends only on its own seed.
pub fn run_protocol(
    protocol: &Protocol,
    opts: &RunOptions,
    traces: Option<&Path>,
    progress: &(dyn Fn() + Sync),
) -> Result<RunOutput, ExperimentError> {
    run_part(protocol, opts, Shard::WHOLE, traces, progress)
}

/// Runs part `shard` of the run (see [`run_protocol`]; the subjects are
/// drawn for the whole run, so a part's trials are the whole run's).
pub fn run_part(
    protocol: &Protocol,
    opts: &RunOptions,
    shard: Shard,
    traces: Option<&Path>,
    progress: &(dyn Fn() + Sync),
) -> Result<RunOutput, ExperimentError> {
    run_part_kept(protocol, opts, shard, traces, progress, &Control::default())
}

/// What a run keeps and heeds beside its trials: where it keeps its
/// progress ([`Checkpoint`]: the trials found there are taken, not run
/// again) and the flag that stops it between two chunks of trials
/// (SIGINT, SIGTERM).
#[derive(Default)]
pub struct Control<'a> {
    /// The run's progress folder.
    pub checkpoint: Option<&'a Checkpoint>,
    /// Set to stop: the run ends after its chunk with
    /// [`ExperimentError::Interrupted`], the chunk kept.
    pub stop: Option<&'a AtomicBool>,
}

/// [`run_part`] under `ctl`: trial `i` of the part is taken from the
/// checkpoint when kept there, else run (in parallel, a chunk at a time)
/// and kept; results and row groups go on in plan order, so the files are
/// the same bytes however often the run was stopped.
pub fn run_part_kept(
    protocol: &Protocol,
    opts: &RunOptions,
    shard: Shard,
    traces: Option<&Path>,
    progress: &(dyn Fn() + Sync),
    ctl: &Control<'_>,
) -> Result<RunOutput, ExperimentError> {
    check(opts)?;
    let bench = TrialBench::new(protocol, opts.params)?;
    let subjects = draw_subjects(protocol, opts.subjects, opts.seed);
    let whole = plan(protocol, opts.subjects);
    let plan = &whole[shard.range(whole.len())];
    let mut writer = traces.map(TracesWriter::create).transpose()?;
    let chunk = CHUNK_PER_THREAD * rayon::current_num_threads().max(1);
    let mut trials = Vec::with_capacity(plan.len());
    let with_traces = writer.is_some();
    let run_one = |t: &PlannedTrial| -> Result<(TrialResult, Option<Bytes>), ExperimentError> {
        let subject = &subjects[(t.subject - 1) as usize];
        let want = with_traces.then_some(opts.trace_every);
        let (result, cols) = run_trial(protocol, &bench, subject, t, opts.seed, want)?;
        let encoded = match cols {
            Some(c) => Some(encode_trial(&trial_key(protocol, t), &c)?),
            None => None,
        };
        progress();
        Ok((result, encoded))
    };
    for (c, part) in plan.chunks(chunk).enumerate() {
        if ctl.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return Err(ExperimentError::Interrupted {
                done: trials.len(),
                total: plan.len(),
            });
        }
        let first = c * chunk;
        let done = (first..first + part.len())
            .into_par_iter()
            .map(|i| {
                if let Some(kept) = ctl
                    .checkpoint
                    .map(|k| k.load(i, writer.is_some()))
                    .transpose()?
                    .flatten()
                {
                    progress();
                    return Ok(kept);
                }
                let (r, e) = run_one(&part[i - first])?;
                if let Some(k) = ctl.checkpoint {
                    k.save(i, &r, e.as_ref())?;
                }
                Ok((r, e))
            })
            .collect::<Result<Vec<_>, ExperimentError>>()?;
        for (result, encoded) in done {
            if let (Some(w), Some(e)) = (writer.as_mut(), encoded) {
                w.append_encoded(e)?;
            }
            trials.push(result);
        }
    }
    if let Some(w) = writer {
        w.finish()?;
    }
    Ok(RunOutput { trials, subjects })
}

/// The key of a planned trial's row group in `traces.parquet`.
pub fn trial_key(protocol: &Protocol, t: &PlannedTrial) -> TrialKey {
    TrialKey {
        subject: t.subject,
        condition: protocol
            .conditions()
            .get(t.condition)
            .map_or("?".into(), |c| c.name.clone()),
        trial: t.trial,
    }
}

/// The text of `trials.csv` (header, then one row per trial in plan
/// order; numbers in Rust's shortest round-trip form).
pub fn trials_csv(protocol: &Protocol, trials: &[TrialResult]) -> String {
    let rows: Vec<TrialRow> = trials
        .iter()
        .map(|r| TrialRow::from_result(protocol, r))
        .collect();
    trials_csv_of(&rows)
}

#[derive(Serialize)]
struct Manifest<'a> {
    program: String,
    protocol_file: String,
    protocol: &'a ProtocolFile,
    seed: u64,
    subjects: u32,
    trials: usize,
    subject_seeds: Vec<u64>,
    driver_population: &'a Population,
    driver_parameters: &'a [SubjectParams],
    controller: Option<cwa_control::EpcParams>,
    trace_every: u32,
}

/// The text of `manifest.json`: the program and version, the protocol
/// (as validated), the seeds, the population and each subject's drawn
/// parameters. No clock, no thread count: equal runs give equal bytes.
pub fn manifest_json(
    protocol: &Protocol,
    protocol_file: &str,
    opts: &RunOptions,
    out: &RunOutput,
) -> Result<String, ExperimentError> {
    manifest_of(
        protocol,
        protocol_file,
        opts,
        out.trials.len(),
        &out.subjects,
    )
}

/// The manifest of a run of `trials` trials in all (a part's manifest is
/// its whole run's: the part itself is named in `shard.json`).
fn manifest_of(
    protocol: &Protocol,
    protocol_file: &str,
    opts: &RunOptions,
    trials: usize,
    subjects: &[SubjectParams],
) -> Result<String, ExperimentError> {
    let out = RunOutput {
        trials: Vec::new(),
        subjects: subjects.to_vec(),
    };
    let m = Manifest {
        program: format!("cwa {}", env!("CARGO_PKG_VERSION")),
        protocol_file: protocol_file.to_string(),
        protocol: &protocol.file,
        seed: opts.seed,
        subjects: opts.subjects,
        trials,
        subject_seeds: (1..=opts.subjects)
            .map(|s| subject_seed(opts.seed, s))
            .collect(),
        driver_population: &protocol.file.driver,
        driver_parameters: &out.subjects,
        controller: opts.params,
        trace_every: opts.trace_every,
    };
    serde_json::to_string_pretty(&m).map_err(crate::error::encode_err("manifest.json"))
}

/// Runs `protocol` and writes the run's files into `dir` (created if
/// missing): the traces into `dir/traces.parquet` (written as the trials
/// end, under a temporary name, renamed when complete), then `scene.json`,
/// `manifest.json` and last `trials.csv`, each atomically.
pub fn run_into(
    dir: &Path,
    protocol: &Protocol,
    protocol_file: &str,
    opts: &RunOptions,
    traces: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<RunOutput, ExperimentError> {
    run_part_into(
        dir,
        protocol,
        protocol_file,
        opts,
        Shard::WHOLE,
        traces,
        progress,
    )
}

/// [`run_into`] for part `shard` of the run: its trials' rows in
/// `trials.csv` and row groups in `traces.parquet`, the whole run's
/// `manifest.json` and `scene.json`, and (for a part of more than one)
/// `shard.json` naming the part (`cwa experiment merge` joins the parts).
pub fn run_part_into(
    dir: &Path,
    protocol: &Protocol,
    protocol_file: &str,
    opts: &RunOptions,
    shard: Shard,
    traces: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<RunOutput, ExperimentError> {
    let keep = KeepOptions::default();
    run_part_into_kept(
        dir,
        protocol,
        protocol_file,
        opts,
        shard,
        traces,
        progress,
        &keep,
    )
}

/// How a run into a folder keeps its progress: whether it completes an
/// unfinished run found there (`--resume`), and the flag that stops it.
#[derive(Default)]
pub struct KeepOptions<'a> {
    /// Complete the unfinished run in the folder (`--resume`).
    pub resume: bool,
    /// Set to stop between two chunks (SIGINT, SIGTERM).
    pub stop: Option<&'a AtomicBool>,
}

/// [`run_part_into`], its progress kept in `dir/.resume/`
/// ([`Checkpoint`]) so that a run killed or stopped at any moment is
/// completed by `keep.resume` with the same bytes. A run stopped by
/// `keep.stop` ends with [`ExperimentError::Interrupted`], its progress
/// kept and no `traces.parquet.partial` left.
#[allow(clippy::too_many_arguments)]
pub fn run_part_into_kept(
    dir: &Path,
    protocol: &Protocol,
    protocol_file: &str,
    opts: &RunOptions,
    shard: Shard,
    traces: bool,
    progress: &(dyn Fn() + Sync),
    keep: &KeepOptions<'_>,
) -> Result<RunOutput, ExperimentError> {
    check(opts)?;
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let partial = dir.join(format!("{TRACES_PARQUET}.partial"));
    let total = plan(protocol, opts.subjects).len();
    let subjects = draw_subjects(protocol, opts.subjects, opts.seed);
    let manifest = manifest_of(protocol, protocol_file, opts, total, &subjects)?;
    let run_id = format!(
        "{manifest}\nshard {}/{}, traces {traces}\n",
        shard.k, shard.n
    );
    let part = shard.range(total).len();
    let checkpoint = Checkpoint::open(dir, &run_id, keep.resume, part)?;
    let ctl = Control {
        checkpoint: Some(&checkpoint),
        stop: keep.stop,
    };
    let out = run_part_kept(
        protocol,
        opts,
        shard,
        traces.then_some(partial.as_path()),
        progress,
        &ctl,
    );
    let out = match out {
        Err(e @ ExperimentError::Interrupted { .. }) => {
            let _ = std::fs::remove_file(&partial);
            return Err(e);
        }
        other => other?,
    };
    write_run_files(dir, protocol, &manifest, shard, traces, &out)?;
    checkpoint.finish()?;
    Ok(out)
}

/// The run's files once its trials are done: the traces renamed into
/// place, then `scene.json`, `manifest.json`, `shard.json` and last
/// `trials.csv`, each atomically.
fn write_run_files(
    dir: &Path,
    protocol: &Protocol,
    manifest: &str,
    shard: Shard,
    traces: bool,
    out: &RunOutput,
) -> Result<(), ExperimentError> {
    let traces_path = dir.join(TRACES_PARQUET);
    if traces {
        let partial = dir.join(format!("{TRACES_PARQUET}.partial"));
        std::fs::rename(&partial, &traces_path).map_err(io_err(&traces_path))?;
    } else if traces_path.exists() {
        // A stale file of an earlier run would be taken for this run's.
        std::fs::remove_file(&traces_path).map_err(io_err(&traces_path))?;
    }
    let scene = serde_json::to_string_pretty(&scene(protocol))
        .map_err(crate::error::encode_err("scene.json"))?;
    cwa_scenario::files::write_atomic(&dir.join(SCENE_JSON), scene.as_bytes())?;
    cwa_scenario::files::write_atomic(&dir.join(MANIFEST_JSON), manifest.as_bytes())?;
    let shard_file = dir.join(crate::run::shard::SHARD_JSON);
    if shard == Shard::WHOLE {
        if shard_file.exists() {
            std::fs::remove_file(&shard_file).map_err(io_err(&shard_file))?;
        }
    } else {
        let text = crate::run::shard::shard_json(shard, out.trials.len(), traces);
        cwa_scenario::files::write_atomic(&shard_file, text.as_bytes())?;
    }
    cwa_scenario::files::write_atomic(
        &dir.join(TRIALS_CSV),
        trials_csv(protocol, &out.trials).as_bytes(),
    )?;
    Ok(())
}
