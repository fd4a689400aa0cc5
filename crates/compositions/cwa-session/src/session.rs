//! One live session: the control loop on its own thread, the recorder, the
//! link server on a thread of its own, the web server, and the end (a
//! signal, the deadline or a watcher), after which the chair is brought to
//! rest and the recording closed.

use crate::{say, SessionError, Trust};
use cwa_link::server::{serve_on as link_serve, Admission, ServerConfig};
use cwa_runtime::live::Driver;
use cwa_runtime::live::{
    lock_memory, queue, try_realtime, LiveConfig, LoopOutcome, Record, RecordReceiver,
    RecordSender, Request, Shared,
};
use cwa_scenario::Scenario;
use cwa_sim::live::sim_loop;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// Records waiting for the recorder at most (about 16 s at 1 kHz).
const RECORD_QUEUE: usize = 1 << 14;

/// Where a session listens and how its loop runs.
#[derive(Debug, Clone)]
pub struct SessionOptions {
    /// The link's address; `None`: no link (ROS 2's `joy` drives).
    pub link: Option<String>,
    /// The HTTP address.
    pub http: String,
    /// The folder of path files the GUI lists, edits and saves.
    pub paths: PathBuf,
    /// Control loop rate, Hz.
    pub rate_hz: f64,
    /// Input older than this stops the chair, ms.
    pub stale_ms: f64,
    /// A stale gap no longer than this is driven on, s (0: none is).
    pub resume_window_s: f64,
    /// Stop by itself after this many seconds.
    pub duration_s: Option<f64>,
    /// The recording's folder (default `out/sessions/<UTC timestamp>/`).
    pub record: Option<PathBuf>,
}

impl SessionOptions {
    /// The names a self-signed certificate is made for: the hosts of the
    /// addresses the servers bind.
    pub fn bound_names(&self) -> Vec<String> {
        self.link
            .iter()
            .chain(std::iter::once(&self.http))
            .filter_map(|a| {
                a.rsplit_once(':')
                    .map(|(h, _)| h.trim_matches(['[', ']']).to_string())
            })
            .filter(|h| !h.is_empty() && h != "0.0.0.0" && h != "::")
            .collect()
    }
}

/// How a session ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SessionEnd {
    /// SIGINT or SIGTERM.
    Signal,
    /// `--duration-s` ran out.
    Deadline,
    /// The session's watcher said so (an experiment's end rule).
    Watcher,
}

/// Watches every recorded cycle (before it goes to the recorder); returns
/// `true` when the session should end.
pub type Watcher = Box<dyn FnMut(&Record) -> bool + Send>;

/// What a session's own loop is built from (see [`Session::make_loop`]).
pub struct LoopParts {
    /// The session's scenario.
    pub scenario: Scenario,
    /// The loop's rate and staleness limit.
    pub config: LiveConfig,
    /// The slots the loop shares.
    pub shared: Arc<Shared>,
    /// The loop's requests.
    pub requests_rx: Receiver<Request>,
    /// A sender of requests (the GUI has another).
    pub requests_tx: Sender<Request>,
    /// The recorder's channel.
    pub records: RecordSender,
    /// Who drives: a stick source other than the link claims the seat
    /// here, as a link client does, so that no second one interleaves.
    pub driver: Arc<Driver>,
}

/// A loop ready to run on the control thread; returns its outcome.
pub type Worker = Box<dyn FnOnce() -> LoopOutcome + Send>;

/// Builds a session's loop from its parts.
pub type LoopFactory = Box<dyn FnOnce(LoopParts) -> Result<Worker, SessionError>>;

/// One session: the scenario's text, where it came from, and what the
/// session adds to the options.
pub struct Session {
    /// The scenario's TOML text.
    pub text: String,
    /// Its label in messages.
    pub label: String,
    /// The folder its relative files are resolved in.
    pub dir: Option<PathBuf>,
    /// The path's name in the GUI.
    pub path_name: String,
    /// Start with the force feedback off.
    pub feedback_off: bool,
    /// Ends the session when it returns true.
    pub watcher: Option<Watcher>,
    /// The loop (default: the simulated chair and ring, [`sim_loop`]).
    pub make_loop: Option<LoopFactory>,
    /// The base is outside the program (recorded as such for the replay).
    pub external_base: bool,
}

