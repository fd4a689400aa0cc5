//! `cwa ros2-sim`: the simulator standing in for the robot, as a ROS 2
//! node of its own. It subscribes to `cmd_vel`, integrates the unicycle
//! exactly ([`cwa_sim::unicycle::integrate`]) every 10 ms, and publishes
//! `odom` (`nav_msgs/Odometry`, pose in `odom`, twist in `base_link`) at
//! `odom_hz` and one `sensor_msgs/Range` a sensor each time the simulated
//! ring updates (or a `LaserScan`, with `sonar = "scan"`). With a joystick
//! script (the format of `cwa joystick --input script:FILE`) it publishes
//! `sensor_msgs/Joy` too: the forward stick on `axis_forward`, the
//! sideways on `axis_sideways`, as fractions of full stick, the deadman
//! held; when the script ends, as its `at_end` says (`neutral`, `hold`,
//! or `silent`/`disconnect`: no more `Joy`, which the node finds stale).
//! A `cmd_vel` older than 0.5 s, or with a non-finite value, is not
//! followed: the simulated base stops, as a real one would.
//!
//! With `contact_stop`, the base is the simulator's own
//! ([`cwa_sim::plant::SimBase`]): the command as the two wheels' rim
//! speeds, each clamped to the wheel limit, and, in a world with obstacles
//! (a scenario's `[world]`, obstacles or a `map`), the chair stops at
//! contact; without, the unicycle is integrated as commanded and passes
//! through obstacles (a collision is still reported). The footprint's
//! clearance is measured every 0.1 s. With `publish_map`, the scenario's
//! map is published once on `map`, latched (transient local), as
//! `map_server` does.
//!
//! Frames (REP 105): the simulated pose is the true one, in `map` (the
//! world's frame). Without a [`Localiser`], the odometry is exact and,
//! when `frames.path` is not `frames.odom`, an identity `map → odom` is
//! latched on `/tf_static` (as `static_transform_publisher` stands in for
//! a localiser). With one, the odometry drifts ([`Localiser`]) and `map →
//! odom` on `/tf`, stamped as each odometry message, corrects it exactly:
//! `T_map,odom = T_map,base(true) ∘ T_odom,base(odometry)⁻¹`.

use crate::config::{Distro, Ros2Config, SonarSource};
use crate::convert::{command_from_twist, pose_msg};
use crate::dds::{publish, take, types, Publisher, RosNode, Subscription};
use crate::error::Ros2Error;
use crate::msgs::geometry::{
    PoseWithCovariance, Twist, TwistStamped, TwistWithCovariance, Vector3,
};
use crate::msgs::nav::Odometry;
use crate::msgs::sensor::{Joy, LaserScan, Range, RangeHumble};
use crate::msgs::tf::TfMessage;
use crate::msgs::Header;
use crate::tf_buffer::Transform2;
use cwa_control::{Command, EpcParams, Pose2};
use cwa_link::input::script::{AtEnd, Script};
use cwa_runtime::Base;
use cwa_sim::Scenario;
use cwa_world::UltrasonicRing;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The physics step, s.
pub const SIM_DT_S: f64 = 0.01;

/// A command older than this is not followed, s.
pub const CMD_TIMEOUT_S: f64 = 0.5;

/// The simulator playing a localiser: its odometry drifts, and `map →
/// odom` on `/tf` corrects it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Localiser {
    /// The odometry's heading error per metre driven, rad/m: `ω_odom = ω
    /// + b·v` (a wheel-diameter mismatch).
    pub heading_bias_rad_per_m: f64,
    /// The odometry's distance scale error: `v_odom = (1 + e)·v`.
    pub scale_error: f64,
    /// Stop publishing `map → odom` after this time, s (a localiser that
    /// dies; `None`: never).
    pub stop_s: Option<f64>,
}

impl Default for Localiser {
    /// 0.01 rad/m (0.57°/m) and +2 %: over 9 m driven straight, the
    /// odometry is off by about `b·s²/2 + e·s` = 0.41 + 0.18 m.
    fn default() -> Self {
        Self {
            heading_bias_rad_per_m: 0.01,
            scale_error: 0.02,
            stop_s: None,
        }
    }
}

