//! The end-to-end harness: what the tests of this binary (and the GUI
//! benchmark) share. Here: the `cwa` binary ([`cwa`]), a test's own
//! folder ([`Scratch`]), a `cwa serve` on random loopback ports
//! ([`serve`] and its kin) until its `open` line ([`announced`]), the
//! replay of a recorded session, chromedriver and a headless Chromium
//! session. Beside, one file an idea: running a command and checking how it
//! ended (`run`), a served session with its token (`session`), raw HTTP
//! and WebSockets (`http`), a scripted joystick (`joystick`), the link's
//! client (`link`), an impairing proxy (`proxy`) and the machine's own
//! pauses (`pauses`).
#![allow(dead_code)]

pub mod http;
pub mod joystick;
pub mod link;
pub mod pauses;
pub mod proxy;
pub mod run;
pub mod session;

// The GUI benchmark (benches/gui_stream.rs) includes this module too, and
// uses few of these.
#[allow(unused_imports)]
pub use http::{authed, request, state, upgrade, websocket, Reply};
#[allow(unused_imports)]
pub use joystick::{joystick, script};
#[allow(unused_imports)]
pub use run::Run;
#[allow(unused_imports)]
pub use session::serve_in;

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

/// A running `cwa serve` and what it announced.
pub struct Served {
    /// The process (stopped when dropped).
    pub proc: Proc,
    /// The HTTP address, `HOST:PORT`.
    pub http: String,
    /// The link's address, `HOST:PORT`.
    pub link: String,
    /// The run's token, from the `open …/?token=` line.
    pub token: String,
    /// Every stdout line up to the `open` line.
    pub said: Vec<String>,
}

/// `cwa serve` on random loopback ports for 300 s (see [`serve_with`]).
pub fn serve(dir: &Path) -> Served {
    serve_for(dir, 300.0)
}

/// `cwa serve` on random loopback ports for `seconds`, its paths in
/// `dir/paths` and its recording in `dir/rec`.
pub fn serve_for(dir: &Path, seconds: f64) -> Served {
    serve_with(dir, seconds, &[])
}

/// [`serve_for`] with more flags; waits for the `open …` line.
pub fn serve_with(dir: &Path, seconds: f64, extra: &[&str]) -> Served {
    serve_at(dir, seconds, "127.0.0.1:0", extra)
}

/// [`serve_with`] with the GUI at `http` (`HOST:PORT`).
pub fn serve_at(dir: &Path, seconds: f64, http: &str, extra: &[&str]) -> Served {
    let child = cwa()
        .args(serve_args(http, seconds, dir, &dir.join("rec")))
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    announced(child)
}

/// `serve` and its flags for a test: the link on a random loopback
/// port, the GUI at `http`, `--duration-s seconds`, its paths in
/// `dir/paths` and its recording in `rec`; for a server started under
/// another program (`prlimit`, `unshare`).
pub fn serve_args(http: &str, seconds: f64, dir: &Path, rec: &Path) -> Vec<std::ffi::OsString> {
    let mut a: Vec<std::ffi::OsString> = ["serve", "--link", "127.0.0.1:0", "--http", http]
        .iter()
        .map(Into::into)
        .collect();
    a.extend(["--duration-s".into(), seconds.to_string().into()]);
    a.extend(["--paths".into(), dir.join("paths").into_os_string()]);
    a.extend(["--record".into(), rec.as_os_str().to_owned()]);
    a
}

