//! The live system's safety rules, end to end: a real link server
//! on a random loopback port round the real-time loop and the simulated
//! chair, and a client speaking the protocol over TCP.

use crate::support::link::Link;
use cwa_link::server::{serve, Admission, ServerConfig};
use cwa_runtime::live::Driver;
use cwa_runtime::live::{LiveConfig, LiveState, Shared};
use cwa_scenario::Scenario;
use cwa_sim::live::sim_loop;
use std::io::BufRead;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A straight 40 m corridor, the chair on it, no world.
const CORRIDOR: &str = "name = \"corridor\"\n[path]\ncontrol_points = [[0.0, 0.0], [20.0, 0.0], [40.0, 0.0]]\n[start]\nx_m = 1.0\ny_m = 0.0\n";

const RATE_HZ: f64 = 100.0;
const STALE_MS: f64 = 100.0;

/// The run's token of every test server here.
const TOKEN: &str = "test-token-0123456789abcdef0123456789";

struct Server {
    addr: String,
    shared: Arc<Shared>,
    stopper: Option<std::thread::JoinHandle<()>>,
}

impl Server {
    fn start(scenario: &str) -> Self {
        let sc = Scenario::parse(scenario, "test", None).unwrap();
        let shared = Arc::new(Shared::default());
        let (_tx, rx) = std::sync::mpsc::channel();
        let lp = sim_loop(
            &sc,
            LiveConfig {
                rate_hz: RATE_HZ,
                stale_ms: STALE_MS,
                resume_window_s: 0.5,
                max_cycles: None,
            },
            shared.clone(),
            rx,
            None,
        )
        .unwrap();
        let p = sc.params();
        let config = ServerConfig {
            rate_hz: RATE_HZ,
            stale_ms: STALE_MS,
            fx_max: p.stick.fx_max,
            fy_max: p.stick.fy_max,
            seat_release_s: 3.0,
        };
        let admission = Admission::new(
            Arc::new(cwa_net::Token::parse(TOKEN, "test").unwrap()),
            cwa_net::Gate::new(8, 8),
        );
        let (addr_tx, addr_rx) = std::sync::mpsc::channel();
        let sh = shared.clone();
        let stopper = std::thread::spawn(move || {
            let worker = std::thread::spawn(move || lp.run());
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(async move {
                let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
                addr_tx
                    .send(listener.local_addr().unwrap().to_string())
                    .unwrap();
                serve(listener, sh, Arc::new(Driver::default()), config, admission).await;
            });
            worker.join().unwrap();
        });
        let addr = addr_rx.recv().unwrap();
        Self {
            addr,
            shared,
            stopper: Some(stopper),
        }
    }

    fn state(&self) -> LiveState {
        self.shared.latest().unwrap()
    }

