//! `cwa bench soak --minutes N`: a served session kept busy for `N`
//! minutes, as a day in a lab keeps it, and measured each minute for
//! what would grow if something leaked.
//!
//! `cwa serve` on the ward (its map, its path through the door) with a
//! driver on the link (a sealed frame every 20 ms, a slow push), a watcher
//! on `/ws` reading the state stream, and every 3 s a path saved
//! (`PUT /api/paths/…`, five names in turn) and, every 9 s, a plan on the
//! map (`POST /api/plan`). Each minute: the server's resident memory, its
//! open descriptors and threads (from `/proc`), the loop's period p99 (its
//! `/state`), the driver's round-trip p99 over the minute, and the
//! recording's size.
//!
//! The descriptors and threads of a minute are the least of ten looks over
//! five seconds (a request in flight holds one for a moment). The verdict (no
//! growth): no minute from the second on holds more descriptors or
//! threads than the second; and, for a run of 10 minutes or more,
//! the resident memory's slope after the first two minutes (a least-
//! squares line), beyond what the recording's index grows by
//! ([`index_mb_per_h`]: the MCAP writer keeps each chunk's index entry
//! for the summary it writes at the end), under [`RSS_SLOPE_MB_PER_H`].
//! A failed verdict is an error (exit 1).

use crate::flood::{drive_with, quantile, read_announcements, with_serve, Announced};
use crate::Result;
use std::io::{BufReader, Read, Write};
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The largest resident-memory slope of a run without a leak, MB/h, over
/// what the recording's own index takes ([`index_mb_per_h`]).
pub const RSS_SLOPE_MB_PER_H: f64 = 1.0;

/// What the recorder keeps in memory for each chunk, bytes: the MCAP
/// writer holds every chunk's index entry (seven offsets, a map of the
/// channels' message-index offsets, the compression's name) until it
/// writes the summary at the end, about 104 bytes in its list and a
/// map node of about 150 on the heap, rounded up for the list's spare
/// capacity.
pub const INDEX_BYTES_PER_CHUNK: f64 = 350.0;

/// The recording's index growth the verdict allows for, MB/h: a chunk
/// every [`cwa_sim::recording::FLUSH_EVERY`], [`INDEX_BYTES_PER_CHUNK`]
/// each (2.5 MB/h at 0.5 s; a day's session holds some 60 MB of it).
pub fn index_mb_per_h() -> f64 {
    INDEX_BYTES_PER_CHUNK * 3600.0 / cwa_sim::recording::FLUSH_EVERY.as_secs_f64() / 1e6
}

const WARD: &str = include_str!("../../../../examples/scenarios/10_ward_map.toml");
const WARD_PATH: &str = include_str!("../../../../examples/paths/ward-door.toml");
const WARD_YAML: &str = include_str!("../../../../examples/maps/ward.yaml");
const WARD_PGM: &[u8] = include_bytes!("../../../../examples/maps/ward.pgm");

/// One minute's figures.
#[derive(Debug, Clone, Copy)]
struct Minute {
    rss_mb: f64,
    fds: usize,
    threads: usize,
    loop_p99_us: f64,
    link_p99_ms: f64,
    recording_mb: f64,
}

/// The ward's scenario, path and map written into `dir` as the examples
/// lay them out: the scenario's file.
fn ward_in(dir: &std::path::Path) -> std::io::Result<std::path::PathBuf> {
    for (sub, name, bytes) in [
        ("scenarios", "10_ward_map.toml", WARD.as_bytes()),
        ("paths", "ward-door.toml", WARD_PATH.as_bytes()),
        ("maps", "ward.yaml", WARD_YAML.as_bytes()),
        ("maps", "ward.pgm", WARD_PGM),
    ] {
        std::fs::create_dir_all(dir.join("ward").join(sub))?;
        std::fs::write(dir.join("ward").join(sub).join(name), bytes)?;
    }
    Ok(dir.join("ward/scenarios/10_ward_map.toml"))
}

