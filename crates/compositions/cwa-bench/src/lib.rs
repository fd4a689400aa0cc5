//! The CWA's benchmarks, run by `cwa bench`: each figure is measured
//! beside its floor or reference in the same run, because these machines
//! are shared and noisy and only side-by-side ratios mean anything.
//!
//! * [`live_timing`]: the control loop's period jitter at 100 Hz and
//!   1 kHz beside a bare loop (idle, then both cores loaded), and the
//!   link's round trip beside a bare TCP echo (`cwa bench loop|latency|all`);
//! * [`flood`]: the driver's round trip while strangers flood a real
//!   `cwa serve`, then churn connections (`cwa bench flood`; [`churn`]);
//! * [`flood_tls`]: the TLS driver's round trip while strangers handshake
//!   continuously (`cwa bench flood --tls`; [`tls_link`]);
//! * [`study_trials`]: the virtual study's trials a second
//!   (`cwa bench experiment`).
//!
//! Results are printed as Markdown tables on stdout. The benchmarks that
//! start processes (the loop's load `cwa bench burn`, the flood's
//! `cwa serve`) start the running program again: call them from the `cwa`
//! binary.
// Unsafe code, only to read the clock ticks a second that a process's CPU
// times in /proc are counted in (`flood`: sysconf). Each block says why
// it is sound (`// SAFETY:`).
#![allow(unsafe_code)]

/// Prints one line of the results on stdout.
macro_rules! say {
    ($($t:tt)*) => {
        $crate::say(format_args!($($t)*))
    };
}

/// Ends the benchmark with [`BenchError::Flag`]: a value out of range.
macro_rules! flag {
    ($flag:expr, $($t:tt)*) => {
        return Err($crate::BenchError::Flag { flag: $flag, message: format!($($t)*) })
    };
}

/// Ends the benchmark with [`BenchError::Peer`]: what the process under
/// measurement did (ended, closed, refused, never answered).
macro_rules! peer {
    ($($t:tt)*) => {
        return Err($crate::BenchError::Peer { what: format!($($t)*) })
    };
}

pub mod churn;
pub mod flood;
pub mod flood_tls;
pub mod live_timing;
pub mod soak;
pub mod study_trials;
pub mod tls_link;

use thiserror::Error;

