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
//! A `cmd_vel` older than 0.5 s on the loop's clock, or with a non-finite
//! value, is not followed: the simulated base stops, as a real one would.
//!
//! The loop is [`SimLoop`], one step at a time on the clock `k·dt`, on a
//! [`Base`] as every loop is ([`sim_base`]) and on its ports
//! ([`SimPorts`]): ROS 2 in [`run_sim`] (paced on absolute deadlines),
//! memory in a test (no network). It runs no tick: it is the robot that
//! the one loop body round the tick (`cwa_runtime::drive`, in `cwa
//! ros2`'s live loop) drives.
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
use cwa_scenario::Scenario;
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

    /// Hands each `cmd_vel` message that has come to `f`, oldest first.
    fn take_commands(&self, bad: &AtomicU64, f: &mut dyn FnMut(&Twist)) {
        match &self.cmd {
            CmdSub::Plain(sub) => {
                while let Some(m) = take(sub, bad) {
                    f(&m);
                }
            }
            CmdSub::Stamped(sub) => {
                while let Some(m) = take(sub, bad) {
                    f(&m.twist);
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
    /// When it came on the loop's clock, s (`None`: none yet).
    at_s: Option<f64>,
}

impl LatestCommand {
    /// Takes one `cmd_vel` come by `now_s` on the loop's clock: a good one
    /// is followed from now on, a non-finite one refused (and reported,
    /// the first five); both counted in `out`.
    fn take(&mut self, tw: &Twist, now_s: f64, out: &mut SimOutcome) {
        match command_from_twist(tw) {
            Ok(cm) => {
                self.command = cm;
                self.at_s = Some(now_s);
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

    /// The command to apply at `now_s` on the loop's clock: the latest, if
    /// it is at most [`CMD_TIMEOUT_S`] old; else rest.
    fn applied(&self, now_s: f64) -> Command {
        let fresh = self.at_s.is_some_and(|at| now_s - at <= CMD_TIMEOUT_S);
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

/// Where `cwa ros2-sim`'s loop ([`SimLoop`]) takes its commands from and
/// where its messages go: ROS 2 in [`run_sim`], memory in a test (no
/// network).
pub trait SimPorts {
    /// Hands each `cmd_vel` come since the last call to `take`, oldest
    /// first.
    fn commands(&mut self, take: &mut dyn FnMut(&Twist));
    /// Publishes the odometry at `odom_pose` (in `odom`) moving as
    /// `applied`, at `t_s`, the true pose being `pose` (in `map`: what a
    /// localiser's `map → odom` corrects the odometry to).
    fn odometry(&mut self, t_s: f64, pose: Pose2, odom_pose: Pose2, applied: Command);
    /// Publishes the ring's new readings, taken at `pose`.
    fn ring(&mut self, ring: &UltrasonicRing, pose: Pose2);
    /// Publishes what falls due at step `k`, time `t_s`, beside the plant
    /// (the scripted `Joy`, the paths to send). Default: nothing.
    fn due(&mut self, _k: u64, _t_s: f64) {}
}

/// The simulator's base without `contact_stop`: the unicycle integrated
/// exactly as commanded (`v`, `ω`, no wheel limit), through obstacles.
#[derive(Debug, Clone, Copy)]
pub struct UnicycleBase {
    pose: Pose2,
}

impl UnicycleBase {
    /// The unicycle at `pose`.
    pub fn at(pose: Pose2) -> Self {
        Self { pose }
    }
}

impl Base for UnicycleBase {
    fn apply(
        &mut self,
        command: Command,
        _wheels: cwa_control::WheelSpeeds,
        dt_s: f64,
    ) -> Result<(), cwa_runtime::BaseError> {
        self.pose = cwa_sim::unicycle::integrate(self.pose, command, dt_s);
        Ok(())
    }

    fn odometry(&mut self) -> Result<Pose2, cwa_runtime::BaseError> {
        Ok(self.pose)
    }
}

/// The base `cwa ros2-sim` drives for `s`: the simulator's own
/// ([`cwa_sim::plant::SimBase`], the wheels' limits, the chair stopped at
/// contact) with `contact_stop`, else the unicycle ([`UnicycleBase`]).
pub fn sim_base(s: &SimSetup) -> Box<dyn Base> {
    if s.contact_stop {
        Box::new(cwa_sim::plant::SimBase::of(&s.scenario))
    } else {
        Box::new(UnicycleBase::at(s.scenario.start()))
    }
}

/// `cwa ros2-sim`'s loop, one step of [`SIM_DT_S`] at a time, on its base
/// (a [`Base`], as every loop's) and its ports ([`SimPorts`]), on the
/// clock `k·dt` (its pacing is the caller's: [`run_sim`] waits for
/// absolute deadlines). It runs no tick: it is the robot the controller
/// drives (`cwa ros2`, whose loop is the one body round the tick,
/// `cwa_runtime::drive`). Each step: the `cmd_vel` come in, the pose
/// gathered from the base, the odometry published at `odom_hz`, the ring
/// read and published when it updates, what else is due published, the
/// latest fresh command applied to the base, contact.
pub struct SimLoop<'a> {
    s: &'a SimSetup,
    base: &'a mut dyn Base,
    ring: UltrasonicRing,
    world: cwa_world::World,
    footprint: cwa_world::Footprint,
    geometry: cwa_control::ChairGeometry,
    latest: LatestCommand,
    odom_pose: Pose2,
    odom_every: u64,
    out: SimOutcome,
}

impl<'a> SimLoop<'a> {
    /// The loop of `s` on `base` (at the scenario's start): the odometry
    /// rate checked (`--odom-hz` in [1, 100]), the localiser's and the
    /// ring's settings.
    pub fn new(s: &'a SimSetup, base: &'a mut dyn Base) -> Result<Self, Ros2Error> {
        check_odom_hz(s.odom_hz)?;
        if let Some(l) = &s.localiser {
            l.validate()?;
        }
        let sc = &s.scenario;
        let world = sc.world().clone();
        let mut ring = UltrasonicRing::new(sc.sensors()).map_err(|e| Ros2Error::Config {
            field: "sensors".into(),
            message: e.to_string(),
        })?;
        ring.reserve_for(&world);
        let pose = base.odometry().map_err(Ros2Error::Base)?;
        Ok(Self {
            s,
            base,
            ring,
            world,
            footprint: sc.footprint(),
            geometry: sc.geometry(),
            latest: LatestCommand::default(),
            odom_pose: pose,
            odom_every: steps_between(s.odom_hz),
            out: SimOutcome::at_start(pose, pose),
        })
    }

    /// Runs step `k = steps so far` at `t = k·dt` on `ports`, unless the
    /// run is over (`stop` set, or `duration_s` reached): `false` then. A
    /// step the base refuses ends the run with [`Ros2Error::Base`] (the
    /// robot has no supervisor to take the fault: its controller sees its
    /// odometry stop).
    pub fn step(&mut self, ports: &mut dyn SimPorts) -> Result<bool, Ros2Error> {
        let s = self.s;
        let k = self.out.steps;
        let t_s = k as f64 * SIM_DT_S;
        if s.stop.load(Ordering::Relaxed) || s.duration_s.is_some_and(|d| t_s >= d) {
            return Ok(false);
        }
        // The latest cmd_vel.
        let (latest, out) = (&mut self.latest, &mut self.out);
        ports.commands(&mut |tw| latest.take(tw, t_s, out));
        let applied = self.latest.applied(t_s);
        // Gather: the pose, the odometry, the ring.
        let pose = self.base.odometry().map_err(Ros2Error::Base)?;
        if k % self.odom_every == 0 {
            ports.odometry(t_s, pose, self.odom_pose, applied);
        }
        if k % 10 == 0 {
            self.out
                .measure(s.scenario.path(), &self.world, &self.footprint, pose);
        }
        if self
            .ring
            .update(t_s, &self.world, pose.position_in_world(), pose.heading_rad)
        {
            ports.ring(&self.ring, pose);
        }
        ports.due(k, t_s);
        // Apply, then contact.
        let wheels = self
            .geometry
            .wheel_speeds(applied.v_mps, applied.omega_radps);
        self.base
            .apply(applied, wheels, SIM_DT_S)
            .map_err(Ros2Error::Base)?;
        let pose = self.base.odometry().map_err(Ros2Error::Base)?;
        if self.base.contact() {
            self.out.contact(pose, t_s);
        }
        self.odom_pose = match &s.localiser {
            None => pose,
            Some(l) => cwa_sim::unicycle::integrate(self.odom_pose, l.distort(applied), SIM_DT_S),
        };
        self.out.record_step(pose, self.odom_pose);
        Ok(true)
    }

    /// What the run did so far.
    pub fn outcome(&self) -> SimOutcome {
        self.out
    }
}

/// The ROS 2 side of `cwa ros2-sim`: its node, and what it publishes
/// beside the plant (the scripted `Joy`, the paths).
struct RosPorts<'a> {
    io: SimIo,
    s: &'a SimSetup,
    params: EpcParams,
    joy_every: u64,
    paths_sent: usize,
    failures: AtomicU64,
    bad: AtomicU64,
}

impl SimPorts for RosPorts<'_> {
    fn commands(&mut self, take: &mut dyn FnMut(&Twist)) {
        self.io.take_commands(&self.bad, take);
    }

    fn odometry(&mut self, t_s: f64, pose: Pose2, odom_pose: Pose2, applied: Command) {
        publish_odometry(
            &self.io,
            self.s,
            t_s,
            pose,
            odom_pose,
            applied,
            &self.failures,
        );
    }

    fn ring(&mut self, ring: &UltrasonicRing, pose: Pose2) {
        let (c, world) = (&self.s.config, self.s.scenario.world());
        publish_ring(&self.io.ranges, ring, pose, world, c, &self.failures);
    }

    fn due(&mut self, k: u64, t_s: f64) {
        let c = &self.s.config;
        if let (Some(j), Some(jp)) = (&self.s.joy_script, &self.io.joy) {
            if k % self.joy_every == 0 {
                if let Some(joy) = scripted_joy(j, t_s, c, &self.params) {
                    publish(jp, joy, &self.failures);
                }
            }
        }
        if let Some(pp) = &self.io.path {
            publish_due_paths(
                pp,
                &self.s.paths,
                &mut self.paths_sent,
                t_s,
                c,
                &self.failures,
            );
        }
    }
}

/// Runs the simulator (see the module docs): [`SimLoop`] on its base
/// ([`sim_base`]) and ROS 2, one step every [`SIM_DT_S`] on absolute
/// deadlines.
pub fn run_sim(s: SimSetup) -> Result<SimOutcome, Ros2Error> {
    let c = &s.config;
    check_odom_hz(s.odom_hz)?;
    let sc = &s.scenario;
    if s.publish_map && sc.map().is_none() {
        return Err(Ros2Error::Config {
            field: "--publish-map".into(),
            message: "the scenario's world has no map ([world] map)".into(),
        });
    }
    let io = SimIo::new(&s, sc.sensors().count, sc.world().is_empty())?;
    let mut base = sim_base(&s);
    let mut lp = SimLoop::new(&s, &mut *base)?;
    let mut ports = RosPorts {
        io,
        s: &s,
        params: sc.params(),
        joy_every: s
            .joy_script
            .as_ref()
            .map_or(1, |j| steps_between(j.rate_hz)),
        paths_sent: 0,
        failures: AtomicU64::new(0),
        bad: AtomicU64::new(0),
    };
    publish_latched(&ports.io, sc, c, &ports.failures);
    let started = Instant::now();
    while lp.step(&mut ports)? {
        // Absolute deadlines: step k + 1 at its time.
        let k = lp.outcome().steps;
        let next = started + Duration::from_secs_f64(k as f64 * SIM_DT_S);
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    Ok(lp.outcome())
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