    /// Waits until `pred` holds of the state (at most `secs`).
    fn wait(&self, secs: f64, pred: impl Fn(&LiveState) -> bool) -> LiveState {
        let t0 = Instant::now();
        loop {
            let s = self.state();
            if pred(&s) {
                return s;
            }
            assert!(
                t0.elapsed().as_secs_f64() < secs,
                "timed out in state {s:?}"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.stopper.take() {
            let _ = h.join();
        }
    }
}

/// A driver, watcher or page speaking the protocol with the test token.
fn connect(addr: &str, role: &str) -> (Link, String) {
    Link::shake(addr, TOKEN, role)
}

fn dist(a: &LiveState, b: &LiveState) -> f64 {
    ((a.pose.x_m - b.pose.x_m).powi(2) + (a.pose.y_m - b.pose.y_m).powi(2)).sqrt()
}

#[test]
fn stale_input_stops_the_chair_within_the_bound() {
    let pauses = crate::support::pauses::Pauses::watch();
    let srv = Server::start(CORRIDOR);
    let (mut c, welcome) = connect(&srv.addr, "drive");
    assert!(welcome.contains("\"type\":\"welcome\""), "{welcome}");
    c.hold(0.0, 0.0, 0.1);
    c.hold(10.0, 0.0, 2.5);
    // Silence, the connection left open: the input goes stale.
    let at_last = srv.state();
    let v = at_last.command.v_mps;
    assert!(v > 0.9, "{v}");
    let rest = srv.wait(5.0, |s| {
        s.command.v_mps == 0.0 && s.cycle > at_last.cycle + 10
    });
    assert_eq!(rest.safety.as_str(), "stale");
    let a = 0.5; // the chair preset's deceleration
    let bound = v * STALE_MS / 1e3 + v * v / (2.0 * a) + v / RATE_HZ;
    let d = dist(&at_last, &rest);
    // The frame in flight and the state read add at most one more cycle;
    // a pause of the machine (docs/CI.md) between the last frame and the
    // stop adds what the chair drove while the test could not look.
    let paused_s: f64 = pauses
        .seen()
        .iter()
        .map(|(from, to)| to.duration_since(*from).as_secs_f64())
        .sum();
    assert!(
        d <= bound + v / RATE_HZ + 0.01 + v * paused_s,
        "stopped in {d} m, bound {bound} m ({})",
        pauses.summary()
    );
    assert!(d >= v * v / (2.0 * a) * 0.8, "it slowed, not braked: {d} m");
    // Held at rest.
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(srv.state().command.v_mps, 0.0);
    drop(c);
}

#[test]
fn neutral_stops_on_the_same_cycle_and_the_link_lost_stops_too() {
    let srv = Server::start(CORRIDOR);
    let (mut c, _) = connect(&srv.addr, "drive");
    c.hold(0.0, 0.0, 0.1);
    c.hold(6.0, 0.0, 1.5);
    let before = srv.state();
    assert!(before.command.v_mps > 0.5);
    let _ = c.stick(0.0, 0.0);
    let neutral = c.seq;
    // The first cycle computed from the neutral frame (the state names the
    // frame it read) already slows down (target 0, one a·dt a cycle); the
    // next cycles go on slowing.
    let s = srv.wait(1.0, |s| s.frame_seq.is_some_and(|q| q >= neutral));
    assert!(
        s.command.v_mps < before.command.v_mps,
        "{} vs {}",
        s.command.v_mps,
        before.command.v_mps
    );
    let later = srv.wait(1.0, |t| t.cycle >= s.cycle + 3);
    assert!(
        later.command.v_mps < s.command.v_mps - 0.01,
        "{} vs {}",
        later.command.v_mps,
        s.command.v_mps
    );
    c.hold(6.0, 0.0, 1.0);
    assert!(srv.state().command.v_mps > 0.3);
    // The link lost: the chair stops and nobody drives.
    drop(c);
    let rest = srv.wait(5.0, |s| s.command.v_mps == 0.0);
    assert_eq!(rest.safety.as_str(), "no-client");
}

#[test]
fn switch_on_is_inhibited_until_neutral() {
    let srv = Server::start(CORRIDOR);
    let (mut c, _) = connect(&srv.addr, "drive");
    c.hold(8.0, 0.0, 0.6);
    let s = srv.state();
    assert_eq!(s.safety.as_str(), "inhibited");
    assert_eq!(s.command.v_mps, 0.0, "no motion before neutral");
    c.hold(0.0, 0.0, 0.1);
    c.hold(8.0, 0.0, 0.6);
    let s = srv.state();
    assert_eq!(s.safety.as_str(), "ok");
    assert!(s.command.v_mps > 0.1);
}

#[test]
fn one_driver_at_a_time_and_watchers_welcome() {
    let srv = Server::start(CORRIDOR);
    let (mut a, w) = connect(&srv.addr, "drive");
    assert!(w.contains("welcome"));
    let (_b, refused) = connect(&srv.addr, "drive");
    assert!(
        refused.contains("\"type\":\"refused\"") && refused.contains("another client drives"),
        "{refused}"
    );
    let (mut watcher, w) = connect(&srv.addr, "watch");
    assert!(w.contains("\"role\":\"watch\""), "{w}");
    watcher.send("{\"type\":\"ping\",\"seq\":1}");
    assert!(watcher.line().contains("\"type\":\"feedback\""));
    // A watcher cannot drive.
    watcher.send("{\"type\":\"stick\",\"seq\":2,\"fx\":5,\"fy\":0}");
    assert!(watcher.line().contains("\"type\":\"error\""));
    a.hold(0.0, 0.0, 0.1);
}

#[test]
fn bad_frames_get_an_error_and_a_disconnect_and_the_server_stays_up() {
    let srv = Server::start(CORRIDOR);
    let bad: Vec<Vec<u8>> = vec![
        b"this is not json".to_vec(),
        b"{\"type\":\"stick\",\"seq\":1,\"fx\":NaN,\"fy\":0}".to_vec(),
        b"{\"type\":\"stick\",\"seq\":1,\"fx\":1e999,\"fy\":0}".to_vec(),
        b"{\"type\":\"stick\",\"seq\":1,\"fx\":99,\"fy\":0}".to_vec(),
        vec![b'x'; 10 * 1024 * 1024],
    ];
    for frame in bad {
        let (mut c, _) = connect(&srv.addr, "drive");
        c.hold(0.0, 0.0, 0.1);
        c.hold(6.0, 0.0, 0.5);
        // Sealed as the session wants, so that the frame's own fault is
        // what the server finds (the 10 MB one is refused at the bound).
        let sealed = c
            .channel
            .as_mut()
            .unwrap()
            .sealer
            .seal(&String::from_utf8_lossy(&frame));
        c.send_raw(sealed.as_bytes());
        let reply = c.line();
        assert!(reply.contains("\"type\":\"error\""), "{reply}");
        // Disconnected: the next read sees the end.
        let mut rest = String::new();
        let n = c.r.read_line(&mut rest).unwrap_or(0);
        assert_eq!(n, 0, "still connected after {reply}");
        // The chair stops, and the server takes a new driver.
        let s = srv.wait(5.0, |s| s.command.v_mps == 0.0);
        assert_eq!(s.safety.as_str(), "no-client");
    }
    let (_c, w) = connect(&srv.addr, "drive");
    assert!(w.contains("welcome"), "the server is still up: {w}");
}

#[test]
fn the_danger_state_shows_in_the_state() {
    let lab = include_str!("../../../../../examples/scenarios/08_obstacle_before_doorway.toml");
    let srv = Server::start(lab);
    let (mut c, _) = connect(&srv.addr, "drive");
    c.hold(0.0, 0.0, 0.1);
    let t0 = Instant::now();
    let mut seen = false;
    while t0.elapsed().as_secs_f64() < 15.0 && !seen {
        let r = c.stick(10.0, 0.0);
        seen = r.contains("\"danger\":true");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(seen, "no danger reported near the bin");
    assert!(srv.state().danger);
}

#[test]
fn the_served_chair_stops_at_a_wall_it_is_driven_into() {
    // The corridor with a wall across it at x = 4 m (its face at 3.9 m).
    let walled = format!(
        "{CORRIDOR}[world]\nobstacles = [{{ name = \"wall\", shape = \"rectangle\", x_m = 4.0, y_m = 0.0, length_m = 0.2, width_m = 4.0 }}]\n"
    );
    let f = Scenario::parse(&walled, "t", None).unwrap().footprint();
    let srv = Server::start(&walled);
    let (mut c, _) = connect(&srv.addr, "drive");
    c.hold(0.0, 0.0, 0.1);
    c.hold(10.0, 0.0, 6.0);
    let s = srv.state();
    let front = s.pose.x_m + f.offset_m + 0.5 * f.length_m;
    assert!(
        front <= 3.9 + 1e-6 && front > 3.8,
        "the chair's front at {front} m, the wall's face at 3.9 m"
    );
    // Still pushed: it stays against the wall.
    c.hold(10.0, 0.0, 1.0);
    let later = srv.state();
    assert!((later.pose.x_m - s.pose.x_m).abs() < 1e-6);
}
