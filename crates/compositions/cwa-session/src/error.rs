//! Errors of a session: each names the flag, file or part that failed.

use thiserror::Error;

/// Why a session could not start, or how it failed.
#[derive(Debug, Error)]
pub enum SessionError {
    /// A command-line value out of range: names the flag.
    #[error("{flag} {message}")]
    Flag {
        /// The flag, e.g. `--duration-s`.
        flag: String,
        /// What is wrong.
        message: String,
    },
    /// Binding, reading or writing failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done, e.g. `--http 127.0.0.1:8080`.
        what: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A scenario, or a file read or written (the scenario layer's
    /// helpers), that failed.
    #[error(transparent)]
    Scenario(#[from] cwa_scenario::ScenarioError),
    /// The simulation layer (a run, the recording).
    #[error(transparent)]
    Sim(#[from] cwa_sim::SimError),
    /// The control loop refused its parts.
    #[error(transparent)]
    Runtime(#[from] cwa_runtime::RuntimeError),
    /// A trust setting (token, TLS, bind address).
    #[error(transparent)]
    Net(#[from] cwa_net::NetError),
    /// A study's protocol or its trials.
    #[error(transparent)]
    Experiment(#[from] cwa_experiment::ExperimentError),
    /// The ROS 2 node.
    #[cfg(feature = "ros2")]
    #[error(transparent)]
    Ros2(#[from] cwa_ros2::Ros2Error),
    /// The joystick's input back end (`--input`): a device, the terminal
    /// or a script that cannot be used.
    #[error("{message}")]
    Input {
        /// What is wrong, naming the device or file.
        message: String,
    },
    /// Another client holds the driver's seat.
    #[error("{by} already drives")]
    SeatTaken {
        /// The address of the one who drives.
        by: std::net::SocketAddr,
    },
    /// The recording stopped before the session (a write failed: the disk
    /// full, a quota, an I/O error); the chair went on, the session ran
    /// to its end, and what was recorded before stays readable.
    #[error("{0}")]
    RecordingStopped(cwa_sim::recording::Stopped),
    /// A thread of the session (the control loop, the recorder) panicked:
    /// a fault of the program, never of its input.
    #[error("the {part} panicked (a fault in the program, not in its input)")]
    Panicked {
        /// The part, e.g. `control loop`.
        part: &'static str,
    },
    /// The control loop's thread ended before its first cycle.
    #[error("the control loop did not start")]
    LoopDidNotStart,
    /// A server was given no address to listen on.
    #[error("the {server} has no listener")]
    NoListener {
        /// `web server` or `link`.
        server: &'static str,
    },
    /// The joystick's link ended badly: refused, a server error, closed,
    /// or its input failed.
    #[error("{message}")]
    Link {
        /// What the server said or what happened.
        message: String,
    },
    /// A trial of a study that cannot be filed.
    #[error("trial {trial}: {message}")]
    Trial {
        /// Its place in the subject's plan, from 1.
        trial: usize,
        /// What happened, and where its recording is.
        message: String,
    },
}

impl SessionError {
    /// A flag's value out of range.
    pub fn flag(flag: &str, message: impl Into<String>) -> Self {
        Self::Flag {
            flag: flag.to_string(),
            message: message.into(),
        }
    }

    /// An I/O failure while doing `what`.
    pub fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> Self {
        let what = what.into();
        move |source| Self::Io { what, source }
    }
}
