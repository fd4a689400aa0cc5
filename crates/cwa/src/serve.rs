//! `cwa serve`: the controller in real time on the simulated chair, with
//! the link server for a joystick computer.

use crate::trust::{NetArgs, Trust};
use anyhow::{bail, Context, Result};
use cwa_link::server::{serve as link_serve, Admission, Driver, ServerConfig};
use cwa_runtime::live::{try_realtime, LiveConfig, Shared};
use cwa_sim::live::sim_loop;
use cwa_sim::Scenario;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

/// The built-in lab scenario: a path through a 0.8 m doorway with a bin
/// beside it (section 5.5.3).
pub(crate) const LAB: &str =
    include_str!("../../../examples/scenarios/08_obstacle_before_doorway.toml");

/// Options of `cwa serve` (its command-line flags).
#[derive(clap::Parser)]
pub struct ServeOptions {
    /// The scenario (TOML); the built-in lab scenario if omitted.
    pub scenario: Option<PathBuf>,
    /// The link's address (loopback unless another is given).
    #[arg(long, default_value = "127.0.0.1:7420")]
    pub link: String,
    /// The HTTP address: the GUI at /, GET /state (JSON), the WebSocket /ws (the state at
    /// 40 Hz) and /link (the link for the page).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub http: String,
    /// The folder of path files the GUI lists, edits and saves (created on the first save).
    #[arg(long, default_value = "paths")]
    pub paths: PathBuf,
    /// Control loop rate, Hz, up to 1000.
    #[arg(long, default_value_t = 100.0)]
    pub rate_hz: f64,
    /// Input older than this stops the chair, ms.
    #[arg(long, default_value_t = 100.0)]
    pub stale_ms: f64,
    /// Stop by itself after this many seconds (as on SIGINT), exit 0.
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// The folder of the session's recording, session.mcap (default out/sessions/<UTC timestamp>/).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Who may connect, and how many (docs/SECURITY.md).
    #[command(flatten)]
    pub net: NetArgs,
}