/// A spawned `cwa serve` (its stdout piped) once it has announced its
/// addresses and the `open …/?token=` line; its stdout is read on to
/// the end after that, so that it never blocks on a full pipe.
pub fn announced(mut child: Child) -> Served {
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let (mut http, mut link, mut token) = (None, None, None);
    let mut said = Vec::new();
    while token.is_none() {
        let mut line = String::new();
        if out.read_line(&mut line).unwrap() == 0 {
            panic!("cwa serve ended before its open line: {said:?}");
        }
        let l = line.trim().to_string();
        if let Some(a) = l.strip_prefix("link listening on ") {
            link = Some(a.to_string());
        }
        if let Some(a) = l
            .strip_prefix("http listening on http://")
            .or_else(|| l.strip_prefix("http listening on https://"))
        {
            http = Some(a.to_string());
        }
        if let Some((_, t)) = l
            .strip_prefix("open ")
            .and_then(|u| u.split_once("/?token="))
        {
            token = Some(t.to_string());
        }
        said.push(l);
    }
    // Keep reading stdout so the server never blocks on a full pipe.
    std::thread::spawn(move || {
        let mut sink = String::new();
        let _ = out.read_to_string(&mut sink);
    });
    Served {
        proc: Proc(child),
        http: http.expect("the http address"),
        link: link.unwrap_or_default(),
        token: token.unwrap(),
        said,
    }
}

/// `cwa replay RECORDING --out OUT`, which must say bit-identical: the
/// replayed `trace.csv`.
pub fn replayed_trace(recording: &Path, out: &Path) -> String {
    let text = cwa()
        .arg("replay")
        .arg(recording)
        .arg("--out")
        .arg(out)
        .ok();
    assert!(text.contains("bit-identical"), "{text}");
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
    // Chromium's own console log, resource errors included.
    caps.insert("goog:loggingPrefs".into(), json!({ "browser": "ALL" }));
    // A script may wait for the page's main thread, which a loaded machine
    // keeps busy for seconds: WebDriver's 30 s default has been hit there.
    caps.insert("timeouts".into(), json!({ "script": 120_000 }));
    ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{port}"))
        .await
        .expect("a WebDriver session in headless Chromium")
}

/// chromedriver's log of the browser's console (`POST /se/log`).
#[derive(Debug)]
struct BrowserLog;

impl fantoccini::wd::WebDriverCompatibleCommand for BrowserLog {
    fn endpoint(
        &self,
        base_url: &url::Url,
        session_id: Option<&str>,
    ) -> Result<url::Url, url::ParseError> {
        base_url.join(&format!("session/{}/se/log", session_id.unwrap_or("")))
    }

    fn method_and_body(&self, _request_url: &url::Url) -> (::http::Method, Option<String>) {
        (
            ::http::Method::POST,
            Some(r#"{"type":"browser"}"#.to_string()),
        )
    }
}

/// The entries of Chromium's console log since the last call (level,
/// message, source), as chromedriver keeps them.
pub async fn browser_log(c: &Client) -> Vec<serde_json::Value> {
    match c.issue_cmd(BrowserLog).await {
        Ok(serde_json::Value::Array(a)) => a,
        Ok(other) => panic!("unexpected browser log {other}"),
        Err(e) => panic!("chromedriver's browser log: {e}"),
    }
}

/// A test's own folder, removed when dropped, also when the test fails
/// (a panic unwinds through the drop); kept, and its path printed, with
/// `CWA_KEEP_TEST_DIRS=1`.
pub struct Scratch(Option<tempfile::TempDir>);

impl Scratch {
    /// A new empty folder `cwa-MODULE-NAME-XXXXXX` in the system's
    /// temporary folder.
    pub fn new(module: &str, name: &str) -> Self {
        let dir = tempfile::Builder::new()
            .prefix(&format!("cwa-{module}-{name}-"))
            .tempdir()
            .unwrap();
        Self(Some(dir))
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        self.0.as_ref().map(|d| d.path()).unwrap()
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.path()
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        self.path()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::env::var_os("CWA_KEEP_TEST_DIRS").is_some() {
            if let Some(d) = self.0.take() {
                eprintln!("kept {}", d.keep().display());
            }
        }
    }
}

/// The `cwa` binary under test.
pub fn cwa() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cwa"))
}

/// The repository's root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../..")
}

/// A `/state`'s forward speed, m/s.
pub fn v(s: &serde_json::Value) -> f64 {
    s["v_mps"].as_f64().unwrap()
}

/// A `/state`'s position (x, y), m.
pub fn pose(s: &serde_json::Value) -> (f64, f64) {
    (
        s["pose"]["x_m"].as_f64().unwrap(),
        s["pose"]["y_m"].as_f64().unwrap(),
    )
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.path().as_os_str()
    }
}
