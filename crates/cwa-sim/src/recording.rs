//! Recorded sessions (`session.mcap`) and their replay.
//!
//! A served session is recorded cycle by cycle into an MCAP file with
//! JSON-schema channels (Foxglove opens and plots it): `/stick` (the stick
//! received and the one applied, with the cycle it was applied in, the
//! soft stop and the safety state), `/state`, `/command`, `/wheels`,
//! `/feedback`, `/sonar` (the ring's ranges the cycle used, `null` for no
//! echo) and `/loop` (the period). A metadata record `cwa-session`
//! holds the scenario's text and the loop's rate, so that [`replay`] can
//! rebuild the same cycle and run the recorded inputs through it.
//!
//! The file is written beside its name and renamed into place when the
//! session closes (synced), so a recording is never left half-written
//! under its name.

use crate::error::SimError;
use crate::files::commit_temp;
use crate::live::{SimBase, SimSensors};
use crate::Scenario;
use cwa_control::{Mode, Pose2, StickInput};
use cwa_runtime::live::{Base, Record, Sensors};
use cwa_runtime::{Cycle, CycleInput};
use cwa_world::Echo;
use serde_json::json;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::Receiver;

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
    /// The base and sensors were outside the program (a robot, `cwa
    /// ros2`): the replay takes each cycle's recorded pose and sonar
    /// instead of simulating the chair and ring.
    pub external_base: bool,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> SimError + '_ {
    move |source| SimError::Io {
        path: path.display().to_string(),
        source,
    }
}

fn mcap_err(path: &Path) -> impl Fn(mcap::McapError) -> SimError + '_ {
    move |e| SimError::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// The channels, with their JSON schemas.
const CHANNELS: [(&str, &str); 8] = [
    (
        "/stick",
        r#"{"type":"object","properties":{"cycle":{"type":"integer"},"received":{"type":"object","properties":{"fx":{"type":"number"},"fy":{"type":"number"}}},"applied":{"type":"object","properties":{"fx":{"type":"number"},"fy":{"type":"number"}}},"soft_stop":{"type":"boolean"},"safety":{"type":"string"}}}"#,
    ),
    (
        "/state",
        r#"{"type":"object","properties":{"cycle":{"type":"integer"},"t_s":{"type":"number"},"mode":{"type":"string"},"pose":{"type":"object","properties":{"x_m":{"type":"number"},"y_m":{"type":"number"},"heading_rad":{"type":"number"}}},"s_d_m":{"type":"number"},"lateral_error_m":{"type":"number"},"lambda":{"type":"number"},"danger":{"type":"boolean"},"nearest_echo_m":{"type":["number","null"]},"status":{"type":"string"}}}"#,
    ),
    (
        "/command",
        r#"{"type":"object","properties":{"cycle":{"type":"integer"},"v_mps":{"type":"number"},"omega_radps":{"type":"number"}}}"#,
    ),
    (
        "/wheels",
        r#"{"type":"object","properties":{"cycle":{"type":"integer"},"left_mps":{"type":"number"},"right_mps":{"type":"number"}}}"#,
    ),
    (
        "/feedback",
        r#"{"type":"object","properties":{"cycle":{"type":"integer"},"fx":{"type":"number"},"fy":{"type":"number"},"f_ob":{"type":"array"},"f_pe":{"type":"array"}}}"#,
    ),
    (
        "/sonar",
        r#"{"type":"object","properties":{"cycle":{"type":"integer"},"ranges_m":{"type":"array","items":{"type":["number","null"]}}}}"#,
    ),
    (
        "/loop",
        r#"{"type":"object","properties":{"cycle":{"type":"integer"},"period_us":{"type":"number"}}}"#,
    ),
    (
        "/restart",
        r#"{"type":"object","properties":{"cycle":{"type":"integer"},"pose":{"type":"object"},"control_points":{"type":["array","null"]}}}"#,
    ),
];

