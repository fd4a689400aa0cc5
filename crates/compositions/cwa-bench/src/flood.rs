//! `cwa bench flood`: the driver's round trip while strangers flood the
//! server, beside the same figure before the flood, in one run.
//!
//! A real `cwa serve` (this binary, on the built-in lab scenario) runs as a
//! child process. A scripted driver holds the link at 50 Hz over loopback
//! TCP and times each frame's reply; a watcher polls `GET /state` with the
//! token every 100 ms on a fresh connection. After a quiet phase, the flood
//! starts from loopback and lasts as long:
//!
//! - 1 500 WebSocket upgrades of `/ws` (half without the token) that stay
//!   open and never read;
//! - 1 000 TCP link connections that stay idle (each comes back 2.2 s after
//!   it was opened, as the server drops silent strangers);
//! - 200 HTTP clients that send their headers one byte a second (each comes
//!   back when cut).
//!
//! A third phase as long: two clients with the token loop
//! `POST /api/paths/preview` of 10 000 control points (the heaviest request
//! a client may make), each as fast as it is answered.
//!
//! Reported: the driver's round trip p50/p99/max in each phase, the
//! replies that said `stale`, `/state` latency, and serve's CPU. Goal: p99
//! during the flood ≤ 3 × p99 before (or ≤ 5 ms), no stale reply, `/state`
//! p99 ≤ 100 ms.

use crate::{Context, Result};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The phases: before, during the flood, during the churn, during the
/// heavy requests, over.
pub(crate) const BEFORE: u8 = 0;
pub(crate) const DURING: u8 = 1;
const CHURN: u8 = 2;
const HEAVY: u8 = 3;
pub(crate) const OVER: u8 = 4;

/// Timed phases.
pub(crate) const PHASES: usize = 4;

pub(crate) struct Announced {
    pub(crate) link: String,
    pub(crate) http: String,
    pub(crate) token: String,
    /// TLS to the link, trusting the announced fingerprint (`--remote`).
    pub(crate) tls: Option<cwa_net::ClientTls>,
}

pub(crate) fn read_announcements(out: &mut impl BufRead) -> Result<Announced> {
    let (mut link, mut http, mut token, mut pin) = (None, None, None, None);
    while token.is_none() {
        let mut l = String::new();
        if out.read_line(&mut l)? == 0 {
            peer!("cwa serve ended before it announced its addresses");
        }
        let l = l.trim();
        if let Some(a) = l.strip_prefix("link listening on ") {
            link = Some(a.to_string());
        }
        if let Some(a) = l
            .strip_prefix("http listening on http://")
            .or_else(|| l.strip_prefix("http listening on https://"))
        {
            http = Some(a.to_string());
        }
        if let Some(f) = l.strip_prefix("tls fingerprint ") {
            pin = Some(cwa_net::Fingerprint::parse(f)?);
        }
        if let Some((_, t)) = l.split_once("/?token=") {
            token = Some(t.to_string());
        }
    }
    let link: String = link.context("no link address")?;
    let tls = match pin {
        Some(p) => Some(cwa_net::ClientTls::pinned_for_addr(p, &link, &[])?),
        None => None,
    };
    Ok(Announced {
        link,
        http: http.context("no http address")?,
        token: token.context("no token")?,
        tls,
    })
}

/// Seconds of CPU (user + system) of process `pid`.
pub(crate) fn cpu_s(pid: u32) -> f64 {
    let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
        return f64::NAN;
    };
    let Some((_, rest)) = stat.rsplit_once(')') else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    match (
        f.get(11).and_then(|v| v.parse::<f64>().ok()),
        f.get(12).and_then(|v| v.parse::<f64>().ok()),
    ) {
        (Some(u), Some(s)) => (u + s) / hz,
        _ => f64::NAN,
    }
}

pub(crate) fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The driver: 50 Hz stick frames, each reply timed, by phase.
pub(crate) fn drive(a: &Announced, phase: &AtomicU8) -> Result<[(Vec<f64>, u64); PHASES]> {
    let mut out: [(Vec<f64>, u64); PHASES] = Default::default();
    drive_with(
        a,
        &|| phase.load(Ordering::Relaxed) == OVER,
        &mut |rtt_ms, stale| {
            let slot = &mut out[usize::from(phase.load(Ordering::Relaxed).min(OVER - 1))];
            slot.0.push(rtt_ms);
            if stale {
                slot.1 += 1;
            }
        },
    )?;
    Ok(out)
}

