//! `cwa experiment serve PROTOCOL --subject N`: a person drives the
//! protocol's trials through a live session (a joystick computer on the
//! link, or the GUI). Each trial is one recorded session on the simulated
//! chair: the condition's mode and force feedback are set, the
//! instructions are printed, the trial starts with the first touch of the
//! stick and ends by the protocol's end rule (watched on every cycle). The
//! session is then replayed from its recording, measured, and filed in
//! DIR/trials.csv with its trace in DIR/trials/; the recording stays in
//! DIR/sessions/.

use crate::flags::LiveArgs;
use crate::{run_session, say, Session, SessionEnd, SessionError, SessionOptions, Trust};
use cwa_experiment::analysis::analyze::TrialRow;
use cwa_experiment::files::filing::{filed, instructions, write_filed};
use cwa_experiment::run::metrics::Monitor;
use cwa_experiment::run::protocol::{PlannedTrial, Protocol};
use cwa_experiment::run::runner::{scene, trace_file_name};
use cwa_experiment::run::trial::{measure_recording, monitor_spec, TrialResult};
use cwa_scenario::Scenario;
use cwa_sim::recording::ReplayOutcome;
use cwa_sim::GroundTruth;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// The flags of `cwa experiment serve`.
// The field docs are the --help texts, written for the terminal.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(clap::Args, Debug, Clone)]
pub struct StudyArgs {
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
    /// Input older than this stops the chair, ms.
    #[arg(long, default_value_t = 100.0)]
    pub stale_ms: f64,
    /// The GUI's address, the loop's rate and who may connect (one token for every trial of
    /// the run, so that `cwa joystick --reconnect` follows them).
    #[command(flatten)]
    pub live: LiveArgs,
}

impl StudyArgs {
    /// Checks the numbers, naming the flag.
    fn validate(&self) -> Result<(), SessionError> {
        let max = cwa_experiment::run::runner::MAX_SUBJECTS;
        if !(1..=max).contains(&self.subject) {
            return Err(SessionError::flag(
                "--subject",
                format!("must be 1–{max}, got {}", self.subject),
            ));
        }
        if !(self.pause_s.is_finite() && (0.0..=600.0).contains(&self.pause_s)) {
            return Err(SessionError::flag(
                "--pause-s",
                format!("must be in [0, 600] s, got {}", self.pause_s),
            ));
        }
        let t = self.start_timeout_s;
        if !(t.is_finite() && t > 0.0 && t <= 86_400.0) {
            return Err(SessionError::flag(
                "--start-timeout-s",
                format!("must be in (0, 86400] s, got {t}"),
            ));
        }
        if self.trials == Some(0) {
            return Err(SessionError::flag("--trials", "must be at least 1"));
        }
        Ok(())
    }
}

/// One study run: the protocol, the flags, the trust kept from trial to
/// trial, and the rows filed so far.
struct Study<'a> {
    a: &'a StudyArgs,
    protocol: Protocol,
    trust: Trust,
    rows: Vec<TrialRow>,
}

/// Runs the subject's trials (see the module docs).
pub fn serve_experiment(a: &StudyArgs) -> Result<(), SessionError> {
    let protocol = Protocol::load(&a.protocol)?;
    let trust = Trust::resolve(&a.live.net, &[])?;
    a.validate()?;
    let mut plan = protocol.plan_for(a.subject);
    if let Some(n) = a.trials {
        plan.truncate(n as usize);
    }
    std::fs::create_dir_all(a.out.join("trials"))
        .map_err(SessionError::io(format!("--out {}", a.out.display())))?;
    let rows: Vec<TrialRow> = filed(&a.out)?
        .into_iter()
        .filter(|r| r.subject != a.subject || r.protocol != protocol.file.name)
        .collect();
    // The scene does not change between trials: written once.
    let scene_json = serde_json::to_string_pretty(&scene(&protocol))
        .map_err(|e| SessionError::flag("scene.json", e.to_string()))?;
    cwa_scenario::files::write_atomic(&a.out.join("scene.json"), scene_json.as_bytes())?;
    let mut study = Study {
        a,
        protocol,
        trust,
        rows,
    };
    let total = plan.len();
    for (k, t) in plan.iter().enumerate() {
        say(format_args!(
            "\ntrial {}/{total} (subject {}, trial {} of the condition): {}",
            k + 1,
            a.subject,
            t.trial,
            instructions(&study.protocol, t.condition)
        ));
        if !study.trial(k, t)? {
            return Ok(());
        }
        if k + 1 < total && a.pause_s > 0.0 {
            say(format_args!("next trial in {} s", a.pause_s));
            std::thread::sleep(Duration::from_secs_f64(a.pause_s));
        }
    }
    say(format_args!(
        "\nall {total} trials filed in {}",
        a.out.join("trials.csv").display()
    ));
    Ok(())
}