impl Localiser {
    /// Refuses a bias beyond ±0.2 rad/m, a scale error beyond ±0.2, or a
    /// negative or non-finite stop time, naming the flag.
    pub fn validate(&self) -> Result<(), Ros2Error> {
        let bad = |field: &str, message: String| Ros2Error::Config {
            field: field.into(),
            message,
        };
        let (b, e) = (self.heading_bias_rad_per_m, self.scale_error);
        if !(b.is_finite() && b.abs() <= 0.2) {
            return Err(bad(
                "--drift-heading-rad-per-m",
                format!("must be within ±0.2, got {b}"),
            ));
        }
        if !(e.is_finite() && e.abs() <= 0.2) {
            return Err(bad(
                "--drift-scale",
                format!("must be within ±0.2, got {e}"),
            ));
        }
        if let Some(t) = self.stop_s {
            if !(t.is_finite() && t >= 0.0) {
                return Err(bad("--localiser-stop-s", format!("must be ≥ 0, got {t}")));
            }
        }
        Ok(())
    }
}

/// What the simulator is given.
pub struct SimSetup {
    /// The ROS settings (topics, frames, QoS, the joystick mapping).
    pub config: Ros2Config,
    /// The world, start, chair and ring.
    pub scenario: Scenario,
    /// The scripted `Joy`, if any.
    pub joy_script: Option<Script>,
    /// Odometry messages a second.
    pub odom_hz: f64,
    /// Stop after this long, s (`None`: until `stop`).
    pub duration_s: Option<f64>,
    /// Set to stop.
    pub stop: Arc<AtomicBool>,
    /// Paths to publish on `set_guide_path` at given times, `(t_s,
    /// positions)`, sent as they are (not validated here: for trying a
    /// node's path handling, as a planner would send them).
    pub paths: Vec<(f64, Vec<[f64; 2]>)>,
    /// Play a localiser over drifting odometry (`None`: exact odometry).
    pub localiser: Option<Localiser>,
    /// Publish the scenario's map on `map` (latched).
    pub publish_map: bool,
    /// Stop the chair at contact with an obstacle.
    pub contact_stop: bool,
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOutcome {
    /// Steps simulated.
    pub steps: u64,
    /// `cmd_vel` messages followed.
    pub commands: u64,
    /// `cmd_vel` messages refused (non-finite).
    pub commands_refused: u64,
    /// The true pose at the end (in `map`).
    pub pose: Pose2,
    /// The odometry's pose at the end (in `odom`; the true pose without a
    /// localiser).
    pub odom_pose: Pose2,
    /// The largest distance between the odometry's position and the true
    /// one over the run, m.
    pub max_drift_m: f64,
    /// The largest distance of the true position from the scenario's
    /// guide path over the run (every 0.1 s), m.
    pub max_off_path_m: f64,
    /// The footprint's least clearance to the world's obstacles over the
    /// run (every 0.1 s), m (`None`: an empty world).
    pub min_clearance_m: Option<f64>,
    /// Steps the base stopped at contact with an obstacle.
    pub contacts: u64,
    /// Whether the footprint touched or overlapped an obstacle (a contact
    /// or a clearance of 0).
    pub collided: bool,
}

enum CmdSub {
    Plain(Subscription<Twist>),
    Stamped(Subscription<TwistStamped>),
}

enum RangePubs {
    Jazzy(Vec<Publisher<Range>>),
    Humble(Vec<Publisher<RangeHumble>>),
    Scan(Box<Publisher<LaserScan>>),
    None,
}

/// The simulator's node, subscription and publishers (dropped in this
/// order: the node last).
struct SimIo {
    /// The ring's `Range` topics, or the scan, or nothing.
    ranges: RangePubs,
    /// `joy`, with a joystick script.
    joy: Option<Publisher<Joy>>,
    /// `set_guide_path`, when there are paths to send.
    path: Option<Publisher<crate::msgs::nav::Path>>,
    /// `odom`.
    odom: Publisher<Odometry>,
    /// `/tf` (`map → odom`), with a localiser.
    tf: Option<Publisher<TfMessage>>,
    /// `/tf_static` (an identity `map → odom`), without one when the path
    /// is not in `odom`.
    tf_static: Option<Publisher<TfMessage>>,
    /// `map` (latched), with `publish_map`.
    map: Option<Publisher<crate::msgs::nav::OccupancyGrid>>,
    /// `cmd_vel`.
    cmd: CmdSub,
    /// The node.
    _node: RosNode,
}

impl SimIo {
    /// Makes the node `<node_name>_sim` with its `cmd_vel` subscription
    /// and its publishers: `odom`; `set_guide_path` with paths to send;
    /// `joy` with a script; and, unless the world is empty or there is no
    /// sonar, the `sensors` ring's `Range` topics or the scan.
    fn new(s: &SimSetup, sensors: usize, world_empty: bool) -> Result<Self, Ros2Error> {
        let c = &s.config;
        let t = &c.topics;
        let mut node = RosNode::new(c, &format!("{}_sim", c.node_name))?;
        let (rel, srel) = (c.qos.reliable, c.qos.sensors_reliable);
        let cmd = if c.twist_stamped {
            CmdSub::Stamped(node.subscription(&t.cmd_vel, types::TWIST_STAMPED, rel)?)
        } else {
            CmdSub::Plain(node.subscription(&t.cmd_vel, types::TWIST, rel)?)
        };
        let odom: Publisher<Odometry> = node.publisher(&t.odom, types::ODOMETRY, srel)?;
        let path: Option<Publisher<crate::msgs::nav::Path>> = if s.paths.is_empty() {
            None
        } else {
            Some(node.publisher(&t.set_guide_path, types::PATH, rel)?)
        };
        let joy: Option<Publisher<Joy>> = match &s.joy_script {
            Some(_) => Some(node.publisher(&t.joy, types::JOY, srel)?),
            None => None,
        };
        let ranges = ring_publishers(&mut node, c, sensors, world_empty)?;
        let needs_tf = !crate::frames::same_frame(&c.frames.path, &c.frames.odom);
        let tf = match (s.localiser, needs_tf) {
            (Some(_), true) => Some(node.tf_publisher(&t.tf, false)?),
            _ => None,
        };
        let tf_static = match (s.localiser, needs_tf) {
            (None, true) => Some(node.tf_publisher(&t.tf_static, true)?),
            _ => None,
        };
        let map = match s.publish_map {
            true => Some(node.latched_publisher(&t.map, types::OCCUPANCY_GRID)?),
            false => None,
        };
        Ok(Self {
            ranges,
            joy,
            path,
            odom,
            tf,
            tf_static,
            map,
            cmd,
            _node: node,
        })
    }

