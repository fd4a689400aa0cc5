//! `cwa bench`: the live system's timing, each figure measured beside its
//! floor in the same run (these machines are shared VMs with millisecond
//! outliers, so only side-by-side ratios mean anything).
//!
//! - `loop`: the control loop's period jitter `|T_k − T|` (p50, p99, max)
//!   at 100 Hz and 1 kHz, beside a bare loop of the same kind (same clock,
//!   same absolute-deadline sleep, no work) running at the same time on the
//!   same core with the same deadlines, one priority above the live loop
//!   (so that it wakes first and the live loop's work never delays it);
//!   one rate at a time, idle, then with both cores loaded by two other
//!   processes. The live loops drive the built-in lab scenario with its
//!   sonar and record the session, as `cwa serve` does, with the process's
//!   memory locked. Beside the jitter, what the live loop's thread asked of
//!   the kernel: page faults, and context switches beyond its one sleep a
//!   period (each one a wait on something else).
//!
//!   Why the same deadlines: on these virtual machines the host stops a
//!   virtual CPU now and then for up to a few milliseconds, at a fixed
//!   phase of its own 100 ms accounting period. A loop whose deadlines
//!   fall in such a stop wakes late every time; a loop half a period away
//!   may never. With different phases the live/bare ratio swung from 0.3×
//!   to 34× between runs on where the stops fell, not on the loop's work;
//!   with the same deadlines both loops meet each stop.
//! - `latency`: over loopback TCP, the link's round trip (a stick frame
//!   out, its feedback reply back), beside a bare TCP echo of the same
//!   bytes, in alternating blocks; and the stick-to-command time, one way,
//!   from a frame's write to the end of the first cycle whose command was
//!   computed from it (the loop's state names the frame and the time, on
//!   the same monotonic clock).

use crate::{Context, Result};
use cwa_link::server::{serve as link_serve, ServerConfig};
use cwa_runtime::live::Driver;
use cwa_runtime::live::{
    bare_loop, lock_memory, pin_to_cpu, try_realtime, write_stick, LiveConfig, LoopOutcome,
    PeriodStats, Shared, ThreadUsage,
};
use cwa_sim::live::sim_loop;
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use cwa_session::LAB;

/// Keeps a core busy for `seconds` (the load of `cwa bench loop`).
pub fn burn(seconds: f64) -> Result<()> {
    let end = Instant::now() + Duration::from_secs_f64(seconds.clamp(0.0, 3600.0));
    let mut x = 1u64;
    while Instant::now() < end {
        for _ in 0..100_000 {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        }
        std::hint::black_box(x);
    }
    Ok(())
}

/// Jitter figures of one loop, µs.
struct Jitter {
    p50: f64,
    p99: f64,
    max: f64,
    overruns: u64,
    periods: u64,
}

fn jitter(s: &PeriodStats, rate_hz: f64) -> Jitter {
    let t = 1e6 / rate_hz;
    Jitter {
        p50: s.jitter_quantile_us(t, 0.5),
        p99: s.jitter_quantile_us(t, 0.99),
        max: s.max_jitter_us(t),
        overruns: s.overruns(),
        periods: s.count(),
    }
}

fn lab() -> Result<cwa_scenario::Scenario> {
    Ok(cwa_scenario::Scenario::parse(
        LAB,
        "the built-in lab scenario",
        None,
    )?)
}

