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
    /// Whether the cycle ran on time with a fresh frame, and far enough
    /// from the last one that did not for the driver's hand and reaction
    /// to have caught up ([`on_time`]): the fit counts the residual of
    /// these rows only (it still steps the model through every row).
    /// Always true for a trace, which holds no timing.
    pub on_time: bool,
}

/// The most a cycle may start away from one period after the previous
/// one, as a fraction of the period, and still count as on time.
pub const LATE_FRACTION: f64 = 0.5;
/// The oldest the driver's frame may be as a cycle starts, in periods,
/// and still count as fresh.
pub const STALE_PERIODS: f64 = 2.0;
/// How long after a cycle that was late, or ran on an old frame, the rows
/// do not count, s: the driver's hand lag three times over
/// (`3 · HAND_TAU_S`), after which what the machine delayed has decayed
/// to 5 %.
pub const SETTLE_S: f64 = 3.0 * crate::driver::virtual_driver::HAND_TAU_S;

/// Which cycles of a live recording count ([`FitRow::on_time`]), from its
/// timing at `rate_hz`: a cycle is disturbed when it started more than
/// [`LATE_FRACTION`] of a period away from one period after the one
/// before (a stalled loop, or its catching up), or its frame was older
/// than [`STALE_PERIODS`] periods (a stalled driver); it and the cycles of
/// the next [`SETTLE_S`] do not count.
pub fn on_time(timing: &[cwa_sim::recording::CycleTiming], rate_hz: f64) -> Vec<bool> {
    let period_ns = 1e9 / rate_hz;
    let settle = (SETTLE_S * rate_hz).ceil() as usize;
    let mut out = vec![true; timing.len()];
    let mut quiet_from = 0usize;
    for (k, c) in timing.iter().enumerate() {
        let late = k > 0 && {
            let gap_ns = c.now_ns.saturating_sub(timing[k - 1].now_ns) as f64;
            (gap_ns - period_ns).abs() > LATE_FRACTION * period_ns
        };
        let stale = c
            .frame_received_ns
            .is_some_and(|r| c.now_ns.saturating_sub(r) as f64 > STALE_PERIODS * period_ns);
        if late || stale {
            quiet_from = k + settle + 1;
        }
        out[k] = k >= quiet_from;
    }
    out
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
            on_time: true,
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
            on_time: true,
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
        let (rate_hz, timing) = cwa_sim::recording::recorded_timing(file)?;
        let counted = on_time(&timing, rate_hz);
        let mut rows = sink.0;
        for (r, c) in rows.iter_mut().zip(counted) {
            r.on_time = c;
        }
        rows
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
    fn timing(now_ms: &[f64], age_ms: &[f64]) -> Vec<cwa_sim::recording::CycleTiming> {
        now_ms
            .iter()
            .zip(age_ms)
            .enumerate()
            .map(|(k, (n, a))| cwa_sim::recording::CycleTiming {
                cycle: k as u64,
                now_ns: (n * 1e6) as u64,
                frame_received_ns: Some(((n - a) * 1e6) as u64),
            })
            .collect()
    }

    #[test]
    fn a_late_cycle_or_an_old_frame_and_the_settling_after_do_not_count() {
        // 100 Hz: cycles every 10 ms, frames 3 ms old; a 100 ms stall
        // before cycle 20, a frame 50 ms old at cycle 80.
        let n = 150;
        let now: Vec<f64> = (0..n)
            .map(|k| k as f64 * 10.0 + if k >= 20 { 90.0 } else { 0.0 })
            .collect();
        let mut age = vec![3.0; n];
        age[80] = 50.0;
        let counted = on_time(&timing(&now, &age), 100.0);
        // The settling is 0.45 s: 45 cycles after the disturbed one.
        let expect: Vec<bool> = (0..n)
            .map(|k| !(20..=65).contains(&k) && !(80..=125).contains(&k))
            .collect();
        assert_eq!(counted, expect);
        // Jitter within half a period and frames under two periods old
        // all count.
        let now: Vec<f64> = (0..n).map(|k| k as f64 * 10.0 + (k % 3) as f64).collect();
        let age: Vec<f64> = (0..n).map(|k| (k % 19) as f64).collect();
        assert!(on_time(&timing(&now, &age), 100.0).iter().all(|c| *c));
    }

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