/// A field of `/proc/PID/status` (`VmRSS`, `Threads`), its first number.
fn status_field(pid: u32, field: &str) -> Option<f64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = text.lines().find(|l| l.starts_with(field))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// One HTTP request with the token on a fresh connection: the status.
fn request(a: &Announced, method: &str, path: &str, body: &str) -> u16 {
    let go = || -> std::io::Result<u16> {
        let mut s = TcpStream::connect(&a.http)?;
        s.set_read_timeout(Some(Duration::from_secs(30)))?;
        write!(
            s,
            "{method} {path} HTTP/1.1\r\nHost: {h}\r\nOrigin: http://{h}\r\nAuthorization: Bearer {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            a.token,
            body.len(),
            h = a.http
        )?;
        let mut reply = Vec::new();
        s.read_to_end(&mut reply)?;
        let head = String::from_utf8_lossy(&reply[..reply.len().min(12)]).into_owned();
        Ok(head.get(9..12).and_then(|c| c.parse().ok()).unwrap_or(0))
    };
    go().unwrap_or(0)
}

/// The `/ws` state stream read until `over`, as the page reads it (its
/// pings answered): the bytes read.
fn watch(a: &Announced, over: &AtomicBool) -> u64 {
    use tungstenite::client::IntoClientRequest;
    let go = || -> std::result::Result<u64, Box<dyn std::error::Error>> {
        let mut req = format!("ws://{}/ws", a.http).into_client_request()?;
        let h = req.headers_mut();
        h.insert("Authorization", format!("Bearer {}", a.token).parse()?);
        h.insert("Origin", format!("http://{}", a.http).parse()?);
        let stream = TcpStream::connect(&a.http)?;
        stream.set_read_timeout(Some(Duration::from_millis(500)))?;
        let (mut ws, _) = tungstenite::client::client(req, stream)?;
        let mut n = 0u64;
        while !over.load(Ordering::Relaxed) {
            match ws.read() {
                Ok(m) => n += m.len() as u64,
                Err(tungstenite::Error::Io(e))
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(e) => return Err(e.into()),
            }
        }
        Ok(n)
    };
    go().unwrap_or(0)
}