impl ServeOptions {
    /// The flags' defaults: the main job (`cwa` with no subcommand).
    pub fn defaults() -> Self {
        <Self as clap::Parser>::parse_from(["cwa"])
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
pub type Watcher = Box<dyn FnMut(&cwa_runtime::live::Record) -> bool + Send>;

/// What a session's own loop is built from (see [`Session::make_loop`]).
pub struct LoopParts {
    /// The session's scenario.
    pub scenario: Scenario,
    /// The loop's rate and staleness limit.
    pub config: LiveConfig,
    /// The slots the loop shares.
    pub shared: Arc<Shared>,
    /// The loop's requests.
    pub requests_rx: std::sync::mpsc::Receiver<cwa_runtime::live::Request>,
    /// A sender of requests (the GUI has another).
    pub requests_tx: std::sync::mpsc::Sender<cwa_runtime::live::Request>,
    /// The recorder's channel.
    pub records: std::sync::mpsc::SyncSender<cwa_runtime::live::Record>,
    /// Who drives: a stick source other than the link claims the seat
    /// here, as a link client does, so that no second one interleaves.
    pub driver: Arc<Driver>,
}

/// A loop ready to run on the control thread; returns its outcome.
pub type Worker = Box<dyn FnOnce() -> cwa_runtime::live::LoopOutcome + Send>;

/// Builds a session's loop from its parts.
pub type LoopFactory = Box<dyn FnOnce(LoopParts) -> Result<Worker>>;

/// One session: the scenario's text, where it came from, and what the
/// session adds to `cwa serve`'s options.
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
    /// Serve the joystick link (`cwa serve`; not with ROS 2's `joy`).
    pub link: bool,
    /// The base is outside the program (recorded as such for the replay).
    pub external_base: bool,
}

/// The names a self-signed certificate is made for: the hosts of the
/// addresses the servers bind.
pub fn bound_names(o: &ServeOptions) -> Vec<String> {
    [&o.link, &o.http]
        .iter()
        .filter_map(|a| {
            a.rsplit_once(':')
                .map(|(h, _)| h.trim_matches(['[', ']']).to_string())
        })
        .filter(|h| !h.is_empty() && h != "0.0.0.0" && h != "::")
        .collect()
}

pub fn serve(o: &ServeOptions) -> Result<()> {
    let trust = Trust::resolve(&o.net, &bound_names(o))?;
    let (text, dir) = match &o.scenario {
        Some(f) => (
            cwa_sim::files::read_text(f)?,
            f.parent().map(|d| d.to_path_buf()),
        ),
        None => (LAB.to_string(), None),
    };
    let label = o
        .scenario
        .as_ref()
        .map_or("the built-in lab scenario".to_string(), |f| {
            f.display().to_string()
        });
    let path_name = o
        .scenario
        .as_ref()
        .and_then(|f| f.file_stem())
        .map_or("lab".to_string(), |n| n.to_string_lossy().into_owned());
    run_session(
        o,
        Session {
            text,
            label,
            dir,
            path_name,
            feedback_off: false,
            watcher: None,
            make_loop: None,
            link: true,
            external_base: false,
        },
        &trust,
    )
    .map(|_| ())
}

/// Runs one `cwa serve` session (see [`serve`]) until a signal, the
/// deadline or the session's watcher ends it; the chair is brought to rest
/// and the recording closed first.
pub fn run_session(o: &ServeOptions, session: Session, trust: &Trust) -> Result<SessionEnd> {
    let Session {
        text,
        label,
        dir,
        path_name,
        feedback_off,
        mut watcher,
        make_loop,
        link,
        external_base,
    } = session;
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
    let link_addr = link
        .then(|| cwa_net::resolve_bind("--link", &o.link, remote))
        .transpose()?;
    let http_addr = cwa_net::resolve_bind("--http", &o.http, remote)?;
    let sc = Scenario::parse(&text, &label, dir.as_deref())?;
    let record_dir = o.record.clone().unwrap_or_else(|| {
        cwa_sim::recording::default_session_dir(std::path::Path::new("out/sessions"))
    });
    let record_file = record_dir.join("session.mcap");
    let (rec_tx, rec_rx) = std::sync::mpsc::sync_channel(1 << 14);
    let info = cwa_sim::recording::SessionInfo {
        scenario_toml: text.clone(),
        scenario_dir: dir.map(|d| std::fs::canonicalize(&d).unwrap_or(d)),
        rate_hz: o.rate_hz,
        stale_ms: o.stale_ms,
        external_base,
    };
    for w in sc.warnings() {
        eprintln!("{w}");
    }
    if let Some(d) = o.duration_s {
        if !(d.is_finite() && d > 0.0 && d <= 86_400.0) {
            bail!("--duration-s must be in (0, 86400] s, got {d}");
        }
    }
    let shared = Arc::new(Shared::default());
    shared.feedback_off.store(feedback_off, Ordering::Relaxed);
    let (requests_tx, requests_rx) = std::sync::mpsc::channel();
    let config = LiveConfig {
        rate_hz: o.rate_hz,
        stale_ms: o.stale_ms,
        max_cycles: None,
    };
    let driver = Arc::new(Driver::default());
    let worker: Worker = match make_loop {
        Some(make) => make(LoopParts {
            scenario: sc.clone(),
            config,
            shared: shared.clone(),
            requests_rx,
            requests_tx: requests_tx.clone(),
            records: rec_tx,
            driver: driver.clone(),
        })?,
        None => {
            let lp = sim_loop(&sc, config, shared.clone(), requests_rx, Some(rec_tx))
                .map_err(anyhow::Error::msg)?;
            Box::new(move || lp.run())
        }
    };
    let watched = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let rec_rx = match watcher.take() {
        None => rec_rx,
        Some(mut w) => {
            // The watcher sees each record on its way to the recorder.
            let (tx, rx) = std::sync::mpsc::sync_channel(1 << 14);
            let flag = watched.clone();
            std::thread::Builder::new()
                .name("cwa-watcher".into())
                .spawn(move || {
                    for r in rec_rx {
                        if !flag.load(Ordering::Relaxed) && w(&r) {
                            flag.store(true, Ordering::Relaxed);
                        }
                        if tx.send(r).is_err() {
                            break;
                        }
                    }
                })?;
            rx
        }
    };
    let recorder = {
        let file = record_file.clone();
        std::thread::Builder::new()
            .name("cwa-recorder".into())
            .spawn(move || cwa_sim::recording::record(&file, &info, rec_rx))?
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .build()?;
    let p = sc.params();
    let server_config = ServerConfig {
        rate_hz: o.rate_hz,
        stale_ms: o.stale_ms,
        fx_max: p.stick.fx_max,
        fy_max: p.stick.fy_max,
        seat_release_s: trust.args.seat_release_s,
    };
    let admission = trust.link_admission()?;
    let acceptor = trust.web_acceptor()?;
    let web_limits = trust.web_limits(nofile);
    rt.block_on(async {
        let listener = match link_addr {
            Some(a) => Some(
                std::net::TcpListener::bind(a).with_context(|| format!("--link {}", o.link))?,
            ),
            None => None,
        };
        let http = tokio::net::TcpListener::bind(http_addr)
            .await
            .with_context(|| format!("--http {}", o.http))?;
        let worker = std::thread::Builder::new()
            .name("cwa-control-loop".into())
            .spawn(move || {
                if let Err(why) = try_realtime(50) {
                    eprintln!("warning: no real-time priority for the control loop (SCHED_FIFO: {why}); running at normal priority");
                }
                worker()
            })?;
        // Announce the ports once the loop has published its first state,
        // so that the first /state a client reads is a real one.
        let waited = tokio::time::Instant::now();
        while shared.state.read().is_none_or(|(_, version)| version == 0) {
            if worker.is_finished() || waited.elapsed() > Duration::from_secs(5) {
                bail!("the control loop did not start");
            }
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        let link_thread = match listener {
            Some(l) => {
                say!("link listening on {}", l.local_addr()?);
                Some(spawn_link(l, shared.clone(), driver.clone(), server_config, admission)?)
            }
            None => None,
        };
        let http_addr = http.local_addr()?;
        let scheme = if remote { "https" } else { "http" };
        say!("http listening on {scheme}://{http_addr}");
        if let Some(id) = &trust.tls {
            say!("tls fingerprint {}", id.fingerprint());
        }
        let page = if http_addr.ip().is_unspecified() {
            std::net::SocketAddr::new([127, 0, 0, 1].into(), http_addr.port())
        } else {
            http_addr
        };
        say!("open {scheme}://{page}/?token={}", trust.token.expose());
        eprintln!(
            "GUI: open the address above in a browser; the joystick takes the token from CWA_TOKEN or --token-file (token {}). Ctrl-C stops the chair and exits.",
            trust.token_source
        );
        let scene = cwa_web::Scene {
            name: sc.name().to_string(),
            path_name,
            path: Arc::new(sc.path().clone()),
            world: sc.world().clone(),
            footprint: sc.footprint(),
            ring: sc.sensors(),
            r_s_m: sc.obstacle_force().r_s_m,
            start: sc.start(),
        };
        let web_trust = cwa_web::WebTrust {
            token: trust.token.clone(),
            hosts: cwa_net::HostRule::new(http_addr, remote, &trust.args.allow_host),
        };
        // Served on [::1] too when on 127.0.0.1: a browser may take
        // `localhost` to [::1], where another program could otherwise
        // listen on the same port and be handed the page's token.
        let mut listeners = vec![http];
        if http_addr.ip() == std::net::IpAddr::from([127, 0, 0, 1]) {
            match tokio::net::TcpListener::bind(("::1", http_addr.port())).await {
                Ok(v6) => listeners.push(v6),
                Err(e) if e.kind() == std::io::ErrorKind::AddrInUse => eprintln!(
                    "warning: [::1]:{} is held by another program: open the printed 127.0.0.1 address, not localhost",
                    http_addr.port()
                ),
                // No IPv6 loopback here: nothing can listen there either.
                Err(_) => {}
            }
        }
        let web = tokio::spawn(cwa_web::serve(
            listeners,
            cwa_web::WebState::new(
                shared.clone(),
                driver.clone(),
                server_config,
                requests_tx,
                scene,
                o.paths.clone(),
                web_trust,
                web_limits,
            ),
            acceptor,
        ));
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
        let mut int = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt())?;
        let deadline = o.duration_s.map(|d| tokio::time::Instant::now() + Duration::from_secs_f64(d));
        let mut tick = tokio::time::interval(Duration::from_secs(1));
        let mut watch = tokio::time::interval(Duration::from_millis(20));
        let end = loop {
            tokio::select! {
                _ = term.recv() => break SessionEnd::Signal,
                _ = int.recv() => break SessionEnd::Signal,
                _ = async { match deadline { Some(d) => tokio::time::sleep_until(d).await, None => std::future::pending().await } } => break SessionEnd::Deadline,
                _ = watch.tick() => {
                    if watched.load(Ordering::Relaxed) {
                        break SessionEnd::Watcher;
                    }
                }
                _ = tick.tick() => {
                    if let Some(s) = shared.latest() {
                        eprintln!(
                            "loop {:.0} Hz (p99 {:.0} µs, {} overruns) | client {} | {} | {} | v {:+.2} m/s | l {:+.3} m",
                            s.rate_hz, s.period_us[1], s.overruns,
                            driver.address().map_or("none".to_string(), |a| a.to_string()),
                            s.safety.as_str(), s.mode.as_str(), s.command.v_mps, s.lateral_error_m
                        );
                    }
                }
            }
        };
        shared.stop.store(true, Ordering::Relaxed);
        let outcome = tokio::task::spawn_blocking(move || worker.join())
            .await?
            .map_err(|_| anyhow::anyhow!("the control loop panicked"))?;
        if let Some(t) = link_thread {
            let _ = tokio::task::spawn_blocking(move || t.join()).await;
        }
        let _ = web.await;
        let recorded = tokio::task::spawn_blocking(move || recorder.join())
            .await?
            .map_err(|_| anyhow::anyhow!("the recorder panicked"))??;
        say!("recorded {recorded} cycles to {}", record_file.display());
        say!(
            "stopped after {} cycles: period p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs, {} overruns",
            outcome.cycles,
            outcome.stats.quantile_us(0.5),
            outcome.stats.quantile_us(0.99),
            outcome.stats.max_us(),
            outcome.stats.overruns()
        );
        Ok(end)
    })
}

/// The link server on a thread and runtime of its own, apart from HTTP and
/// the WebSockets, so that their load cannot delay the driver's frames.
/// It ends with the loop's stop flag.
fn spawn_link(
    listener: std::net::TcpListener,
    shared: Arc<Shared>,
    driver: Arc<Driver>,
    config: ServerConfig,
    admission: Admission,
) -> Result<std::thread::JoinHandle<()>> {
    listener.set_nonblocking(true)?;
    // The I/O driver is polled every 8 task polls (not 61): a session's
    // frame is read soon even while a flood keeps many tasks ready.
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .event_interval(8)
        .build()?;
    Ok(std::thread::Builder::new()
        .name("cwa-link".into())
        .spawn(move || {
            // At normal priority: measured with `cwa bench flood`, a
            // SCHED_FIFO or a reniced link thread answered the driver no
            // faster during a flood, and SCHED_FIFO slower before it.
            rt.block_on(async move {
                match tokio::net::TcpListener::from_std(listener) {
                    Ok(l) => link_serve(l, shared, driver, config, admission).await,
                    Err(e) => eprintln!("error: the link server could not start: {e}"),
                }
            })
        })?)
}