/// Records every [`Record`] from `records` into `file` until the sender
/// is dropped (the loop has stopped), then closes the file cleanly.
/// Returns the number of cycles recorded.
pub fn record(file: &Path, info: &SessionInfo, records: Receiver<Record>) -> Result<u64, SimError> {
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    let (out, tmp) = crate::files::temp_file_beside(file)?;
    let result = (|| {
        let mut w = mcap::Writer::with_options(
            BufWriter::new(out),
            mcap::WriteOptions::new().compression(None).profile("cwa"),
        )
        .map_err(mcap_err(file))?;
        let mut meta = BTreeMap::new();
        meta.insert("scenario_toml".to_string(), info.scenario_toml.clone());
        if let Some(d) = &info.scenario_dir {
            meta.insert("scenario_dir".to_string(), d.display().to_string());
        }
        meta.insert("rate_hz".to_string(), info.rate_hz.to_string());
        meta.insert("stale_ms".to_string(), info.stale_ms.to_string());
        meta.insert(
            "base".to_string(),
            if info.external_base {
                "external"
            } else {
                "simulated"
            }
            .to_string(),
        );
        meta.insert("version".to_string(), env!("CARGO_PKG_VERSION").to_string());
        w.write_metadata(&mcap::records::Metadata {
            name: "cwa-session".into(),
            metadata: meta,
        })
        .map_err(mcap_err(file))?;
        let mut ids = [0u16; CHANNELS.len()];
        for (i, (topic, schema)) in CHANNELS.iter().enumerate() {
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
            let step = &r.report.step;
            let msgs = [
                json!({"cycle": r.cycle, "received": {"fx": r.received.fx, "fy": r.received.fy}, "applied": {"fx": r.applied.fx, "fy": r.applied.fy}, "soft_stop": r.soft_stop, "safety": r.safety.as_str()}),
                json!({"cycle": r.cycle, "t_s": r.t_s, "mode": step.mode.as_str(), "pose": {"x_m": r.pose.x_m, "y_m": r.pose.y_m, "heading_rad": r.pose.heading_rad}, "s_d_m": step.s_d_m, "lateral_error_m": step.lateral_error_m, "lambda": step.lambda, "danger": r.report.danger, "nearest_echo_m": r.report.nearest_echo_m, "status": step.status.as_str()}),
                json!({"cycle": r.cycle, "v_mps": step.command.v_mps, "omega_radps": step.command.omega_radps}),
                json!({"cycle": r.cycle, "left_mps": step.wheels.left_mps, "right_mps": step.wheels.right_mps}),
                json!({"cycle": r.cycle, "fx": r.report.f_fb_in_chair[0], "fy": r.report.f_fb_in_chair[1], "f_ob": r.report.f_ob_in_chair, "f_pe": r.report.f_pe_in_chair}),
                json!({"cycle": r.cycle, "ranges_m": r.sonar.as_slice().iter().map(|v| v.is_finite().then_some(*v)).collect::<Vec<_>>()}),
                json!({"cycle": r.cycle, "period_us": r.period_us}),
            ];
            let restart = r.restart.as_ref().map(|x| {
                json!({"cycle": r.cycle, "pose": {"x_m": x.pose.x_m, "y_m": x.pose.y_m, "heading_rad": x.pose.heading_rad}, "control_points": x.path.as_ref().map(|p| p.control_points().iter().map(|c| [c.x, c.y]).collect::<Vec<_>>())})
            });
            for (i, m) in msgs.iter().chain(restart.iter()).enumerate() {
                let data = serde_json::to_vec(m).map_err(|e| SimError::Io {
                    path: file.display().to_string(),
                    source: std::io::Error::other(e),
                })?;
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
    })();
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

/// How a replay compared with the recording.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayOutcome {
    /// Every command the same to the bit.
    BitIdentical {
        /// Cycles compared.
        cycles: u64,
    },
    /// The first cycle whose command differs, with both.
    Differs {
        /// The cycle.
        cycle: u64,
        /// `(v, ω)` recorded.
        recorded: (f64, f64),
        /// `(v, ω)` replayed.
        replayed: (f64, f64),
    },
}

struct Cyc {
    applied: StickInput,
    soft_stop: bool,
    mode: Option<Mode>,
    command: Option<(f64, f64)>,
    /// The recorded pose (used for an external base).
    pose: Option<Pose2>,
    /// The recorded sonar ranges, `None` for no echo (external base).
    sonar: Vec<Echo>,
    /// A restart before this cycle: the pose and the new path's control
    /// points, if any.
    restart: Option<(Pose2, Option<Vec<[f64; 2]>>)>,
}

fn field<'a>(
    v: &'a serde_json::Value,
    key: &str,
    file: &Path,
) -> Result<&'a serde_json::Value, SimError> {
    v.get(key).ok_or_else(|| SimError::Io {
        path: file.display().to_string(),
        source: std::io::Error::other(format!("a recorded message lacks {key:?}")),
    })
}

