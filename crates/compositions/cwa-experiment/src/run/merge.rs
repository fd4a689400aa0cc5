//! Joining the parts of a sharded run (`cwa experiment run --shard K/N`,
//! then `cwa experiment merge --out DIR PART…`) into the files one run
//! writes, byte for byte.
//!
//! A part's folder holds its trials' rows of `trials.csv` and row groups of
//! `traces.parquet` (a contiguous block of the plan,
//! [`crate::run::shard::Shard::range`]), the whole run's `manifest.json` and
//! `scene.json`, and `shard.json` (`{"k": K, "n": N, "trials": …,
//! "traces": …}`). The merge checks that the parts are of one run (their
//! manifests, which hold the program's version, the protocol, the seed,
//! the subjects and their parameters, are the same bytes; the scenes too),
//! that each of `1…N` is there once and that all or none have traces; then
//! writes `trials.csv` (the header once, the parts' rows in order),
//! `traces.parquet` (the parts' row groups in order, byte for byte),
//! `manifest.json` and `scene.json`, each atomically.

use crate::error::{io_err, ExperimentError};
use crate::files::run_files::{MANIFEST_JSON, SCENE_JSON, TRACES_PARQUET, TRIALS_CSV};
use crate::files::traces_file::{TracesReader, TracesWriter};
use crate::run::shard::{ShardFile, SHARD_JSON};
use std::path::{Path, PathBuf};

fn bad(dir: &Path, message: String) -> ExperimentError {
    ExperimentError::Parameter {
        name: dir.display().to_string(),
        message,
    }
}

/// A part as read: its `shard.json`, folder, `manifest.json` and
/// `scene.json`.
type Part<'a> = (ShardFile, &'a PathBuf, String, String);

/// The first top-level key whose value differs between two manifests.
fn first_difference(a: &str, b: &str) -> String {
    let parse = |t: &str| serde_json::from_str::<serde_json::Value>(t).ok();
    match (parse(a), parse(b)) {
        (Some(serde_json::Value::Object(x)), Some(serde_json::Value::Object(y))) => x
            .iter()
            .find(|(k, v)| y.get(*k) != Some(v))
            .map_or("its layout".into(), |(k, _)| k.clone()),
        _ => "it is not JSON".into(),
    }
}

/// Writes the parts' row groups, in order, into `partial`.
fn join_traces(partial: &Path, found: &[Part<'_>]) -> Result<(), ExperimentError> {
    let mut w = TracesWriter::create(partial)?;
    for (s, dir, _, _) in found {
        let r = TracesReader::open(&dir.join(TRACES_PARQUET))?;
        if r.row_groups() != s.trials {
            return Err(bad(
                dir,
                format!(
                    "traces.parquet has {} trials, shard.json says {}",
                    r.row_groups(),
                    s.trials
                ),
            ));
        }
        for i in 0..r.row_groups() {
            w.append_row_group(&r.row_group(i))?;
        }
    }
    w.finish()
}

fn remove_stale(f: &Path) -> Result<(), ExperimentError> {
    if f.exists() {
        std::fs::remove_file(f).map_err(io_err(f))?;
    }
    Ok(())
}

/// Joins the parts in `parts` (folders, any order) into `out` (see the
/// module docs). Returns the trials merged.
pub fn merge_parts(out: &Path, parts: &[PathBuf]) -> Result<usize, ExperimentError> {
    if parts.is_empty() {
        return Err(bad(out, "no parts to merge".into()));
    }
    let found = read_parts(parts)?;
    check_parts(out, &found)?;
    let traces = found[0].0.traces;
    let (first_manifest, first_scene) = (&found[0].2, &found[0].3);
    let (csv, trials) = join_trials(&found)?;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    if traces {
        let target = out.join(TRACES_PARQUET);
        let partial = out.join(format!("{TRACES_PARQUET}.partial"));
        // A part that fails half-way leaves nothing behind.
        join_traces(&partial, &found).inspect_err(|_| {
            let _ = std::fs::remove_file(&partial);
        })?;
        std::fs::rename(&partial, &target).map_err(io_err(&target))?;
    } else {
        remove_stale(&out.join(TRACES_PARQUET))?;
    }
    // The merged folder is a whole run, not a part.
    remove_stale(&out.join(SHARD_JSON))?;
    cwa_scenario::files::write_atomic(&out.join(SCENE_JSON), first_scene.as_bytes())?;
    cwa_scenario::files::write_atomic(&out.join(MANIFEST_JSON), first_manifest.as_bytes())?;
    cwa_scenario::files::write_atomic(&out.join(TRIALS_CSV), csv.as_bytes())?;
    Ok(trials)
}

/// The parts read, in the order of their `k`.
fn read_parts(parts: &[PathBuf]) -> Result<Vec<Part<'_>>, ExperimentError> {
    let mut found = Vec::new();
    for dir in parts {
        let text = cwa_scenario::files::read_text(&dir.join(SHARD_JSON))
            .map_err(|e| bad(dir, format!("not a part of a sharded run ({e})")))?;
        let s: ShardFile =
            serde_json::from_str(&text).map_err(|e| bad(dir, format!("{SHARD_JSON}: {e}")))?;
        let manifest = cwa_scenario::files::read_text(&dir.join(MANIFEST_JSON))?;
        let scene = cwa_scenario::files::read_text(&dir.join(SCENE_JSON))?;
        found.push((s, dir, manifest, scene));
    }
    found.sort_by_key(|f| f.0.k);
    Ok(found)
}

