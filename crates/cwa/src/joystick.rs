//! `cwa joystick`: the joystick computer's client.

use anyhow::{bail, Result};
use cwa_link::client::{drive, Ended, LastFeedback};
use cwa_link::input::evdev_device::EvdevStick;
use cwa_link::input::script::{Script, ScriptSource};
use cwa_link::input::terminal::{KeyboardSource, RawTerminal};
use cwa_link::input::{InputKind, StickSource};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Between two connections of `--reconnect`, s.
const RECONNECT_PAUSE_S: f64 = 0.5;

pub fn joystick(connect: &str, input: &str, rate_hz: f64, reconnect: bool) -> Result<()> {
    if !(rate_hz.is_finite() && (50.0..=1000.0).contains(&rate_hz)) {
        bail!("--rate-hz must be in [50, 1000], got {rate_hz}");
    }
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
                let driving = drive(connect, source.as_mut(), stop.clone(), last.clone());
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
