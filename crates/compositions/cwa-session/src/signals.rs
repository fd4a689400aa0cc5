//! SIGINT and SIGTERM as a stop flag, for the loops that poll one.

use crate::SessionError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Sets `stop` on the first SIGINT or SIGTERM (on a thread of its own).
pub fn stop_on_signal(stop: Arc<AtomicBool>) -> Result<(), SessionError> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .build()
        .map_err(SessionError::io("the signals' runtime"))?;
    std::thread::Builder::new()
        .name("cwa-signals".into())
        .spawn(move || {
            rt.block_on(async {
                use tokio::signal::unix::{signal, SignalKind};
                if let (Ok(mut term), Ok(mut int)) = (
                    signal(SignalKind::terminate()),
                    signal(SignalKind::interrupt()),
                ) {
                    tokio::select! {
                        _ = term.recv() => {}
                        _ = int.recv() => {}
                    }
                    stop.store(true, Ordering::Relaxed);
                }
            })
        })
        .map_err(SessionError::io("starting the signal watcher"))?;
    Ok(())
}
