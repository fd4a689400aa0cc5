//! `cwa joystick`: the joystick computer's client, put together: the input
//! back end, the token, TLS pinning, the link client and its reconnects,
//! and the signals.

use crate::link_status::LinkStatus;
use crate::{say, SessionError};
use cwa_link::client::{drive, Ended, LastFeedback, Target};
use cwa_link::input::evdev_device::EvdevStick;
use cwa_link::input::script::{Script, ScriptSource};
use cwa_link::input::terminal::{KeyboardSource, RawTerminal};
use cwa_link::input::{InputKind, StickSource};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Between two connections of `--reconnect`, s.
const RECONNECT_PAUSE_S: f64 = 0.5;

/// How often the link's status is looked at, ms.
const STATUS_EVERY_MS: u64 = 10;

/// Says on stderr what the feedback replies tell of the link (a gap driven
/// on, a gap that wants the stick at the centre), until aborted.
async fn say_link_status(last: Arc<Mutex<LastFeedback>>) {
    let mut status = LinkStatus::default();
    let t0 = std::time::Instant::now();
    let mut every = tokio::time::interval(std::time::Duration::from_millis(STATUS_EVERY_MS));
    loop {
        every.tick().await;
        let (replies, safety) = match last.lock() {
            Ok(l) => (l.replies, l.safety.clone()),
            Err(_) => return,
        };
        let now_ns = t0.elapsed().as_nanos() as u64;
        if let Some(words) = status.look(now_ns, replies, &safety) {
            eprintln!("joystick: {words}");
        }
    }
}

/// `cwa joystick`'s flags.
// The field docs are the --help texts, written for the terminal.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(clap::Args, Debug, Clone)]
pub struct JoystickArgs {
    /// The server's link address.
    #[arg(long, default_value = "127.0.0.1:7420")]
    pub connect: String,
    /// The input back end: evdev (the first joystick under /dev/input),
    /// evdev:DEVICE, keyboard (the terminal's arrow keys) or script:FILE.
    #[arg(long)]
    pub input: String,
    /// Frames a second for evdev and keyboard, in [50, 1000] (a script
    /// gives its own).
    #[arg(long, default_value_t = 50.0)]
    pub rate_hz: f64,
    /// When the server closes the link or cannot be reached, connect again every 0.5 s
    /// until Ctrl-C (a script starts over): for `cwa experiment serve`, whose trials are
    /// sessions of their own.
    #[arg(long)]
    pub reconnect: bool,
    /// The run's token from this file (mode 0600 or stricter), as `cwa serve --token-file`
    /// wrote it. Without it, the token is taken from the environment variable CWA_TOKEN
    /// (never from an argument: `ps` shows arguments to every user).
    #[arg(long)]
    pub token_file: Option<std::path::PathBuf>,
    /// Connect over TLS (a `cwa serve --remote`); needs --pin.
    #[arg(long, requires = "pin")]
    pub tls: bool,
    /// The server's certificate fingerprint, `sha256:HEX` as `cwa serve` prints it: any other
    /// certificate is refused.
    #[arg(long, requires = "tls")]
    pub pin: Option<String>,
}

