//! The controller as a ROS 2 node (`cwa ros2`), and the simulator standing
//! in for the robot (`cwa ros2-sim`): the session's loop with ROS 2 as its
//! base, sensors and stick (see the `cwa-ros2` crate).

use crate::flags::{LiveArgs, RecordArgs};
use crate::{
    run_session, say, stop_on_signal, LoopParts, ScenarioText, Session, SessionError,
    SessionOptions, Trust, Worker,
};
use cwa_ros2::node::{start, NodeSetup};
use cwa_ros2::sim::{run_sim, SimSetup};
use cwa_ros2::Ros2Config;
use cwa_scenario::Scenario;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The flags of `cwa ros2`.
// The field docs are the --help texts, written for the terminal.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(clap::Args, Debug, Clone)]
pub struct Ros2Args {
    /// The scenario: path, start, chair, controller, world, sensors and its [ros2] table (the
    /// built-in lab scenario if omitted).
    pub scenario: Option<PathBuf>,
    /// Override any scenario key, e.g. `--set ros2.topics.cmd_vel=/chair/cmd_vel`,
    /// `--set ros2.twist_stamped=true`, `--set controller.elastic.beta=0.2` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// When the session ends by itself, and where it is recorded.
    #[command(flatten)]
    pub end: RecordArgs,
    /// The GUI's address, the loop's rate and who may open the GUI and /state.
    #[command(flatten)]
    pub live: LiveArgs,
}

/// The flags of `cwa ros2-sim`.
// The field docs are the --help texts, written for the terminal.
#[allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]
#[derive(clap::Args, Debug, Clone)]
pub struct Ros2SimArgs {
    /// The scenario: the world (its obstacles, or a ROS map with `[world] map`, e.g.
    /// examples/scenarios/10_ward_map.toml: the chair stops at contact, the sonar sees the
    /// walls), start, chair and ring, and its [ros2] table.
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
    /// Play a localiser: the odometry drifts (--drift-heading-rad-per-m, --drift-scale) and
    /// map → odom on /tf corrects it exactly (the true pose is in map).
    #[arg(long)]
    pub localiser: bool,
    /// With --localiser: the odometry's heading error per metre driven, rad/m.
    #[arg(long, default_value_t = 0.01)]
    pub drift_heading_rad_per_m: f64,
    /// With --localiser: the odometry's distance scale error (0.02: 2 % long).
    #[arg(long, default_value_t = 0.02)]
    pub drift_scale: f64,
    /// With --localiser: stop publishing map → odom after this many seconds (a localiser that
    /// dies).
    #[arg(long)]
    pub localiser_stop_s: Option<f64>,
    /// Publish the scenario's map (`[world] map`) once on the map topic, latched (transient
    /// local), as map_server does.
    #[arg(long)]
    pub publish_map: bool,
    /// Stop the chair at contact with an obstacle, as `cwa sim` does (the simulator's base:
    /// wheel speeds clamped to the wheel limit); without it the chair passes through
    /// obstacles, and the summary still reports the collision.
    #[arg(long)]
    pub contact_stop: bool,
}

/// Runs `cwa ros2`: checks the `[ros2]` table before any DDS starts, then
/// serves a session whose loop is the node.
pub fn ros2(a: &Ros2Args) -> Result<(), SessionError> {
    let source = ScenarioText::read(a.scenario.as_deref(), &a.set)?;
    let sc = Scenario::parse(&source.text, &source.label, source.dir.as_deref())?;
    let config = Ros2Config::of_scenario(&sc)?;
    let o = SessionOptions {
        link: None,
        http: a.live.http.clone(),
        paths: PathBuf::from("paths"),
        rate_hz: a.live.rate_hz,
        stale_ms: config.timeouts.joy_ms,
        resume_window_s: a.live.resume_window_s,
        duration_s: a.end.duration_s,
        record: a.end.record.clone(),
    };
    let trust = Trust::resolve(&a.live.net, &o.bound_names())?;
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
    let make = Box::new(move |parts: LoopParts| node_loop(parts, config));
    run_session(
        &o,
        Session {
            text: source.text,
            label: source.label,
            dir: source.dir,
            path_name: "ros2".into(),
            feedback_off: false,
            watcher: None,
            make_loop: Some(make),
            external_base: true,
        },
        &trust,
    )
    .map(|_| ())
}

