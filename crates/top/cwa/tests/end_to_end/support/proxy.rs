//! A user-space impairment proxy for the link (this kernel has no netem):
//! between a client and `cwa serve` on loopback, it forwards bytes both
//! ways and can add delay with jitter, stall (hold everything for a
//! while, then deliver the backlog), throttle, and cut half-open (stop
//! forwarding without closing either side, as a lost cable or Wi-Fi
//! does), or stall for a while every so often (a Wi-Fi link's pauses:
//! [`Impairment::wifi`]).
#![allow(dead_code)]

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// What the proxy does to the bytes now (both directions).
#[derive(Debug, Clone, Copy, Default)]
pub struct Impairment {
    /// Added delay, ms.
    pub delay_ms: f64,
    /// The delay varies uniformly by ± this, ms (order is kept).
    pub jitter_ms: f64,
    /// Hold every byte until this is cleared.
    pub stalled: bool,
    /// Forward nothing more, ever, and keep both sockets open.
    pub cut: bool,
    /// At most this many bytes a second each way (0: no limit).
    pub bytes_per_s: f64,
    /// Every this many ms (0: never), from the proxy's start, hold every
    /// byte for [`Self::pause_ms`], both ways.
    pub pause_every_ms: f64,
    /// How long each periodic pause lasts, ms.
    pub pause_ms: f64,
}

impl Impairment {
    /// A Wi-Fi-like link: a delay of 20 ± 15 ms, and a 150 ms stall every
    /// 2 s.
    pub fn wifi() -> Self {
        Self {
            delay_ms: 20.0,
            jitter_ms: 15.0,
            pause_every_ms: 2000.0,
            pause_ms: 150.0,
            ..Self::default()
        }
    }

    /// How long a byte due at `at` waits for the periodic pause it falls
    /// in (none: zero), the pauses counted from `epoch`.
    fn paused_for(&self, epoch: Instant, at: Instant) -> Duration {
        if self.pause_every_ms <= 0.0 || self.pause_ms <= 0.0 {
            return Duration::ZERO;
        }
        let phase_ms = (at.duration_since(epoch).as_secs_f64() * 1e3) % self.pause_every_ms;
        Duration::from_secs_f64((self.pause_ms - phase_ms).max(0.0) / 1e3)
    }
}

/// Chunks on their way, each with the time it is due.
type Queue = Arc<(Mutex<VecDeque<(Instant, Vec<u8>)>>, Condvar)>;

struct Shared {
    /// When the proxy started: the periodic pauses' clock.
    epoch: Instant,
    now: Mutex<Impairment>,
    changed: Condvar,
    stop: AtomicBool,
}

/// A running proxy: clients connect to [`Proxy::addr`].
pub struct Proxy {
    /// Where clients connect.
    pub addr: String,
    shared: Arc<Shared>,
}

impl Proxy {
    /// A proxy to `upstream` on a free loopback port.
    pub fn start(upstream: &str) -> Self {
        Self::start_at("127.0.0.1:0", upstream)
    }

    /// A proxy to `upstream` listening on `listen` (`HOST:PORT`, port 0:
    /// any free one).
    pub fn start_at(listen: &str, upstream: &str) -> Self {
        let l = TcpListener::bind(listen).unwrap();
        let addr = l.local_addr().unwrap().to_string();
        let shared = Arc::new(Shared {
            epoch: Instant::now(),
            now: Mutex::new(Impairment::default()),
            changed: Condvar::new(),
            stop: AtomicBool::new(false),
        });
        let up = upstream.to_string();
        let sh = shared.clone();
        l.set_nonblocking(true).unwrap();
        std::thread::spawn(move || {
            while !sh.stop.load(Ordering::Relaxed) {
                match l.accept() {
                    Ok((client, _)) => {
                        client.set_nonblocking(false).unwrap();
                        let Ok(server) = TcpStream::connect(&up) else {
                            continue;
                        };
                        for s in [&client, &server] {
                            s.set_nodelay(true).unwrap();
                        }
                        let (c2, s2) = (client.try_clone().unwrap(), server.try_clone().unwrap());
                        pipe(client, server, sh.clone());
                        pipe(s2, c2, sh.clone());
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(5)),
                }
            }
        });
        Self { addr, shared }
    }

    /// Sets the impairment.
    pub fn set(&self, i: Impairment) {
        *self.shared.now.lock().unwrap() = i;
        self.shared.changed.notify_all();
    }

    /// Changes the impairment with `f`.
    pub fn update(&self, f: impl FnOnce(&mut Impairment)) {
        let mut g = self.shared.now.lock().unwrap();
        f(&mut g);
        drop(g);
        self.shared.changed.notify_all();
    }
}

impl Drop for Proxy {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        self.update(|i| i.stalled = false);
    }
}

/// A small deterministic generator for the jitter.
fn next(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state % 1_000_000) as f64 / 1_000_000.0
}

/// Forwards `from` → `to` through a queue of timed chunks: a reader
/// thread stamps each chunk with its due time, a writer thread delivers
/// it then (or later, while stalled; never, once cut).
fn pipe(mut from: TcpStream, mut to: TcpStream, sh: Arc<Shared>) {
    let queue: Queue = Arc::new((Mutex::new(VecDeque::new()), Condvar::new()));
    let q = queue.clone();
    let s = sh.clone();
    std::thread::spawn(move || {
        let mut buf = [0u8; 16 * 1024];
        let mut rng = 0x9e37_79b9_7f4a_7c15u64 ^ (Instant::now().elapsed().as_nanos() as u64 | 1);
        let mut last_due = Instant::now();
        loop {
            let n = match from.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => n,
            };
            let i = *s.now.lock().unwrap();
            if i.cut {
                // Swallowed: the peer never hears of it, nor of the end.
                continue;
            }
            let jitter = (next(&mut rng) * 2.0 - 1.0) * i.jitter_ms;
            let due = (Instant::now()
                + Duration::from_secs_f64((i.delay_ms + jitter).max(0.0) / 1e3))
            .max(last_due);
            last_due = due;
            let (m, cv) = &*q;
            m.lock().unwrap().push_back((due, buf[..n].to_vec()));
            cv.notify_all();
        }
        // The source closed: close the other side too, unless cut.
        let (m, cv) = &*q;
        m.lock().unwrap().push_back((Instant::now(), Vec::new()));
        cv.notify_all();
    });
    std::thread::spawn(move || loop {
        let (due, chunk) = {
            let (m, cv) = &*queue;
            let mut g = m.lock().unwrap();
            while g.is_empty() {
                g = cv.wait(g).unwrap();
            }
            g.pop_front().unwrap()
        };
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        // Held while stalled; dropped for good once cut.
        let mut g = sh.now.lock().unwrap();
        while g.stalled && !g.cut && !sh.stop.load(Ordering::Relaxed) {
            g = sh.changed.wait(g).unwrap();
        }
        let i = *g;
        drop(g);
        if i.cut {
            continue;
        }
        // Within a periodic pause: held to its end.
        let pause = i.paused_for(sh.epoch, Instant::now());
        if !pause.is_zero() {
            std::thread::sleep(pause);
        }
        if chunk.is_empty() {
            let _ = to.shutdown(Shutdown::Write);
            break;
        }
        if i.bytes_per_s > 0.0 {
            std::thread::sleep(Duration::from_secs_f64(chunk.len() as f64 / i.bytes_per_s));
        }
        if to.write_all(&chunk).is_err() {
            break;
        }
    });
}
