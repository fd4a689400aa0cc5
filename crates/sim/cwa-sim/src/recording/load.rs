//! Reading a recording back: every record checked before any message is
//! trusted, then the typed channels gathered cycle by cycle.

use super::channels::{ChangeData, ChangeMsg, CommandMsg, SonarMsg, StateMsg, TickMsg};
use super::integrity::{self, Ending};
use super::{bad_file, io_err, mcap_err, FORMAT};
use crate::error::SimError;
use cwa_control::Pose2;
use cwa_scenario::Scenario;
use cwa_world::Echo;
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One recorded cycle's inputs and its command.
#[derive(Debug, Clone, Default)]
pub(crate) struct Cyc {
    pub tick: Option<TickMsg>,
    pub command: Option<CommandMsg>,
    /// The recorded pose (used for an external base).
    pub pose: Option<Pose2>,
    /// The recorded sonar ranges (used for an external base).
    pub sonar: Vec<Echo>,
    pub change: Option<ChangeData>,
}

/// A recording read back: the session's scenario, rate and cycles.
pub(crate) struct Loaded {
    pub scenario: Scenario,
    pub rate_hz: f64,
    pub stale_ms: f64,
    pub resume_window_s: f64,
    pub cycles: BTreeMap<u64, Cyc>,
    pub external_base: bool,
    /// Finished, or where an unfinished one ends.
    pub ending: Ending,
}

/// A recording read and checked ([`open_recording`]): its whole records,
/// its `cwa-session` metadata, and how it ends.
pub(crate) struct Opened {
    /// The file's bytes up to its last whole record.
    pub bytes: Vec<u8>,
    /// The `cwa-session` metadata.
    pub info: BTreeMap<String, String>,
    /// Finished, or where an unfinished one ends.
    pub ending: Ending,
}

impl Opened {
    /// The reader's options: every chunk's CRC checked; an unfinished
    /// file ends at its last whole record.
    fn options(&self) -> enumset::EnumSet<mcap::read::Options> {
        let crcs = enumset::EnumSet::from(mcap::read::Options::ValidateChunkCrcs);
        match self.ending {
            Ending::Finished => crcs,
            Ending::Unfinished { .. } => crcs | mcap::read::Options::IgnoreEndMagic,
        }
    }

    /// Its messages, in file order, every chunk's CRC checked.
    pub fn messages<'a>(&'a self, file: &Path) -> Result<mcap::MessageStream<'a>, SimError> {
        mcap::MessageStream::new_with_options(&self.bytes, self.options()).map_err(mcap_err(file))
    }

    /// Its top-level records, in file order.
    pub fn records<'a>(&'a self, file: &Path) -> Result<mcap::read::LinearReader<'a>, SimError> {
        mcap::read::LinearReader::new_with_options(&self.bytes, self.options())
            .map_err(mcap_err(file))
    }
}

/// Reads `file` and checks it before anything else reads it
/// ([`integrity::check`]: the mcap crate's readers trust record lengths
/// that a damaged or crafted file gets wrong, and check no CRC unless
/// asked): its whole records, its `cwa-session` metadata, and how it
/// ends. A damaged file, or one that is not a CWA recording, is an error
/// naming it. Every reader of recordings starts here.
pub(crate) fn open_recording(file: &Path) -> Result<Opened, SimError> {
    let mut bytes = std::fs::read(file).map_err(io_err(file))?;
    let bad = bad_file(file);
    let ending = integrity::check(&bytes).map_err(&bad)?;
    if let Ending::Unfinished { complete_bytes, .. } = ending {
        bytes.truncate(complete_bytes as usize);
    }
    let mut opened = Opened {
        bytes,
        info: BTreeMap::new(),
        ending,
    };
    let mut info = None;
    for rec in opened.records(file)? {
        if let mcap::records::Record::Metadata(m) = rec.map_err(mcap_err(file))? {
            if m.name == "cwa-session" {
                info = Some(m.metadata);
            }
        }
    }
    opened.info = info.ok_or_else(|| bad("no cwa-session metadata: not a CWA recording".into()))?;
    Ok(opened)
}

fn decode<T: DeserializeOwned>(file: &Path, topic: &str, data: &[u8]) -> Result<T, SimError> {
    serde_json::from_slice(data).map_err(|e| bad_file(file)(format!("a {topic} message: {e}")))
}

fn number(info: &BTreeMap<String, String>, key: &str, file: &Path) -> Result<f64, SimError> {
    let bad = bad_file(file);
    info.get(key)
        .ok_or_else(|| bad(format!("cwa-session lacks {key}")))?
        .parse()
        .map_err(|_| bad(format!("cwa-session: {key} is not a number")))
}

/// How the recording `file` ends: finished, or where an unfinished one
/// (a session killed, a disk that filled) ends. A damaged file, or one
/// that is not a CWA recording, is an error naming it.
pub fn ending_of(file: &Path) -> Result<Ending, SimError> {
    Ok(open_recording(file)?.ending)
}