/// The session's loop on the node's base and sensors.
fn node_loop(parts: LoopParts, config: Ros2Config) -> Result<Worker, SessionError> {
    let sc = &parts.scenario;
    let p = sc.params();
    // The joy topic drives: it holds the driver's seat (shown as
    // 0.0.0.0:0), so the GUI can watch but not drive alongside it.
    let session = parts
        .driver
        .claim(std::net::SocketAddr::from(([0, 0, 0, 0], 0)))
        .map_err(|by| SessionError::SeatTaken { by })?;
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
        footprint: sc.footprint(),
        limits: sc.limits(),
    })?;
    let cycle = cwa_scenario::cycle_for(sc)?;
    let lp = cwa_runtime::live::LiveLoop::new(
        cycle,
        base,
        sensors,
        parts.config,
        parts.shared,
        parts.requests_rx,
        Some(parts.records),
    )?;
    Ok(Box::new(move || {
        let out = lp.run();
        handle.join();
        out
    }))
}

/// Reads one `--publish-path T=X,Y;X,Y;...`: the time and the positions,
/// as given (NaN included: the node is to refuse a bad path).
fn published_path(spec: &str) -> Result<(f64, Vec<[f64; 2]>), SessionError> {
    let bad = || {
        SessionError::flag(
            "--publish-path",
            format!("{spec:?}: expected T=X,Y;X,Y;... (numbers)"),
        )
    };
    let (t, pts) = spec.split_once('=').ok_or_else(bad)?;
    let t: f64 = t.trim().parse().map_err(|_| bad())?;
    if !(t.is_finite() && t >= 0.0) {
        return Err(bad());
    }
    let mut v = Vec::new();
    for p in pts.split(';').filter(|p| !p.trim().is_empty()) {
        let (x, y) = p.split_once(',').ok_or_else(bad)?;
        v.push([
            x.trim().parse().map_err(|_| bad())?,
            y.trim().parse().map_err(|_| bad())?,
        ]);
    }
    Ok((t, v))
}

/// Runs `cwa ros2-sim` until `--duration-s`, SIGINT or SIGTERM.
pub fn ros2_sim(a: &Ros2SimArgs) -> Result<(), SessionError> {
    let source = ScenarioText::read(a.scenario.as_deref(), &a.set)?;
    let sc = Scenario::parse(&source.text, &source.label, source.dir.as_deref())?;
    let config = Ros2Config::of_scenario(&sc)?;
    if let Some(d) = a.duration_s {
        if !(d.is_finite() && d > 0.0 && d <= 86_400.0) {
            return Err(SessionError::flag(
                "--duration-s",
                format!("must be in (0, 86400] s, got {d}"),
            ));
        }
    }
    let joy_script = match &a.joy_script {
        Some(f) => {
            let text = cwa_scenario::files::read_text(f)?;
            Some(
                cwa_link::input::script::Script::parse(&text, &f.display().to_string())
                    .map_err(|e| SessionError::flag("--joy-script", e))?,
            )
        }
        None => None,
    };
    let mut paths = a
        .publish_path
        .iter()
        .map(|s| published_path(s))
        .collect::<Result<Vec<_>, _>>()?;
    paths.sort_by(|a, b| a.0.total_cmp(&b.0));
    let stop = Arc::new(AtomicBool::new(false));
    stop_on_signal(stop.clone())?;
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
        localiser: a.localiser.then_some(cwa_ros2::sim::Localiser {
            heading_bias_rad_per_m: a.drift_heading_rad_per_m,
            scale_error: a.drift_scale,
            stop_s: a.localiser_stop_s,
        }),
        publish_map: a.publish_map,
        contact_stop: a.contact_stop,
    })?;
    say(format_args!(
        "ros2-sim: {} steps, {} cmd_vel followed, {} refused, final pose ({:.3}, {:.3}) m, {:.1}°",
        out.steps,
        out.commands,
        out.commands_refused,
        out.pose.x_m,
        out.pose.y_m,
        out.pose.heading_rad.to_degrees()
    ));
    say(format_args!(
        "ros2-sim: odometry ({:.3}, {:.3}) m, {:.1}°; drift max {:.3} m; true pose off the scenario's path max {:.4} m",
        out.odom_pose.x_m,
        out.odom_pose.y_m,
        out.odom_pose.heading_rad.to_degrees(),
        out.max_drift_m,
        out.max_off_path_m
    ));
    match out.min_clearance_m {
        Some(c) => say(format_args!(
            "ros2-sim: world: min clearance {c:.3} m, collided {}, contact steps {}",
            out.collided, out.contacts
        )),
        None => say(format_args!("ros2-sim: world: empty")),
    }
    Ok(())
}

