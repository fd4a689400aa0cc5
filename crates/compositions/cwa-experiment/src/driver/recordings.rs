//! The recorded trials a fit reads ([`crate::driver::fit`]): a study's folder
//! (`cwa experiment serve`'s `sessions/sNNN-COND-tNN/session.mcap`, or
//! the traces `trials/sNNN-COND-tNN.csv`), single recordings or traces,
//! and virtual subjects' trials run in memory.

use crate::driver::percept::Motion;
use crate::driver::population::SubjectParams;
use crate::error::ExperimentError;
use crate::run::metrics::Monitor;
use crate::run::protocol::{PlannedTrial, Protocol};
use crate::run::trial::{monitor_spec, trial_driver, TrialBench};
use cwa_control::Pose2;
use cwa_sim::{SimError, TraceRow, TraceSink};
use std::path::{Path, PathBuf};

/// One row of a recorded trial: what the fit reads of a trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitRow {
    /// Time, s.
    pub t_s: f64,
    /// The chair's pose.
    pub pose: Pose2,
    /// The commanded speed and turn rate and the stick's force this cycle.
    pub motion: Motion,
    /// The stick given, N.
    pub stick: [f64; 2],
}

/// The columns of a trace the fit reads, in [`FitRow`]'s order.
pub const FIT_COLUMNS: [&str; 10] = [
    "t_s",
    "x_m",
    "y_m",
    "heading_rad",
    "v_mps",
    "omega_radps",
    "f_fb_x",
    "f_fb_y",
    "fx",
    "fy",
];

impl FitRow {
    /// The row of a trace row.
    pub fn of(r: &cwa_sim::TraceRow) -> Self {
        Self {
            t_s: r.t_s,
            pose: Pose2::new(r.x_m, r.y_m, r.heading_rad),
            motion: Motion {
                v_mps: r.v_mps,
                omega_radps: r.omega_radps,
                f_fb_in_chair: r.f_fb_in_chair,
            },
            stick: [r.fx, r.fy],
        }
    }

    /// The row of values read in [`FIT_COLUMNS`] order.
    pub fn of_columns(v: &[f64]) -> Option<Self> {
        let [t, x, y, h, vv, w, fbx, fby, fx, fy] = v.try_into().ok()?;
        Some(Self {
            t_s: t,
            pose: Pose2::new(x, y, h),
            motion: Motion {
                v_mps: vv,
                omega_radps: w,
                f_fb_in_chair: [fbx, fby],
            },
            stick: [fx, fy],
        })
    }
}

/// A recorded trial: whose, in which condition, and its rows.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedTrial {
    /// The subject, from 1.
    pub subject: u32,
    /// The condition's index in the protocol.
    pub condition: usize,
    /// The trial's number in its condition, from 1.
    pub trial: u32,
    /// The rows, in time order.
    pub rows: Vec<FitRow>,
}

/// The subject, condition name and trial of a name `sNNN-COND-tNN`
/// (with any extension).
pub fn parse_trial_name(name: &str) -> Option<(u32, String, u32)> {
    let stem = name.split('.').next()?;
    let rest = stem.strip_prefix('s')?;
    let (subject, rest) = rest.split_once('-')?;
    let (condition, trial) = rest.rsplit_once("-t")?;
    Some((
        subject.parse().ok()?,
        condition.to_string(),
        trial.parse().ok()?,
    ))
}

struct Rows(Vec<FitRow>);

impl TraceSink for Rows {
    fn row(&mut self, row: &TraceRow) -> Result<(), SimError> {
        self.0.push(FitRow::of(row));
        Ok(())
    }
}

fn trial_of(
    protocol: &Protocol,
    file: &Path,
    name: &str,
    rows: Vec<FitRow>,
) -> Result<RecordedTrial, ExperimentError> {
    let bad = |m: String| ExperimentError::Parameter {
        name: file.display().to_string(),
        message: m,
    };
    let (subject, condition, trial) = parse_trial_name(name)
        .ok_or_else(|| bad(format!("{name:?} is not named sNNN-CONDITION-tNN")))?;
    let c = protocol
        .conditions()
        .iter()
        .position(|k| k.name == condition)
        .ok_or_else(|| {
            bad(format!(
                "condition {condition:?} is not one of the protocol's"
            ))
        })?;
    Ok(RecordedTrial {
        subject,
        condition: c,
        trial,
        rows,
    })
}

/// One recorded trial from `file`: a `session.mcap` (replayed through the
/// tick; named by its folder) or a trace CSV (named by itself).
pub fn load_trial(protocol: &Protocol, file: &Path) -> Result<RecordedTrial, ExperimentError> {
    let is_mcap = file.extension().is_some_and(|e| e == "mcap");
    let name = if is_mcap {
        file.parent().and_then(|d| d.file_name())
    } else {
        file.file_name()
    }
    .map(|n| n.to_string_lossy().to_string())
    .unwrap_or_default();
    let rows = if is_mcap {
        let mut sink = Rows(Vec::new());
        cwa_sim::recording::replay_rows(file, &mut sink)?;
        sink.0
    } else {
        cwa_sim::trace_reader::read_columns(file, &FIT_COLUMNS)?
            .iter()
            .filter_map(|v| FitRow::of_columns(v))
            .collect()
    };
    trial_of(protocol, file, &name, rows)
}

