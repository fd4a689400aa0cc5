//! The CWA's live sessions, put together: what `cwa serve`, `cwa
//! experiment serve` and (with the `ros2` feature) `cwa ros2` run.
//!
//! A session ([`run_session`]) is the control loop on its own thread (at
//! real-time priority when granted), the recorder (with an optional
//! watcher in front of it), the link server on a thread and runtime of its
//! own, the web server, and the end: SIGINT, SIGTERM, `--duration-s` or the
//! watcher. The chair is brought to rest and the recording closed before
//! it returns. The loop is the runtime's [`cwa_runtime::live::LiveLoop`]
//! round the one clock-free [`cwa_runtime::Tick`]; this crate adds only the
//! threads, the servers and the clock's owner.
//!
//! * [`flags`]: the flags every live command shares ([`LiveArgs`],
//!   [`NetArgs`]), flattened into each;
//! * [`trust`]: what the trust flags resolve to once a run ([`Trust`]);
//! * [`scenario_source`]: a scenario file or the built-in lab one, with
//!   `--set` overrides;
//! * [`session`]: one session; [`serve()`]: `cwa serve`;
//! * [`study`]: a person's study trials, each a session, filed one by one;
//! * [`joystick`]: the joystick computer's client (`cwa joystick`);
//! * `ros2` (feature `ros2`): the controller as a ROS 2 node.
//!
//! Every error is a [`SessionError`] naming the flag, file or part.

mod error;
pub mod flags;
pub mod joystick;
mod link_status;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod scenario_source;
pub mod serve;
pub mod session;
mod signals;
pub mod study;
pub mod trust;

pub use error::SessionError;
pub use flags::{LiveArgs, NetArgs, RecordArgs};
pub use scenario_source::{apply_sets, ScenarioText, LAB};
pub use serve::{serve, ServeOptions};
pub use session::{
    run_session, LoopFactory, LoopParts, Session, SessionEnd, SessionOptions, Watcher, Worker,
};
pub use signals::stop_on_signal;
pub use trust::Trust;

/// Prints one line on stdout (the lines that scripts and tests read:
/// `link listening on …`, `open …`); a closed stdout ends the printing
/// quietly.
pub fn say(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    // A closed pipe or stdout is no error of the run: nothing more to say.
    let _ = o
        .write_fmt(args)
        .and_then(|()| o.write_all(b"\n"))
        .and_then(|()| o.flush());
}