    /// Takes the `cmd_vel` messages that have come into `latest`.
    fn take_commands(&self, bad: &AtomicU64, latest: &mut LatestCommand, out: &mut SimOutcome) {
        match &self.cmd {
            CmdSub::Plain(sub) => {
                while let Some(m) = take(sub, bad) {
                    latest.take(&m, out);
                }
            }
            CmdSub::Stamped(sub) => {
                while let Some(m) = take(sub, bad) {
                    latest.take(&m.twist, out);
                }
            }
        }
    }
}

/// The publishers of the ring of `sensors`: none for an empty world or no
/// sonar, a `LaserScan`, or one `Range` topic a sensor (`<range_prefix>NN`)
/// in the distro's layout.
fn ring_publishers(
    node: &mut RosNode,
    c: &Ros2Config,
    sensors: usize,
    world_empty: bool,
) -> Result<RangePubs, Ros2Error> {
    let (t, srel) = (&c.topics, c.qos.sensors_reliable);
    let names: Vec<String> = (0..sensors)
        .map(|i| format!("{}{i:02}", t.range_prefix))
        .collect();
    Ok(match (c.sonar, c.distro, world_empty) {
        (_, _, true) | (SonarSource::None, _, _) => RangePubs::None,
        (SonarSource::Scan, _, _) => RangePubs::Scan(Box::new(node.publisher(
            &t.scan,
            types::LASER_SCAN,
            srel,
        )?)),
        (SonarSource::Ranges, Distro::Jazzy, _) => RangePubs::Jazzy(
            names
                .iter()
                .map(|n| node.publisher(n, types::RANGE, srel))
                .collect::<Result<_, _>>()?,
        ),
        (SonarSource::Ranges, Distro::Humble, _) => RangePubs::Humble(
            names
                .iter()
                .map(|n| node.publisher(n, types::RANGE, srel))
                .collect::<Result<_, _>>()?,
        ),
    })
}

/// The latest `cmd_vel` followed and when it came.
#[derive(Default)]
struct LatestCommand {
    /// The command.
    command: Command,
    /// When it came (`None`: none yet).
    at: Option<Instant>,
}

impl LatestCommand {
    /// Takes one `cmd_vel`: a good one is followed from now on, a
    /// non-finite one refused (and reported, the first five); both counted
    /// in `out`.
    fn take(&mut self, tw: &Twist, out: &mut SimOutcome) {
        match command_from_twist(tw) {
            Ok(cm) => {
                self.command = cm;
                self.at = Some(Instant::now());
                out.commands += 1;
            }
            Err(e) => {
                out.commands_refused += 1;
                if out.commands_refused <= 5 {
                    eprintln!("ros2-sim: cmd_vel ignored ({e})");
                }
            }
        }
    }

