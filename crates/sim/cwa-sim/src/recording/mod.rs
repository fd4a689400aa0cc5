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
//! The file has its final name from the start (`O_EXCL`: an earlier
//! recording is never written over) and is written so that a killed
//! process loses at most the last second: the recorder closes its chunk
//! (its records, its CRC) and hands it to the OS at least every
//! [`FLUSH_EVERY`], asks the OS to put it on the disk (`fdatasync`) at
//! least every [`SYNC_EVERY`], and at a clean end adds the summary and
//! index and syncs. Every reader checks the file first (`integrity`):
//! an unfinished file is read up to its last whole chunk and said to be
//! unfinished ([`Ending::Unfinished`]); damage anywhere is refused.

pub mod channels;
mod integrity;
mod load;
mod recover;
mod replay;

pub use integrity::Ending;
pub use load::{ending_of, recorded_timing, recorded_trail, CycleTiming};
pub use recover::{recover, Recovered};
pub use replay::{replay, replay_into, replay_rows, ReplayOutcome};

use crate::error::SimError;
use cwa_runtime::live::Record;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How often, at least, the recorder closes its chunk and hands it to the
/// OS: what a killed process can lose of a recording, at most (plus what
/// the loop's queue held).
pub const FLUSH_EVERY: Duration = Duration::from_millis(500);
/// How often, at least, the recorder asks the OS to put what it was handed
/// on the disk (`fdatasync`): what a power cut can lose, at most.
pub const SYNC_EVERY: Duration = Duration::from_secs(10);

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
    // The OS's own error (the disk full, a quota) kept as it is.
    move |source| match source {
        mcap::McapError::Io(source) => SimError::Io {
            path: path.display().to_string(),
            source,
        },
        source => SimError::Mcap {
            path: path.display().to_string(),
            source,
        },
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
/// Returns the number of cycles recorded; a write that fails is an error
/// (the recording written before it stays readable). `file`'s folder is
/// opened first ([`session_folder`]); see [`record_in`].
pub fn record(
    file: &Path,
    info: &SessionInfo,
    records: impl IntoIterator<Item = Record>,
) -> Result<u64, SimError> {
    let dir = file
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let out = record_in(&session_folder(dir)?, file, info, records, &|_| {})?;
    match out.stopped {
        None => Ok(out.cycles),
        Some(s) => Err(s.error),
    }
}

/// Why a recording stopped before its session ended.
#[derive(Debug)]
pub struct Stopped {
    /// The first cycle not recorded.
    pub cycle: u64,
    /// Its time, s.
    pub t_s: f64,
    /// The write that failed (the disk full, a quota, an I/O error).
    pub error: SimError,
}

impl std::fmt::Display for Stopped {
    /// The one line said when it happens: what failed, that the chair
    /// goes on, and that what was recorded stays readable.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the recording stopped at cycle {} (t = {:.2} s): {}; the chair goes on as before, and the {} cycles recorded before stay readable (cwa replay)",
            self.cycle, self.t_s, self.error, self.cycle
        )
    }
}

/// What a recorder did: the cycles recorded, and why it stopped early if
/// it did.
#[derive(Debug)]
pub struct RecordOutcome {
    /// Cycles recorded.
    pub cycles: u64,
    /// Why the recording stopped before the records ended (`None`: it
    /// recorded them all).
    pub stopped: Option<Stopped>,
}

/// [`record`] into the folder `folder`, opened before (so a folder
/// swapped for a link during the session never receives the recording):
/// the new file named by `file`'s last component (`file` names it in
/// errors), made under that name at once, chunk by chunk (see the
/// module's docs), synced at the end. When a write fails (the disk full,
/// a quota, an I/O error) the recorder stops writing, calls `on_stop`
/// with the one line that says so ([`Stopped`]), and takes the records
/// that follow without writing them, so that the loop, which never waits
/// on it, goes on exactly as before; the file keeps what was written
/// before (nothing more is written to it, not even on closing). An error
/// only when the file cannot be made.
pub fn record_in(
    folder: &cwa_folder::Folder,
    file: &Path,
    info: &SessionInfo,
    records: impl IntoIterator<Item = Record>,
    on_stop: &dyn Fn(&Stopped),
) -> Result<RecordOutcome, SimError> {
    Ok(record_to(
        create(folder, file)?,
        file,
        info,
        records,
        on_stop,
    ))
}