/// Why a benchmark could not run or measure.
#[derive(Debug, Error)]
pub enum BenchError {
    /// A benchmark whose verdict failed (the soak: something grew).
    #[error("{what}")]
    Verdict {
        /// What failed.
        what: String,
    },
    /// A command-line value out of range: names the flag.
    #[error("{flag} {message}")]
    Flag {
        /// The flag, e.g. `--seconds`.
        flag: &'static str,
        /// What is wrong.
        message: String,
    },
    /// An operating-system call failed while doing `what`.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A session, scenario or study part refused to start.
    #[error(transparent)]
    Session(#[from] cwa_session::SessionError),
    /// A scenario, or a file read or written.
    #[error(transparent)]
    Scenario(#[from] cwa_scenario::ScenarioError),
    /// The simulation layer (a run, the recording).
    #[error(transparent)]
    Sim(#[from] cwa_sim::SimError),
    /// The live loop.
    #[error(transparent)]
    Runtime(#[from] cwa_runtime::RuntimeError),
    /// A trust setting (the token).
    #[error(transparent)]
    Net(#[from] cwa_net::NetError),
    /// A link frame that does not decode.
    #[error(transparent)]
    Link(#[from] cwa_link::LinkError),
    /// The virtual study.
    #[error(transparent)]
    Experiment(#[from] cwa_experiment::ExperimentError),
    /// The process or server under measurement ended, closed, refused or
    /// never answered: what it did.
    #[error("{what}")]
    Peer {
        /// What happened, naming the frame or the step.
        what: String,
    },
    /// A step of the measurement failed with a cause.
    #[error("{what}: {source}")]
    Step {
        /// The step, e.g. `the driver's handshake`.
        what: String,
        /// The cause.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// Something the measurement needs is not there.
    #[error("{what}")]
    Missing {
        /// What is missing.
        what: String,
    },
    /// A thread of the benchmark panicked (a fault of the program).
    #[error("the {part} panicked")]
    Panicked {
        /// The part, e.g. `control loop`.
        part: String,
    },
    /// The flood opens more files than the hard limit allows.
    #[error("the flood needs {need} open files; the limit here is {have} (ulimit -Hn)")]
    OpenFiles {
        /// The hard limit.
        have: u64,
        /// What the flood needs.
        need: u64,
    },
}

impl From<std::io::Error> for BenchError {
    fn from(source: std::io::Error) -> Self {
        BenchError::Io {
            what: "I/O".into(),
            source,
        }
    }
}

/// A benchmark's result.
pub type Result<T> = std::result::Result<T, BenchError>;

/// Runs `cwa bench WHAT`: `burn` (the loop benchmark's load processes),
/// `experiment` (`trials` user-study trials), `flood` (over TLS with
/// `tls`), `soak` (`minutes`, [`soak::bench_soak`]), or `loop`, `latency`
/// and `all` ([`live_timing::bench`]); `seconds` defaults to 15 s for the
/// flood and 60 s otherwise.
pub fn run(a: &BenchArgs) -> Result<()> {
    let seconds = a.seconds;
    match a.what.as_str() {
        "burn" => live_timing::burn(seconds.unwrap_or(60.0)),
        "experiment" => study_trials::bench_experiment(a.trials),
        "flood" if a.tls => flood_tls::bench_flood_tls(seconds.unwrap_or(15.0)),
        "flood" => flood::bench_flood(seconds.unwrap_or(15.0)),
        "soak" => soak::bench_soak(a.minutes),
        what => live_timing::bench(what, seconds.unwrap_or(60.0), a.frames),
    }
}

/// `cwa bench`'s arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// `loop`, `latency`, `all` (loop and latency), `experiment` (user-study trials),
    /// `flood` (the driver's round trip while strangers flood `cwa serve`, then churn
    /// connections; `--tls`: while strangers handshake TLS) or `soak` (a busy session for
    /// `--minutes`, measured each minute for growth).
    #[arg(default_value = "all")]
    pub what: String,
    /// Trials of the experiment benchmark.
    #[arg(long, default_value_t = 1000)]
    pub trials: u32,
    /// Length of each loop round (default 60 s), or of each flood phase (default 15 s), s.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Frames of each kind in the latency run.
    #[arg(long, default_value_t = 10_000)]
    pub frames: usize,
    /// The flood over TLS (`cwa serve --remote`): 64 strangers handshaking continuously
    /// while a TLS driver holds the link.
    #[arg(long)]
    pub tls: bool,
    /// Length of the soak, minutes (1 to 1440).
    #[arg(long, default_value_t = 3.0)]
    pub minutes: f64,
}

/// Names the step that failed, on a `Result` or an `Option`.
pub(crate) trait Context<T> {
    /// Fails as [`BenchError::Step`] (`what` and the cause) or, on an
    /// `Option`, as [`BenchError::Missing`].
    fn context(self, what: &str) -> Result<T>;
    /// As [`Context::context`], the text made only on failure.
    fn with_context(self, what: impl FnOnce() -> String) -> Result<T>
    where
        Self: Sized,
    {
        self.context(&what())
    }
}

impl<T, E: Into<Box<dyn std::error::Error + Send + Sync>>> Context<T>
    for std::result::Result<T, E>
{
    fn context(self, what: &str) -> Result<T> {
        self.map_err(|e| BenchError::Step {
            what: what.to_string(),
            source: e.into(),
        })
    }
}

impl<T> Context<T> for Option<T> {
    fn context(self, what: &str) -> Result<T> {
        self.ok_or_else(|| BenchError::Missing {
            what: what.to_string(),
        })
    }
}
/// Prints one line of the results on stdout (see [`cwa_session::say`]).
pub(crate) fn say(args: std::fmt::Arguments) {
    cwa_session::say(args)
}
