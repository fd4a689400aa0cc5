//! The command-line flags every live command shares: the trust flags
//! ([`NetArgs`]) and the live ones ([`LiveArgs`]), flattened into
//! `cwa serve`, `cwa ros2` and `cwa experiment serve` alike.

use crate::SessionError;
use std::path::PathBuf;

/// How a session that a person does not end ends, and where it is
/// recorded (`cwa serve`, `cwa ros2`).
// The field docs are the --help texts, written for the terminal.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(clap::Args, Debug, Clone)]
pub struct RecordArgs {
    /// Stop by itself after this many seconds (as on SIGINT), exit 0.
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// The folder of the session's recording, session.mcap (default out/sessions/<UTC timestamp>/).
    #[arg(long)]
    pub record: Option<PathBuf>,
}

/// The live flags: where the GUI is served, the loop's rate, and who may
/// connect.
// The field docs are the --help texts, written for the terminal.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(clap::Args, Debug, Clone)]
pub struct LiveArgs {
    /// The HTTP address: the GUI at /, GET /state (JSON), the WebSocket /ws (the state at
    /// 40 Hz) and /link (the link for the page).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub http: String,
    /// Control loop rate, Hz, up to 1000.
    #[arg(long, default_value_t = 100.0)]
    pub rate_hz: f64,
    /// A gap in the driver's frames (stale input) no longer than this only slows the chair,
    /// which drives on when the frames return; after a longer one the stick must return to
    /// the centre first, s, in [0, 2] (0: after every stale gap).
    #[arg(long, default_value_t = 0.5)]
    pub resume_window_s: f64,
    /// Who may connect, and how many (docs/SECURITY.md).
    #[command(flatten)]
    pub net: NetArgs,
}

/// The flags (flattened into each serving command).
// The field docs are the --help texts, written for the terminal.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(clap::Args, Debug, Clone)]
pub struct NetArgs {
    /// Read the run's token from this file (mode 0600 or stricter; made with a fresh token
    /// when missing) instead of making a fresh one. Share it with `cwa joystick --token-file`.
    #[arg(long)]
    pub token_file: Option<PathBuf>,
    /// Serve clients beyond loopback (the joystick computer on the lab's network): both
    /// servers then speak TLS. Without it, a non-loopback --link or --http is refused.
    #[arg(long)]
    pub remote: bool,
    /// With --remote: the server's certificate chain (PEM) …
    #[arg(long, requires = "tls_key")]
    pub tls_cert: Option<PathBuf>,
    /// … and its private key (PEM, mode 0600 or stricter).
    #[arg(long, requires = "tls_cert")]
    pub tls_key: Option<PathBuf>,
    /// With --remote and no --tls-cert: the folder of the self-signed certificate made on the
    /// first run and kept, so that its fingerprint stays the same from run to run.
    #[arg(long, default_value = "out/tls")]
    pub tls_dir: PathBuf,
    /// Also answer HTTP requests naming this host (a DNS name of this machine, as clients type
    /// it); repeatable. 127.0.0.1, localhost, [::1] and the bound address always are.
    #[arg(long = "allow-host", value_name = "NAME")]
    pub allow_host: Vec<String>,
    /// Link clients at most (TCP joysticks that have shown the token); more are refused
    /// ("server full"). Up to 128 more may be saying hello, the oldest pushed out by a newcomer.
    #[arg(long, default_value_t = 4)]
    pub max_link_clients: usize,
    /// State streams (/ws) at most, and GUI pages on /link at most; more get HTTP 503.
    #[arg(long, default_value_t = 16)]
    pub max_watchers: usize,
    /// A driver whose stick has been silent this long loses the driver's seat, s.
    #[arg(long, default_value_t = 3.0)]
    pub seat_release_s: f64,
}

impl NetArgs {
    /// Checks the numbers, naming the flag.
    pub fn validate(&self) -> Result<(), SessionError> {
        if !(1..=1024).contains(&self.max_link_clients) {
            return Err(SessionError::flag(
                "--max-link-clients",
                format!("must be in [1, 1024], got {}", self.max_link_clients),
            ));
        }
        if !(1..=4096).contains(&self.max_watchers) {
            return Err(SessionError::flag(
                "--max-watchers",
                format!("must be in [1, 4096], got {}", self.max_watchers),
            ));
        }
        if !(self.seat_release_s.is_finite()
            && self.seat_release_s > 0.0
            && self.seat_release_s <= 600.0)
        {
            return Err(SessionError::flag(
                "--seat-release-s",
                format!("must be in (0, 600] s, got {}", self.seat_release_s),
            ));
        }
        if !self.remote && self.tls_cert.is_some() {
            return Err(SessionError::flag(
                "--tls-cert",
                "is for --remote (plain TCP is used only on loopback)",
            ));
        }
        Ok(())
    }
}