/// The new recording `file` (named by its last component) in `folder`,
/// made under its name at once (`O_EXCL`): refused when a recording is
/// there already (a recording is never written over). Made before the
/// session starts, so that a refusal stops it before anyone drives.
pub fn create(folder: &cwa_folder::Folder, file: &Path) -> Result<std::fs::File, SimError> {
    let name = file
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| bad_file(file)("not a file name".into()))?;
    let out = folder.create_new(name, 0o600).map_err(|e| match e {
        cwa_folder::FolderError::Exists { .. } => bad_file(file)(
            "a recording is there already, and a recording is never written over: record into another folder"
                .into(),
        ),
        e => e.into(),
    })?;
    folder.sync();
    Ok(out)
}

/// A recording an earlier session left at `file` (the same `--record`
/// folder again, a trial run again) is kept beside it as
/// `NAME.earlier-N.mcap` (the first free `N`), so that the new one can
/// take the name and nothing is written over: the name it is kept under,
/// if there was one.
pub fn keep_earlier(file: &Path) -> Result<Option<PathBuf>, SimError> {
    if std::fs::symlink_metadata(file).is_err() {
        return Ok(None);
    }
    let dir = file.parent().unwrap_or(Path::new("."));
    let stem = file
        .file_stem()
        .map_or_else(|| "session".into(), |s| s.to_string_lossy().into_owned());
    let free = (1..10_000)
        .map(|n| dir.join(format!("{stem}.earlier-{n}.mcap")))
        .find(|p| std::fs::symlink_metadata(p).is_err())
        .ok_or_else(|| bad_file(file)("10 000 earlier recordings are kept beside it".into()))?;
    std::fs::rename(file, &free).map_err(io_err(file))?;
    Ok(Some(free))
}

/// [`record_in`] into `out`, the recording made by [`create`] (`file`
/// names it in errors).
pub fn record_to(
    out: std::fs::File,
    file: &Path,
    info: &SessionInfo,
    records: impl IntoIterator<Item = Record>,
    on_stop: &dyn Fn(&Stopped),
) -> RecordOutcome {
    let mut records = records.into_iter();
    let sync = match out.try_clone() {
        Ok(s) => s,
        Err(e) => return stop(0, (None, io_err(file)(e)), &mut records, on_stop),
    };
    let (cycles, failed) = write_all(file, info, Latch::new(out), &sync, &mut records);
    let failed = failed.or_else(|| sync.sync_all().err().map(|e| (None, io_err(file)(e))));
    match failed {
        None => RecordOutcome {
            cycles,
            stopped: None,
        },
        Some(f) => stop(cycles, f, &mut records, on_stop),
    }
}

/// The recording stopped after `cycles` by `failed`: said once, and the
/// records that follow taken without writing them (the loop never waits
/// on the recorder).
fn stop(
    cycles: u64,
    (at, error): (Option<Record>, SimError),
    records: &mut dyn Iterator<Item = Record>,
    on_stop: &dyn Fn(&Stopped),
) -> RecordOutcome {
    let (cycle, t_s) = at.map_or((cycles, 0.0), |r| (r.cycle, r.t_s));
    let s = Stopped { cycle, t_s, error };
    on_stop(&s);
    records.for_each(drop);
    RecordOutcome {
        cycles,
        stopped: Some(s),
    }
}

/// A file that, after its first failed write, refuses every write, flush
/// and seek without touching the file again: so that a recording whose
/// disk filled keeps what was written before it (the MCAP writer's
/// closing, on drop, cannot add a half-written summary).
struct Latch {
    file: std::fs::File,
    failed: bool,
}

/// The recorder's output: buffered in front of the latch (so that the
/// buffer's own flush on drop meets the latch too).
type Out = std::io::BufWriter<Latch>;

impl Latch {
    fn new(file: std::fs::File) -> Out {
        std::io::BufWriter::new(Self {
            file,
            failed: false,
        })
    }

    fn guard<T>(
        &mut self,
        f: impl FnOnce(&mut std::fs::File) -> std::io::Result<T>,
    ) -> std::io::Result<T> {
        if self.failed {
            return Err(std::io::Error::other("an earlier write failed"));
        }
        let r = f(&mut self.file);
        self.failed = r.is_err();
        r
    }
}