/// Reads `file` ([`open_recording`]) into the session's scenario and
/// cycles.
pub(crate) fn load(file: &Path) -> Result<Loaded, SimError> {
    let opened = open_recording(file)?;
    let info = &opened.info;
    let bad = bad_file(file);
    if info.get("format").map(String::as_str) != Some(FORMAT) {
        return Err(bad(format!(
            "recorded in format {} by cwa {}; this cwa replays format {FORMAT} (the tick's inputs)",
            info.get("format").map_or("1", String::as_str),
            info.get("version").map_or("?", String::as_str)
        )));
    }
    let toml = info
        .get("scenario_toml")
        .ok_or_else(|| bad("cwa-session lacks scenario_toml".into()))?;
    let dir = info.get("scenario_dir").map(PathBuf::from);
    let scenario = Scenario::parse(toml, "the recorded scenario", dir.as_deref())?;
    let rate_hz = number(info, "rate_hz", file)?;
    if !(rate_hz.is_finite() && (1.0..=1000.0).contains(&rate_hz)) {
        return Err(bad(format!("rate_hz {rate_hz} out of range")));
    }
    let stale_ms = number(info, "stale_ms", file)?;
    if !(stale_ms.is_finite() && stale_ms > 0.0 && stale_ms <= 10_000.0) {
        return Err(bad(format!("stale_ms {stale_ms} out of range")));
    }
    // Recorded before the window existed: every stale gap re-armed.
    let resume_window_s = match info.get("resume_window_s") {
        Some(_) => number(info, "resume_window_s", file)?,
        None => 0.0,
    };
    if !(resume_window_s.is_finite()
        && (0.0..=cwa_runtime::MAX_RESUME_WINDOW_S).contains(&resume_window_s))
    {
        return Err(bad(format!(
            "resume_window_s {resume_window_s} out of range"
        )));
    }
    let external_base = info.get("base").is_some_and(|b| b == "external");
    let mut cycles: BTreeMap<u64, Cyc> = BTreeMap::new();
    for msg in opened.messages(file)? {
        let msg = msg.map_err(mcap_err(file))?;
        let topic = msg.channel.topic.as_str();
        let data = &msg.data;
        match topic {
            "/tick" => {
                let m: TickMsg = decode(file, topic, data)?;
                let k = m.cycle;
                cycles.entry(k).or_default().tick = Some(m);
            }
            "/command" => {
                let m: CommandMsg = decode(file, topic, data)?;
                let k = m.cycle;
                cycles.entry(k).or_default().command = Some(m);
            }
            "/state" if external_base => {
                let m: StateMsg = decode(file, topic, data)?;
                cycles.entry(m.cycle).or_default().pose = Some(m.pose.into());
            }
            "/sonar" if external_base => {
                let m: SonarMsg = decode(file, topic, data)?;
                cycles.entry(m.cycle).or_default().sonar = m
                    .ranges_m
                    .iter()
                    .map(|r| r.map_or(Echo::NoEcho, Echo::Range))
                    .collect();
            }
            "/change" => {
                let m: ChangeMsg = decode(file, topic, data)?;
                cycles.entry(m.cycle).or_default().change = Some(m.change);
            }
            _ => {}
        }
    }
    Ok(Loaded {
        scenario,
        rate_hz,
        stale_ms,
        resume_window_s,
        cycles,
        external_base,
        ending: opened.ending.clone(),
    })
}

/// The chair's positions in a recording, cycle by cycle (from `/state`),
/// for walk-through programming (`cwa path from-trace`). A damaged file is
/// an error naming it.
pub fn recorded_trail(file: &Path) -> Result<Vec<[f64; 2]>, SimError> {
    let opened = open_recording(file)?;
    let mut poses: BTreeMap<u64, [f64; 2]> = BTreeMap::new();
    for msg in opened.messages(file)? {
        let msg = msg.map_err(mcap_err(file))?;
        if msg.channel.topic != "/state" {
            continue;
        }
        let m: StateMsg = decode(file, "/state", &msg.data)?;
        if m.pose.x_m.is_finite() && m.pose.y_m.is_finite() {
            poses.insert(m.cycle, [m.pose.x_m, m.pose.y_m]);
        }
    }
    if poses.is_empty() {
        return Err(bad_file(file)(
            "the recording holds no /state message".into(),
        ));
    }
    Ok(poses.into_values().collect())
}

/// When one recorded cycle ran, and how old the driver's frame was: what a
/// reader needs to tell a cycle the machine delayed from one on time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CycleTiming {
    /// The cycle's number.
    pub cycle: u64,
    /// The loop's clock as the cycle began, ns.
    pub now_ns: u64,
    /// When the driver's frame arrived, ns on the same clock (`None`:
    /// nobody drove).
    pub frame_received_ns: Option<u64>,
}

/// The loop's rate, Hz, and the timing of every cycle of a recording
/// (from `/tick`), in cycle order. A damaged file is an error naming it.
pub fn recorded_timing(file: &Path) -> Result<(f64, Vec<CycleTiming>), SimError> {
    let opened = open_recording(file)?;
    let rate_hz = number(&opened.info, "rate_hz", file)?;
    if !(rate_hz.is_finite() && (1.0..=1000.0).contains(&rate_hz)) {
        return Err(bad_file(file)(format!("rate_hz {rate_hz} out of range")));
    }
    let mut out: BTreeMap<u64, CycleTiming> = BTreeMap::new();
    for msg in opened.messages(file)? {
        let msg = msg.map_err(mcap_err(file))?;
        if msg.channel.topic != "/tick" {
            continue;
        }
        let m: TickMsg = decode(file, "/tick", &msg.data)?;
        out.insert(
            m.cycle,
            CycleTiming {
                cycle: m.cycle,
                now_ns: m.now_ns,
                frame_received_ns: m.frame.map(|f| f.received_ns),
            },
        );
    }
    if out.is_empty() {
        return Err(bad_file(file)(
            "the recording holds no /tick message".into(),
        ));
    }
    Ok((rate_hz, out.into_values().collect()))
}