/// Every trial of a `traces.parquet` (a virtual run's traces), in file
/// order.
pub fn load_parquet(
    protocol: &Protocol,
    file: &Path,
) -> Result<Vec<RecordedTrial>, ExperimentError> {
    use crate::files::traces_file::{ColumnValues, TracesReader};
    let reader = TracesReader::open(file)?;
    let mut out = Vec::new();
    for i in 0..reader.row_groups() {
        let (key, columns) = reader.trial(i)?;
        let col = |name: &str| -> Result<&Vec<f64>, ExperimentError> {
            columns
                .iter()
                .find_map(|(n, v)| match v {
                    ColumnValues::F64(x) if n == name => Some(x),
                    _ => None,
                })
                .ok_or_else(|| ExperimentError::Parameter {
                    name: file.display().to_string(),
                    message: format!("row group {i}: no {name} column of numbers"),
                })
        };
        let cols = FIT_COLUMNS
            .iter()
            .map(|n| col(n))
            .collect::<Result<Vec<_>, _>>()?;
        let rows = (0..cols[0].len())
            .filter_map(|k| {
                let v: Vec<f64> = cols
                    .iter()
                    .map(|c| c.get(k).copied().unwrap_or(f64::NAN))
                    .collect();
                FitRow::of_columns(&v)
            })
            .collect();
        let name = crate::files::run_files::trace_name(key.subject, &key.condition, key.trial);
        out.push(trial_of(protocol, file, &name, rows)?);
    }
    Ok(out)
}

/// Every recorded trial under `paths`: a study folder gives its
/// `sessions/*/session.mcap` (or, without sessions, its
/// `traces.parquet` or its `trials/*.csv`); a file is one trial, or every
/// trial of a `.parquet`. In name order.
pub fn load_recordings(
    protocol: &Protocol,
    paths: &[PathBuf],
) -> Result<Vec<RecordedTrial>, ExperimentError> {
    let mut files = Vec::new();
    let mut out = Vec::new();
    for p in paths {
        let parquet = p.join(crate::files::run_files::TRACES_PARQUET);
        if p.extension().is_some_and(|e| e == "parquet") {
            out.extend(load_parquet(protocol, p)?);
        } else if p.is_dir() && !p.join("sessions").is_dir() && parquet.is_file() {
            out.extend(load_parquet(protocol, &parquet)?);
        } else if p.is_dir() {
            let list = |d: &Path, pick: &dyn Fn(&Path) -> Option<PathBuf>| -> Vec<PathBuf> {
                let mut v: Vec<PathBuf> = std::fs::read_dir(d)
                    .map(|r| r.filter_map(|e| pick(&e.ok()?.path())).collect())
                    .unwrap_or_default();
                v.sort();
                v
            };
            let sessions = list(&p.join("sessions"), &|d| {
                let f = d.join("session.mcap");
                f.is_file().then_some(f)
            });
            let found = if sessions.is_empty() {
                list(&p.join("trials"), &|f| {
                    (f.extension().is_some_and(|e| e == "csv")).then(|| f.to_path_buf())
                })
            } else {
                sessions
            };
            if found.is_empty() {
                return Err(ExperimentError::Parameter {
                    name: p.display().to_string(),
                    message: "no sessions/*/session.mcap and no trials/*.csv in this folder".into(),
                });
            }
            files.extend(found);
        } else {
            files.push(p.clone());
        }
    }
    for f in &files {
        out.push(load_trial(protocol, f)?);
    }
    Ok(out)
}

/// Runs `planned` (a trial of `protocol`) with a virtual subject of
/// parameters `subject` in a run seeded `seed`, in memory, and returns it
/// as a recorded trial (its rows up to the end rule).
pub fn virtual_trial(
    protocol: &Protocol,
    bench: &TrialBench,
    subject: &SubjectParams,
    planned: &PlannedTrial,
    seed: u64,
) -> Result<RecordedTrial, ExperimentError> {
    let (scenario, _, mut driver) = trial_driver(protocol, bench, subject, planned, seed)?;
    let world = bench.world();
    let dt = scenario.sim().dt_s;
    struct Sink(Monitor, Vec<FitRow>);
    impl TraceSink for Sink {
        fn row(&mut self, row: &TraceRow) -> Result<(), SimError> {
            self.0.push(row);
            self.1.push(FitRow::of(row));
            Ok(())
        }
        fn done(&self) -> bool {
            self.0.done()
        }
    }
    let mut sink = Sink(
        Monitor::new(monitor_spec(protocol, world, dt, false)),
        Vec::new(),
    );
    cwa_sim::run_driven(scenario, &mut driver, &mut sink)?;
    Ok(RecordedTrial {
        subject: planned.subject,
        condition: planned.condition,
        trial: planned.trial,
        rows: sink.1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_names_give_subject_condition_and_trial() {
        assert_eq!(
            parse_trial_name("s007-Ty1-t03.csv"),
            Some((7, "Ty1".into(), 3))
        );
        assert_eq!(
            parse_trial_name("s012-my-cond-t10"),
            Some((12, "my-cond".into(), 10))
        );
        assert_eq!(parse_trial_name("trace.csv"), None);
        assert_eq!(parse_trial_name("s1-A-tx.csv"), None);
    }
}