/// A path saved every 3 s under five names in turn, and a plan on the map
/// every 9 s, until `over`: the requests answered 200, and those sent.
fn change_paths(a: &Announced, over: &AtomicBool) -> (u64, u64) {
    let (mut ok, mut sent) = (0, 0);
    let plan = r#"{"to": {"x_m": 9.5, "y_m": 4.4, "heading_deg": 0}}"#;
    for k in 0u64.. {
        for _ in 0..30 {
            if over.load(Ordering::Relaxed) {
                return (ok, sent);
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let path = format!(
            "{{\"control_points\": [[0.0, 0.0], [2.0, {}], [4.0, 0.0], [6.0, 0.0]]}}",
            (k % 5) as f64 * 0.1
        );
        let name = format!("/api/paths/soak-{}", k % 5);
        ok += u64::from(request(a, "PUT", &name, &path) == 200);
        sent += 1;
        if k % 3 == 2 {
            ok += u64::from(request(a, "POST", "/api/plan", plan) == 200);
            sent += 1;
        }
    }
    (ok, sent)
}

/// The slope of `ys` (MB) against minutes, MB an hour (least squares).
fn slope_mb_per_h(ys: &[f64]) -> f64 {
    let n = ys.len() as f64;
    let mx = (n - 1.0) / 2.0;
    let my = ys.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, y) in ys.iter().enumerate() {
        sxy += (i as f64 - mx) * (y - my);
        sxx += (i as f64 - mx).powi(2);
    }
    if sxx == 0.0 {
        0.0
    } else {
        60.0 * sxy / sxx
    }
}

/// Runs `cwa bench soak` for `minutes` (see the module docs).
pub fn bench_soak(minutes: f64) -> Result<()> {
    if !(minutes.is_finite() && (1.0..=1440.0).contains(&minutes)) {
        flag!("--minutes", "must be in [1, 1440], got {minutes}");
    }
    let seconds = minutes * 15.0 + 30.0;
    with_serve(
        "soak",
        seconds,
        |dir| {
            ward_in(dir)
                .map(|f| vec![f.display().to_string()])
                .unwrap_or_default()
        },
        |out, pid| soak(out, pid, minutes),
    )
}

/// The soak itself on the served `pid` (see [`bench_soak`]).
fn soak(out: std::process::ChildStdout, pid: u32, minutes: f64) -> Result<()> {
    let mut out = BufReader::new(out);
    let a = Arc::new(read_announcements(&mut out)?);
    std::thread::spawn(move || {
        let mut sink = String::new();
        let _ = out.read_to_string(&mut sink);
    });
    let over = Arc::new(AtomicBool::new(false));
    let rtts = Arc::new(Mutex::new(Vec::<f64>::new()));
    let driver = {
        let (a, over, rtts) = (a.clone(), over.clone(), rtts.clone());
        std::thread::spawn(move || {
            drive_with(&a, &|| over.load(Ordering::Relaxed), &mut |ms, _| {
                if let Ok(mut v) = rtts.lock() {
                    v.push(ms);
                }
            })
        })
    };
    let watcher = {
        let (a, over) = (a.clone(), over.clone());
        std::thread::spawn(move || watch(&a, &over))
    };
    let changer = {
        let (a, over) = (a.clone(), over.clone());
        std::thread::spawn(move || change_paths(&a, &over))
    };
    say!("soak: cwa serve (pid {pid}) on the ward, a driver, a /ws watcher, a path saved every 3 s and a plan every 9 s, for {minutes} min");
    say!("| minute | RSS (MB) | descriptors | threads | loop p99 (µs) | link p99 (ms) | recording (MB) |");
    say!("|---|---|---|---|---|---|---|");
    let started = Instant::now();
    let mut rows: Vec<Minute> = Vec::new();
    for m in 1..=(minutes.ceil() as u32) {
        let due = started + Duration::from_secs(60 * u64::from(m));
        while Instant::now() < due {
            std::thread::sleep(Duration::from_millis(200));
        }
        let mut minute_rtts =
            std::mem::take(&mut *rtts.lock().map_err(|_| crate::BenchError::Panicked {
                part: "soak driver".into(),
            })?);
        let row = measure(&a, pid, &mut minute_rtts);
        say!(
            "| {m} | {:.1} | {} | {} | {:.0} | {:.2} | {:.1} |",
            row.rss_mb,
            row.fds,
            row.threads,
            row.loop_p99_us,
            row.link_p99_ms,
            row.recording_mb
        );
        rows.push(row);
    }
    over.store(true, Ordering::Relaxed);
    let driven = driver.join().map_err(|_| crate::BenchError::Panicked {
        part: "soak driver".into(),
    })?;
    let watched = watcher.join().unwrap_or(0);
    let (ok, sent) = changer.join().unwrap_or((0, 0));
    driven?;
    say!(
        "the watcher read {:.1} MB of state; {ok} of {sent} path saves and plans answered 200",
        watched as f64 / 1e6
    );
    verdict(&rows)
}

/// One minute's figures (see [`Minute`]).
fn measure(a: &Announced, pid: u32, rtts: &mut [f64]) -> Minute {
    let state = {
        let mut s = String::new();
        if let Ok(mut c) = TcpStream::connect(&a.http) {
            let _ = c.set_read_timeout(Some(Duration::from_secs(5)));
            let _ = write!(c, "GET /state HTTP/1.1\r\nHost: {}\r\nAuthorization: Bearer {}\r\nConnection: close\r\n\r\n", a.http, a.token);
            let _ = c.read_to_string(&mut s);
        }
        s
    };
    let loop_p99_us = state
        .split("\"period_p99_us\":")
        .nth(1)
        .and_then(|t| t.split([',', '}']).next())
        .and_then(|t| t.parse().ok())
        .unwrap_or(f64::NAN);
    // A request in flight holds a descriptor (and a planning job a
    // thread) for a moment: the least of ten looks over five seconds is
    // what the server keeps; a leak stays in it.
    let (mut fds, mut threads) = (usize::MAX, usize::MAX);
    for _ in 0..10 {
        fds = fds.min(std::fs::read_dir(format!("/proc/{pid}/fd")).map_or(0, Iterator::count));
        threads = threads.min(status_field(pid, "Threads:").unwrap_or(0.0) as usize);
        std::thread::sleep(Duration::from_millis(500));
    }
    Minute {
        rss_mb: status_field(pid, "VmRSS:").unwrap_or(f64::NAN) / 1024.0,
        fds,
        threads,
        loop_p99_us,
        link_p99_ms: if rtts.is_empty() {
            f64::NAN
        } else {
            quantile(rtts, 0.99)
        },
        recording_mb: recording_bytes(pid) as f64 / 1e6,
    }
}

/// The size of the server's open `session.mcap` (through its descriptor).
fn recording_bytes(pid: u32) -> u64 {
    std::fs::read_dir(format!("/proc/{pid}/fd"))
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| std::fs::read_link(e.path()).is_ok_and(|t| t.ends_with("session.mcap")))
        .filter_map(|e| std::fs::metadata(e.path()).ok())
        .map(|m| m.len())
        .max()
        .unwrap_or(0)
}