fn num(v: &serde_json::Value, file: &Path) -> Result<f64, SimError> {
    v.as_f64().ok_or_else(|| SimError::Io {
        path: file.display().to_string(),
        source: std::io::Error::other(format!("a recorded value {v} is not a number")),
    })
}

/// A recording read back: the session's scenario, rate and cycles.
struct Loaded {
    scenario: Scenario,
    rate_hz: f64,
    cycles: BTreeMap<u64, Cyc>,
    external_base: bool,
}

fn bad_file(file: &Path) -> impl Fn(String) -> SimError + '_ {
    move |m| SimError::Io {
        path: file.display().to_string(),
        source: std::io::Error::other(m),
    }
}

/// Reads `file` and checks every record of it before anything else reads
/// it (the message reader of the mcap crate trusts record lengths that a
/// damaged or crafted file gets wrong): its bytes and its `cwa-session`
/// metadata. A damaged or truncated file, or one that is not a CWA
/// recording, is an error naming it. Every reader of recordings starts
/// here.
fn open_recording(file: &Path) -> Result<(Vec<u8>, BTreeMap<String, String>), SimError> {
    let bytes = std::fs::read(file).map_err(io_err(file))?;
    let bad = bad_file(file);
    let mut info = None;
    for rec in mcap::read::LinearReader::new(&bytes).map_err(mcap_err(file))? {
        if let mcap::records::Record::Metadata(m) = rec.map_err(mcap_err(file))? {
            if m.name == "cwa-session" {
                info = Some(m.metadata);
            }
        }
    }
    let info = info.ok_or_else(|| bad("no cwa-session metadata: not a CWA recording".into()))?;
    Ok((bytes, info))
}

/// Reads `file` ([`open_recording`]) into the session's scenario and
/// cycles.
fn load(file: &Path) -> Result<Loaded, SimError> {
    let (bytes, info) = open_recording(file)?;
    let bad = bad_file(file);
    let get = |k: &str| {
        info.get(k)
            .cloned()
            .ok_or_else(|| bad(format!("cwa-session lacks {k}")))
    };
    let dir = info.get("scenario_dir").map(PathBuf::from);
    let scenario = Scenario::parse(
        &get("scenario_toml")?,
        "the recorded scenario",
        dir.as_deref(),
    )?;
    let rate_hz: f64 = get("rate_hz")?.parse().map_err(|_| bad("rate_hz".into()))?;
    if !(rate_hz.is_finite() && (1.0..=1000.0).contains(&rate_hz)) {
        return Err(bad(format!("rate_hz {rate_hz} out of range")));
    }
    let external_base = info.get("base").is_some_and(|b| b == "external");
    // The per-cycle inputs and commands.
    let mut cycles: BTreeMap<u64, Cyc> = BTreeMap::new();
    for msg in mcap::MessageStream::new(&bytes).map_err(mcap_err(file))? {
        let msg = msg.map_err(mcap_err(file))?;
        let v: serde_json::Value = serde_json::from_slice(&msg.data)
            .map_err(|e| bad(format!("a message is not JSON: {e}")))?;
        let k = field(&v, "cycle", file)?
            .as_u64()
            .ok_or_else(|| bad("cycle is not an integer".into()))?;
        let c = cycles.entry(k).or_insert(Cyc {
            applied: StickInput::default(),
            soft_stop: true,
            mode: None,
            command: None,
            pose: None,
            sonar: Vec::new(),
            restart: None,
        });
        match msg.channel.topic.as_str() {
            "/stick" => {
                let a = field(&v, "applied", file)?;
                c.applied = StickInput::new(
                    num(field(a, "fx", file)?, file)?,
                    num(field(a, "fy", file)?, file)?,
                );
                c.soft_stop = field(&v, "soft_stop", file)?.as_bool().unwrap_or(true);
            }
            "/state" => {
                let m = field(&v, "mode", file)?.as_str().unwrap_or("");
                c.mode = Some(m.parse().map_err(|_| bad(format!("unknown mode {m:?}")))?);
                if external_base {
                    let p = field(&v, "pose", file)?;
                    c.pose = Some(Pose2::new(
                        num(field(p, "x_m", file)?, file)?,
                        num(field(p, "y_m", file)?, file)?,
                        num(field(p, "heading_rad", file)?, file)?,
                    ));
                }
            }
            "/restart" => {
                let p = field(&v, "pose", file)?;
                let pose = Pose2::new(
                    num(field(p, "x_m", file)?, file)?,
                    num(field(p, "y_m", file)?, file)?,
                    num(field(p, "heading_rad", file)?, file)?,
                );
                let points = match field(&v, "control_points", file)? {
                    serde_json::Value::Null => None,
                    serde_json::Value::Array(a) => Some(
                        a.iter()
                            .map(|q| {
                                let q = q.as_array().filter(|q| q.len() == 2).ok_or_else(|| {
                                    bad("a restart's control point is not [x, y]".into())
                                })?;
                                Ok([num(&q[0], file)?, num(&q[1], file)?])
                            })
                            .collect::<Result<Vec<_>, SimError>>()?,
                    ),
                    _ => return Err(bad("control_points is not a list".into())),
                };
                c.restart = Some((pose, points));
            }
            "/sonar" if external_base => {
                let r = field(&v, "ranges_m", file)?
                    .as_array()
                    .ok_or_else(|| bad("ranges_m is not a list".into()))?;
                c.sonar = r
                    .iter()
                    .map(|x| match x {
                        serde_json::Value::Null => Ok(Echo::NoEcho),
                        x => num(x, file).map(Echo::Range),
                    })
                    .collect::<Result<_, _>>()?;
            }
            "/command" => {
                c.command = Some((
                    num(field(&v, "v_mps", file)?, file)?,
                    num(field(&v, "omega_radps", file)?, file)?,
                ));
            }
            _ => {}
        }
    }
    Ok(Loaded {
        scenario,
        rate_hz,
        cycles,
        external_base,
    })
}