/// A live loop on the lab scenario at `rate_hz`, recording into `dir`,
/// with a driver that pushes forward after a neutral start. Returns what
/// the loop did.
fn live_round(rate_hz: f64, cycles: u64, dir: &std::path::Path, cpu: usize) -> Result<LoopOutcome> {
    let sc = lab()?;
    let shared = Arc::new(Shared::default());
    let (_req_tx, req_rx) = std::sync::mpsc::channel();
    let (rec_tx, rec_rx) = cwa_runtime::live::queue(1 << 14);
    let lp = sim_loop(
        &sc,
        LiveConfig {
            rate_hz,
            stale_ms: 100.0,
            resume_window_s: 0.5,
            max_cycles: Some(cycles),
        },
        shared.clone(),
        req_rx,
        Some(rec_tx),
    )
    .context("starting the control loop")?;
    let info = cwa_sim::recording::SessionInfo {
        scenario_toml: LAB.to_string(),
        scenario_dir: None,
        rate_hz,
        stale_ms: 100.0,
        resume_window_s: 0.5,
        external_base: false,
    };
    let file = dir.join(format!("bench-{rate_hz:.0}hz.mcap"));
    // The bench's own scratch: the previous round's recording goes.
    let _ = std::fs::remove_file(&file);
    let recorder = named("bench-recorder", move || {
        cwa_sim::recording::record(&file, &info, rec_rx)
    })?;
    let done = Arc::new(AtomicBool::new(false));
    let feeder = {
        let (shared, done) = (shared.clone(), done.clone());
        named("bench-feeder", move || {
            let start = Instant::now();
            while !done.load(Ordering::Relaxed) {
                let fx = if start.elapsed() < Duration::from_millis(300) {
                    0.0
                } else {
                    3.0
                };
                let now = cwa_runtime::live::monotonic_ns();
                write_stick(&shared.input, cwa_control::StickInput::new(fx, 0.0), now, 1);
                std::thread::sleep(Duration::from_millis(10));
            }
        })?
    };
    let worker = named("bench-live-loop", move || {
        let _ = pin_to_cpu(cpu);
        let _ = try_realtime(50);
        lp.run()
    })?;
    let out = worker.join().map_err(|_| crate::BenchError::Panicked {
        part: "control loop".into(),
    })?;
    done.store(true, Ordering::Relaxed);
    let _ = feeder.join();
    recorder.join().map_err(|_| crate::BenchError::Panicked {
        part: "recorder".into(),
    })??;
    Ok(out)
}

/// Spawns `f` on a thread named `name`, so that a scheduler trace (`perf
/// sched timehist`) tells the loops, the recorder and the feeder apart.
fn named<T: Send + 'static>(
    name: &str,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<std::thread::JoinHandle<T>> {
    std::thread::Builder::new()
        .name(name.into())
        .spawn(f)
        .with_context(|| format!("starting {name}"))
}

/// One round of the loop benchmark: the bare and the live loop at
/// `rate_hz`, side by side, for `seconds`. (One rate at a time: four
/// real-time loops on two cores, their deadlines aligned on the same
/// milliseconds, would queue behind each other.)
fn loop_round(
    rate_hz: f64,
    seconds: f64,
    loaded: bool,
    dir: &std::path::Path,
) -> Result<(Jitter, Jitter, LoopOutcome)> {
    let mut burners = Vec::new();
    if loaded {
        let exe = std::env::current_exe().context("the cwa binary")?;
        for _ in 0..2 {
            burners.push(
                std::process::Command::new(&exe)
                    .args(["bench", "burn", "--seconds"])
                    .arg(format!("{}", seconds + 30.0))
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::null())
                    .spawn()
                    .context("starting a load process")?,
            );
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    let live_done = Arc::new(AtomicBool::new(false));
    let cycles = (seconds * rate_hz).round() as u64;
    // Both loops on the same core: a VM's cores are disturbed unequally
    // (steal time), and side by side must mean the same disturbances.
    let cpu = std::thread::available_parallelism().map_or(0, |n| n.get() - 1);
    let bare = {
        let live_done = live_done.clone();
        named("bench-bare-loop", move || {
            let _ = pin_to_cpu(cpu);
            let _ = try_realtime(51);
            // The same deadlines as the live loop (whole multiples of the
            // period), for as long as the live loop runs, its stop
            // included (at most 10 s more).
            bare_loop(rate_hz, cycles + (10.0 * rate_hz) as u64, &live_done)
        })?
    };
    let live = live_round(rate_hz, cycles, dir, cpu);
    live_done.store(true, Ordering::Relaxed);
    let bare = bare.join().map_err(|_| crate::BenchError::Panicked {
        part: "bare loop".into(),
    });
    for mut b in burners {
        let _ = b.kill();
        let _ = b.wait();
    }
    let live = live?;
    Ok((jitter(&bare?, rate_hz), jitter(&live.stats, rate_hz), live))
}

/// The live loop's kernel requests beyond its sleeps, for the table:
/// `faults / extra voluntary switches / involuntary switches`.
fn waits(u: &ThreadUsage, periods: u64) -> String {
    format!(
        "{} / {} / {}",
        u.faults(),
        u.voluntary_switches.saturating_sub(periods),
        u.involuntary_switches
    )
}

fn quantiles(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let i = ((v.len() as f64 * p).ceil() as usize).clamp(1, v.len()) - 1;
        v[i]
    };
    (q(0.5), q(0.99), v[v.len() - 1])
}

/// A pseudo-random pause in [0, 1 ms) (xorshift), ns.
fn next_phase(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state % 1_000_000
}

