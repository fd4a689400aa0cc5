//! `cwa experiment serve PROTOCOL --subject N`: a person drives the
//! protocol's trials through `cwa serve` (a joystick computer on the link,
//! or the GUI). Each trial is one recorded session on the simulated chair:
//! the condition's mode and force feedback are set, the instructions are
//! printed, the trial starts with the first touch of the stick and ends by
//! the protocol's end rule (watched on every cycle). The session is then
//! replayed from its recording, measured, and filed in DIR/trials.csv with
//! its trace in DIR/trials/; the recording stays in DIR/sessions/.

use crate::serve::{run_session, ServeOptions, Session, SessionEnd};
use anyhow::{bail, Context, Result};
use clap::Args;
use cwa_experiment::analyze::{parse_trials, trials_csv_of, TrialRow};
use cwa_experiment::metrics::Monitor;
use cwa_experiment::protocol::Protocol;
use cwa_experiment::run::{scene, trace_file_name};
use cwa_experiment::trial::{measure_recording, monitor_spec, TrialResult};
use cwa_sim::recording::ReplayOutcome;
use cwa_sim::{GroundTruth, Scenario};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// `cwa experiment serve`.
#[derive(Args)]
pub struct ServeArgs {
    /// The protocol file.
    pub protocol: PathBuf,
    /// The subject's number (from 1, the `subject` column of trials.csv; it also sets the
    /// order of a `rotated` protocol).
    #[arg(long)]
    pub subject: u32,
    /// The study's directory: trials.csv, trials/, sessions/, manifest.json, scene.json.
    #[arg(long, default_value = "out/experiment")]
    pub out: PathBuf,
    /// Only the first N trials of the subject's plan.
    #[arg(long)]
    pub trials: Option<u32>,
    /// Pause between two trials, s.
    #[arg(long, default_value_t = 5.0)]
    pub pause_s: f64,
    /// A trial nobody starts (no stick off neutral) within this is abandoned, s.
    #[arg(long, default_value_t = 300.0)]
    pub start_timeout_s: f64,
    /// The link's address.
    #[arg(long, default_value = "127.0.0.1:7420")]
    pub link: String,
    /// The HTTP address (GUI, /state, /ws, /link).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub http: String,
    /// Control loop rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub rate_hz: f64,
    /// Input older than this stops the chair, ms.
    #[arg(long, default_value_t = 100.0)]
    pub stale_ms: f64,
    /// Who may connect (one token for every trial of the run, so that
    /// `cwa joystick --reconnect` follows them).
    #[command(flatten)]
    pub net: crate::trust::NetArgs,
}

fn instructions(p: &Protocol, condition: usize) -> String {
    let Some(c) = p.conditions().get(condition) else {
        return String::new();
    };
    let eyes = if c.vision {
        "you may look at the room and the GUI"
    } else {
        "close your eyes before the chair moves (no vision)"
    };
    let force = if c.force_feedback {
        "force feedback ON"
    } else {
        "force feedback OFF"
    };
    let target = match &p.target {
        cwa_experiment::protocol::Target::CrossLine(l) => {
            format!("get the front across the line '{l}' without touching anything")
        }
        cwa_experiment::protocol::Target::PassLine(l) => {
            format!("pass through '{l}' without touching anything, to the end of the path")
        }
        cwa_experiment::protocol::Target::Reach(r) => format!(
            "reach ({:.1}, {:.1}) m without touching anything",
            r.x_m, r.y_m
        ),
    };
    format!("{}: {}; {eyes}; {force}; {target}", c.name, c.description)
}

/// The trials already filed in `dir` (other subjects, earlier sessions).
fn filed(dir: &Path) -> Result<Vec<TrialRow>> {
    let f = dir.join("trials.csv");
    if !f.exists() {
        return Ok(Vec::new());
    }
    let text = cwa_sim::files::read_text(&f)?;
    Ok(parse_trials(&text, &f.display().to_string())?)
}

fn write_filed(dir: &Path, protocol: &Protocol, rows: &mut [TrialRow]) -> Result<()> {
    let order: Vec<&str> = protocol
        .conditions()
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    let rank = |c: &str| order.iter().position(|o| *o == c).unwrap_or(usize::MAX);
    rows.sort_by(|a, b| {
        (a.subject, rank(&a.condition), a.trial).cmp(&(b.subject, rank(&b.condition), b.trial))
    });
    cwa_sim::files::write_atomic(&dir.join("trials.csv"), trials_csv_of(rows).as_bytes())?;
    let mut subjects: Vec<u32> = rows.iter().map(|r| r.subject).collect();
    subjects.dedup();
    let manifest = serde_json::json!({
        "program": format!("cwa {}", env!("CARGO_PKG_VERSION")),
        "protocol_file": protocol.source.display().to_string(),
        "protocol": &protocol.file,
        "drivers": "people (cwa experiment serve)",
        "subjects": subjects.len(),
        "subject_numbers": subjects,
        "seed": 0,
    });
    cwa_sim::files::write_atomic(
        &dir.join("manifest.json"),
        serde_json::to_string_pretty(&manifest)?.as_bytes(),
    )?;
    Ok(())
}

