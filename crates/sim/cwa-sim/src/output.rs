//! Writing a run's outputs to a directory as it runs, and checking
//! expectations.

use crate::error::SimError;
use crate::plot::plot_trajectory;
use crate::run::{run_streaming, StreamOutcome, TraceSink};
use crate::trace::{SensorLog, TraceRow, TRACE_HEADER};
use cwa_scenario::files::{commit_temp, write_atomic};
use cwa_scenario::Scenario;
use cwa_world::Echo;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The files a run writes.
#[derive(Debug, Clone)]
pub struct Outputs {
    /// `DIR/trace.csv`.
    pub trace_csv: PathBuf,
    /// `DIR/summary.json`.
    pub summary_json: PathBuf,
    /// `DIR/trajectory.png`.
    pub trajectory_png: PathBuf,
    /// `DIR/sensors.csv`, with `[sim] sensors_csv`.
    pub sensors_csv: Option<PathBuf>,
}

impl std::fmt::Display for Outputs {
    /// The files, one a line, as `cwa sim` and `cwa replay --out` list them.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "  trace:      {}", self.trace_csv.display())?;
        writeln!(f, "  summary:    {}", self.summary_json.display())?;
        write!(f, "  trajectory: {}", self.trajectory_png.display())
    }
}

/// The prefix of a run's staging folder inside the output directory.
const STAGING: &str = ".cwa-staging-";

fn io(path: &Path) -> impl Fn(std::io::Error) -> SimError + '_ {
    move |source| SimError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Streams rows (and sensor updates) to CSV files as the run makes them.
struct FileSink {
    trace: BufWriter<std::fs::File>,
    trace_path: PathBuf,
    sensors: Option<(BufWriter<std::fs::File>, PathBuf, bool)>,
    line: String,
}

impl TraceSink for FileSink {
    fn row(&mut self, row: &TraceRow) -> Result<(), SimError> {
        self.line.clear();
        row.write_csv(&mut self.line);
        self.trace
            .write_all(self.line.as_bytes())
            .map_err(io(&self.trace_path))
    }

    fn sensors(&mut self, t_s: f64, readings: &[Echo]) -> Result<(), SimError> {
        if let Some((w, path, header)) = self.sensors.as_mut() {
            self.line.clear();
            if !*header {
                self.line.push_str(&SensorLog::csv_header(readings.len()));
                *header = true;
            }
            SensorLog::write_csv_row(&mut self.line, t_s, readings.iter().map(|e| e.range_m()));
            w.write_all(self.line.as_bytes()).map_err(io(path))?;
        }
        Ok(())
    }
}

fn finish_writer(w: BufWriter<std::fs::File>, path: &Path) -> Result<(), SimError> {
    w.into_inner()
        .map_err(|e| io(path)(e.into_error()))?
        .sync_all()
        .map_err(io(path))
}

/// Runs `scenario` and writes `trace.csv` (streamed: memory stays bounded
/// whatever the duration), `summary.json`, `trajectory.png` and, with
/// `[sim] sensors_csv`, `sensors.csv` into `dir` (created if missing).
///
/// The files are made in a staging folder inside `dir` and moved into
/// place only when all of them are complete, `summary.json` last; an old
/// `sensors.csv` that this run does not replace is removed, so the folder
/// never mixes two runs. A run that fails leaves the old outputs as they
/// were, and staging folders left by a killed run are removed at the next
/// run into the same folder.
pub fn simulate_into(
    dir: &Path,
    scenario: &Scenario,
) -> Result<(StreamOutcome, Outputs), SimError> {
    let with_sensors = scenario.sim().sensors_csv && !scenario.world().is_empty();
    let written = write_outputs(dir, scenario, with_sensors, |sink| {
        run_streaming(scenario, sink).map(|o| (o, true))
    })?;
    written.ok_or_else(|| SimError::Io {
        path: dir.display().to_string(),
        source: std::io::Error::other("the run's outputs were not committed"),
    })
}

/// Writes the outputs of `run` (which streams its rows into the sink it is
/// given and says whether to keep them) into `dir`, as [`simulate_into`]
/// does: staged, then moved into place, `summary.json` last. `None` when
/// `run` said not to keep them; the old outputs are then left as they were.
pub(crate) fn write_outputs(
    dir: &Path,
    scenario: &Scenario,
    with_sensors: bool,
    run: impl FnOnce(&mut dyn TraceSink) -> Result<(StreamOutcome, bool), SimError>,
) -> Result<Option<(StreamOutcome, Outputs)>, SimError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    for entry in std::fs::read_dir(dir).map_err(io(dir))?.flatten() {
        if entry.file_name().to_string_lossy().starts_with(STAGING) {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
    let stage = dir.join(format!("{STAGING}{}", std::process::id()));
    std::fs::create_dir(&stage).map_err(io(&stage))?;
    let result = stage_run(&stage, dir, scenario, with_sensors, run);
    let _ = std::fs::remove_dir_all(&stage);
    result
}

fn stage_run(
    stage: &Path,
    dir: &Path,
    scenario: &Scenario,
    with_sensors: bool,
    run: impl FnOnce(&mut dyn TraceSink) -> Result<(StreamOutcome, bool), SimError>,
) -> Result<Option<(StreamOutcome, Outputs)>, SimError> {
    let open = |name: &str| -> Result<(BufWriter<std::fs::File>, PathBuf), SimError> {
        let p = stage.join(name);
        let f = std::fs::File::create(&p).map_err(io(&p))?;
        Ok((BufWriter::with_capacity(1 << 16, f), p))
    };
    let (mut trace, trace_path) = open("trace.csv")?;
    writeln!(trace, "{TRACE_HEADER}").map_err(io(&trace_path))?;
    let sensors = if with_sensors {
        let (w, p) = open("sensors.csv")?;
        Some((w, p, false))
    } else {
        None
    };
    let mut sink = FileSink {
        trace,
        trace_path,
        sensors,
        line: String::with_capacity(512),
    };
    let (outcome, keep) = run(&mut sink)?;
    if !keep {
        return Ok(None);
    }
    let FileSink {
        trace,
        trace_path,
        sensors,
        ..
    } = sink;
    finish_writer(trace, &trace_path)?;
    if let Some((w, p, _)) = sensors {
        finish_writer(w, &p)?;
    }
    let json = serde_json::to_string_pretty(&outcome.summary).map_err(|e| SimError::Io {
        path: stage.join("summary.json").display().to_string(),
        source: std::io::Error::other(e),
    })?;
    write_atomic(&stage.join("summary.json"), format!("{json}\n").as_bytes())?;
    plot_trajectory(
        &stage.join("trajectory.png"),
        scenario.name(),
        scenario.path(),
        &outcome.trail.points(),
        Some(scenario.world()),
    )?;
    let out = Outputs {
        trace_csv: dir.join("trace.csv"),
        summary_json: dir.join("summary.json"),
        trajectory_png: dir.join("trajectory.png"),
        sensors_csv: with_sensors.then(|| dir.join("sensors.csv")),
    };
    // Into place: the data first, the summary last.
    commit_temp(&stage.join("trace.csv"), &out.trace_csv)?;
    match &out.sensors_csv {
        Some(p) => commit_temp(&stage.join("sensors.csv"), p)?,
        None => {
            let old = dir.join("sensors.csv");
            if old.exists() {
                std::fs::remove_file(&old).map_err(io(&old))?;
            }
        }
    }
    commit_temp(&stage.join("trajectory.png"), &out.trajectory_png)?;
    commit_temp(&stage.join("summary.json"), &out.summary_json)?;
    Ok(Some((outcome, out)))
}
