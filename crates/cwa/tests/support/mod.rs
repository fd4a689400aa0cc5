//! What the browser test, the GUI benchmark and the CLI and ROS 2 tests
//! share: a `cwa serve` on random loopback ports, the replay of a recorded
//! session, chromedriver, and a headless Chromium session.
#![allow(dead_code)]

use fantoccini::{Client, ClientBuilder};
use serde_json::json;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Debian's Chromium.
pub const CHROMIUM: &str = "/usr/bin/chromium";

pub fn find_on_path(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join(name))
            .find(|f| f.is_file())
    })
}

/// A child process stopped (SIGTERM, then kill) when dropped.
pub struct Proc(pub Child);

impl Drop for Proc {
    fn drop(&mut self) {
        // Already waited for (see `Proc::finish`): nothing to stop.
        if let Ok(Some(_)) = self.0.try_wait() {
            return;
        }
        let _ = Command::new("kill")
            .args(["-TERM", &self.0.id().to_string()])
            .status();
        let t = Instant::now();
        while t.elapsed() < Duration::from_secs(5) {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Ends every browser process started with this profile folder when
/// dropped, even when the test panics (chromedriver, stopped, leaves its
/// Chromium running).
pub struct ProfileGuard(pub PathBuf);

impl Drop for ProfileGuard {
    fn drop(&mut self) {
        let pattern = format!("user-data-dir={}", self.0.display());
        let _ = Command::new("pkill")
            .args(["-KILL", "-f", &pattern])
            .status();
    }
}

impl Proc {
    /// Waits for the process to end by itself: its exit status.
    pub fn finish(mut self) -> std::process::ExitStatus {
        self.0.wait().unwrap()
    }
}

/// `cwa serve` on random loopback ports: (process, http address).
pub fn serve(dir: &Path) -> (Proc, String) {
    serve_for(dir, 300.0)
}

/// `cwa serve` on random loopback ports for `seconds`, its paths in
/// `dir/paths` and its recording in `dir/rec`: (process, http address).
pub fn serve_for(dir: &Path, seconds: f64) -> (Proc, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cwa"))
        .args([
            "serve",
            "--link",
            "127.0.0.1:0",
            "--http",
            "127.0.0.1:0",
            "--duration-s",
            &seconds.to_string(),
            "--paths",
        ])
        .arg(dir.join("paths"))
        .arg("--record")
        .arg(dir.join("rec"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut http = None;
    for _ in 0..2 {
        let mut line = String::new();
        out.read_line(&mut line).unwrap();
        if let Some(a) = line.trim().strip_prefix("http listening on http://") {
            http = Some(a.to_string());
        }
    }
    // Keep reading stdout so the server never blocks on a full pipe.
    std::thread::spawn(move || {
        let mut sink = String::new();
        let _ = out.read_to_string(&mut sink);
    });
    (Proc(child), http.expect("the http address"))
}

/// `cwa replay RECORDING --out OUT`, which must say bit-identical: the
/// replayed `trace.csv`.
pub fn replayed_trace(recording: &Path, out: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_cwa"))
        .arg("replay")
        .arg(recording)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && text.contains("bit-identical"),
        "{text}"
    );
    std::fs::read_to_string(out.join("trace.csv")).unwrap()
}

pub fn chromedriver(dir: &Path) -> Option<(Proc, u16)> {
    let driver = find_on_path("chromedriver")?;
    if !Path::new(CHROMIUM).exists() {
        return None;
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let child = Command::new(driver)
        .arg(format!("--port={port}"))
        .arg(format!(
            "--log-path={}",
            dir.join("chromedriver.log").display()
        ))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let p = Proc(child);
    let t = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        if t.elapsed() > Duration::from_secs(10) {
            return None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Some((p, port))
}

pub async fn browser(port: u16, profile: &Path) -> Client {
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({
            "binary": CHROMIUM,
            "args": [
                "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--disable-quic", "--window-size=1280,800",
                format!("--user-data-dir={}", profile.display()),
            ],
        }),
    );
    ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{port}"))
        .await
        .expect("a WebDriver session in headless Chromium")
}