/// The session's parts once built, before the servers start.
struct Parts {
    scenario: Scenario,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    requests_tx: Sender<Request>,
    recorder: JoinHandle<Result<cwa_sim::recording::RecordOutcome, cwa_sim::SimError>>,
    record_file: PathBuf,
    watched: Arc<AtomicBool>,
    path_name: String,
}

/// Runs one session until a signal, the deadline or the session's watcher
/// ends it; the chair is brought to rest and the recording closed first.
///
/// Prints `link listening on HOST:PORT` (with a link), `http listening on
/// SCHEME://HOST:PORT` and `open SCHEME://HOST:PORT/?token=TOKEN` once the
/// loop has published its first state; a status line a second on stderr.
pub fn run_session(
    o: &SessionOptions,
    session: Session,
    trust: &Trust,
) -> Result<SessionEnd, SessionError> {
    // The loopback rule first: nothing starts, and nothing is recorded,
    // when an address is refused.
    let nofile = match cwa_net::raise_nofile_limit() {
        Ok(n) => Some(n),
        Err(why) => {
            eprintln!("warning: the open-files limit could not be raised ({why})");
            None
        }
    };
    let remote = trust.tls.is_some();
    // Both loopbacks held (a squatter on either refuses the start), each
    // with a listen queue sized for a flood.
    let link_listeners = o
        .link
        .as_ref()
        .map(|l| cwa_net::listen("--link", l, remote))
        .transpose()?;
    let http_listeners = cwa_net::listen("--http", &o.http, remote)?;
    if let Some(d) = o.duration_s {
        if !(d.is_finite() && d > 0.0 && d <= 86_400.0) {
            return Err(SessionError::flag(
                "--duration-s",
                format!("must be in (0, 86400] s, got {d}"),
            ));
        }
    }
    let (parts, worker) = build(o, session)?;
    let p = parts.scenario.params();
    let server_config = ServerConfig {
        rate_hz: o.rate_hz,
        stale_ms: o.stale_ms,
        fx_max: p.stick.fx_max,
        fy_max: p.stick.fy_max,
        seat_release_s: trust.args.seat_release_s,
    };
    let admission = trust.link_admission()?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .build()
        .map_err(SessionError::io("the session's runtime"))?;
    rt.block_on(async {
        let worker = spawn_worker(worker)?;
        wait_first_state(&parts.shared, &worker).await?;
        let link_thread = match link_listeners {
            Some(ls) => Some(announce_link(ls, &parts, server_config, admission)?),
            None => None,
        };
        let web = serve_web(o, trust, &parts, http_listeners, server_config, nofile)?;
        let end = wait_end(o, &parts).await?;
        parts.shared.stop.store(true, Ordering::Relaxed);
        let outcome = tokio::task::spawn_blocking(move || worker.join())
            .await
            .map_err(|_| SessionError::Panicked {
                part: "control loop",
            })?
            .map_err(|_| SessionError::Panicked {
                part: "control loop",
            })?;
        if let Some(t) = link_thread {
            let _ = tokio::task::spawn_blocking(move || t.join()).await;
        }
        if let Ok(Err(e)) = web.await {
            eprintln!("error: the web server: {e}");
        }
        let recorder = parts.recorder;
        let recorded = tokio::task::spawn_blocking(move || recorder.join())
            .await
            .map_err(|_| SessionError::Panicked { part: "recorder" })?
            .map_err(|_| SessionError::Panicked { part: "recorder" })??;
        say(format_args!(
            "recorded {} cycles to {}",
            recorded.cycles,
            parts.record_file.display()
        ));
        say(format_args!(
            "stopped after {} cycles: period p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs, {} overruns",
            outcome.cycles,
            outcome.stats.quantile_us(0.5),
            outcome.stats.quantile_us(0.99),
            outcome.stats.max_us(),
            outcome.stats.overruns()
        ));
        if let Some(stopped) = recorded.stopped {
            return Err(SessionError::RecordingStopped(stopped));
        }
        Ok(end)
    })
}