/// Replays `file`: rebuilds the session's cycle from its metadata and runs
/// the recorded inputs (the stick applied and the soft stop of every cycle,
/// the mode) through it on the simulated chair, comparing each command to
/// the recorded one bit for bit. A damaged or truncated file is an error.
pub fn replay(file: &Path) -> Result<ReplayOutcome, SimError> {
    let loaded = load(file)?;
    Ok(run_replay(&loaded, file, &mut crate::run::NullSink)?.0)
}

/// [`replay`], handing each replayed cycle's trace row to `sink` (as
/// [`crate::run_streaming`] does): the rows of a live session, from its
/// recording.
pub fn replay_rows(
    file: &Path,
    sink: &mut dyn crate::run::TraceSink,
) -> Result<ReplayOutcome, SimError> {
    let loaded = load(file)?;
    Ok(run_replay(&loaded, file, sink)?.0)
}

/// [`replay`], and when the replay is bit-identical, the session's `cwa
/// sim` outputs (`trace.csv`, `summary.json`, `trajectory.png`) written
/// into `dir` as [`crate::simulate_into`] writes them. When a command
/// differs the outputs are not written (the replay is then not the
/// session) and `None` is returned with the difference.
pub fn replay_into(
    file: &Path,
    dir: &Path,
) -> Result<(ReplayOutcome, Option<crate::output::Outputs>), SimError> {
    let loaded = load(file)?;
    let mut outcome = None;
    let written = crate::output::write_outputs(dir, &loaded.scenario, false, |sink| {
        let (o, stream) = run_replay(&loaded, file, sink)?;
        let keep = matches!(o, ReplayOutcome::BitIdentical { .. });
        outcome = Some(o);
        Ok((stream, keep))
    })?;
    let outcome = outcome.ok_or_else(|| bad_file(file)("the replay did not run".into()))?;
    Ok((outcome, written.map(|(_, out)| out)))
}