impl std::io::Write for Latch {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.guard(|f| f.write(buf))
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.guard(|f| f.flush())
    }
}

impl std::io::Seek for Latch {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.guard(|f| f.seek(pos))
    }
}

/// The MCAP writer of a recording: uncompressed chunks, each with its CRC,
/// the data section's and the summary's CRCs.
fn writer<W: std::io::Write + std::io::Seek>(
    file: &Path,
    out: W,
) -> Result<mcap::Writer<W>, SimError> {
    mcap::Writer::with_options(
        out,
        mcap::WriteOptions::new()
            .compression(None)
            .profile("cwa")
            .calculate_chunk_crcs(true)
            .calculate_data_section_crc(true)
            .calculate_summary_section_crc(true),
    )
    .map_err(mcap_err(file))
}

/// Writes the records as they come: the cycles written, and the record
/// at which a write failed (`None`: the header or the close) with the
/// error, if one did.
fn write_all(
    file: &Path,
    info: &SessionInfo,
    out: Out,
    sync: &std::fs::File,
    records: &mut dyn Iterator<Item = Record>,
) -> (u64, Option<(Option<Record>, SimError)>) {
    let mut w = match start(file, info, out) {
        Ok(w) => w,
        Err(e) => return (0, Some((None, e))),
    };
    let mut n = 0u64;
    let mut cadence = Cadence::new();
    for r in &mut *records {
        if let Err(e) = write_record(&mut w.0, &w.1, file, &r)
            .and_then(|()| cadence.after_record(&mut w.0, sync, file))
        {
            return (n, Some((Some(r), e)));
        }
        n += 1;
    }
    match w.0.finish() {
        Ok(_) => (n, None),
        Err(e) => (n, Some((None, mcap_err(file)(e)))),
    }
}

/// The writer with the session's metadata and every channel, and the
/// channels' ids.
fn start(
    file: &Path,
    info: &SessionInfo,
    out: Out,
) -> Result<(mcap::Writer<Out>, [u16; 8]), SimError> {
    let mut w = writer(file, out)?;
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
    Ok((w, ids))
}

/// One record's messages, each on its channel.
fn write_record(
    w: &mut mcap::Writer<Out>,
    ids: &[u16; 8],
    file: &Path,
    r: &Record,
) -> Result<(), SimError> {
    let t_ns = (r.t_s * 1e9).round() as u64;
    let msgs = channels::messages(r).map_err(|e| SimError::Io {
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
    Ok(())
}

/// When the recorder last closed its chunk and last synced.
struct Cadence {
    flushed: Instant,
    synced: Instant,
}

impl Cadence {
    fn new() -> Self {
        Self {
            flushed: Instant::now(),
            synced: Instant::now(),
        }
    }

    /// After a record: the chunk closed and handed to the OS once
    /// [`FLUSH_EVERY`] has passed, and synced once [`SYNC_EVERY`] has.
    fn after_record<W: std::io::Write + std::io::Seek>(
        &mut self,
        w: &mut mcap::Writer<W>,
        sync: &std::fs::File,
        file: &Path,
    ) -> Result<(), SimError> {
        if self.flushed.elapsed() < FLUSH_EVERY {
            return Ok(());
        }
        w.flush().map_err(mcap_err(file))?;
        self.flushed = Instant::now();
        if self.synced.elapsed() >= SYNC_EVERY {
            sync.sync_data().map_err(io_err(file))?;
            self.synced = Instant::now();
        }
        Ok(())
    }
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

    #[test]
    fn an_earlier_recording_is_kept_beside_and_never_written_over() {
        let d = tempfile::tempdir().unwrap();
        let file = d.path().join("session.mcap");
        assert_eq!(keep_earlier(&file).unwrap(), None);
        for (n, text) in [(1, "first"), (2, "second")] {
            std::fs::write(&file, text).unwrap();
            let kept = keep_earlier(&file).unwrap().unwrap();
            assert_eq!(kept, d.path().join(format!("session.earlier-{n}.mcap")));
            assert_eq!(std::fs::read_to_string(&kept).unwrap(), text);
            assert!(!file.exists());
        }
        // The new one is made under the name; a second make is refused.
        let folder = session_folder(d.path()).unwrap();
        create(&folder, &file).unwrap();
        let e = create(&folder, &file).unwrap_err().to_string();
        assert!(e.contains("never written over"), "{e}");
    }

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