/// Runs the subject's trials (see the module docs).
pub fn serve_experiment(a: &ServeArgs) -> Result<()> {
    let protocol = Protocol::load(&a.protocol)?;
    let trust = crate::trust::Trust::resolve(&a.net, &[])?;
    if !(1..=cwa_experiment::run::MAX_SUBJECTS).contains(&a.subject) {
        bail!(
            "--subject must be 1–{}, got {}",
            cwa_experiment::run::MAX_SUBJECTS,
            a.subject
        );
    }
    if !(a.pause_s.is_finite() && (0.0..=600.0).contains(&a.pause_s)) {
        bail!("--pause-s must be in [0, 600] s, got {}", a.pause_s);
    }
    if !(a.start_timeout_s.is_finite() && a.start_timeout_s > 0.0 && a.start_timeout_s <= 86_400.0)
    {
        bail!(
            "--start-timeout-s must be in (0, 86400] s, got {}",
            a.start_timeout_s
        );
    }
    let mut plan = protocol.plan_for(a.subject);
    if let Some(n) = a.trials {
        if n == 0 {
            bail!("--trials must be at least 1");
        }
        plan.truncate(n as usize);
    }
    std::fs::create_dir_all(a.out.join("trials"))
        .with_context(|| format!("--out {}", a.out.display()))?;
    let mut rows: Vec<TrialRow> = filed(&a.out)?
        .into_iter()
        .filter(|r| r.subject != a.subject || r.protocol != protocol.file.name)
        .collect();
    let total = plan.len();
    let world = std::sync::Arc::new(protocol.scenario.world().clone());
    // The scene does not change between trials: written once.
    cwa_sim::files::write_atomic(
        &a.out.join("scene.json"),
        serde_json::to_string_pretty(&scene(&protocol))?.as_bytes(),
    )?;
    for (k, t) in plan.iter().enumerate() {
        let name = trace_file_name(&protocol, t);
        let stem = name.trim_end_matches(".csv").to_string();
        let session_dir = a.out.join("sessions").join(&stem);
        say!(
            "\ntrial {}/{total} (subject {}, trial {} of the condition): {}",
            k + 1,
            a.subject,
            t.trial,
            instructions(&protocol, t.condition)
        );
        let text = protocol.scenario_text_for(t.condition)?;
        let scenario = Scenario::parse(
            &text,
            &protocol.scenario_source.label,
            protocol.scenario_source.dir.as_deref(),
        )?;
        let mut monitor = Monitor::new(monitor_spec(
            &protocol,
            world.clone(),
            1.0 / a.rate_hz,
            true,
        ));
        let timeout = a.start_timeout_s;
        let watcher = Box::new(move |r: &cwa_runtime::live::Record| {
            let row =
                GroundTruth::of(&scenario).row(r.t_s, r.pose, r.applied, &r.report, r.contact);
            monitor.push(&row);
            monitor.done() || (!monitor.started() && r.t_s >= timeout)
        });
        let options = ServeOptions {
            scenario: None,
            link: a.link.clone(),
            http: a.http.clone(),
            paths: a.out.join("paths"),
            rate_hz: a.rate_hz,
            stale_ms: a.stale_ms,
            duration_s: None,
            record: Some(session_dir.clone()),
            net: a.net.clone(),
        };
        let feedback_off = protocol
            .conditions()
            .get(t.condition)
            .is_none_or(|c| !c.force_feedback);
        say!("drive when ready: the trial starts when the stick leaves neutral");
        let end = run_session(
            &options,
            Session {
                text,
                label: protocol.scenario_source.label.clone(),
                dir: protocol.scenario_source.dir.clone(),
                path_name: protocol.file.name.clone(),
                feedback_off,
                watcher: Some(watcher),
                make_loop: None,
                link: true,
                external_base: false,
            },
            &trust,
        )?;
        let recording = session_dir.join("session.mcap");
        if end == SessionEnd::Signal {
            say!(
                "stopped by a signal: trial {} is not filed (its recording is {}); {} trials filed",
                k + 1,
                recording.display(),
                k
            );
            return Ok(());
        }
        let (metrics, cycles, csv, outcome) =
            measure_recording(&protocol, world.clone(), &recording, a.rate_hz)?;
        if cycles == 0 {
            bail!(
                "trial {}: nobody touched the stick within {timeout} s; {} trials filed, the recording is {}",
                k + 1,
                k,
                recording.display()
            );
        }
        if let ReplayOutcome::Differs { cycle, .. } = outcome {
            bail!(
                "trial {}: the replay of {} differs from the recording at cycle {cycle}; the trial is not filed",
                k + 1,
                recording.display()
            );
        }
        cwa_sim::files::write_atomic(&a.out.join("trials").join(&name), csv.as_bytes())?;
        let result = TrialResult {
            planned: t.clone(),
            seed: 0,
            metrics,
            cycles,
        };
        rows.retain(|r| {
            !(r.subject == a.subject
                && r.protocol == protocol.file.name
                && protocol
                    .conditions()
                    .get(t.condition)
                    .is_some_and(|c| c.name == r.condition)
                && r.trial == t.trial)
        });
        rows.push(TrialRow::from_result(&protocol, &result));
        write_filed(&a.out, &protocol, &mut rows)?;
        say!(
            "filed: {} in {:.1} s, shortest distance {:.3} m, parallel/normal move {:.1}/{:.1} N",
            metrics.outcome.as_str(),
            metrics.travel_time_s,
            metrics.min_distance_m,
            metrics.parallel_move,
            metrics.normal_move
        );
        if k + 1 < total && a.pause_s > 0.0 {
            say!("next trial in {} s", a.pause_s);
            std::thread::sleep(Duration::from_secs_f64(a.pause_s));
        }
    }
    say!(
        "\nall {total} trials filed in {}",
        a.out.join("trials.csv").display()
    );
    Ok(())
}