/// Runs the loaded cycles, each row into `sink`, until the end or the
/// first command that differs.
fn run_replay(
    loaded: &Loaded,
    file: &Path,
    sink: &mut dyn crate::run::TraceSink,
) -> Result<(ReplayOutcome, crate::run::StreamOutcome), SimError> {
    let bad = bad_file(file);
    let (scenario, rate_hz, cycles) = (&loaded.scenario, loaded.rate_hz, &loaded.cycles);
    // The same cycle on the simulated chair.
    let controller = cwa_control::Controller::new(
        std::sync::Arc::new(scenario.path().clone()),
        scenario.params(),
        scenario.limits(),
        scenario.mode(),
        scenario.start(),
    )
    .and_then(|c| c.with_geometry(scenario.geometry()))
    .map_err(|e| bad(e.to_string()))?;
    let mut cycle = Cycle::new(controller, scenario.sensors(), scenario.obstacle_force())
        .map_err(|e| bad(e.to_string()))?;
    let mut base = SimBase::new(scenario.start());
    let mut sensors = SimSensors::new(scenario.sensors(), scenario.world().clone())
        .map_err(|e| bad(e.to_string()))?;
    let dt = 1.0 / rate_hz;
    let truth = crate::run::GroundTruth::of(scenario);
    let mut summary = crate::run::summary_for(scenario, dt);
    let mut trail = crate::trail::Trail::new(4000);
    let mut n = 0u64;
    for (expect_k, (k, c)) in cycles.iter().enumerate() {
        if *k != expect_k as u64 {
            return Err(bad(format!(
                "the recording skips from cycle {} to {k}: truncated or damaged",
                expect_k.saturating_sub(1)
            )));
        }
        let Some(recorded) = c.command else {
            return Err(bad(format!(
                "cycle {k} has no command: truncated or damaged"
            )));
        };
        if let Some(m) = c.mode {
            if m != cycle.controller().mode() {
                cycle.set_mode(m);
            }
        }
        // A restart recorded before this cycle: the same one.
        if let Some((pose, points)) = &c.restart {
            let path = match points {
                Some(p) => Some(std::sync::Arc::new(
                    cwa_path::GuidePath::from_xy(p)
                        .map_err(|e| bad(format!("cycle {k}: the restart's path: {e}")))?,
                )),
                None => None,
            };
            if !loaded.external_base {
                base.reset_pose(*pose).map_err(&bad)?;
            }
            cycle
                .restart(path, *pose)
                .map_err(|e| bad(format!("cycle {k}: the restart: {e}")))?;
        }
        cycle.set_soft_stop(c.soft_stop);
        let t = *k as f64 * dt;
        // An external base's pose and sonar are the recorded ones; the
        // simulated chair and ring are re-run otherwise.
        let (pose, echoes) = if loaded.external_base {
            let pose = c
                .pose
                .ok_or_else(|| bad(format!("cycle {k} has no pose: truncated or damaged")))?;
            (pose, (!c.sonar.is_empty()).then_some(c.sonar.as_slice()))
        } else {
            let pose = base.odometry().map_err(&bad)?;
            (pose, sensors.read(t, pose))
        };
        let r = cycle.step(&CycleInput {
            pose,
            stick: c.applied,
            dt_s: dt,
            echoes,
        });
        let row = truth.row(t, pose, c.applied, &r);
        summary.push(&row);
        trail.push(pose.x_m, pose.y_m);
        sink.row(&row)?;
        let got = (r.step.command.v_mps, r.step.command.omega_radps);
        if got.0.to_bits() != recorded.0.to_bits() || got.1.to_bits() != recorded.1.to_bits() {
            let stream = crate::run::StreamOutcome {
                summary: summary.finish(),
                trail,
            };
            return Ok((
                ReplayOutcome::Differs {
                    cycle: *k,
                    recorded,
                    replayed: got,
                },
                stream,
            ));
        }
        base.apply(r.step.command, r.step.wheels, dt)
            .map_err(&bad)?;
        n += 1;
    }
    if n == 0 {
        return Err(bad("the recording holds no cycle".into()));
    }
    Ok((
        ReplayOutcome::BitIdentical { cycles: n },
        crate::run::StreamOutcome {
            summary: summary.finish(),
            trail,
        },
    ))
}

/// The chair's positions in a recording, cycle by cycle (from `/state`),
/// for walk-through programming (`cwa path from-trace`). A damaged file is
/// an error naming it.
pub fn recorded_trail(file: &Path) -> Result<Vec<[f64; 2]>, SimError> {
    let (bytes, _) = open_recording(file)?;
    let bad = bad_file(file);
    let mut poses: BTreeMap<u64, [f64; 2]> = BTreeMap::new();
    for msg in mcap::MessageStream::new(&bytes).map_err(mcap_err(file))? {
        let msg = msg.map_err(mcap_err(file))?;
        if msg.channel.topic != "/state" {
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&msg.data)
            .map_err(|e| bad(format!("a message is not JSON: {e}")))?;
        let k = field(&v, "cycle", file)?
            .as_u64()
            .ok_or_else(|| bad("cycle is not an integer".into()))?;
        let pose = field(&v, "pose", file)?;
        poses.insert(
            k,
            [
                num(field(pose, "x_m", file)?, file)?,
                num(field(pose, "y_m", file)?, file)?,
            ],
        );
    }
    if poses.is_empty() {
        return Err(bad("the recording holds no /state message".into()));
    }
    Ok(poses.into_values().collect())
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
