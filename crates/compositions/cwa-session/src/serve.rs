//! `cwa serve`: the controller in real time on the simulated chair, with
//! the link server for a joystick computer and the GUI.

use crate::flags::{LiveArgs, RecordArgs};
use crate::{run_session, ScenarioText, Session, SessionError, SessionOptions, Trust};
use std::path::PathBuf;

/// The flags of `cwa serve` (and of `cwa` with no subcommand).
// The field docs are the --help texts, written for the terminal.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(clap::Parser, Debug, Clone)]
pub struct ServeOptions {
    /// The scenario (TOML); the built-in lab scenario if omitted.
    pub scenario: Option<PathBuf>,
    /// The link's address (loopback unless another is given).
    #[arg(long, default_value = "127.0.0.1:7420")]
    pub link: String,
    /// The folder of path files the GUI lists, edits and saves (created on the first save).
    #[arg(long, default_value = "paths")]
    pub paths: PathBuf,
    /// Input older than this stops the chair, ms.
    #[arg(long, default_value_t = 100.0)]
    pub stale_ms: f64,
    /// When the session ends by itself, and where it is recorded.
    #[command(flatten)]
    pub end: RecordArgs,
    /// The GUI's address, the loop's rate and who may connect.
    #[command(flatten)]
    pub live: LiveArgs,
}

impl ServeOptions {
    /// The flags' defaults: the main job (`cwa` with no subcommand).
    pub fn defaults() -> Self {
        <Self as clap::Parser>::parse_from(["cwa"])
    }

    /// The session's options.
    pub fn session(&self) -> SessionOptions {
        SessionOptions {
            link: Some(self.link.clone()),
            http: self.live.http.clone(),
            paths: self.paths.clone(),
            rate_hz: self.live.rate_hz,
            stale_ms: self.stale_ms,
            resume_window_s: self.live.resume_window_s,
            duration_s: self.end.duration_s,
            record: self.end.record.clone(),
        }
    }
}

/// Runs `cwa serve` until SIGINT, SIGTERM or `--duration-s`.
pub fn serve(o: &ServeOptions) -> Result<(), SessionError> {
    let options = o.session();
    let trust = Trust::resolve(&o.live.net, &options.bound_names())?;
    let source = ScenarioText::read(o.scenario.as_deref(), &[])?;
    let path_name = o
        .scenario
        .as_ref()
        .and_then(|f| f.file_stem())
        .map_or("lab".to_string(), |n| n.to_string_lossy().into_owned());
    run_session(
        &options,
        Session {
            text: source.text,
            label: source.label,
            dir: source.dir,
            path_name,
            feedback_off: false,
            watcher: None,
            make_loop: None,
            external_base: false,
        },
        &trust,
    )
    .map(|_| ())
}