    /// The command to apply: the latest, if it is at most
    /// [`CMD_TIMEOUT_S`] old; else rest.
    fn applied(&self) -> Command {
        let fresh = self
            .at
            .is_some_and(|at| at.elapsed().as_secs_f64() <= CMD_TIMEOUT_S);
        if fresh {
            self.command
        } else {
            Command::default()
        }
    }
}

/// Refuses an odometry rate outside [1, 100] Hz.
fn check_odom_hz(odom_hz: f64) -> Result<(), Ros2Error> {
    if !(odom_hz.is_finite() && (1.0..=100.0).contains(&odom_hz)) {
        return Err(Ros2Error::Config {
            field: "--odom-hz".into(),
            message: format!("must be in [1, 100], got {odom_hz}"),
        });
    }
    Ok(())
}

/// Steps of [`SIM_DT_S`] between two messages at `hz` (at least 1).
fn steps_between(hz: f64) -> u64 {
    (1.0 / (hz * SIM_DT_S)).round().max(1.0) as u64
}

impl SimOutcome {
    /// Nothing done yet, the chair at `pose` and the odometry at
    /// `odom_pose`.
    fn at_start(pose: Pose2, odom_pose: Pose2) -> Self {
        Self {
            steps: 0,
            commands: 0,
            commands_refused: 0,
            pose,
            odom_pose,
            max_drift_m: 0.0,
            max_off_path_m: 0.0,
            min_clearance_m: None,
            contacts: 0,
            collided: false,
        }
    }

    /// Takes in the distance of `pose` from the guide path and, in a world
    /// with obstacles, the footprint's clearance there.
    fn measure(
        &mut self,
        guide: &cwa_path::GuidePath,
        world: &cwa_world::World,
        footprint: &cwa_world::Footprint,
        pose: Pose2,
    ) {
        let at = pose.position_in_world();
        let off = (guide.nearest_global(at).position_in_world - at).norm();
        self.max_off_path_m = self.max_off_path_m.max(off);
        if !world.is_empty() {
            let cl = world.clearance(footprint, at, pose.heading_rad);
            let least = self.min_clearance_m.map_or(cl.min_m, |m| m.min(cl.min_m));
            self.min_clearance_m = Some(least);
            self.collided |= cl.collided;
        }
    }

    /// Counts a step stopped at contact at `pose`, time `t_s`, reporting
    /// the first.
    fn contact(&mut self, pose: Pose2, t_s: f64) {
        self.contacts += 1;
        self.collided = true;
        if self.contacts == 1 {
            eprintln!(
                "ros2-sim: contact with an obstacle at ({:.3}, {:.3}) m, t = {t_s:.2} s: the chair stops there",
                pose.x_m, pose.y_m
            );
        }
    }