fn read_reply(r: &mut BufReader<TcpStream>, line: &mut String, what: &str) -> Result<()> {
    line.clear();
    let n = r
        .read_line(line)
        .with_context(|| format!("no reply within 2 s to {what}"))?;
    if n == 0 {
        peer!("the connection closed at {what}");
    }
    Ok(())
}

fn connect(addr: std::net::SocketAddr) -> Result<(TcpStream, BufReader<TcpStream>)> {
    let s = TcpStream::connect(addr)?;
    s.set_nodelay(true)?;
    s.set_read_timeout(Some(Duration::from_secs(2)))?;
    let r = BufReader::new(s.try_clone()?);
    Ok((s, r))
}

/// Latency figures, µs: echo round trip, link round trip, stick to
/// command; and the count of round trips over 20 ms (Nagle stalls).
struct Latency {
    echo: (f64, f64, f64),
    link: (f64, f64, f64),
    to_command: (f64, f64, f64),
    stalls: usize,
    frames: usize,
}

/// The link server on its own tokio thread, on a free loopback port, with
/// a fresh token; it ends with the loop's stop flag.
type LinkServer = (
    std::net::SocketAddr,
    Arc<cwa_net::Token>,
    std::thread::JoinHandle<Result<()>>,
);

fn start_link_server(shared: &Arc<Shared>, config: ServerConfig) -> Result<LinkServer> {
    let token = Arc::new(cwa_net::Token::generate()?);
    let admission = cwa_link::server::Admission::new(
        token.clone(),
        cwa_net::Gate::new(4, cwa_link::server::PENDING_PLACES),
    );
    let std_listener = TcpListener::bind("127.0.0.1:0")?;
    std_listener.set_nonblocking(true)?;
    let link_addr = std_listener.local_addr()?;
    let shared = shared.clone();
    let server = std::thread::spawn(move || -> Result<()> {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_io()
            .enable_time()
            .build()?;
        rt.block_on(async move {
            let l = tokio::net::TcpListener::from_std(std_listener)?;
            link_serve(l, shared, Arc::new(Driver::default()), config, admission).await;
            Ok(())
        })
    });
    Ok((link_addr, token, server))
}

/// The bare echo: lines back as they come, TCP_NODELAY, for one client.
fn start_echo() -> Result<(
    std::net::SocketAddr,
    std::thread::JoinHandle<std::io::Result<()>>,
)> {
    let echo_listener = TcpListener::bind("127.0.0.1:0")?;
    let echo_addr = echo_listener.local_addr()?;
    let echo = std::thread::spawn(move || -> std::io::Result<()> {
        let (s, _) = echo_listener.accept()?;
        s.set_nodelay(true)?;
        let mut w = s.try_clone()?;
        let mut r = BufReader::new(s);
        let mut line = String::new();
        while r.read_line(&mut line)? > 0 {
            w.write_all(line.as_bytes())?;
            line.clear();
        }
        Ok(())
    });
    Ok((echo_addr, echo))
}

fn latency(frames: usize) -> Result<Latency> {
    let sc = lab()?;
    let p = sc.params();
    let shared = Arc::new(Shared::default());
    let (_req_tx, req_rx) = std::sync::mpsc::channel();
    let rate_hz = 1000.0;
    let lp = sim_loop(
        &sc,
        LiveConfig {
            rate_hz,
            stale_ms: 100.0,
            resume_window_s: 0.5,
            max_cycles: None,
        },
        shared.clone(),
        req_rx,
        None,
    )
    .context("starting the control loop")?;
    let worker = std::thread::spawn(move || {
        let _ = try_realtime(50);
        lp.run()
    });
    let config = ServerConfig {
        rate_hz,
        stale_ms: 100.0,
        fx_max: p.stick.fx_max,
        fy_max: p.stick.fy_max,
        seat_release_s: 3.0,
    };
    let (link_addr, token, server) = start_link_server(&shared, config)?;
    let (echo_addr, echo) = start_echo()?;
    let result = measure_latency(link_addr, echo_addr, &token, &shared, frames);
    shared.stop.store(true, Ordering::Relaxed);
    let _ = worker.join();
    let _ = server.join();
    let _ = echo.join();
    result
}

/// A connected driver of the link and its line buffer.
struct LinkClient {
    w: TcpStream,
    r: BufReader<TcpStream>,
    line: String,
    channel: cwa_link::Channel,
}

