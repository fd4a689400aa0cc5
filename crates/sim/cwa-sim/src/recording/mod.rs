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

pub use load::{recorded_timing, recorded_trail, CycleTiming};
pub use replay::{replay, replay_into, replay_rows, ReplayOutcome};

use crate::error::SimError;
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
    move |source| SimError::Mcap {
        path: path.display().to_string(),
        source,
    }
}

pub(crate) fn bad_file(file: &Path) -> impl Fn(String) -> SimError + '_ {
    move |m| SimError::Io {
        path: file.display().to_string(),
        source: std::io::Error::other(m),
    }
}

/// The session's folder `dir`, made if missing and opened (a symbolic
/// link refused, see [`cwa_folder`]), to record into with [`record_in`].
/// Opened as the session starts, before anyone can connect.
pub fn session_folder(dir: &Path) -> Result<cwa_folder::Folder, SimError> {
    Ok(cwa_folder::Folder::open_or_make(
        dir,
        format!("the session folder {}", dir.display()),
        0o755,
    )?)
}

/// Records every [`Record`] from `records` into `file` until they end
/// (the loop has stopped and dropped its [`cwa_runtime::live::RecordSender`]), then closes the file cleanly.
/// Returns the number of cycles recorded. `file`'s folder is opened
/// first ([`session_folder`]); see [`record_in`].
pub fn record(
    file: &Path,
    info: &SessionInfo,
    records: impl IntoIterator<Item = Record>,
) -> Result<u64, SimError> {
    let dir = file
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    record_in(&session_folder(dir)?, file, info, records)
}

/// [`record`] into the folder `folder`, opened before: the file (named
/// by `file`'s last component; `file` names it in errors) is written
/// under a fresh temporary name in that descriptor and renamed there when
/// the records end, so a folder swapped for a link during the session
/// never receives the recording.
pub fn record_in(
    folder: &cwa_folder::Folder,
    file: &Path,
    info: &SessionInfo,
    records: impl IntoIterator<Item = Record>,
) -> Result<u64, SimError> {
    let name = file
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| bad_file(file)("not a file name".into()))?;
    let tmp = folder.temp(name, 0o600)?;
    let n = write_all(file, info, BufWriter::new(tmp.file()), records)?;
    tmp.commit()?;
    Ok(n)
}

fn write_all<W: std::io::Write + std::io::Seek>(
    file: &Path,
    info: &SessionInfo,
    out: BufWriter<W>,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn info() -> SessionInfo {
        SessionInfo {
            scenario_toml: String::new(),
            scenario_dir: None,
            rate_hz: 50.0,
            stale_ms: 100.0,
            resume_window_s: 0.5,
            external_base: false,
        }
    }

    #[test]
    fn a_session_folder_swapped_for_a_link_keeps_the_recording() {
        let d = tempfile::tempdir().unwrap();
        let session = d.path().join("sessions/20260101T000000Z");
        let elsewhere = d.path().join("elsewhere");
        std::fs::create_dir(&elsewhere).unwrap();
        let file = session.join("session.mcap");
        let (s, moved, e) = (session.clone(), d.path().join("moved"), elsewhere.clone());
        // The swap happens while the session runs: after the folder was
        // opened, before the recording is committed.
        let mut swapped = false;
        let records = std::iter::from_fn(move || {
            if !swapped {
                std::fs::rename(&s, &moved).unwrap();
                std::os::unix::fs::symlink(&e, &s).unwrap();
                swapped = true;
            }
            None
        });
        assert_eq!(record(&file, &info(), records).unwrap(), 0);
        let kept = d.path().join("moved/session.mcap");
        assert!(std::fs::metadata(&kept).unwrap().len() > 0);
        assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
        assert_eq!(
            std::fs::read_dir(d.path().join("moved")).unwrap().count(),
            1
        );
        // A session folder that is a link at the start is refused.
        let e = record(&file, &info(), std::iter::empty())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("symbolic link") && e.contains("session folder"),
            "{e}"
        );
        assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    }
}