/// An earlier session of trial `k` that was interrupted (the process
/// killed, the disk full) left its recording unfinished at `recording`: a
/// finished copy is made beside it, `session.recovered-N.mcap` (`cwa
/// recording recover`), noted in the study's manifest when the trial is
/// filed (`recovered_sessions`), and said; the unfinished file itself is
/// kept as the session starts (`session.earlier-N.mcap`). The trial is run
/// again.
fn recover_interrupted(recording: &std::path::Path, k: usize) -> Result<(), SessionError> {
    use cwa_sim::recording::{ending_of, recover, Ending};
    if !recording.exists() || !matches!(ending_of(recording)?, Ending::Unfinished { .. }) {
        return Ok(());
    }
    let dir = recording.parent().unwrap_or(std::path::Path::new("."));
    let copy = (1..10_000)
        .map(|n| dir.join(format!("session.recovered-{n}.mcap")))
        .find(|p| !p.exists())
        .ok_or_else(|| {
            SessionError::flag(
                "--out",
                format!("{} holds 10 000 recovered recordings", dir.display()),
            )
        })?;
    let r = recover(recording, &copy)?;
    say(format_args!(
        "trial {}: an earlier session of it was interrupted; its recording ({r}) is kept finished as {}; the trial runs again",
        k + 1,
        copy.display()
    ));
    Ok(())
}

impl Study<'_> {
    /// Runs, measures and files trial `k` of the plan; `false` when a
    /// signal stopped it (nothing filed).
    fn trial(&mut self, k: usize, t: &PlannedTrial) -> Result<bool, SessionError> {
        let (a, protocol) = (self.a, &self.protocol);
        let name = trace_file_name(protocol, t);
        let stem = name.trim_end_matches(".csv").to_string();
        let session_dir = a.out.join("sessions").join(&stem);
        let text = protocol.scenario_text_for(t.condition)?;
        let world = Arc::new(protocol.scenario.world().clone());
        let watcher = self.end_rule(&text, world.clone())?;
        let options = SessionOptions {
            link: Some(a.link.clone()),
            http: a.live.http.clone(),
            paths: a.out.join("paths"),
            rate_hz: a.live.rate_hz,
            stale_ms: a.stale_ms,
            resume_window_s: a.live.resume_window_s,
            duration_s: None,
            record: Some(session_dir.clone()),
        };
        let feedback_off = protocol
            .conditions()
            .get(t.condition)
            .is_none_or(|c| !c.force_feedback);
        say(format_args!(
            "drive when ready: the trial starts when the stick leaves neutral"
        ));
        let session = Session {
            text,
            label: protocol.scenario_source.label.clone(),
            dir: protocol.scenario_source.dir.clone(),
            path_name: protocol.file.name.clone(),
            feedback_off,
            watcher: Some(watcher),
            make_loop: None,
            external_base: false,
        };
        recover_interrupted(&session_dir.join("session.mcap"), k)?;
        let end = run_session(&options, session, &self.trust)?;
        let recording = session_dir.join("session.mcap");
        if end == SessionEnd::Signal {
            say(format_args!(
                "stopped by a signal: trial {} is not filed (its recording is {}); {k} trials filed",
                k + 1,
                recording.display(),
            ));
            return Ok(false);
        }
        let (metrics, cycles, csv, outcome) =
            measure_recording(protocol, world, &recording, a.live.rate_hz)?;
        let unfiled = |message: String| SessionError::Trial {
            trial: k + 1,
            message,
        };
        if cycles == 0 {
            return Err(unfiled(format!(
                "nobody touched the stick within {} s; {k} trials filed, the recording is {}",
                a.start_timeout_s,
                recording.display()
            )));
        }
        if let ReplayOutcome::Differs { cycle, .. } = outcome {
            return Err(unfiled(format!(
                "the replay of {} differs from the recording at cycle {cycle}; the trial is not filed",
                recording.display()
            )));
        }
        cwa_scenario::files::write_atomic(&a.out.join("trials").join(&name), csv.as_bytes())?;
        self.file(
            t,
            TrialResult {
                planned: t.clone(),
                seed: 0,
                metrics,
                cycles,
            },
        )?;
        say(format_args!(
            "filed: {} in {:.1} s, shortest distance {:.3} m, parallel/normal move {:.1}/{:.1} N",
            metrics.outcome.as_str(),
            metrics.travel_time_s,
            metrics.min_distance_m,
            metrics.parallel_move,
            metrics.normal_move
        ));
        Ok(true)
    }

    /// The protocol's end rule, watched on every recorded cycle; a trial
    /// nobody starts within `--start-timeout-s` ends too.
    fn end_rule(
        &self,
        text: &str,
        world: Arc<cwa_world::World>,
    ) -> Result<crate::Watcher, SessionError> {
        let protocol = &self.protocol;
        let scenario = Scenario::parse(
            text,
            &protocol.scenario_source.label,
            protocol.scenario_source.dir.as_deref(),
        )?;
        let mut monitor = Monitor::new(monitor_spec(
            protocol,
            world,
            1.0 / self.a.live.rate_hz,
            true,
        ));
        let timeout = self.a.start_timeout_s;
        Ok(Box::new(move |r: &cwa_runtime::live::Record| {
            let row =
                GroundTruth::of(&scenario).row(r.t_s, r.pose, r.applied, &r.report, r.contact);
            monitor.push(&row);
            monitor.done() || (!monitor.started() && r.t_s >= timeout)
        }))
    }

    /// Files one trial's result, replacing an earlier filing of the same
    /// trial.
    fn file(&mut self, t: &PlannedTrial, result: TrialResult) -> Result<(), SessionError> {
        let (a, protocol) = (self.a, &self.protocol);
        let condition = protocol.conditions().get(t.condition).map(|c| &c.name);
        self.rows.retain(|r| {
            !(r.subject == a.subject
                && r.protocol == protocol.file.name
                && condition.is_some_and(|c| *c == r.condition)
                && r.trial == t.trial)
        });
        self.rows.push(TrialRow::from_result(protocol, &result));
        write_filed(&a.out, protocol, &mut self.rows)?;
        Ok(())
    }
}
