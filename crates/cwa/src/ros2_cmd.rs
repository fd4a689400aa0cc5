//! `cwa ros2` and `cwa ros2-sim`: the controller as a ROS 2 node, and the
//! simulator standing in for the robot (see the `cwa-ros2` crate).

use crate::serve::{run_session, LoopParts, ServeOptions, Session, Worker};
use anyhow::{bail, Context, Result};
use clap::Args;
use cwa_ros2::node::{start, NodeSetup};
use cwa_ros2::sim::{run_sim, SimSetup};
use cwa_ros2::Ros2Config;
use cwa_sim::Scenario;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// `cwa ros2`.
#[derive(Args)]
pub struct Ros2Args {
    /// The scenario: path, start, chair, controller, world, sensors and its [ros2] table (the
    /// built-in lab scenario if omitted).
    pub scenario: Option<PathBuf>,
    /// Override any scenario key, e.g. `--set ros2.topics.cmd_vel=/chair/cmd_vel`,
    /// `--set ros2.twist_stamped=true`, `--set controller.elastic.beta=0.2` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The HTTP address: GET /state, /ws and the GUI.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub http: String,
    /// Control loop rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub rate_hz: f64,
    /// Stop by itself after this many seconds, exit 0.
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// The folder of the session's recording (default out/sessions/<UTC timestamp>/).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Who may open the GUI and /state (docs/SECURITY.md).
    #[command(flatten)]
    pub net: crate::trust::NetArgs,
}

/// `cwa ros2-sim`.
#[derive(Args)]
pub struct Ros2SimArgs {
    /// The scenario: the world, start, chair and ring, and its [ros2] table.
    pub scenario: Option<PathBuf>,
    /// Override any scenario key (as `cwa ros2 --set`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Publish sensor_msgs/Joy from this script (the format of `cwa joystick --input
    /// script:FILE`).
    #[arg(long)]
    pub joy_script: Option<PathBuf>,
    /// Odometry messages a second.
    #[arg(long, default_value_t = 50.0)]
    pub odom_hz: f64,
    /// Publish a nav_msgs/Path on set_guide_path at a time, as `T=X,Y;X,Y;...` (seconds, then
    /// the poses' positions in odom, m), as a planner would; sent as given, so a node's
    /// refusal of a bad path can be tried (repeatable).
    #[arg(long = "publish-path", value_name = "T=X,Y;X,Y;...")]
    pub publish_path: Vec<String>,
    /// Stop after this many seconds.
    #[arg(long)]
    pub duration_s: Option<f64>,
}

/// Applies `KEY=VALUE` overrides to scenario text: the value is read as a
/// TOML value (a number, `true`, `"text"`, `[1, 2]`), or else as a string.
pub fn apply_sets(text: &str, label: &str, sets: &[String]) -> Result<String> {
    if sets.is_empty() {
        return Ok(text.to_string());
    }
    let mut t: toml::Table = text.parse().with_context(|| format!("{label}: not TOML"))?;
    for s in sets {
        let Some((key, value)) = s.split_once('=') else {
            bail!("--set {s}: expected KEY=VALUE");
        };
        let parts: Vec<&str> = key.trim().split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            bail!("--set {s}: {key:?} is not a key");
        }
        let v: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let mut table = &mut t;
        for p in &parts[..parts.len() - 1] {
            let e = table
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = e
                .as_table_mut()
                .with_context(|| format!("--set {s}: {p} is not a table"))?;
        }
        table.insert(parts[parts.len() - 1].to_string(), v);
    }
    Ok(toml::to_string(&t)?)
}

fn scenario_text(
    file: &Option<PathBuf>,
    sets: &[String],
) -> Result<(String, String, Option<PathBuf>)> {
    let (text, dir, label) = match file {
        Some(f) => (
            cwa_sim::files::read_text(f)?,
            f.parent().map(|d| d.to_path_buf()),
            f.display().to_string(),
        ),
        None => (
            crate::serve::LAB.to_string(),
            None,
            "the built-in lab scenario".to_string(),
        ),
    };
    Ok((apply_sets(&text, &label, sets)?, label, dir))
}

fn signals(stop: Arc<AtomicBool>) -> Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .build()?;
    std::thread::Builder::new()
        .name("cwa-signals".into())
        .spawn(move || {
            rt.block_on(async {
                use tokio::signal::unix::{signal, SignalKind};
                if let (Ok(mut term), Ok(mut int)) = (
                    signal(SignalKind::terminate()),
                    signal(SignalKind::interrupt()),
                ) {
                    tokio::select! {
                        _ = term.recv() => {}
                        _ = int.recv() => {}
                    }
                    stop.store(true, Ordering::Relaxed);
                }
            })
        })?;
    Ok(())
}