/// The scenario, the shared slots, the loop and the recorder (with the
/// watcher in front of it).
fn build(o: &SessionOptions, session: Session) -> Result<(Parts, Worker), SessionError> {
    let Session {
        text,
        label,
        dir,
        path_name,
        feedback_off,
        watcher,
        make_loop,
        external_base,
    } = session;
    let scenario = Scenario::parse(&text, &label, dir.as_deref())?;
    for w in scenario.warnings() {
        eprintln!("{w}");
    }
    let record_dir = o.record.clone().unwrap_or_else(|| {
        cwa_sim::recording::default_session_dir(std::path::Path::new("out/sessions"))
    });
    let record_file = record_dir.join("session.mcap");
    // Held from the start: a link here is refused before anyone connects.
    let record_folder = cwa_sim::recording::session_folder(&record_dir)?;
    let info = cwa_sim::recording::SessionInfo {
        scenario_toml: text,
        scenario_dir: dir.map(|d| std::fs::canonicalize(&d).unwrap_or(d)),
        rate_hz: o.rate_hz,
        stale_ms: o.stale_ms,
        resume_window_s: o.resume_window_s,
        external_base,
    };
    let (rec_tx, rec_rx) = queue(RECORD_QUEUE);
    let shared = Arc::new(Shared::default());
    shared.feedback_off.store(feedback_off, Ordering::Relaxed);
    let (requests_tx, requests_rx) = std::sync::mpsc::channel();
    let config = LiveConfig {
        rate_hz: o.rate_hz,
        stale_ms: o.stale_ms,
        resume_window_s: o.resume_window_s,
        max_cycles: None,
    };
    let driver = Arc::new(Driver::default());
    let worker: Worker = match make_loop {
        Some(make) => make(LoopParts {
            scenario: scenario.clone(),
            config,
            shared: shared.clone(),
            requests_rx,
            requests_tx: requests_tx.clone(),
            records: rec_tx,
            driver: driver.clone(),
        })?,
        None => {
            let lp = sim_loop(&scenario, config, shared.clone(), requests_rx, Some(rec_tx))?;
            Box::new(move || lp.run())
        }
    };
    let watched = Arc::new(AtomicBool::new(false));
    let rec_rx = watch_records(rec_rx, watcher, watched.clone())?;
    if let Some(kept) = cwa_sim::recording::keep_earlier(&record_file)? {
        say(format_args!(
            "the recording already in {} is kept as {}",
            record_dir.display(),
            kept.display()
        ));
    }
    let out = cwa_sim::recording::create(&record_folder, &record_file)?;
    let recorder = {
        let file = record_file.clone();
        let stopped_in = shared.clone();
        std::thread::Builder::new()
            .name("cwa-recorder".into())
            .spawn(move || {
                let said = |s: &cwa_sim::recording::Stopped| {
                    eprintln!("error: {s}");
                    let _ = stopped_in.recording_stopped.set(s.to_string());
                };
                Ok(cwa_sim::recording::record_to(
                    out, &file, &info, rec_rx, &said,
                ))
            })
            .map_err(SessionError::io("starting the recorder"))?
    };
    let parts = Parts {
        scenario,
        shared,
        driver,
        requests_tx,
        recorder,
        record_file,
        watched,
        path_name,
    };
    Ok((parts, worker))
}

/// The records on their way to the recorder: straight from the loop's
/// queue, or through the watcher.
type Records = Box<dyn Iterator<Item = Record> + Send>;

/// Puts the watcher (if any) between the loop and the recorder: it sees
/// each record on its way and sets `watched` when it says so.
fn watch_records(
    rec_rx: RecordReceiver,
    watcher: Option<Watcher>,
    watched: Arc<AtomicBool>,
) -> Result<Records, SessionError> {
    let Some(mut w) = watcher else {
        return Ok(Box::new(rec_rx));
    };
    let (tx, rx) = std::sync::mpsc::sync_channel(RECORD_QUEUE);
    std::thread::Builder::new()
        .name("cwa-watcher".into())
        .spawn(move || {
            for r in rec_rx {
                if !watched.load(Ordering::Relaxed) && w(&r) {
                    watched.store(true, Ordering::Relaxed);
                }
                if tx.send(r).is_err() {
                    break;
                }
            }
        })
        .map_err(SessionError::io("starting the watcher"))?;
    Ok(Box::new(rx.into_iter()))
}