/// The bench's driver: a link session sending a sealed frame every 20 ms
/// (neutral for the first second, then a slow push forward) and reading
/// each reply, until `over` says so; `on_reply` gets each round trip (ms)
/// after the first 1.5 s, and whether the reply said `stale`.
pub(crate) fn drive_with(
    a: &Announced,
    over: &dyn Fn() -> bool,
    on_reply: &mut dyn FnMut(f64, bool),
) -> Result<()> {
    // The joystick computer is a machine of its own: here, a thread with a
    // larger share of the cores than the flood's (when allowed).
    let _ = cwa_net::limits::set_thread_nice(-10);
    let (mut r, mut w) = crate::tls_link::open_link(&a.link, a.tls.as_ref())?;
    let token = cwa_net::Token::parse(&a.token, "the announced token")?;
    let mut line = String::new();
    let shaken = cwa_link::handshake::blocking_handshake(
        &token,
        cwa_link::Role::Drive,
        Some("cwa bench".into()),
        |l| w.write_all(l.as_bytes()),
        || {
            let mut l = String::new();
            r.read_line(&mut l)?;
            Ok(l)
        },
    )
    .context("the driver's handshake")?;
    let Some(mut channel) = shaken.channel else {
        peer!("the bench's driver was not welcomed: {:?}", shaken.last);
    };
    let start = Instant::now();
    let mut seq = 0u64;
    while !over() {
        let fx = if start.elapsed().as_secs_f64() < 1.0 {
            0.0
        } else {
            0.5
        };
        let t0 = Instant::now();
        let frame = format!("{{\"type\":\"stick\",\"seq\":{seq},\"fx\":{fx},\"fy\":0.0}}");
        writeln!(w, "{}", channel.sealer.seal(&frame))?;
        line.clear();
        if r.read_line(&mut line)? == 0 {
            peer!("the server closed the driver's link");
        }
        let rtt_ms = t0.elapsed().as_secs_f64() * 1e3;
        let reply = channel
            .opener
            .open(line.trim_end().as_bytes())
            .context("the driver's reply")?;
        let stale = reply.windows(17).any(|x| x == b"\"safety\":\"stale\"");
        if start.elapsed().as_secs_f64() > 1.5 {
            on_reply(rtt_ms, stale);
        }
        seq += 1;
        let next = start + Duration::from_millis(20 * seq);
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
    Ok(())
}

/// `GET /state` with the token on a fresh connection every 100 ms: each
/// latency (ms), by phase; a failure counts as its time-out.
fn watch_state(a: &Announced, phase: &AtomicU8) -> [Vec<f64>; PHASES] {
    let mut out: [Vec<f64>; PHASES] = Default::default();
    loop {
        let p = phase.load(Ordering::Relaxed);
        if p == OVER {
            break;
        }
        let p = usize::from(p);
        let t0 = Instant::now();
        let ok = (|| -> std::io::Result<bool> {
            let mut s = TcpStream::connect(&a.http)?;
            s.set_read_timeout(Some(Duration::from_secs(5)))?;
            write!(
                s,
                "GET /state HTTP/1.1\r\nHost: {}\r\nAuthorization: Bearer {}\r\nConnection: close\r\n\r\n",
                a.http, a.token
            )?;
            let mut reply = Vec::new();
            s.read_to_end(&mut reply)?;
            Ok(reply.starts_with(b"HTTP/1.1 200") && reply.windows(7).any(|w| w == b"\"cycle\""))
        })()
        .unwrap_or(false);
        out[p].push(if ok {
            t0.elapsed().as_secs_f64() * 1e3
        } else {
            5000.0
        });
        std::thread::sleep(Duration::from_millis(100));
    }
    out
}

/// The flood, on a runtime of its own, until `stop`.
async fn flood(
    http: String,
    link: String,
    token: String,
    stop: Arc<AtomicBool>,
    opened: Arc<Mutex<[u64; 3]>>,
) {
    use tokio::io::AsyncWriteExt;
    use tokio::net::TcpStream;
    let mut tasks = Vec::new();
    for i in 0..1500 {
        let (http, token, stop, opened) =
            (http.clone(), token.clone(), stop.clone(), opened.clone());
        tasks.push(tokio::spawn(async move {
            let Ok(mut s) = TcpStream::connect(&http).await else { return };
            let auth = if i % 2 == 0 { format!("Authorization: Bearer {token}\r\n") } else { String::new() };
            let req = format!(
                "GET /ws HTTP/1.1\r\nHost: {http}\r\nOrigin: http://{http}\r\n{auth}Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n"
            );
            if s.write_all(req.as_bytes()).await.is_ok() {
                if let Ok(mut o) = opened.lock() {
                    o[0] += 1;
                }
            }
            // Never read; hold it until the end.
            while !stop.load(Ordering::Relaxed) {
                tokio::time::sleep(Duration::from_millis(200)).await;
            }
            drop(s);
        }));
    }
    for _ in 0..1000 {
        let (link, stop, opened) = (link.clone(), stop.clone(), opened.clone());
        tasks.push(tokio::spawn(async move {
            while !stop.load(Ordering::Relaxed) {
                if let Ok(s) = TcpStream::connect(&link).await {
                    if let Ok(mut o) = opened.lock() {
                        o[1] += 1;
                    }
                    tokio::time::sleep(Duration::from_millis(2200)).await;
                    drop(s);
                } else {
                    tokio::time::sleep(Duration::from_millis(200)).await;
                }
            }
        }));
    }
    for _ in 0..200 {
        let (http, stop, opened) = (http.clone(), stop.clone(), opened.clone());
        tasks.push(tokio::spawn(async move {
            let head = format!("GET /state HTTP/1.1\r\nHost: {http}\r\nX-Slow: ");
            while !stop.load(Ordering::Relaxed) {
                let Ok(mut s) = TcpStream::connect(&http).await else {
                    tokio::time::sleep(Duration::from_millis(200)).await;
                    continue;
                };
                if let Ok(mut o) = opened.lock() {
                    o[2] += 1;
                }
                for &b in head.as_bytes().iter().chain(std::iter::repeat(&b'a')) {
                    if stop.load(Ordering::Relaxed) || s.write_all(&[b]).await.is_err() {
                        break;
                    }
                    tokio::time::sleep(Duration::from_secs(1)).await;
                }
            }
        }));
    }
    for t in tasks {
        let _ = t.await;
    }
}

/// Loops `POST /api/paths/preview` of 10 000 control points with the
/// token until the phase is over: the requests answered.
fn heavy_client(a: &Announced, phase: &AtomicU8) -> u64 {
    let points: Vec<String> = (0..10_000)
        .map(|i| {
            let x = i as f64 * 0.5;
            format!("[{x}, {:.3}]", (x * 0.05).sin())
        })
        .collect();
    let body = format!("{{\"control_points\": [{}]}}", points.join(", "));
    let mut answered = 0;
    while phase.load(Ordering::Relaxed) == HEAVY {
        let ok = (|| -> std::io::Result<bool> {
            let mut s = TcpStream::connect(&a.http)?;
            s.set_read_timeout(Some(Duration::from_secs(30)))?;
            write!(
                s,
                "POST /api/paths/preview HTTP/1.1\r\nHost: {}\r\nAuthorization: Bearer {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
                a.http,
                a.token,
                body.len()
            )?;
            let mut reply = Vec::new();
            s.read_to_end(&mut reply)?;
            Ok(reply.starts_with(b"HTTP/1.1 200"))
        })()
        .unwrap_or(false);
        if ok {
            answered += 1;
        } else {
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    answered
}

/// Runs the benchmark: `seconds` before the flood, `seconds` during, and
/// `seconds` of heavy requests.
/// A real `cwa serve` on free loopback ports, recording into `dir`, that
/// stops by itself after the bench's phases: this program, or the one the
/// environment variable `CWA_BENCH_SERVE` names.
pub(crate) fn spawn_serve(
    dir: &std::path::Path,
    seconds: f64,
    extra: &[&str],
) -> Result<std::process::Child> {
    // Another build's `cwa` may be served instead (`CWA_BENCH_SERVE`), to
    // measure it beside this one with the same clients.
    let cwa = match std::env::var_os("CWA_BENCH_SERVE") {
        Some(p) => std::path::PathBuf::from(p),
        None => std::env::current_exe()?,
    };
    Ok(Command::new(cwa)
        .args([
            "serve",
            "--link",
            "127.0.0.1:0",
            "--http",
            "127.0.0.1:0",
            "--duration-s",
        ])
        .arg(format!("{}", 4.0 * seconds + 30.0))
        .args(extra)
        .arg("--record")
        .arg(dir.join("rec"))
        .arg("--paths")
        .arg(dir.join("paths"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()?)
}

/// What the three phases measured.
struct Measured {
    /// The driver's round trips (ms) and stale replies, per phase.
    rtt: [(Vec<f64>, u64); PHASES],
    /// `GET /state` latencies (ms), per phase.
    states: [Vec<f64>; PHASES],
    /// serve's CPU, % of one core, in each phase.
    cpu: [f64; PHASES],
    /// Connections the flood opened: upgrades, link, slow HTTP.
    opened: [u64; 3],
    /// Connections the churn opened: upgrades, link, slow HTTP.
    churned: [u64; 3],
    /// Previews answered in the heavy phase.
    previews: u64,
}

/// Runs `cwa bench flood` (see the module docs) and prints its table.
pub fn bench_flood(seconds: f64) -> Result<()> {
    if !(seconds.is_finite() && (2.0..=600.0).contains(&seconds)) {
        flag!(
            "--seconds",
            "must be in [2, 600] for the flood, got {seconds}"
        );
    }
    let files = cwa_net::raise_nofile_limit().context("raising the open-file limit")?;
    if files < 6000 {
        return Err(crate::BenchError::OpenFiles {
            have: files,
            need: 6000,
        });
    }
    with_serve(
        "flood",
        seconds,
        |_| Vec::new(),
        |out, pid| phases(out, pid, seconds).map(|m| report(&m, seconds)),
    )
}

/// Runs `body` with a `cwa serve` child (its stdout and pid) serving
/// from a temporary folder of its own, with the flags `extra` makes from
/// that folder; the child is stopped and the folder removed afterwards,
/// whatever `body` returned.
pub(crate) fn with_serve<T>(
    name: &str,
    seconds: f64,
    extra: impl FnOnce(&std::path::Path) -> Vec<String>,
    body: impl FnOnce(std::process::ChildStdout, u32) -> Result<T>,
) -> Result<T> {
    let dir_guard = tempfile::Builder::new()
        .prefix(&format!("cwa-bench-{name}-"))
        .tempdir()?;
    let dir = dir_guard.path().to_path_buf();
    let flags = extra(&dir);
    let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
    let mut child = spawn_serve(&dir, seconds, &flags)?;
    let pid = child.id();
    let result = match child.stdout.take().context("serve's stdout") {
        Ok(out) => body(out, pid),
        Err(e) => Err(e),
    };
    let _ = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status();
    let _ = child.wait();
    result
}

/// The quiet phase, the flood and the heavy previews, `seconds` each,
/// with the driver and the `/state` watcher throughout.
fn phases(out: std::process::ChildStdout, pid: u32, seconds: f64) -> Result<Measured> {
    let mut out = BufReader::new(out);
    let a = Arc::new(read_announcements(&mut out)?);
    std::thread::spawn(move || {
        let mut sink = String::new();
        let _ = out.read_to_string(&mut sink);
    });
    let phase = Arc::new(AtomicU8::new(BEFORE));
    let driver = {
        let (a, phase) = (a.clone(), phase.clone());
        std::thread::spawn(move || drive(&a, &phase))
    };
    let watcher = {
        let (a, phase) = (a.clone(), phase.clone());
        std::thread::spawn(move || watch_state(&a, &phase))
    };
    let cpu0 = (cpu_s(pid), Instant::now());
    std::thread::sleep(Duration::from_secs_f64(seconds));
    let cpu1 = (cpu_s(pid), Instant::now());
    phase.store(DURING, Ordering::Relaxed);
    let stop = Arc::new(AtomicBool::new(false));
    let opened = Arc::new(Mutex::new([0u64; 3]));
    let flooder = {
        let (http, link, token) = (a.http.clone(), a.link.clone(), a.token.clone());
        let (stop, opened) = (stop.clone(), opened.clone());
        std::thread::spawn(move || -> Result<()> {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()?;
            rt.block_on(flood(http, link, token, stop, opened));
            Ok(())
        })
    };
    std::thread::sleep(Duration::from_secs_f64(seconds));
    let cpu2 = (cpu_s(pid), Instant::now());
    stop.store(true, Ordering::Relaxed);
    let panicked = |what: &str| crate::BenchError::Panicked {
        part: what.to_string(),
    };
    flooder.join().map_err(|_| panicked("flood"))??;
    phase.store(CHURN, Ordering::Relaxed);
    let churned = churn_phase(&a, seconds)?;
    let cpu3 = (cpu_s(pid), Instant::now());
    phase.store(HEAVY, Ordering::Relaxed);
    let heavy: Vec<_> = (0..2)
        .map(|_| {
            let (a, phase) = (a.clone(), phase.clone());
            std::thread::spawn(move || heavy_client(&a, &phase))
        })
        .collect();
    std::thread::sleep(Duration::from_secs_f64(seconds));
    let cpu4 = (cpu_s(pid), Instant::now());
    phase.store(OVER, Ordering::Relaxed);
    let previews: u64 = heavy.into_iter().map(|h| h.join().unwrap_or(0)).sum();
    let rtt = driver.join().map_err(|_| panicked("driver"))??;
    let states = watcher.join().map_err(|_| panicked("watcher"))?;
    let opened = *opened.lock().map_err(|_| panicked("flood's counter"))?;
    let cpu = |(c0, t0): (f64, Instant), (c1, t1): (f64, Instant)| {
        100.0 * (c1 - c0) / (t1 - t0).as_secs_f64()
    };
    Ok(Measured {
        rtt,
        states,
        cpu: [
            cpu(cpu0, cpu1),
            cpu(cpu1, cpu2),
            cpu(cpu2, cpu3),
            cpu(cpu3, cpu4),
        ],
        opened,
        churned,
        previews,
    })
}

/// The churn ([`crate::churn::churn`]) for `seconds`, from a runtime of
/// its own: the connections it opened.
fn churn_phase(a: &Announced, seconds: f64) -> Result<[u64; 3]> {
    let stop = Arc::new(AtomicBool::new(false));
    let opened: crate::churn::Opened = Arc::new(Default::default());
    let churner = {
        let (http, link, token) = (a.http.clone(), a.link.clone(), a.token.clone());
        let (stop, opened) = (stop.clone(), opened.clone());
        std::thread::spawn(move || -> Result<()> {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()?;
            rt.block_on(crate::churn::churn(http, link, token, stop, opened));
            Ok(())
        })
    };
    std::thread::sleep(Duration::from_secs_f64(seconds));
    stop.store(true, Ordering::Relaxed);
    churner.join().map_err(|_| crate::BenchError::Panicked {
        part: "churn".into(),
    })??;
    Ok([0, 1, 2].map(|i| opened[i].load(Ordering::Relaxed)))
}

/// p50, p99 and max of `v`.
pub(crate) fn spread(v: &[f64]) -> (f64, f64, f64) {
    let mut v = v.to_vec();
    (
        quantile(&mut v, 0.5),
        quantile(&mut v, 0.99),
        quantile(&mut v, 1.0),
    )
}

/// "met" or "NOT met".
pub(crate) fn met(ok: bool) -> &'static str {
    if ok {
        "met"
    } else {
        "NOT met"
    }
}

/// Prints the flood's table, each figure beside its goal, and the
/// verdict line.
fn report(m: &Measured, seconds: f64) {
    let [(before, s0), (during, s1), (churn, s2), (heavy_rtt, s3)] = &m.rtt;
    let (b50, b99, bmax) = spread(before);
    let (d50, d99, dmax) = spread(during);
    let (c50, c99, cmax) = spread(churn);
    let (h50, h99, hmax) = spread(heavy_rtt);
    let st: Vec<(f64, f64, f64)> = m.states.iter().map(|v| spread(v)).collect();
    let stale = s0 + s1 + s2 + s3;
    let p99_ok = |p: f64| p <= 3.0 * b99 || p <= 5.0;
    let state_ok = [1, 2, 3].iter().all(|&i| st[i].1 <= 100.0);
    say!("flood from loopback: {seconds} s quiet; {seconds} s of 1500 non-reading /ws upgrades (half without the token), 1000 idle link connections (back every 2.2 s), 200 slow-header HTTP clients; {seconds} s of churn ({:.0} connections a second, each closed after 0.3 s: of 27, 15 /ws upgrades half without the token, 10 idle link connections, 2 one-byte-a-second headers); {seconds} s of 2 clients looping 10 000-point previews", crate::churn::CHURN_PER_S);
    say!(
        "connections opened by the flood: {} WebSocket upgrades, {} link, {} slow HTTP; by the churn: {}, {}, {}; previews answered: {}",
        m.opened[0], m.opened[1], m.opened[2], m.churned[0], m.churned[1], m.churned[2], m.previews
    );
    say!("| figure | before | flood | churn | heavy previews | goal |");
    say!("|---|---|---|---|---|---|");
    say!("| driver's round trip p50 (ms) | {b50:.3} | {d50:.3} | {c50:.3} | {h50:.3} | |");
    say!(
        "| driver's round trip p99 (ms) | {b99:.3} | {d99:.3} | {c99:.3} | {h99:.3} | flood, churn, heavy ≤ 3 × before ({:.3}) or ≤ 5: {} |",
        3.0 * b99,
        met(p99_ok(d99) && p99_ok(c99) && p99_ok(h99))
    );
    say!("| driver's round trip max (ms) | {bmax:.3} | {dmax:.3} | {cmax:.3} | {hmax:.3} | |");
    say!(
        "| frames timed | {} | {} | {} | {} | |",
        before.len(),
        during.len(),
        churn.len(),
        heavy_rtt.len()
    );
    say!(
        "| replies saying stale | {s0} | {s1} | {s2} | {s3} | 0: {} |",
        met(stale == 0)
    );
    say!(
        "| GET /state p50 (ms) | {:.2} | {:.2} | {:.2} | {:.2} | |",
        st[0].0,
        st[1].0,
        st[2].0,
        st[3].0
    );
    say!(
        "| GET /state p99 (ms) | {:.2} | {:.2} | {:.2} | {:.2} | ≤ 100: {} |",
        st[0].1,
        st[1].1,
        st[2].1,
        st[3].1,
        met(state_ok)
    );
    say!(
        "| GET /state max (ms) | {:.2} | {:.2} | {:.2} | {:.2} | |",
        st[0].2,
        st[1].2,
        st[2].2,
        st[3].2
    );
    say!(
        "| serve's CPU (% of one core) | {:.0} | {:.0} | {:.0} | {:.0} | |",
        m.cpu[0],
        m.cpu[1],
        m.cpu[2],
        m.cpu[3]
    );
    say!(
        "| driver's p99 / p99 before | 1 | {:.2} | {:.2} | {:.2} | ≤ 3, or p99 ≤ 5 ms |",
        d99 / b99,
        c99 / b99,
        h99 / b99
    );
    let all = p99_ok(d99) && p99_ok(c99) && p99_ok(h99) && stale == 0 && state_ok;
    say!(
        "verdict: {} (driver p99 {b99:.2} ms before, {d99:.2} flood, {c99:.2} churn, {h99:.2} heavy, goal ≤ {:.2}; {stale} stale; /state p99 {:.1} flood, {:.1} churn, {:.1} heavy, goal ≤ 100 ms)",
        met(all),
        (3.0 * b99).max(5.0),
        st[1].1,
        st[2].1,
        st[3].1
    );
}