    /// Ends a step with the chair at `pose` and the odometry at
    /// `odom_pose`.
    fn record_step(&mut self, pose: Pose2, odom_pose: Pose2) {
        self.steps += 1;
        self.pose = pose;
        self.odom_pose = odom_pose;
        let drift = (odom_pose.x_m - pose.x_m).hypot(odom_pose.y_m - pose.y_m);
        self.max_drift_m = self.max_drift_m.max(drift);
    }
}

/// Publishes, once at the start, the scenario's map (with `publish_map`)
/// and the identity `map → odom` on `/tf_static` (without a localiser).
fn publish_latched(io: &SimIo, sc: &Scenario, c: &Ros2Config, failures: &AtomicU64) {
    if let (Some(mp), Some(m)) = (&io.map, sc.map()) {
        let msg = crate::map_convert::grid_msg(&m.grid, &c.frames.path, crate::msgs::Time::now());
        publish(mp, msg, failures);
        eprintln!(
            "ros2-sim: published the scenario's map ({} × {} cells) on {}",
            m.grid.width(),
            m.grid.height(),
            c.topics.map
        );
    }
    if let Some(ts) = &io.tf_static {
        let stamp = crate::msgs::Time::now();
        publish(ts, map_to_odom(c, stamp, Transform2::IDENTITY), failures);
    }
}

/// Publishes the odometry at `odom_pose` moving as `applied` and, while
/// the localiser lives (at `t_s`), the `map → odom` correcting it to the
/// true `pose`, both stamped now.
fn publish_odometry(
    io: &SimIo,
    s: &SimSetup,
    t_s: f64,
    pose: Pose2,
    odom_pose: Pose2,
    applied: Command,
    failures: &AtomicU64,
) {
    let c = &s.config;
    let stamp = crate::msgs::Time::now();
    publish(
        &io.odom,
        odometry_msg(c, stamp, odom_pose, applied),
        failures,
    );
    let live = s
        .localiser
        .is_some_and(|l| l.stop_s.is_none_or(|stop| t_s < stop));
    if let (Some(tf), true) = (&io.tf, live) {
        let correction = to_tf(pose).then(&to_tf(odom_pose).inverse());
        publish(tf, map_to_odom(c, stamp, correction), failures);
    }
}

/// Drives the simulator's base one step with `applied` (as the wheels'
/// speeds of `geometry`) and returns its pose.
fn step_base(
    base: &mut cwa_sim::plant::SimBase,
    geometry: cwa_control::ChairGeometry,
    applied: Command,
) -> Result<Pose2, Ros2Error> {
    let wheels = geometry.wheel_speeds(applied.v_mps, applied.omega_radps);
    base.apply(applied, wheels, SIM_DT_S)
        .map_err(|e| Ros2Error::Base(e.to_string()))?;
    base.odometry().map_err(|e| Ros2Error::Base(e.to_string()))
}

/// Runs the simulator (see the module docs).
pub fn run_sim(s: SimSetup) -> Result<SimOutcome, Ros2Error> {
    let c = &s.config;
    check_odom_hz(s.odom_hz)?;
    let sc = &s.scenario;
    let world = sc.world().clone();
    if s.publish_map && sc.map().is_none() {
        return Err(Ros2Error::Config {
            field: "--publish-map".into(),
            message: "the scenario's world has no map ([world] map)".into(),
        });
    }
    let ring_params = sc.sensors();
    let io = SimIo::new(&s, ring_params.count, world.is_empty())?;
    let mut ring = UltrasonicRing::new(ring_params).map_err(|e| Ros2Error::Config {
        field: "sensors".into(),
        message: e.to_string(),
    })?;
    ring.reserve_for(&world);
    let p = sc.params();
    let failures = AtomicU64::new(0);
    let bad = AtomicU64::new(0);
    let mut pose = sc.start();
    let mut base = cwa_sim::plant::SimBase::of(sc);
    let (geometry, footprint) = (sc.geometry(), sc.footprint());
    let mut latest = LatestCommand::default();
    let mut paths_sent = 0usize;
    if let Some(l) = &s.localiser {
        l.validate()?;
    }
    let mut odom_pose = pose;
    let mut out = SimOutcome::at_start(pose, odom_pose);
    publish_latched(&io, sc, c, &failures);
    let guide = sc.path();
    let started = Instant::now();
    let odom_every = steps_between(s.odom_hz);
    let joy_every = s
        .joy_script
        .as_ref()
        .map_or(1, |j| steps_between(j.rate_hz));
    loop {
        let k = out.steps;
        let t_s = k as f64 * SIM_DT_S;
        if s.stop.load(Ordering::Relaxed) || s.duration_s.is_some_and(|d| t_s >= d) {
            break;
        }
        // The latest cmd_vel.
        io.take_commands(&bad, &mut latest, &mut out);
        let applied = latest.applied();
        if k % odom_every == 0 {
            publish_odometry(&io, &s, t_s, pose, odom_pose, applied, &failures);
        }
        if k % 10 == 0 {
            out.measure(guide, &world, &footprint, pose);
        }
        if ring.update(t_s, &world, pose.position_in_world(), pose.heading_rad) {
            publish_ring(&io.ranges, &ring, pose, &world, c, &failures);
        }
        if let (Some(j), Some(jp)) = (&s.joy_script, &io.joy) {
            if k % joy_every == 0 {
                if let Some(joy) = scripted_joy(j, t_s, c, &p) {
                    publish(jp, joy, &failures);
                }
            }
        }
        if let Some(pp) = &io.path {
            publish_due_paths(pp, &s.paths, &mut paths_sent, t_s, c, &failures);
        }
        if s.contact_stop {
            pose = step_base(&mut base, geometry, applied)?;
        } else {
            pose = cwa_sim::unicycle::integrate(pose, applied, SIM_DT_S);
        }
        if s.contact_stop && base.contact() {
            out.contact(pose, t_s);
        }
        odom_pose = match &s.localiser {
            None => pose,
            Some(l) => cwa_sim::unicycle::integrate(odom_pose, l.distort(applied), SIM_DT_S),
        };
        out.record_step(pose, odom_pose);
        // Absolute deadlines: step k + 1 at its time.
        let next = started + Duration::from_secs_f64((k + 1) as f64 * SIM_DT_S);
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    Ok(out)
}

impl Localiser {
    /// The command as the drifting odometry sees it: `v_odom = (1 + e)·v`,
    /// `ω_odom = ω + b·v`.
    pub fn distort(&self, c: Command) -> Command {
        Command {
            v_mps: (1.0 + self.scale_error) * c.v_mps,
            omega_radps: c.omega_radps + self.heading_bias_rad_per_m * c.v_mps,
        }
    }
}

/// A pose as the transform of its frame.
fn to_tf(p: Pose2) -> Transform2 {
    Transform2::new(p.x_m, p.y_m, p.heading_rad)
}

/// `frames.path → frames.odom` (`map → odom`) stamped `stamp`.
fn map_to_odom(c: &Ros2Config, stamp: crate::msgs::Time, t: Transform2) -> TfMessage {
    TfMessage {
        transforms: vec![crate::msgs::geometry::TransformStamped {
            header: Header {
                stamp,
                frame_id: c.frames.path.clone(),
            },
            child_frame_id: c.frames.odom.clone(),
            transform: crate::msgs::geometry::Transform {
                translation: Vector3 {
                    x: t.x_m,
                    y: t.y_m,
                    z: 0.0,
                },
                rotation: crate::msgs::geometry::Quaternion::from_yaw(t.yaw_rad),
            },
        }],
    }
}

/// The `odom` message stamped `stamp`: `pose` in the odometry frame, the
/// `applied` command as the twist in the body frame.
fn odometry_msg(
    c: &Ros2Config,
    stamp: crate::msgs::Time,
    pose: Pose2,
    applied: Command,
) -> Odometry {
    let header = Header {
        stamp,
        frame_id: c.frames.odom.clone(),
    };
    Odometry {
        header,
        child_frame_id: c.frames.base.clone(),
        pose: PoseWithCovariance {
            pose: pose_msg(pose.x_m, pose.y_m, pose.heading_rad),
            ..PoseWithCovariance::default()
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3 {
                    x: applied.v_mps,
                    y: 0.0,
                    z: 0.0,
                },
                angular: Vector3 {
                    x: 0.0,
                    y: 0.0,
                    z: applied.omega_radps,
                },
            },
            ..TwistWithCovariance::default()
        },
    }
}

/// The script's stick at `t_s`, controller units; after its end as
/// `at_end` says: neutral, the last value held, or NaN (no more `Joy`).
fn script_stick(j: &Script, t_s: f64) -> (f64, f64) {
    if t_s < j.duration_s {
        Some(j.at(t_s))
    } else {
        match j.at_end {
            AtEnd::Neutral => Some((0.0, 0.0)),
            AtEnd::Hold => Some(j.at(j.duration_s)),
            AtEnd::Silent | AtEnd::Disconnect => None,
        }
    }
    .map_or((f64::NAN, f64::NAN), |v| v)
}

/// The `Joy` of the script at `t_s` (none once it has fallen silent): the
/// forward and sideways sticks as fractions of the full stick of `p`
/// times the mapping's scales, on the mapped axes, the deadman held.
fn scripted_joy(j: &Script, t_s: f64, c: &Ros2Config, p: &EpcParams) -> Option<Joy> {
    let (fx, fy) = script_stick(j, t_s);
    if !fx.is_finite() {
        return None;
    }
    let map = &c.joy;
    let n = map.axis_forward.max(map.axis_sideways) + 1;
    let mut axes = vec![0.0f32; n];
    axes[map.axis_forward] = (fx / p.stick.fx_max * map.scale_forward) as f32;
    axes[map.axis_sideways] = (fy / p.stick.fy_max * map.scale_sideways) as f32;
    let mut buttons = vec![0i32; (map.deadman_button.max(0) + 1) as usize];
    if map.deadman_button >= 0 {
        buttons[map.deadman_button as usize] = 1;
    }
    Some(Joy {
        header: Header::now(&c.frames.base),
        axes,
        buttons,
    })
}

/// Publishes on `set_guide_path` the paths whose time has come by `t_s`
/// (from `paths[*sent]` on), each a list of poses in the path's frame.
fn publish_due_paths(
    pp: &Publisher<crate::msgs::nav::Path>,
    paths: &[(f64, Vec<[f64; 2]>)],
    sent: &mut usize,
    t_s: f64,
    c: &Ros2Config,
    failures: &AtomicU64,
) {
    while let Some((at, pts)) = paths.get(*sent) {
        if *at > t_s {
            break;
        }
        let header = Header::now(&c.frames.path);
        let poses = pts
            .iter()
            .map(|p| crate::msgs::geometry::PoseStamped {
                header: header.clone(),
                pose: pose_msg(p[0], p[1], 0.0),
            })
            .collect();
        publish(pp, crate::msgs::nav::Path { header, poses }, failures);
        eprintln!(
            "ros2-sim: published a path of {} poses at {t_s:.2} s",
            pts.len()
        );
        *sent += 1;
    }
}

fn publish_ring(
    ranges: &RangePubs,
    ring: &UltrasonicRing,
    pose: Pose2,
    world: &cwa_world::World,
    c: &Ros2Config,
    failures: &AtomicU64,
) {
    let rp = ring.params();
    let range_of = |i: usize| -> Range {
        Range {
            header: Header::now(&format!("sonar_{i:02}")),
            radiation_type: 0,
            field_of_view: rp.beam_width_deg.to_radians() as f32,
            min_range: rp.min_range_m as f32,
            max_range: rp.max_range_m as f32,
            range: ring.readings()[i]
                .range_m()
                .map_or(f32::INFINITY, |r| r as f32),
            variance: 0.0,
        }
    };
    match ranges {
        RangePubs::Jazzy(pubs) => {
            for (i, p) in pubs.iter().enumerate() {
                publish(p, range_of(i), failures);
            }
        }
        RangePubs::Humble(pubs) => {
            for (i, p) in pubs.iter().enumerate() {
                publish(p, range_of(i).into(), failures);
            }
        }
        RangePubs::Scan(p) => {
            // 360 rays, 1° apart, from the VCP.
            let n = 360;
            let max = rp.max_range_m + rp.mount_radius_m;
            let ranges = (0..n)
                .map(|k| {
                    let a = pose.heading_rad - std::f64::consts::PI
                        + std::f64::consts::TAU * k as f64 / n as f64;
                    let dir = cwa_path::Vec2::new(a.cos(), a.sin());
                    world
                        .ray_cast(pose.position_in_world(), dir, max)
                        .map_or(f32::INFINITY, |r| r as f32)
                })
                .collect();
            publish(
                p,
                LaserScan {
                    header: Header::now(&c.frames.base),
                    angle_min: -std::f32::consts::PI,
                    angle_max: std::f32::consts::PI * (1.0 - 2.0 / n as f32),
                    angle_increment: std::f32::consts::TAU / n as f32,
                    time_increment: 0.0,
                    scan_time: (1.0 / rp.update_hz) as f32,
                    range_min: 0.0,
                    range_max: max as f32,
                    ranges,
                    intensities: Vec::new(),
                },
                failures,
            );
        }
        RangePubs::None => {}
    }
}
