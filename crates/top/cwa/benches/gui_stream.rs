//! The benchmark of the GUI's state-stream rate and display lag,
//! measured in headless Chromium, beside a plain WebSocket client in Rust
//! reading the same stream at the same time (the floor).
//!
//! - rate: states received a second over the window;
//! - display lag: from the server's timestamp of a state (`server_ms`, read
//!   from the loop's slot as the message is built) to the end of the first
//!   animation frame that draws it; for the floor, to its arrival.
//!
//! `cargo bench -p cwa --bench gui_stream [-- SECONDS]` (default 20).
//! Needs Debian's `chromium` and `chromium-driver`.

#[path = "../tests/end_to_end/support/mod.rs"]
mod support;

use std::time::{Duration, Instant};

fn quantiles(mut v: Vec<f64>) -> (f64, f64, f64, usize) {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN, 0);
    }
    let q = |p: f64| v[((v.len() as f64 * p).ceil() as usize).clamp(1, v.len()) - 1];
    (q(0.5), q(0.95), v[v.len() - 1], v.len())
}

fn wall_ms() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1e3)
}

#[tokio::main(flavor = "current_thread")]
async fn main() {
    let seconds: f64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(20.0);
    let dir_guard = tempfile::Builder::new()
        .prefix("cwa-gui-bench-")
        .tempdir()
        .unwrap();
    let dir = dir_guard.path().to_path_buf();
    let Some((_driver, port)) = support::chromedriver(&dir) else {
        eprintln!("gui_stream: chromium and chromedriver are needed (apt-get install chromium chromium-driver)");
        std::process::exit(2);
    };
    let served = support::serve(&dir);
    let (addr, token) = (served.http.clone(), served.token.clone());
    let _browser_processes = support::ProfileGuard(dir.join("profile"));
    let c = support::browser(port, &dir.join("profile")).await;
    c.goto(&format!("http://{addr}/?token={token}"))
        .await
        .unwrap();
    let t = Instant::now();
    while c
        .execute("return window.cwaReady === true && !!window.cwa.st", vec![])
        .await
        .unwrap()
        .as_bool()
        != Some(true)
    {
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "the page did not start"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    // The floor: a Rust client on the same stream, on its own thread.
    let floor_addr = addr.clone();
    let floor = std::thread::spawn(move || {
        let mut ws = support::websocket(&floor_addr, &token, "/ws");
        let (mut n, mut lags) = (0usize, Vec::new());
        let t = Instant::now();
        while t.elapsed().as_secs_f64() < seconds {
            if let Ok(tungstenite::Message::Text(m)) = ws.read() {
                let v: serde_json::Value = serde_json::from_str(&m).unwrap();
                if let Some(s) = v["server_ms"].as_f64() {
                    lags.push(wall_ms() - s);
                }
                n += 1;
            }
        }
        (n as f64 / t.elapsed().as_secs_f64(), lags)
    });
    let base = c
        .execute("const s = window.cwa.stats; s.lagAll = []; s.drawMsAll = []; return [s.received, Date.now()]", vec![])
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_secs_f64(seconds)).await;
    let end = c
        .execute(
            "const s = window.cwa.stats; return [s.received, Date.now(), s.lagAll, s.drawMsAll]",
            vec![],
        )
        .await
        .unwrap();
    let (floor_rate, floor_lags) = floor.join().unwrap();
    let n = end[0].as_f64().unwrap() - base[0].as_f64().unwrap();
    let dt_s = (end[1].as_f64().unwrap() - base[1].as_f64().unwrap()) / 1e3;
    let page_lags: Vec<f64> = end[2]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_f64())
        .collect();
    let (p50, p95, max, drawn) = quantiles(page_lags);
    let draw_ms: Vec<f64> = end[3]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_f64())
        .collect();
    let (d50, d95, dmax, _) = quantiles(draw_ms);
    let (f50, f95, fmax, _) = quantiles(floor_lags);
    println!("GUI state stream over {seconds} s, headless Chromium beside a Rust WebSocket client");
    println!("| client | states/s | lag p50 (ms) | lag p95 (ms) | lag max (ms) |");
    println!("|---|---|---|---|---|");
    println!(
        "| page (server stamp → frame drawn, {drawn} states drawn) | {:.1} | {p50:.1} | {p95:.1} | {max:.1} |",
        n / dt_s
    );
    println!("| Rust client (server stamp → received) | {floor_rate:.1} | {f50:.1} | {f95:.1} | {fmax:.1} |");
    println!("the page's drawing per frame: p50 {d50:.1} ms, p95 {d95:.1} ms, max {dmax:.1} ms");
    println!("targets: ≥ 30 states/s and ≤ 50 ms lag");
    let _ = c.close().await;
}
