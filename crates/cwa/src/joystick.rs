//! `cwa joystick`: the joystick computer's client.

use anyhow::{bail, Result};
use cwa_link::client::{drive_script, Ended, LastFeedback, Script};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

pub fn joystick(connect: &str, input: &str) -> Result<()> {
    let script = match input.split_once(':') {
        Some(("script", file)) => {
            let text = cwa_sim::files::read_text(std::path::Path::new(file))?;
            Script::parse(&text, file).map_err(anyhow::Error::msg)?
        }
        _ if input == "keyboard" || input.starts_with("evdev") => {
            bail!("--input {input}: not available in this build yet; use script:FILE")
        }
        _ => bail!("--input {input}: use script:FILE"),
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
        let drive = drive_script(connect, &script, stop.clone(), last.clone());
        tokio::pin!(drive);
        let r = tokio::select! {
            r = &mut drive => r,
            _ = term.recv() => { stop.store(true, Ordering::Relaxed); drive.await }
            _ = int.recv() => { stop.store(true, Ordering::Relaxed); drive.await }
        };
        Ok::<_, anyhow::Error>(r)
    })?;
    let replies = last.lock().map(|l| l.replies).unwrap_or(0);
    match ended.map_err(anyhow::Error::msg)? {
        Ended::Done => {
            say!("joystick done: {replies} feedback replies");
            Ok(())
        }
        Ended::Refused(reason) => bail!("refused by the server: {reason}"),
        Ended::ServerError(reason) => bail!("the server reported an error: {reason}"),
        Ended::Closed => bail!("the server closed the connection"),
    }
}
