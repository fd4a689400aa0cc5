//! Recorded sessions (`session.mcap`) and their replay.
//!
//! A served session is recorded cycle by cycle into an MCAP file with
//! JSON-schema channels (Foxglove opens and plots it), one serde type a
//! channel with its schema generated from the type ([`channels`]):
//! `/tick` (every input the tick took: the clock, the driver's frame, the
//! base's state, and what the supervisor decided), `/state`, `/command`,
//! `/wheels`, `/feedback`, `/sonar` (the ring's ranges the cycle used,
//! `null` for no echo), `/loop` (the period) and `/change` (a change asked
//! from outside, applied before the cycle). A metadata record
//! `cwa-session` holds the scenario's text, the loop's rate and its
//! staleness limit, so that [`replay`] rebuilds the same tick and runs the
//! recorded inputs through it.
//!
//! The file is written beside its name and renamed into place when the
//! session closes (synced), so a recording is never left half-written
//! under its name.

pub mod channels;
mod load;
mod replay;

pub use load::recorded_trail;
pub use replay::{replay, replay_into, replay_rows, ReplayOutcome};

use crate::error::SimError;
use crate::files::commit_temp;
use cwa_runtime::live::Record;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The recording format's version (2: the tick's inputs, typed channels).
pub const FORMAT: &str = "2";

/// What a session needs to be replayed.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionInfo {
    /// The scenario's TOML text.
    pub scenario_toml: String,
    /// The folder its relative files (`[path] file`) are resolved in.
    pub scenario_dir: Option<PathBuf>,
    /// The loop's rate, Hz.
    pub rate_hz: f64,
    /// The staleness limit, ms.
    pub stale_ms: f64,
    /// The resume window, s (0: every stale gap arms the inhibit).
    pub resume_window_s: f64,
    /// The base and sensors were outside the program (a robot, `cwa
    /// ros2`): the replay takes each cycle's recorded pose and sonar
    /// instead of simulating the chair and ring.
    pub external_base: bool,
}

impl SessionInfo {
    fn metadata(&self) -> BTreeMap<String, String> {
        let mut meta = BTreeMap::new();
        meta.insert("scenario_toml".to_string(), self.scenario_toml.clone());
        if let Some(d) = &self.scenario_dir {
            meta.insert("scenario_dir".to_string(), d.display().to_string());
        }
        meta.insert("rate_hz".to_string(), self.rate_hz.to_string());
        meta.insert("stale_ms".to_string(), self.stale_ms.to_string());
        meta.insert(
            "resume_window_s".to_string(),
            self.resume_window_s.to_string(),
        );
        let base = if self.external_base {
            "external"
        } else {
            "simulated"
        };
        meta.insert("base".to_string(), base.to_string());
        meta.insert("format".to_string(), FORMAT.to_string());
        meta.insert("version".to_string(), env!("CARGO_PKG_VERSION").to_string());
        meta
    }
}

pub(crate) fn io_err(path: &Path) -> impl Fn(std::io::Error) -> SimError + '_ {
    move |source| SimError::Io {
        path: path.display().to_string(),
        source,
    }
}

pub(crate) fn mcap_err(path: &Path) -> impl Fn(mcap::McapError) -> SimError + '_ {
    move |e| SimError::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(e.to_string()),
    }
}

pub(crate) fn bad_file(file: &Path) -> impl Fn(String) -> SimError + '_ {
    move |m| SimError::Io {
        path: file.display().to_string(),
        source: std::io::Error::other(m),
    }
}

/// Records every [`Record`] from `records` into `file` until they end
/// (the loop has stopped and dropped its [`cwa_runtime::live::RecordSender`]), then closes the file cleanly.
/// Returns the number of cycles recorded.
pub fn record(
    file: &Path,
    info: &SessionInfo,
    records: impl IntoIterator<Item = Record>,
) -> Result<u64, SimError> {
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    let (out, tmp) = crate::files::temp_file_beside(file)?;
    let result = write_all(file, info, BufWriter::new(out), records);
    match result {
        Ok(n) => {
            commit_temp(&tmp, file)?;
            Ok(n)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

fn write_all(
    file: &Path,
    info: &SessionInfo,
    out: BufWriter<std::fs::File>,
    records: impl IntoIterator<Item = Record>,
) -> Result<u64, SimError> {
    let mut w = mcap::Writer::with_options(
        out,
        mcap::WriteOptions::new().compression(None).profile("cwa"),
    )
    .map_err(mcap_err(file))?;
    w.write_metadata(&mcap::records::Metadata {
        name: "cwa-session".into(),
        metadata: info.metadata(),
    })
    .map_err(mcap_err(file))?;
    let schemas = channels::schemas();
    let mut ids = [0u16; 8];
    for (i, (topic, schema)) in schemas.iter().enumerate() {
        let s = w
            .add_schema(&topic[1..], "jsonschema", schema.as_bytes())
            .map_err(mcap_err(file))?;
        ids[i] = w
            .add_channel(s, topic, "json", &BTreeMap::new())
            .map_err(mcap_err(file))?;
    }
    let mut n = 0u64;
    for r in records {
        let t_ns = (r.t_s * 1e9).round() as u64;
        let msgs = channels::messages(&r).map_err(|e| SimError::Io {
            path: file.display().to_string(),
            source: std::io::Error::other(e),
        })?;
        for (i, data) in msgs {
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ids[i],
                    sequence: r.cycle as u32,
                    log_time: t_ns,
                    publish_time: t_ns,
                },
                &data,
            )
            .map_err(mcap_err(file))?;
        }
        n += 1;
    }
    w.finish().map_err(mcap_err(file))?;
    Ok(n)
}

/// `out/sessions/<UTC timestamp>/`, the default recording folder.
pub fn default_session_dir(root: &Path) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    root.join(format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    ))
}