/// The control loop on a thread of its own, at real-time priority when
/// the system grants it, with the process's memory locked (before the
/// thread starts, so that its stack is locked too) when it may be.
fn spawn_worker(worker: Worker) -> Result<JoinHandle<LoopOutcome>, SessionError> {
    if let Err(why) = lock_memory() {
        eprintln!("warning: the control loop's memory is not locked in RAM ({why}); a page fault may delay a cycle");
    }
    std::thread::Builder::new()
        .name("cwa-control-loop".into())
        .spawn(move || {
            if let Err(why) = try_realtime(50) {
                eprintln!("warning: no real-time priority for the control loop (SCHED_FIFO: {why}); running at normal priority");
            }
            worker()
        })
        .map_err(SessionError::io("starting the control loop"))
}

/// Waits (at most 5 s) for the loop's first state, so that the first
/// /state a client reads is a real one.
async fn wait_first_state(
    shared: &Shared,
    worker: &JoinHandle<LoopOutcome>,
) -> Result<(), SessionError> {
    let waited = tokio::time::Instant::now();
    while shared.state.read().is_none_or(|(_, version)| version == 0) {
        if worker.is_finished() || waited.elapsed() > Duration::from_secs(5) {
            return Err(SessionError::LoopDidNotStart);
        }
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    Ok(())
}

/// The addresses of `listeners` (the first is the one announced).
fn addresses(
    listeners: &[std::net::TcpListener],
    what: &'static str,
) -> Result<Vec<std::net::SocketAddr>, SessionError> {
    listeners
        .iter()
        .map(|l| l.local_addr().map_err(SessionError::io(what)))
        .collect()
}

/// Starts the web server on its listeners (both loopbacks when on
/// loopback, held before any address is printed, so that whoever reads
/// the page's address finds both listening) and prints its address and
/// the page's.
fn serve_web(
    o: &SessionOptions,
    trust: &Trust,
    parts: &Parts,
    listeners: Vec<std::net::TcpListener>,
    server_config: ServerConfig,
    nofile: Option<u64>,
) -> Result<tokio::task::JoinHandle<std::io::Result<()>>, SessionError> {
    let remote = trust.tls.is_some();
    let held = addresses(&listeners, "the HTTP address")?;
    let http_addr = *held.first().ok_or(SessionError::NoListener {
        server: "web server",
    })?;
    let scheme = if remote { "https" } else { "http" };
    say(format_args!("http listening on {scheme}://{http_addr}"));
    for a in held.iter().skip(1) {
        eprintln!("http: listening on {scheme}://{a} too (both loopbacks held)");
    }
    if let Some(id) = &trust.tls {
        say(format_args!("tls fingerprint {}", id.fingerprint()));
    }
    let page = if http_addr.ip().is_unspecified() {
        std::net::SocketAddr::new([127, 0, 0, 1].into(), http_addr.port())
    } else {
        http_addr
    };
    say(format_args!(
        "open {scheme}://{page}/?token={}",
        trust.token.expose()
    ));
    eprintln!(
        "GUI: open the address above in a browser; the joystick takes the token from CWA_TOKEN or --token-file (token {}). Ctrl-C stops the chair and exits.",
        trust.token_source
    );
    let sc = &parts.scenario;
    let scene = cwa_web::Scene {
        name: sc.name().to_string(),
        path_name: parts.path_name.clone(),
        path: Arc::new(sc.path().clone()),
        world: sc.world().clone(),
        footprint: sc.footprint(),
        ring: sc.sensors(),
        r_s_m: sc.obstacle_force().r_s_m,
        start: sc.start(),
        map: sc.map().map(|m| Arc::new(m.grid.clone())),
        plan_params: cwa_plan::PlanParams::for_chair(
            sc.limits().omega_max_radps,
            sc.limits().v_max_mps,
        ),
    };
    let web_trust = cwa_web::WebTrust {
        token: trust.token.clone(),
        hosts: cwa_net::HostRule::new(http_addr, remote, &trust.args.allow_host),
    };
    let state = cwa_web::WebState::new(
        parts.shared.clone(),
        parts.driver.clone(),
        server_config,
        parts.requests_tx.clone(),
        scene,
        o.paths.clone(),
        web_trust,
        trust.web_limits(nofile),
    );
    Ok(tokio::spawn(cwa_web::serve(
        listeners,
        state,
        trust.web_acceptor()?,
    )))
}

/// Waits for the session's end, printing a status line a second.
async fn wait_end(o: &SessionOptions, parts: &Parts) -> Result<SessionEnd, SessionError> {
    use tokio::signal::unix::{signal, SignalKind};
    let mut term = signal(SignalKind::terminate()).map_err(SessionError::io("SIGTERM"))?;
    let mut int = signal(SignalKind::interrupt()).map_err(SessionError::io("SIGINT"))?;
    let deadline = o
        .duration_s
        .map(|d| tokio::time::Instant::now() + Duration::from_secs_f64(d));
    let mut tick = tokio::time::interval(Duration::from_secs(1));
    let mut watch = tokio::time::interval(Duration::from_millis(20));
    Ok(loop {
        tokio::select! {
            _ = term.recv() => break SessionEnd::Signal,
            _ = int.recv() => break SessionEnd::Signal,
            _ = async { match deadline { Some(d) => tokio::time::sleep_until(d).await, None => std::future::pending().await } } => break SessionEnd::Deadline,
            _ = watch.tick() => {
                if parts.watched.load(Ordering::Relaxed) {
                    break SessionEnd::Watcher;
                }
            }
            _ = tick.tick() => status_line(&parts.shared, &parts.driver),
        }
    })
}

/// The status line on stderr.
fn status_line(shared: &Shared, driver: &Driver) {
    if let Some(s) = shared.latest() {
        eprintln!(
            "loop {:.0} Hz (p99 {:.0} µs, {} overruns) | client {} | {} | {} | v {:+.2} m/s | l {:+.3} m",
            s.rate_hz,
            s.period_us[1],
            s.overruns,
            driver
                .address()
                .map_or("none".to_string(), |a| a.to_string()),
            s.safety.as_str(),
            s.mode.as_str(),
            s.command.v_mps,
            s.lateral_error_m
        );
    }
}

/// Prints the link's address and starts its server.
fn announce_link(
    listeners: Vec<std::net::TcpListener>,
    parts: &Parts,
    config: ServerConfig,
    admission: Admission,
) -> Result<JoinHandle<()>, SessionError> {
    let held = addresses(&listeners, "the link's address")?;
    let at = held
        .first()
        .ok_or(SessionError::NoListener { server: "link" })?;
    say(format_args!("link listening on {at}"));
    for a in held.iter().skip(1) {
        eprintln!("link: listening on {a} too (both loopbacks held)");
    }
    spawn_link(
        listeners,
        parts.shared.clone(),
        parts.driver.clone(),
        config,
        admission,
    )
}

/// The link server on a thread and runtime of its own, apart from HTTP and
/// the WebSockets, so that their load cannot delay the driver's frames.
/// It ends with the loop's stop flag.
fn spawn_link(
    listeners: Vec<std::net::TcpListener>,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    config: ServerConfig,
    admission: Admission,
) -> Result<JoinHandle<()>, SessionError> {
    // The I/O driver is polled every 8 task polls (not 61): a session's
    // frame is read soon even while a flood keeps many tasks ready.
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .event_interval(8)
        .build()
        .map_err(SessionError::io("the link's runtime"))?;
    std::thread::Builder::new()
        .name("cwa-link".into())
        .spawn(move || {
            // At normal priority: measured with `cwa bench flood`, a
            // SCHED_FIFO or a reniced link thread answered the driver no
            // faster during a flood, and SCHED_FIFO slower before it.
            rt.block_on(link_serve(listeners, shared, driver, config, admission))
        })
        .map_err(SessionError::io("starting the link server"))
}
