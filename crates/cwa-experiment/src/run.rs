//! Running a protocol's trials for N virtual subjects in parallel
//! (rayon), and the files of a run: `trials.csv`, `trials/*.csv`,
//! `manifest.json`, `scene.json`.

use crate::error::{io_err, ExperimentError};
use crate::population::{Population, SubjectParams};
use crate::protocol::{PlannedTrial, Protocol, ProtocolFile};
use crate::run_files::{trace_name, MANIFEST_JSON, SCENE_JSON, TRACES_DIR, TRIALS_CSV};
use crate::seeds::subject_seed;
use crate::trial::{run_trial, TrialBench, TrialResult};
use crate::trials_table::{trials_csv_of, TrialRow};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;

pub use crate::scene_file::{scene, SceneFile};
pub use crate::trials_table::TRIALS_HEADER;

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
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Every trial, in plan order (subject by subject, each in its order).
    pub trials: Vec<TrialResult>,
    /// Each subject's drawn parameters, subject 1 first.
    pub subjects: Vec<SubjectParams>,
}

/// Each subject's parameters, drawn from the protocol's population with
/// the subject's own seed.
pub fn draw_subjects(protocol: &Protocol, subjects: u32, seed: u64) -> Vec<SubjectParams> {
    (1..=subjects)
        .map(|s| {
            let mut rng = ChaCha8Rng::seed_from_u64(subject_seed(seed, s));
            protocol.file.driver.draw(&mut rng)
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
    if !(1..=MAX_SUBJECTS).contains(&opts.subjects) {
        return Err(ExperimentError::Parameter {
            name: "--subjects".into(),
            message: format!("must be 1–{MAX_SUBJECTS}, got {}", opts.subjects),
        });
    }
    Ok(())
}

/// Runs every trial on the current rayon pool. `trace_dir`: where each
/// trial's trace is written (atomically, one file per trial), or `None`.
/// `progress` is called once per finished trial, from any thread. The
/// results are in plan order whatever the number of threads, and each
/// trial depends only on its own seed.
pub fn run_protocol(
    protocol: &Protocol,
    opts: &RunOptions,
    trace_dir: Option<&Path>,
    progress: &(dyn Fn() + Sync),
) -> Result<RunOutput, ExperimentError> {
    check(opts)?;
    let bench = TrialBench::new(protocol, opts.params)?;
    let subjects = draw_subjects(protocol, opts.subjects, opts.seed);
    let plan = plan(protocol, opts.subjects);
    if let Some(dir) = trace_dir {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    let trials = plan
        .par_iter()
        .map(|t| {
            let subject = &subjects[(t.subject - 1) as usize];
            let (result, csv) =
                run_trial(protocol, &bench, subject, t, opts.seed, trace_dir.is_some())?;
            if let (Some(dir), Some(csv)) = (trace_dir, csv) {
                cwa_sim::files::write_atomic(
                    &dir.join(trace_file_name(protocol, t)),
                    csv.as_bytes(),
                )?;
            }
            progress();
            Ok(result)
        })
        .collect::<Result<Vec<_>, ExperimentError>>()?;
    Ok(RunOutput { trials, subjects })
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
    let m = Manifest {
        program: format!("cwa {}", env!("CARGO_PKG_VERSION")),
        protocol_file: protocol_file.to_string(),
        protocol: &protocol.file,
        seed: opts.seed,
        subjects: opts.subjects,
        trials: out.trials.len(),
        subject_seeds: (1..=opts.subjects)
            .map(|s| subject_seed(opts.seed, s))
            .collect(),
        driver_population: &protocol.file.driver,
        driver_parameters: &out.subjects,
        controller: opts.params,
    };
    serde_json::to_string_pretty(&m).map_err(|e| ExperimentError::Parameter {
        name: "manifest".into(),
        message: e.to_string(),
    })
}

/// Runs `protocol` and writes the run's files into `dir` (created if
/// missing): each trace into `dir/trials/` as its trial ends, then
/// `scene.json`, `manifest.json` and last `trials.csv`, each atomically.
pub fn run_into(
    dir: &Path,
    protocol: &Protocol,
    protocol_file: &str,
    opts: &RunOptions,
    traces: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<RunOutput, ExperimentError> {
    check(opts)?;
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let trace_dir = dir.join(TRACES_DIR);
    let out = run_protocol(
        protocol,
        opts,
        traces.then_some(trace_dir.as_path()),
        progress,
    )?;
    let scene =
        serde_json::to_string_pretty(&scene(protocol)).map_err(|e| ExperimentError::Parameter {
            name: "scene".into(),
            message: e.to_string(),
        })?;
    cwa_sim::files::write_atomic(&dir.join(SCENE_JSON), scene.as_bytes())?;
    let manifest = manifest_json(protocol, protocol_file, opts, &out)?;
    cwa_sim::files::write_atomic(&dir.join(MANIFEST_JSON), manifest.as_bytes())?;
    cwa_sim::files::write_atomic(
        &dir.join(TRIALS_CSV),
        trials_csv(protocol, &out.trials).as_bytes(),
    )?;
    Ok(out)
}
