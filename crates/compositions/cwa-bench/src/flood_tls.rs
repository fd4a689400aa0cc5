//! `cwa bench flood --tls`: the TLS driver's round trip while strangers
//! handshake TLS continuously, beside the same figure before, in one run.
//!
//! A real `cwa serve --remote` (TLS on both servers; bound to loopback)
//! runs as a child process. The driver holds the link at 50 Hz over TLS,
//! trusting the printed fingerprint. First, 20 handshakes one after
//! another (0.15 s apart, within the server's rate for one address) are
//! timed (the handshake's cost on this machine); after the
//! quiet phase, 64 strangers without the token handshake over and over
//! from another thread's runtime for as long (at niceness 10: they stand
//! for a host of their own). Goal: driver p99 during ≤
//! max(3 × before, 5 ms), no stale reply, a handshake ≤ 5 ms (p50).

use crate::flood::{drive, met, read_announcements, spread, with_serve, BEFORE, DURING, OVER};
use crate::{Context, Result};
use std::io::{BufReader, Read};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Strangers handshaking at once.
const STRANGERS: usize = 64;

/// Handshakes timed one after another before the flood.
const TIMED_HANDSHAKES: usize = 20;

/// Runs `cwa bench flood --tls` (see the module docs) and prints its
/// table and verdict.
pub fn bench_flood_tls(seconds: f64) -> Result<()> {
    if !(seconds.is_finite() && (2.0..=600.0).contains(&seconds)) {
        flag!(
            "--seconds",
            "must be in [2, 600] for the flood, got {seconds}"
        );
    }
    let _ = cwa_net::raise_nofile_limit();
    let tls = |dir: &std::path::Path| {
        let tls_dir = dir.join("tls").to_string_lossy().into_owned();
        vec!["--remote".to_string(), "--tls-dir".to_string(), tls_dir]
    };
    with_serve("flood-tls", seconds, tls, |out, _| run(out, seconds))
}

fn run(out: std::process::ChildStdout, seconds: f64) -> Result<()> {
    let mut out = BufReader::new(out);
    let a = Arc::new(read_announcements(&mut out)?);
    std::thread::spawn(move || {
        let mut sink = String::new();
        let _ = out.read_to_string(&mut sink);
    });
    let tls = a
        .tls
        .clone()
        .context("cwa serve --remote printed no TLS fingerprint")?;
    // One every 0.15 s: within the server's rate for one address (8 a
    // second), which the bench's loopback shares with the strangers.
    let quiet_ms = (0..TIMED_HANDSHAKES)
        .map(|_| {
            std::thread::sleep(Duration::from_millis(150));
            crate::tls_link::handshake_ms(&a.link, &tls)
        })
        .collect::<Result<Vec<f64>>>()?;
    let phase = Arc::new(AtomicU8::new(BEFORE));
    let driver = {
        let (a, phase) = (a.clone(), phase.clone());
        std::thread::spawn(move || drive(&a, &phase))
    };
    std::thread::sleep(Duration::from_secs_f64(seconds));
    phase.store(DURING, Ordering::Relaxed);
    let stop = Arc::new(AtomicBool::new(false));
    let did = Arc::new(Mutex::new(crate::churn::StrangersDid::default()));
    let strangers = {
        let (link, stop, did) = (a.link.clone(), stop.clone(), did.clone());
        std::thread::spawn(move || -> Result<()> {
            // The strangers stand for a host of their own: their TLS
            // client's work gets a smaller share of the cores than the
            // server's and the driver's.
            let _ = cwa_net::limits::set_thread_nice(10);
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()?;
            rt.block_on(crate::churn::tls_strangers(link, tls, STRANGERS, stop, did));
            Ok(())
        })
    };
    std::thread::sleep(Duration::from_secs_f64(seconds));
    phase.store(OVER, Ordering::Relaxed);
    stop.store(true, Ordering::Relaxed);
    let panicked = |what: &str| crate::BenchError::Panicked {
        part: what.to_string(),
    };
    strangers.join().map_err(|_| panicked("strangers"))??;
    let rtt = driver.join().map_err(|_| panicked("driver"))??;
    let did = did.lock().map_err(|_| panicked("strangers' counter"))?;
    let [(before, s0), (during, s1), ..] = &rtt;
    let (b50, b99, bmax) = spread(before);
    let (d50, d99, dmax) = spread(during);
    let (q50, _, qmax) = spread(&quiet_ms);
    let (f50, f99, _) = spread(&did.handshake_ms);
    let stale = s0 + s1;
    let goal_ms = (3.0 * b99).max(5.0);
    say!("TLS flood from loopback: {seconds} s quiet; {seconds} s of {STRANGERS} strangers without the token handshaking TLS with the link over and over");
    say!(
        "strangers' handshakes: {} completed, {} closed or refused by the server ({:.0} a second completed)",
        did.completed,
        did.refused,
        did.completed as f64 / seconds
    );
    say!("| figure | before | TLS flood | goal |");
    say!("|---|---|---|---|");
    say!("| driver's round trip p50 (ms) | {b50:.3} | {d50:.3} | |");
    say!(
        "| driver's round trip p99 (ms) | {b99:.3} | {d99:.3} | ≤ max(3 × before, 5) = {goal_ms:.3}: {} |",
        met(d99 <= goal_ms)
    );
    say!("| driver's round trip max (ms) | {bmax:.3} | {dmax:.3} | |");
    say!("| frames timed | {} | {} | |", before.len(), during.len());
    say!(
        "| replies saying stale | {s0} | {s1} | 0: {} |",
        met(stale == 0)
    );
    say!(
        "| a TLS handshake p50 (ms) | {q50:.2} (max {qmax:.2}, {TIMED_HANDSHAKES} alone) | {f50:.2} (p99 {f99:.2}, the strangers') | alone ≤ 5: {} |",
        met(q50 <= 5.0)
    );
    say!(
        "verdict: {} (driver p99 {b99:.2} → {d99:.2} ms, goal ≤ {goal_ms:.2}; {stale} stale; a handshake {q50:.2} ms, goal ≤ 5)",
        met(d99 <= goal_ms && stale == 0 && q50 <= 5.0)
    );
    Ok(())
}