/// Checks that the parts (sorted, at least one) are `1…N` of one run, each
/// once, all or none with traces.
fn check_parts(out: &Path, found: &[Part<'_>]) -> Result<(), ExperimentError> {
    let n = found[0].0.n;
    let (first_manifest, first_scene) = (&found[0].2, &found[0].3);
    let traces = found[0].0.traces;
    for (i, (s, dir, manifest, scene)) in found.iter().enumerate() {
        if s.n != n {
            return Err(bad(
                dir,
                format!("is a part of {} parts, the first of {n}", s.n),
            ));
        }
        if s.k as usize != i + 1 {
            return Err(bad(
                dir,
                format!("parts of {n}: part {} is missing or given twice", i + 1),
            ));
        }
        if manifest != first_manifest {
            return Err(bad(
                dir,
                format!(
                    "is a part of another run: its manifest.json differs from {}'s in {:?} (protocol, seed, subjects or version)",
                    found[0].1.display(),
                    first_difference(first_manifest, manifest)
                ),
            ));
        }
        if scene != first_scene {
            return Err(bad(
                dir,
                "its scene.json differs from the first part's".into(),
            ));
        }
        if s.traces != traces {
            return Err(bad(
                dir,
                "some parts have traces.parquet and some not".into(),
            ));
        }
    }
    if found.len() as u32 != n {
        return Err(bad(out, format!("{} parts given of {n}", found.len())));
    }
    Ok(())
}

/// The parts' `trials.csv` joined (the header once, the rows in order) and
/// the rows in all.
fn join_trials(found: &[Part<'_>]) -> Result<(String, usize), ExperimentError> {
    let mut csv = String::new();
    let mut trials = 0;
    for (s, dir, _, _) in found {
        let text = cwa_scenario::files::read_text(&dir.join(TRIALS_CSV))?;
        let mut lines = text.lines();
        let header = lines.next().unwrap_or_default();
        if csv.is_empty() {
            csv.push_str(header);
            csv.push('\n');
        } else if !csv.starts_with(&format!("{header}\n")) {
            return Err(bad(
                dir,
                "its trials.csv header differs from the first part's".into(),
            ));
        }
        let rows: Vec<&str> = lines.filter(|l| !l.trim().is_empty()).collect();
        if rows.len() != s.trials {
            return Err(bad(
                dir,
                format!(
                    "trials.csv has {} rows, shard.json says {}",
                    rows.len(),
                    s.trials
                ),
            ));
        }
        trials += rows.len();
        for r in rows {
            csv.push_str(r);
            csv.push('\n');
        }
    }
    Ok((csv, trials))
}