impl LinkClient {
    /// Connects to the link and shows the token (the handshake).
    fn connect(addr: std::net::SocketAddr, token: &cwa_net::Token) -> Result<Self> {
        let (mut w, mut r) = connect(addr)?;
        let mut line = String::new();
        let shaken = cwa_link::handshake::blocking_handshake(
            token,
            cwa_link::Role::Drive,
            Some("cwa bench".into()),
            |l| w.write_all(l.as_bytes()),
            || {
                read_reply(&mut r, &mut line, "the handshake").map_err(std::io::Error::other)?;
                Ok(line.clone())
            },
        )
        .context("the bench client's handshake")?;
        let Some(channel) = shaken.channel else {
            peer!(
                "the server did not welcome the bench client: {:?}",
                shaken.last
            );
        };
        Ok(Self {
            w,
            r,
            line,
            channel,
        })
    }

    /// Sends stick frame `seq` (the message `frame`, sealed: its seal's
    /// cost is part of the round trip) and waits for its feedback reply.
    fn round_trip(&mut self, seq: u64, frame: &str) -> Result<()> {
        let mut sealed = self.channel.sealer.seal(frame.trim_end());
        sealed.push('\n');
        self.w.write_all(sealed.as_bytes())?;
        loop {
            read_reply(&mut self.r, &mut self.line, "a stick frame")?;
            let json = self
                .channel
                .opener
                .open(self.line.trim_end().as_bytes())
                .context("a reply")?;
            match cwa_link::decode_server(json)? {
                cwa_link::ServerMsg::Feedback { seq: s, .. } if s == seq => return Ok(()),
                cwa_link::ServerMsg::Error { reason } => {
                    peer!("the server refused frame {seq}: {reason}")
                }
                _ => {}
            }
        }
    }
}

/// The goal for the link's round trip: its p99 at most this many times a
/// bare TCP echo's, every frame sealed to its session (docs/BENCHMARKS.md).
pub const LINK_RATIO_GOAL: f64 = 3.0;

/// Stick to command, one way: the end of the first cycle that computed
/// its command from frame `seq` (the bench shares the process with the
/// loop and reads its state slot), on the monotonic clock, ns.
fn computed_ns(shared: &Shared, seq: u64) -> Result<u64> {
    let wait_from = Instant::now();
    loop {
        if let Some(st) = shared.latest() {
            if st.frame_seq.is_some_and(|q| q >= seq) {
                return Ok(st.computed_ns);
            }
        }
        if wait_from.elapsed() > Duration::from_secs(2) {
            peer!("frame {seq} did not reach a cycle within 2 s");
        }
        std::hint::spin_loop();
    }
}