/// `cwa ros2 --help`: topics, types, frames and the settings.
pub fn help() -> String {
    "TOPICS (names in the scenario's [ros2.topics], or --set ros2.topics.NAME=...)
  publishes   cmd_vel         geometry_msgs/Twist (TwistStamped with ros2.twist_stamped = true),
                              linear.x m/s, angular.z rad/s, base_link
              guide_path      nav_msgs/Path, frames.path (map), a pose every 5 cm (1 Hz)
              desired_pose    geometry_msgs/PoseStamped, map: the desired point R_d, along the path
              lateral_error   geometry_msgs/Vector3Stamped, map: l = R - R_d, m
              feedback_force  geometry_msgs/Vector3Stamped, base_link: F_FB, N (x forward, y left)
              /diagnostics    diagnostic_msgs/DiagnosticArray: safety, mode, speeds, ignored messages
  subscribes  odom            nav_msgs/Odometry (pose in odom; stale after timeouts.odom_ms)
              /tf, /tf_static tf2_msgs/TFMessage: map -> odom (stale after tf.stale_ms), sensor frames
              joy             sensor_msgs/Joy: axis 1 forward, axis 0 sideways (left +), button 0
                              the deadman; an axis at ±1 is a full stick (stale after timeouts.joy_ms)
              sonar/range_NN  sensor_msgs/Range, one per sensor (or scan: sensor_msgs/LaserScan)
              set_guide_path  nav_msgs/Path in map: validated, replaces the guide path at rest
              /map            nav_msgs/OccupancyGrid in map (transient local, as map_server): planned on
              /goal_pose      geometry_msgs/PoseStamped in map (RViz's 2D Goal Pose): a path is planned
                              from the chair's pose (ros2.plan.{margin_m, kappa_max_per_m,
                              max_expansions}) and replaces the guide path at rest

FRAMES (REP 105)
  The controller's pose is the chair's in frames.path (map): map -> odom from TF composed with the
  odometry's odom -> base_link. frames.path = odom: no TF needed. tf.publish_odom_to_base = true:
  cwa publishes odom -> base_link on /tf (default: nothing).

SAFETY
  Stale joy, odom or map -> odom, or a released deadman, ramps cmd_vel to zero; the switch-on inhibit applies to
  joy; a message with a non-finite value is ignored and counted in /diagnostics; a bad path is
  refused and the old one kept; a map in another frame is refused and the old map kept; a goal
  with no map, in an obstacle or with no way found is refused with its reason (stderr and
  /diagnostics) and the guide path kept.

DDS
  ros2.domain_id (0), ros2.loopback_only (true: 127.0.0.1 only), ros2.distro (jazzy | humble:
  sensor_msgs/Range without variance), ros2.qos.{reliable, sensors_reliable, depth}.
  See docs/ROS2.md for running beside ROS 2 Humble or Jazzy and Nav2.
"
    .to_string()
}