/// Runs `cwa ros2`.
pub fn ros2(a: &Ros2Args) -> Result<()> {
    let (text, label, dir) = scenario_text(&a.scenario, &a.set)?;
    let sc = Scenario::parse(&text, &label, dir.as_deref())?;
    let config = Ros2Config::from_table(sc.ros2_table())?;
    let o = ServeOptions {
        scenario: None,
        link: "127.0.0.1:0".into(),
        http: a.http.clone(),
        paths: PathBuf::from("paths"),
        rate_hz: a.rate_hz,
        stale_ms: config.timeouts.joy_ms,
        duration_s: a.duration_s,
        record: a.record.clone(),
        net: a.net.clone(),
    };
    let trust = crate::trust::Trust::resolve(&a.net, &crate::serve::bound_names(&o))?;
    eprintln!(
        "ros2: node /{} on domain {}{}: cmd_vel {}, odom {}, joy {}, sonar {:?}",
        config.node_name,
        config.domain_id,
        if config.loopback_only {
            " (loopback only)"
        } else {
            ""
        },
        config.topics.cmd_vel,
        config.topics.odom,
        config.topics.joy,
        config.sonar
    );
    let make = Box::new(move |parts: LoopParts| -> Result<Worker> {
        let sc = &parts.scenario;
        let p = sc.params();
        // The joy topic drives: it holds the driver's seat (shown as
        // 0.0.0.0:0), so the GUI can watch but not drive alongside it.
        let session = parts
            .driver
            .claim(std::net::SocketAddr::from(([0, 0, 0, 0], 0)))
            .map_err(|other| anyhow::anyhow!("{other} already drives"))?;
        let (base, sensors, handle) = start(NodeSetup {
            session,
            driver: parts.driver.clone(),
            config,
            path: Arc::new(sc.path().clone()),
            start: sc.start(),
            ring: sc.sensors(),
            fx_max: p.stick.fx_max,
            fy_max: p.stick.fy_max,
            shared: parts.shared.clone(),
            requests: parts.requests_tx.clone(),
        })?;
        let cycle = cwa_sim::live::cycle_for(sc)?;
        let lp = cwa_runtime::live::LiveLoop::new(
            cycle,
            base,
            sensors,
            parts.config,
            parts.shared,
            parts.requests_rx,
            Some(parts.records),
        )
        .map_err(anyhow::Error::msg)?;
        Ok(Box::new(move || {
            let out = lp.run();
            handle.join();
            out
        }))
    });
    run_session(
        &o,
        Session {
            text,
            label,
            dir,
            path_name: "ros2".into(),
            feedback_off: false,
            watcher: None,
            make_loop: Some(make),
            link: false,
            external_base: true,
        },
        &trust,
    )
    .map(|_| ())
}

/// Runs `cwa ros2-sim`.
pub fn ros2_sim(a: &Ros2SimArgs) -> Result<()> {
    let (text, label, dir) = scenario_text(&a.scenario, &a.set)?;
    let sc = Scenario::parse(&text, &label, dir.as_deref())?;
    let config = Ros2Config::from_table(sc.ros2_table())?;
    if let Some(d) = a.duration_s {
        if !(d.is_finite() && d > 0.0 && d <= 86_400.0) {
            bail!("--duration-s must be in (0, 86400] s, got {d}");
        }
    }
    let joy_script = match &a.joy_script {
        Some(f) => {
            let text = cwa_sim::files::read_text(f)?;
            let label = f.display().to_string();
            Some(
                cwa_link::input::script::Script::parse(&text, &label)
                    .map_err(anyhow::Error::msg)?,
            )
        }
        None => None,
    };
    let mut paths = Vec::new();
    for spec in &a.publish_path {
        let bad = || anyhow::anyhow!("--publish-path {spec:?}: expected T=X,Y;X,Y;... (numbers)");
        let (t, pts) = spec.split_once('=').ok_or_else(bad)?;
        let t: f64 = t.trim().parse().map_err(|_| bad())?;
        if !(t.is_finite() && t >= 0.0) {
            return Err(bad());
        }
        let mut v = Vec::new();
        for p in pts.split(';').filter(|p| !p.trim().is_empty()) {
            let (x, y) = p.split_once(',').ok_or_else(bad)?;
            // Any number, NaN included: the node is to refuse a bad path.
            v.push([
                x.trim().parse().map_err(|_| bad())?,
                y.trim().parse().map_err(|_| bad())?,
            ]);
        }
        paths.push((t, v));
    }
    paths.sort_by(|a, b| a.0.total_cmp(&b.0));
    let stop = Arc::new(AtomicBool::new(false));
    signals(stop.clone())?;
    eprintln!(
        "ros2-sim: node /{}_sim on domain {}",
        config.node_name, config.domain_id
    );
    let out = run_sim(SimSetup {
        config,
        scenario: sc,
        joy_script,
        odom_hz: a.odom_hz,
        duration_s: a.duration_s,
        stop,
        paths,
    })?;
    say!(
        "ros2-sim: {} steps, {} cmd_vel followed, {} refused, final pose ({:.3}, {:.3}) m, {:.1}°",
        out.steps,
        out.commands,
        out.commands_refused,
        out.pose.x_m,
        out.pose.y_m,
        out.pose.heading_rad.to_degrees()
    );
    Ok(())
}