/// The latency run: blocks of echo round trips and link round trips in
/// turn, each frame after a pseudo-random pause.
fn measure_latency(
    link_addr: std::net::SocketAddr,
    echo_addr: std::net::SocketAddr,
    token: &cwa_net::Token,
    shared: &Shared,
    frames: usize,
) -> Result<Latency> {
    let mut link = LinkClient::connect(link_addr, token)?;
    let (mut echo_w, mut echo_r) = connect(echo_addr)?;
    let mut line = String::new();
    let (mut e_rtt, mut l_rtt, mut s2c) = (Vec::new(), Vec::new(), Vec::new());
    let mut seq = 0u64;
    // Each frame (link and echo alike) leaves after a pseudo-random
    // pause, at a random phase of the loop's period, as a joystick's
    // frames do: otherwise ping-pong locks onto the cycle and every frame
    // waits a whole period.
    let mut phase = 0x2545_f491_4f6c_dd1du64;
    // Blocks short enough (about 25 ms of echoes) that the link's input
    // stays fresh between them, as a steady joystick's does: the seat is
    // kept by a duty of fresh frames (cwa_link::duty).
    let block = 50;
    while l_rtt.len() < frames {
        let n = block.min(frames - l_rtt.len());
        for _ in 0..n {
            let frame = format!("{{\"type\":\"stick\",\"seq\":{seq},\"fx\":0.0,\"fy\":0.0}}\n");
            // The same pause as before a link frame: both paths start cold.
            std::thread::sleep(Duration::from_nanos(next_phase(&mut phase)));
            let t0 = Instant::now();
            echo_w.write_all(frame.as_bytes())?;
            read_reply(&mut echo_r, &mut line, "an echo")?;
            e_rtt.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        for _ in 0..n {
            // Neutral first (switch-on inhibit), then a forward push.
            let fx = if seq < 200 { 0.0 } else { 2.0 };
            std::thread::sleep(Duration::from_nanos(next_phase(&mut phase)));
            let frame = format!("{{\"type\":\"stick\",\"seq\":{seq},\"fx\":{fx:.1},\"fy\":0.0}}\n");
            let t0 = Instant::now();
            let sent_ns = cwa_runtime::live::monotonic_ns();
            link.round_trip(seq, &frame)?;
            l_rtt.push(t0.elapsed().as_secs_f64() * 1e6);
            s2c.push(computed_ns(shared, seq)?.saturating_sub(sent_ns) as f64 / 1e3);
            seq += 1;
        }
    }
    let bye = link.channel.sealer.seal("{\"type\":\"bye\"}");
    let _ = link.w.write_all(format!("{bye}\n").as_bytes());
    let stalls = e_rtt
        .iter()
        .chain(&l_rtt)
        .filter(|&&us| us > 20_000.0)
        .count();
    Ok(Latency {
        echo: quantiles(e_rtt),
        link: quantiles(l_rtt),
        to_command: quantiles(s2c),
        stalls,
        frames,
    })
}

/// Runs `what` (`loop`, `latency` or `all`) and prints the figures.
pub fn bench(what: &str, seconds: f64, frames: usize) -> Result<()> {
    if !(seconds.is_finite() && (1.0..=3600.0).contains(&seconds)) {
        flag!("--seconds", "must be in [1, 3600], got {seconds}");
    }
    if !(100..=1_000_000).contains(&frames) {
        flag!("--frames", "must be in [100, 1000000], got {frames}");
    }
    if !matches!(what, "loop" | "latency" | "all") {
        flag!(
            "WHAT",
            "{what}: expected loop, latency, all, experiment or flood"
        );
    }
    // Probed on a thread of its own: threads and processes inherit the
    // policy, and only the loops may have it.
    let probe = std::thread::spawn(|| try_realtime(50))
        .join()
        .map_err(|_| crate::BenchError::Panicked {
            part: "priority probe".into(),
        })?;
    match probe {
        Ok(()) => say!("real-time priority (SCHED_FIFO 50, the bare loop 51): yes"),
        Err(why) => {
            say!("real-time priority (SCHED_FIFO): no ({why}); figures are at normal priority")
        }
    }
    if what != "latency" {
        match lock_memory() {
            Ok(()) => say!("memory locked (mlockall): yes"),
            Err(why) => say!("memory locked (mlockall): no ({why})"),
        }
    }
    if what != "latency" {
        let dir_guard = tempfile::Builder::new().prefix("cwa-bench-").tempdir()?;
        let dir = dir_guard.path().to_path_buf();
        for loaded in [false, true] {
            say!(
                "\nloop period jitter |T_k - T| over {seconds} s a rate, {} (µs; bare = same clock and sleep, no work)",
                if loaded { "both cores loaded by 2 other processes" } else { "idle" }
            );
            say!("| rate | loop | periods | p50 | p99 | max | overruns | p99 live/bare (goal ≤ 1.25) | faults / waits / preemptions |");
            say!("|---|---|---|---|---|---|---|---|---|");
            for rate in [100.0, 1000.0] {
                let (b, l, out) = loop_round(rate, seconds, loaded, &dir)?;
                for (name, j) in [("bare", &b), ("live", &l)] {
                    let (ratio, waited) = if name == "live" {
                        (
                            format!("{:.2}", l.p99.max(1.0) / b.p99.max(1.0)),
                            waits(&out.usage, l.periods),
                        )
                    } else {
                        (String::new(), String::new())
                    };
                    say!(
                        "| {rate:.0} Hz | {name} | {} | {:.0} | {:.0} | {:.0} | {} | {ratio} | {waited} |",
                        j.periods,
                        j.p50,
                        j.p99,
                        j.max,
                        j.overruns
                    );
                }
            }
        }
    }
    if what != "loop" {
        let l = latency(frames)?;
        say!(
            "\nlatency over loopback TCP, {} frames a kind, TCP_NODELAY, control loop at 1 kHz (µs)",
            l.frames
        );
        say!("| path | p50 | p99 | max |");
        say!("|---|---|---|---|");
        for (name, q) in [
            ("bare TCP echo (round trip)", l.echo),
            ("link: stick frame → feedback reply", l.link),
            (
                "stick frame written → a cycle's command from it (one way)",
                l.to_command,
            ),
        ] {
            say!("| {name} | {:.0} | {:.0} | {:.0} |", q.0, q.1, q.2);
        }
        let ratio = l.link.1 / l.echo.1.max(1.0);
        say!(
            "link p99 / echo p99 = {ratio:.2} (goal ≤ {LINK_RATIO_GOAL}, every frame sealed: {}); round trips over 20 ms (Nagle stalls): {}",
            if ratio <= LINK_RATIO_GOAL { "met" } else { "NOT met" },
            l.stalls
        );
    }
    Ok(())
}
