//! `cwa joystick`: the joystick computer's client.

use anyhow::{bail, Context, Result};
use cwa_link::client::{drive, Ended, LastFeedback, Target};
use cwa_link::input::evdev_device::EvdevStick;
use cwa_link::input::script::{Script, ScriptSource};
use cwa_link::input::terminal::{KeyboardSource, RawTerminal};
use cwa_link::input::{InputKind, StickSource};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Between two connections of `--reconnect`, s.
const RECONNECT_PAUSE_S: f64 = 0.5;

/// `cwa joystick`'s flags.
#[derive(clap::Args)]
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
fn token(a: &JoystickArgs) -> Result<cwa_net::Token> {
    match &a.token_file {
        Some(f) => Ok(cwa_net::Token::read_file(f).context("--token-file")?),
        None => match std::env::var("CWA_TOKEN") {
            Ok(t) => Ok(cwa_net::Token::parse(&t, "CWA_TOKEN")?),
            Err(_) => bail!(
                "no token: give --token-file FILE, or set CWA_TOKEN to the token `cwa serve` printed (open …/?token=TOKEN)"
            ),
        },
    }
}

pub fn joystick(a: &JoystickArgs) -> Result<()> {
    let (connect, input, rate_hz, reconnect) =
        (&a.connect, a.input.as_str(), a.rate_hz, a.reconnect);
    if !(rate_hz.is_finite() && (50.0..=1000.0).contains(&rate_hz)) {
        bail!("--rate-hz must be in [50, 1000], got {rate_hz}");
    }
    if a.pin.is_none() && !is_loopback(connect) {
        bail!(
            "--connect {connect}: the link would leave this machine in the clear; a remote `cwa serve --remote` speaks TLS: add --tls --pin sha256:HEX (docs/SECURITY.md)"
        );
    }
    let tls = match &a.pin {
        Some(p) => Some(cwa_net::ClientTls::pinned_for_addr(
            cwa_net::Fingerprint::parse(p)?,
            connect,
            &[],
        )?),
        None => None,
    };

    // The terminal's mode is restored when `_terminal` drops, on every
    // way out of this function.
    let mut _terminal = None;
    let kind = InputKind::parse(input)?;
    let script = match &kind {
        InputKind::Script(file) => {
            let text = cwa_sim::files::read_text(std::path::Path::new(file))?;
            Some(Script::parse(&text, file).map_err(anyhow::Error::msg)?)
        }
        _ => None,
    };
    let mut source: Box<dyn StickSource> = match kind {
        InputKind::Script(_) => match &script {
            Some(s) => Box::new(ScriptSource::new(s.clone())),
            None => bail!("no script"),
        },
        InputKind::Evdev(device) => {
            let stick = EvdevStick::open(device.as_deref().map(std::path::Path::new), rate_hz)?;
            if let Some(why) = &stick.no_force {
                eprintln!("warning: {why}");
            }
            eprintln!("joystick: {}", stick.path().display());
            Box::new(stick)
        }
        InputKind::Keyboard => {
            _terminal = Some(RawTerminal::enter()?);
            Box::new(KeyboardSource::start(rate_hz)?)
        }
    };
    // The token last: a missing device or terminal is named first.
    let target = Target {
        addr: connect.clone(),
        token: token(a)?,
        tls,
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .build()?;
    let stop = Arc::new(AtomicBool::new(false));
    let last = Arc::new(Mutex::new(LastFeedback::default()));
    let ended = rt.block_on(async {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
        let mut int = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt())?;
        loop {
            let r = {
                let driving = drive(&target, source.as_mut(), stop.clone(), last.clone());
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
            let again = reconnect
                && !stop.load(Ordering::Relaxed)
                && matches!(r, Ok(Ended::Closed) | Err(_));
            if !again {
                break Ok::<_, anyhow::Error>(r);
            }
            if let Err(why) = &r {
                eprintln!("joystick: {why}; trying again");
            } else {
                eprintln!("joystick: the server closed the connection; trying again");
            }
            if let Some(s) = &script {
                source = Box::new(ScriptSource::new(s.clone()));
            }
            tokio::select! {
                _ = tokio::time::sleep(std::time::Duration::from_secs_f64(RECONNECT_PAUSE_S)) => {}
                // Stopped while waiting: the chair is not driven.
                _ = term.recv() => break Ok(Ok(Ended::Done)),
                _ = int.recv() => break Ok(Ok(Ended::Done)),
            }
        }
    })?;
    drop(_terminal);
    let replies = last.lock().map(|l| l.replies).unwrap_or(0);
    match ended.map_err(anyhow::Error::msg)? {
        Ended::Done => {
            say!("joystick done: {replies} feedback replies");
            Ok(())
        }
        Ended::Refused(reason) => bail!("refused by the server: {reason}"),
        Ended::ServerError(reason) => bail!("the server reported an error: {reason}"),
        Ended::Closed => bail!("the server closed the connection"),
        Ended::InputFault(reason) => {
            bail!("the input failed: {reason}; neutral was sent and the link closed")
        }
    }
}