/// The verdict on the minutes (see the module docs).
fn verdict(rows: &[Minute]) -> Result<()> {
    let settled = rows.get(1..).unwrap_or_default();
    let kept =
        |f: fn(&Minute) -> usize| settled.iter().all(|m| f(m) <= settled.first().map_or(0, f));
    let fds_ok = kept(|m| m.fds);
    let threads_ok = kept(|m| m.threads);
    say!(
        "descriptors no more than at minute 2 ever after: {}; threads no more than at minute 2: {}",
        crate::flood::met(fds_ok),
        crate::flood::met(threads_ok)
    );
    let mut ok = fds_ok && threads_ok;
    if rows.len() >= 10 {
        let rss: Vec<f64> = rows[2..].iter().map(|m| m.rss_mb).collect();
        let slope = slope_mb_per_h(&rss);
        let index = index_mb_per_h();
        let rss_ok = slope - index < RSS_SLOPE_MB_PER_H;
        say!(
            "RSS slope after minute 2: {slope:+.2} MB/h, {:+.2} MB/h beyond the recording's index ({index:.2} MB/h; goal < {RSS_SLOPE_MB_PER_H} MB/h): {}",
            slope - index,
            crate::flood::met(rss_ok)
        );
        ok &= rss_ok;
    } else {
        say!("RSS slope: not judged (a run of 10 minutes or more is)");
    }
    if ok {
        say!("verdict: met");
        Ok(())
    } else {
        Err(crate::BenchError::Verdict {
            what: "the soak: descriptors, threads or memory grew".into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn minute(rss_mb: f64, fds: usize, threads: usize) -> Minute {
        Minute {
            rss_mb,
            fds,
            threads,
            loop_p99_us: 10_000.0,
            link_p99_ms: 1.0,
            recording_mb: 0.0,
        }
    }

    #[test]
    fn the_slope_is_the_least_squares_line_in_mb_an_hour() {
        // 0.5 MB a minute is 30 MB an hour, whatever the offset.
        let ys: Vec<f64> = (0..12).map(|m| 90.0 + 0.5 * f64::from(m)).collect();
        assert!((slope_mb_per_h(&ys) - 30.0).abs() < 1e-9);
        assert_eq!(slope_mb_per_h(&[5.0; 8]), 0.0);
        // Noise about a flat line: no slope worth the name.
        let noisy = [90.0, 90.4, 89.8, 90.1, 90.3, 89.9, 90.0, 90.2];
        assert!(slope_mb_per_h(&noisy).abs() < 2.5);
    }

    #[test]
    fn a_descriptor_or_thread_gained_after_the_second_minute_fails_the_verdict() {
        let flat: Vec<Minute> = (0..4).map(|_| minute(90.0, 30, 6)).collect();
        assert!(verdict(&flat).is_ok());
        // The first minute may differ (the server settling in).
        let mut settling = flat.clone();
        settling[0].fds = 28;
        assert!(verdict(&settling).is_ok());
        let mut leak = flat.clone();
        leak[3].fds = 31;
        assert!(verdict(&leak).is_err());
        let mut threads = flat.clone();
        threads[2].threads = 7;
        assert!(verdict(&threads).is_err());
        // One fewer later (a connection closed) is no growth.
        let mut fewer = flat;
        fewer[3].fds = 29;
        assert!(verdict(&fewer).is_ok());
        // Ten minutes or more: the memory's slope is judged too.
        let growing: Vec<Minute> = (0..12)
            .map(|m| minute(90.0 + 0.1 * f64::from(m), 30, 6))
            .collect();
        assert!(verdict(&growing).is_err(), "6 MB an hour is a leak");
    }
}