/// Whether `addr` (`HOST:PORT`) names this machine: `localhost` or a
/// loopback address (no name is looked up).
fn is_loopback(addr: &str) -> bool {
    let host = addr.rsplit_once(':').map_or(addr, |(h, _)| h);
    let host = host.trim_start_matches('[').trim_end_matches(']');
    host.eq_ignore_ascii_case("localhost")
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// The token: from `--token-file`, else `CWA_TOKEN`.
fn token(a: &JoystickArgs) -> Result<cwa_net::Token, SessionError> {
    match &a.token_file {
        Some(f) => cwa_net::Token::read_file(f)
            .map_err(|e| SessionError::flag("--token-file", e.to_string())),
        None => match std::env::var("CWA_TOKEN") {
            Ok(t) => Ok(cwa_net::Token::parse(&t, "CWA_TOKEN")?),
            Err(_) => Err(SessionError::flag(
                "--token-file",
                "or CWA_TOKEN: no token given; give --token-file FILE, or set CWA_TOKEN to the token `cwa serve` printed (open …/?token=TOKEN)",
            )),
        },
    }
}

/// The stick source of `--input` (and the script, kept to start over on
/// a reconnect); the terminal's raw mode while it lives.
struct Input {
    source: Box<dyn StickSource>,
    script: Option<Script>,
    _terminal: Option<RawTerminal>,
}

/// Opens `--input`: a missing device or terminal, or a bad script, is
/// named before anything connects.
fn open_input(input: &str, rate_hz: f64) -> Result<Input, SessionError> {
    let input_err = |e: cwa_link::input::InputError| SessionError::Input { message: e.0 };
    let kind = InputKind::parse(input).map_err(input_err)?;
    Ok(match kind {
        InputKind::Script(file) => {
            let text = cwa_scenario::files::read_text(std::path::Path::new(&file))?;
            let script =
                Script::parse(&text, &file).map_err(|message| SessionError::Input { message })?;
            Input {
                source: Box::new(ScriptSource::new(script.clone())),
                script: Some(script),
                _terminal: None,
            }
        }
        InputKind::Evdev(device) => {
            let stick = EvdevStick::open(device.as_deref().map(std::path::Path::new), rate_hz)
                .map_err(input_err)?;
            if let Some(why) = &stick.no_force {
                eprintln!("warning: {why}");
            }
            eprintln!("joystick: {}", stick.path().display());
            Input {
                source: Box::new(stick),
                script: None,
                _terminal: None,
            }
        }
        InputKind::Keyboard => {
            // The terminal's mode is restored when the input drops, on
            // every way out.
            let terminal = RawTerminal::enter().map_err(input_err)?;
            Input {
                source: Box::new(KeyboardSource::start(rate_hz).map_err(input_err)?),
                script: None,
                _terminal: Some(terminal),
            }
        }
    })
}

/// Where to connect, checked: the rate, the loopback rule (plain TCP only
/// on this machine) and the pinned certificate.
fn target_tls(a: &JoystickArgs) -> Result<Option<cwa_net::ClientTls>, SessionError> {
    let rate_hz = a.rate_hz;
    if !(rate_hz.is_finite() && (50.0..=1000.0).contains(&rate_hz)) {
        return Err(SessionError::flag(
            "--rate-hz",
            format!("must be in [50, 1000], got {rate_hz}"),
        ));
    }
    let connect = &a.connect;
    if a.pin.is_none() && !is_loopback(connect) {
        return Err(SessionError::flag(
            &format!("--connect {connect}:"),
            "the link would leave this machine in the clear; a remote `cwa serve --remote` speaks TLS: add --tls --pin sha256:HEX (docs/SECURITY.md)",
        ));
    }
    Ok(match &a.pin {
        Some(p) => Some(cwa_net::ClientTls::pinned_for_addr(
            cwa_net::Fingerprint::parse(p)?,
            connect,
            &[],
        )?),
        None => None,
    })
}

/// Drives until the input ends, a signal, or (without `--reconnect`) the
/// link closes; with `--reconnect` a closed or refused connection is tried
/// again every 0.5 s and a script starts over.
async fn drive_until_done(
    target: &Target,
    input: &mut Input,
    reconnect: bool,
    last: Arc<Mutex<LastFeedback>>,
) -> Result<Result<Ended, String>, SessionError> {
    use tokio::signal::unix::{signal, SignalKind};
    let mut term = signal(SignalKind::terminate()).map_err(SessionError::io("SIGTERM"))?;
    let mut int = signal(SignalKind::interrupt()).map_err(SessionError::io("SIGINT"))?;
    let stop = Arc::new(AtomicBool::new(false));
    let status = tokio::spawn(say_link_status(last.clone()));
    let r = drive_again(target, input, reconnect, last, &stop, &mut term, &mut int).await;
    status.abort();
    r
}

/// [`drive_until_done`]'s loop of connections.
async fn drive_again(
    target: &Target,
    input: &mut Input,
    reconnect: bool,
    last: Arc<Mutex<LastFeedback>>,
    stop: &Arc<AtomicBool>,
    term: &mut tokio::signal::unix::Signal,
    int: &mut tokio::signal::unix::Signal,
) -> Result<Result<Ended, String>, SessionError> {
    loop {
        let r = {
            let driving = drive(target, input.source.as_mut(), stop.clone(), last.clone());
            tokio::pin!(driving);
            tokio::select! {
                r = &mut driving => r,
                _ = term.recv() => { stop.store(true, Ordering::Relaxed); driving.await }
                _ = int.recv() => { stop.store(true, Ordering::Relaxed); driving.await }
            }
        };
        // With --reconnect a closed or refused connection (the server
        // between two sessions, e.g. `cwa experiment serve`) is tried
        // again; a script starts over.
        let again =
            reconnect && !stop.load(Ordering::Relaxed) && matches!(r, Ok(Ended::Closed) | Err(_));
        if !again {
            return Ok(r.map_err(|e| e.to_string()));
        }
        match &r {
            Err(why) => eprintln!("joystick: {why}; trying again"),
            Ok(_) => eprintln!("joystick: the server closed the connection; trying again"),
        }
        if let Some(s) = &input.script {
            input.source = Box::new(ScriptSource::new(s.clone()));
        }
        tokio::select! {
            _ = tokio::time::sleep(std::time::Duration::from_secs_f64(RECONNECT_PAUSE_S)) => {}
            // Stopped while waiting: the chair is not driven.
            _ = term.recv() => return Ok(Ok(Ended::Done)),
            _ = int.recv() => return Ok(Ok(Ended::Done)),
        }
    }
}

/// Runs `cwa joystick`: opens the input, connects with the run's token and
/// drives; a refusal, a server error, a closed link or a failed input is
/// an error naming it (after neutral was sent).
pub fn joystick(a: &JoystickArgs) -> Result<(), SessionError> {
    let tls = target_tls(a)?;
    let mut input = open_input(&a.input, a.rate_hz)?;
    // The token last: a missing device or terminal is named first.
    let target = Target {
        addr: a.connect.clone(),
        token: token(a)?,
        tls,
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .build()
        .map_err(SessionError::io("the joystick's runtime"))?;
    let last = Arc::new(Mutex::new(LastFeedback::default()));
    let ended = rt.block_on(drive_until_done(
        &target,
        &mut input,
        a.reconnect,
        last.clone(),
    ))?;
    drop(input);
    let replies = last.lock().map(|l| l.replies).unwrap_or(0);
    let link = |message: String| SessionError::Link { message };
    match ended.map_err(link)? {
        Ended::Done => {
            say(format_args!("joystick done: {replies} feedback replies"));
            Ok(())
        }
        Ended::Refused(reason) => Err(link(format!("refused by the server: {reason}"))),
        Ended::ServerError(reason) => Err(link(format!("the server reported an error: {reason}"))),
        Ended::Closed => Err(link("the server closed the connection".into())),
        Ended::InputFault(reason) => Err(link(format!(
            "the input failed: {reason}; neutral was sent and the link closed"
        ))),
        Ended::Tampered(reason) => Err(link(format!(
            "the link was tampered with: {reason}; the joystick closed it, and the chair stops \
             when its frames stop"
        ))),
    }
}
