//! `cwa ros2`: the live loop with ROS 2 as its base, sensors and stick.
//!
//! A thread of its own (`cwa-ros2`) holds the DDS node. It takes every
//! message as it arrives and hands the loop what it needs through
//! lock-free slots: the chair's pose in the path's frame (`frames.path`:
//! the odometry's `odom → base_link` composed with `path → odom` from
//! `/tf` and `/tf_static`, [`crate::frames`]), the echoes from the `Range`
//! topics (or a `LaserScan`), the stick from `joy` (into the same input
//! slot the joystick link writes, so the safety rules are the same:
//! staleness, neutral, the switch-on inhibit). It publishes each command
//! on `cmd_vel` as the loop makes it, and at its rates the guide path, the
//! desired point, the error vector, the feedback force and the
//! diagnostics. The loop itself allocates nothing and never waits on DDS.
//!
//! Safety: a stale `joy` (older than `timeouts.joy_ms`, the loop's
//! staleness limit) or a released deadman brings the chair to rest at the
//! deceleration limit; so does a stale `odom` (older than
//! `timeouts.odom_ms`, or none yet: [`RosBase::stale`]), and a stale or
//! missing `path → odom` (its slowest `/tf` edge older than
//! `tf.stale_ms`; the diagnostics' `tf` names it). A message with a
//! non-finite value, a missing axis or a foreign frame is ignored, counted
//! in the diagnostics and reported on stderr. A `Path` on
//! `set_guide_path` is validated ([`crate::convert::path_from_msg`]): a bad
//! one is refused and reported and the old path kept; a good one replaces
//! the guide path as soon as the chair is at rest (a restart from the
//! current pose, as the GUI's).
//!
//! Maps and goals (docs/ROS2.md "Maps and goals"): a
//! `nav_msgs/OccupancyGrid` on `map` (transient local, as `map_server`
//! publishes it) in the path's frame becomes the planner's map (one in
//! another frame is refused and the old map kept); a
//! `geometry_msgs/PoseStamped` on `goal_pose` in the path's frame is
//! planned to from the chair's pose on the planning thread
//! ([`crate::goal_planner`]), and the planned path replaces the guide
//! path as a `set_guide_path` one does (at rest). A refusal (no map, the
//! goal occupied, no way found, …) is reported with its reason on
//! stderr and in the diagnostics, and the guide path kept.

use crate::config::{Distro, Ros2Config, SonarSource};
use crate::convert::{
    echo_from_range, echoes_from_scan, path_from_msg, path_msg, pose_from_odometry, pose_msg,
    stick_from_joy, twist, vector_msg,
};
use crate::dds::{publish, take, types, Publisher, RosNode, Subscription};
use crate::error::Ros2Error;
use crate::frames::{same_frame, ChairFrames, TfHealth};
use crate::goal_planner::{goal_text, GoalPlanner, PlanOutcome, PoseSource};
use crate::map_convert::{goal_from_msg, grid_from_msg};
use crate::msgs::diagnostic::{level, DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::msgs::geometry::{PoseStamped, Twist, TwistStamped, Vector3Stamped};
use crate::msgs::geometry::{Transform, TransformStamped, Vector3};
use crate::msgs::nav::{OccupancyGrid as GridMsg, Odometry, Path};
use crate::msgs::sensor::{Joy, LaserScan, Range, RangeHumble};
use crate::msgs::tf::TfMessage;
use crate::msgs::Header;
use crate::tf_buffer::stamp_ns;
use cwa_control::{Command, Pose2, WheelSpeeds};
use cwa_path::GuidePath;
use cwa_runtime::live::{monotonic_ns, Answer, LiveState, Request, Shared, Slot};
use cwa_runtime::{Base, BaseError, Change, Sensors, SonarRanges, MAX_RECORDED_SENSORS};
use cwa_world::Echo;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, SyncSender};
use std::sync::Arc;
use std::time::Duration;

/// How long the node has to report ready after its thread starts.
const READY_WITHIN: Duration = Duration::from_secs(20);

/// The chair's latest pose in the path's frame.
#[derive(Debug, Clone, Copy)]
struct PoseFix {
    /// The pose.
    pose: Pose2,
    /// When its odometry came, ns on the monotonic clock.
    odom_ns: u64,
    /// Until when its transform is fresh, ns on the monotonic clock
    /// (`u64::MAX`: no `/tf` edge is involved).
    tf_fresh_until_ns: u64,
}

/// The pose slot (`None`: none yet).
type OdomSlot = Slot<Option<PoseFix>>;

/// The ring's latest ranges, each with when it came.
#[derive(Debug, Clone, Copy)]
struct StampedRanges {
    /// The ranges (NaN: no echo).
    ranges: SonarRanges,
    /// When each came, ns on the monotonic clock (0: never).
    received_ns: [u64; MAX_RECORDED_SENSORS],
}

impl Default for StampedRanges {
    fn default() -> Self {
        Self {
            ranges: SonarRanges::default(),
            received_ns: [0; MAX_RECORDED_SENSORS],
        }
    }
}

/// What the ROS thread counts (reported in the diagnostics).
#[derive(Debug, Default)]
pub struct Counters {
    /// `odom` messages refused.
    pub odom_refused: AtomicU64,
    /// Transforms refused (`/tf`, `/tf_static`).
    pub tf_refused: AtomicU64,
    /// `joy` messages refused.
    pub joy_refused: AtomicU64,
    /// `Range`/`LaserScan` messages refused.
    pub sonar_refused: AtomicU64,
    /// `set_guide_path` messages refused.
    pub path_refused: AtomicU64,
    /// Paths that replaced the guide path (from `set_guide_path` or
    /// planned).
    pub paths_applied: AtomicU64,
    /// Maps taken from `map`.
    pub maps_taken: AtomicU64,
    /// Maps refused (a foreign frame, a bad size, …).
    pub maps_refused: AtomicU64,
    /// Goals planned.
    pub goals_planned: AtomicU64,
    /// Goals refused (the message, or the plan).
    pub goals_refused: AtomicU64,
    /// Messages that did not deserialise.
    pub undecodable: AtomicU64,
    /// Writes that failed.
    pub publish_failures: AtomicU64,
    /// Commands the ROS thread could not take in time.
    pub commands_dropped: AtomicU64,
}

/// What the ROS thread and the loop's base and sensors share.
#[derive(Debug, Default)]
pub struct RosShared {
    odom: OdomSlot,
    sonar: Slot<StampedRanges>,
    /// The counters.
    pub counters: Counters,
}

/// The loop's base: odometry from `odom`, commands to `cmd_vel`.
pub struct RosBase {
    shared: Arc<RosShared>,
    start: Pose2,
    odom_timeout_ns: u64,
    commands: SyncSender<Command>,
    last: Option<PoseFix>,
}

impl Base for RosBase {
    fn apply(
        &mut self,
        command: Command,
        _wheels: WheelSpeeds,
        _dt_s: f64,
    ) -> Result<(), BaseError> {
        if self.commands.try_send(command).is_err() {
            self.shared
                .counters
                .commands_dropped
                .fetch_add(1, Ordering::Relaxed);
        }
        Ok(())
    }

    /// The latest pose in the path's frame; before the first, the
    /// scenario's start (the chair is then held at rest:
    /// [`RosBase::stale`]).
    fn odometry(&mut self) -> Result<Pose2, BaseError> {
        if let Some((Some(latest), _)) = self.shared.odom.try_read() {
            self.last = Some(latest);
        }
        Ok(self.last.map_or(self.start, |l| l.pose))
    }

    /// A restart starts from the robot's own odometry: nothing to set.
    fn reset_pose(&mut self, _pose: Pose2) -> Result<(), BaseError> {
        Ok(())
    }

    fn stale(&mut self) -> bool {
        match self.last {
            None => true,
            Some(f) => {
                let now = monotonic_ns();
                now.saturating_sub(f.odom_ns) > self.odom_timeout_ns || now > f.tf_fresh_until_ns
            }
        }
    }
}

/// The loop's sensors: the ring's echoes from the `Range` topics (or the
/// scan); a sensor not heard for `timeouts.sonar_ms` reads no echo.
pub struct RosSensors {
    shared: Arc<RosShared>,
    source: SonarSource,
    timeout_ns: u64,
    latest: StampedRanges,
    readings: Vec<Echo>,
}

impl Sensors for RosSensors {
    fn read(&mut self, _t_s: f64, _pose: Pose2) -> Option<&[Echo]> {
        if self.source == SonarSource::None {
            return None;
        }
        let now = monotonic_ns();
        if let Some((latest, _)) = self.shared.sonar.try_read() {
            self.latest = latest;
        }
        let a = &self.latest;
        for (i, e) in self.readings.iter_mut().enumerate() {
            *e = match i < a.ranges.count {
                true => {
                    let (r, t) = (a.ranges.ranges_m[i], a.received_ns[i]);
                    if r.is_finite() && t > 0 && now.saturating_sub(t) <= self.timeout_ns {
                        Echo::Range(r)
                    } else {
                        Echo::NoEcho
                    }
                }
                false => Echo::NoEcho,
            };
        }
        Some(&self.readings)
    }
}

/// The running ROS side: join it after the loop has stopped.
pub struct NodeHandle {
    thread: std::thread::JoinHandle<()>,
    /// The counters.
    pub shared: Arc<RosShared>,
}

impl NodeHandle {
    /// Waits for the ROS thread (it ends once the loop has dropped its
    /// base, after a last zero command).
    pub fn join(self) {
        let _ = self.thread.join();
    }
}

/// What the node is given.
pub struct NodeSetup {
    /// The settings.
    pub config: Ros2Config,
    /// The guide path at the start.
    pub path: Arc<GuidePath>,
    /// The pose before the first `odom`.
    pub start: Pose2,
    /// The ring's sensors (for the `Range` topics and the scan's sectors).
    pub ring: cwa_world::RingParams,
    /// The stick's full scale.
    pub fx_max: f64,
    /// The stick's full scale sideways.
    pub fy_max: f64,
    /// The driver's session the joy topic writes under (its claim of the
    /// driver's seat).
    pub session: u64,
    /// The seat, through which the joy topic writes the loop's input slot.
    pub driver: Arc<cwa_runtime::live::Driver>,
    /// The loop's slots.
    pub shared: Arc<Shared>,
    /// The loop's requests (path replacement).
    pub requests: Sender<Request>,
    /// The chair's footprint, for planning goals.
    pub footprint: cwa_world::Footprint,
    /// The chair's limits: the planned path's curvature bound defaults to
    /// `ω_max / v_max`.
    pub limits: cwa_control::ChairLimits,
}

/// Starts the ROS side: the node, its subscriptions and publishers (an
/// error here, before the loop runs, names what could not be made), and
/// returns the loop's base and sensors.
pub fn start(setup: NodeSetup) -> Result<(RosBase, RosSensors, NodeHandle), Ros2Error> {
    let c = &setup.config;
    if setup.ring.count > MAX_RECORDED_SENSORS {
        return Err(Ros2Error::Config {
            field: "sensors.count".into(),
            message: format!("at most {MAX_RECORDED_SENSORS} sensors"),
        });
    }
    let rs = Arc::new(RosShared::default());
    let (cmd_tx, cmd_rx) = std::sync::mpsc::sync_channel::<Command>(16);
    let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<(), Ros2Error>>();
    let base = RosBase {
        shared: rs.clone(),
        start: setup.start,
        odom_timeout_ns: (c.timeouts.odom_ms * 1e6) as u64,
        commands: cmd_tx,
        last: None,
    };
    let sensors = RosSensors {
        shared: rs.clone(),
        source: c.sonar,
        timeout_ns: (c.timeouts.sonar_ms * 1e6) as u64,
        latest: StampedRanges::default(),
        readings: vec![Echo::NoEcho; setup.ring.count],
    };
    let params = c
        .plan
        .params(setup.limits.omega_max_radps, setup.limits.v_max_mps)?;
    let planner = GoalPlanner::spawn(setup.footprint, params, pose_source(&rs, c))?;
    let rs2 = rs.clone();
    let thread = std::thread::Builder::new()
        .name("cwa-ros2".into())
        .spawn(move || match Io::new(&setup) {
            Err(e) => {
                let _ = ready_tx.send(Err(e));
            }
            Ok(io) => {
                let _ = ready_tx.send(Ok(()));
                io.run(setup, rs2, cmd_rx, planner);
            }
        })
        .map_err(Ros2Error::Thread)?;
    match ready_rx.recv_timeout(READY_WITHIN) {
        Ok(Ok(())) => Ok((base, sensors, NodeHandle { thread, shared: rs })),
        Ok(Err(e)) => Err(e),
        Err(_) => Err(Ros2Error::NotStarted {
            within_s: READY_WITHIN.as_secs(),
        }),
    }
}

/// The chair's pose in the path's frame for the planner: the latest, if
/// its odometry is at most `timeouts.odom_ms` old and its `path → odom`
/// fresh; else why not.
fn pose_source(rs: &Arc<RosShared>, c: &Ros2Config) -> PoseSource {
    let rs = rs.clone();
    let odom_timeout_ns = (c.timeouts.odom_ms * 1e6) as u64;
    let edge = format!("{} → {}", c.frames.path, c.frames.odom);
    Box::new(move || match rs.odom.read() {
        Some((Some(f), _)) => {
            let now = monotonic_ns();
            let age_ns = now.saturating_sub(f.odom_ns);
            if age_ns > odom_timeout_ns {
                Err(format!(
                    "the odometry is {:.0} ms old",
                    age_ns as f64 * 1e-6
                ))
            } else if now > f.tf_fresh_until_ns {
                Err(format!("{edge} is stale"))
            } else {
                Ok(f.pose)
            }
        }
        Some((None, _)) => Err("no odometry in the map yet".into()),
        None => Err("the pose could not be read".into()),
    })
}

enum CmdPub {
    Plain(Publisher<Twist>),
    Stamped(Publisher<TwistStamped>),
}

enum RangeSubs {
    Jazzy(Vec<Subscription<Range>>),
    Humble(Vec<Subscription<RangeHumble>>),
}

/// The node's publishers and subscriptions.
struct Io {
    _node: RosNode,
    cmd: CmdPub,
    guide_path: Publisher<Path>,
    desired: Publisher<PoseStamped>,
    lateral: Publisher<Vector3Stamped>,
    feedback: Publisher<Vector3Stamped>,
    diagnostics: Publisher<DiagnosticArray>,
    odom: Subscription<Odometry>,
    tf: Subscription<TfMessage>,
    tf_static: Subscription<TfMessage>,
    /// `/tf`, with `tf.publish_odom_to_base`.
    tf_out: Option<Publisher<TfMessage>>,
    joy: Subscription<Joy>,
    ranges: RangeSubs,
    scan: Option<Subscription<LaserScan>>,
    set_path: Subscription<Path>,
    map: Subscription<GridMsg>,
    goal: Subscription<PoseStamped>,
}

impl Io {
    fn new(s: &NodeSetup) -> Result<Self, Ros2Error> {
        let c = &s.config;
        let t = &c.topics;
        let mut node = RosNode::new(c, &c.node_name)?;
        let (rel, srel) = (c.qos.reliable, c.qos.sensors_reliable);
        let cmd = if c.twist_stamped {
            CmdPub::Stamped(node.publisher(&t.cmd_vel, types::TWIST_STAMPED, rel)?)
        } else {
            CmdPub::Plain(node.publisher(&t.cmd_vel, types::TWIST, rel)?)
        };
        let names: Vec<String> = (0..s.ring.count)
            .map(|i| format!("{}{i:02}", t.range_prefix))
            .collect();
        let ranges = match (c.sonar, c.distro) {
            (SonarSource::Ranges, Distro::Jazzy) => RangeSubs::Jazzy(
                names
                    .iter()
                    .map(|n| node.subscription(n, types::RANGE, srel))
                    .collect::<Result<_, _>>()?,
            ),
            (SonarSource::Ranges, Distro::Humble) => RangeSubs::Humble(
                names
                    .iter()
                    .map(|n| node.subscription(n, types::RANGE, srel))
                    .collect::<Result<_, _>>()?,
            ),
            _ => RangeSubs::Jazzy(Vec::new()),
        };
        Ok(Self {
            cmd,
            guide_path: node.publisher(&t.guide_path, types::PATH, rel)?,
            desired: node.publisher(&t.desired_pose, types::POSE_STAMPED, rel)?,
            lateral: node.publisher(&t.lateral_error, types::VECTOR3_STAMPED, rel)?,
            feedback: node.publisher(&t.feedback_force, types::VECTOR3_STAMPED, rel)?,
            diagnostics: node.publisher(&t.diagnostics, types::DIAGNOSTIC_ARRAY, rel)?,
            odom: node.subscription(&t.odom, types::ODOMETRY, srel)?,
            tf: node.tf_subscription(&t.tf, false)?,
            tf_static: node.tf_subscription(&t.tf_static, true)?,
            tf_out: match c.tf.publish_odom_to_base {
                true => Some(node.tf_publisher(&t.tf, false)?),
                false => None,
            },
            joy: node.subscription(&t.joy, types::JOY, srel)?,
            ranges,
            scan: match c.sonar {
                SonarSource::Scan => Some(node.subscription(&t.scan, types::LASER_SCAN, srel)?),
                _ => None,
            },
            set_path: node.subscription(&t.set_guide_path, types::PATH, rel)?,
            map: node.latched_subscription(&t.map, types::OCCUPANCY_GRID)?,
            goal: node.subscription(&t.goal_pose, types::POSE_STAMPED, rel)?,
            _node: node,
        })
    }

    fn publish_command(&self, c: Command, base_frame: &str, failures: &AtomicU64) {
        match &self.cmd {
            CmdPub::Plain(p) => publish(p, twist(c), failures),
            CmdPub::Stamped(p) => publish(
                p,
                TwistStamped {
                    header: Header::now(base_frame),
                    twist: twist(c),
                },
                failures,
            ),
        }
    }

    /// The ROS thread's loop: each round publishes the loop's commands,
    /// takes the messages that have come (odometry, stick, sonar, guide
    /// paths), offers a waiting path to the loop, and publishes the guide
    /// path and the state when due. Ends once the loop has ended.
    fn run(
        self,
        s: NodeSetup,
        rs: Arc<RosShared>,
        commands: Receiver<Command>,
        planner: GoalPlanner,
    ) {
        let c = &s.config;
        let k = &rs.counters;
        let mut state = RunState::new(&s, planner);
        loop {
            // Commands first: published as the loop makes them.
            if !self.publish_commands(&commands, &c.frames.base, &k.publish_failures) {
                return;
            }
            self.take_tf(k, &mut state.frames);
            self.take_odom(c, &rs, &mut state);
            self.take_joy(&s, k);
            let from_ranges = self.take_ranges(k, &mut state.sonar);
            let from_scan = self.take_scan(&s.ring, k, &mut state);
            if from_ranges || from_scan {
                rs.sonar.write(state.sonar);
            }
            self.take_paths(c, k, &mut state);
            self.take_map(c, k, &mut state);
            self.take_goals(c, k, &mut state);
            state.poll_plans(k);
            state.poll_pending(&s.requests, k);
            self.publish_due(&s, &rs, &mut state);
        }
    }

    /// Publishes the commands the loop has made, waiting up to 1 ms for
    /// the first; `false` once the loop has ended (after a last zero
    /// command).
    fn publish_commands(
        &self,
        commands: &Receiver<Command>,
        base_frame: &str,
        failures: &AtomicU64,
    ) -> bool {
        match commands.recv_timeout(Duration::from_millis(1)) {
            Ok(cmd) => {
                self.publish_command(cmd, base_frame, failures);
                while let Ok(cmd) = commands.try_recv() {
                    self.publish_command(cmd, base_frame, failures);
                }
                true
            }
            Err(RecvTimeoutError::Timeout) => true,
            Err(RecvTimeoutError::Disconnected) => {
                // The loop has ended: a last zero command.
                self.publish_command(Command::default(), base_frame, failures);
                false
            }
        }
    }

    /// Takes the `/tf` and `/tf_static` messages into the buffer; a
    /// transform it refuses is reported.
    fn take_tf(&self, k: &Counters, frames: &mut ChairFrames) {
        for (sub, is_static, topic) in [
            (&self.tf, false, "tf"),
            (&self.tf_static, true, "tf_static"),
        ] {
            while let Some(m) = take(sub, &k.undecodable) {
                for t in &m.transforms {
                    if let Err(e) = frames.insert(t, is_static) {
                        refused(topic, &e.to_string(), &k.tf_refused);
                    }
                }
            }
        }
    }

    /// Takes the `odom` messages: each good pose, taken into the path's
    /// frame, goes to the loop's slot (stamped, with how long its
    /// transform stays fresh) and into `last_pose`; a bad one is refused;
    /// one that cannot be taken into the path's frame is not written (the
    /// chair goes stale) and the health says why. With
    /// `tf.publish_odom_to_base`, each good one is published on `/tf`.
    fn take_odom(&self, c: &Ros2Config, rs: &RosShared, state: &mut RunState) {
        let k = &rs.counters;
        while let Some(m) = take(&self.odom, &k.undecodable) {
            match pose_from_odometry(&m, &c.frames.odom) {
                Ok(p) => {
                    if let Some(out) = &self.tf_out {
                        publish(out, odom_to_base(c, &m, p), &k.publish_failures);
                    }
                    let now = stamp_ns(&crate::msgs::Time::now());
                    let (pose, health) =
                        state.frames.pose_in_path(p, stamp_ns(&m.header.stamp), now);
                    let fresh_for = health.usable_for_ns(state.frames.stale_ns);
                    state.set_health(health, c);
                    if let Ok(pose) = pose {
                        let odom_ns = monotonic_ns();
                        state.last_pose = pose;
                        rs.odom.write(Some(PoseFix {
                            pose,
                            odom_ns,
                            tf_fresh_until_ns: odom_ns.saturating_add(fresh_for),
                        }));
                    }
                }
                Err(e) => refused("odom", &e.to_string(), &k.odom_refused),
            }
        }
    }

    /// Takes the `joy` messages: each good stick goes to the loop's input
    /// slot under the driver's session; a bad one is refused.
    fn take_joy(&self, s: &NodeSetup, k: &Counters) {
        while let Some(m) = take(&self.joy, &k.undecodable) {
            match stick_from_joy(&m, &s.config.joy, s.fx_max, s.fy_max) {
                Ok(st) => {
                    s.driver.write(s.session, &s.shared, st, None);
                }
                Err(e) => refused("joy", &e.to_string(), &k.joy_refused),
            }
        }
    }

    /// Takes the `Range` messages into `sonar`, each sensor's range with
    /// when it came; whether any did.
    fn take_ranges(&self, k: &Counters, sonar: &mut StampedRanges) -> bool {
        let mut sonar_changed = false;
        let mut on_range = |i: usize, m: Range| match echo_from_range(&m) {
            Ok(e) => {
                sonar.ranges.ranges_m[i] = e.range_m().unwrap_or(f64::NAN);
                sonar.received_ns[i] = monotonic_ns();
                sonar_changed = true;
            }
            Err(e) => refused("sonar", &e.to_string(), &k.sonar_refused),
        };
        match &self.ranges {
            RangeSubs::Jazzy(subs) => {
                for (i, sub) in subs.iter().enumerate() {
                    while let Some(m) = take(sub, &k.undecodable) {
                        on_range(i, m);
                    }
                }
            }
            RangeSubs::Humble(subs) => {
                for (i, sub) in subs.iter().enumerate() {
                    while let Some(m) = take(sub, &k.undecodable) {
                        on_range(i, m.into());
                    }
                }
            }
        }
        sonar_changed
    }

    /// Takes the `LaserScan` messages (when the sonar is a scan) into
    /// `sonar`, the ring's sectors read through `scan_buf`; whether any
    /// did.
    ///
    /// A scan whose `frame_id` is neither empty nor `frames.base` is read
    /// through TF (`base → frame_id`); one whose frame is not known yet is
    /// refused.
    fn take_scan(&self, ring: &cwa_world::RingParams, k: &Counters, state: &mut RunState) -> bool {
        let mut sonar_changed = false;
        let (sonar, scan_buf) = (&mut state.sonar, &mut state.scan_buf);
        if let Some(sub) = &self.scan {
            while let Some(m) = take(sub, &k.undecodable) {
                let frame = &m.header.frame_id;
                let mount = match frame.is_empty() || same_frame(frame, &state.frames.base) {
                    true => None,
                    false => match state.frames.sensor_mount(frame) {
                        Ok(t) => Some(t),
                        Err(e) => {
                            refused("scan", &e.to_string(), &k.sonar_refused);
                            continue;
                        }
                    },
                };
                match echoes_from_scan(&m, ring, mount.as_ref(), scan_buf) {
                    Ok(()) => {
                        let now = monotonic_ns();
                        for (i, e) in scan_buf.iter().enumerate().take(MAX_RECORDED_SENSORS) {
                            sonar.ranges.ranges_m[i] = e.range_m().unwrap_or(f64::NAN);
                            sonar.received_ns[i] = now;
                        }
                        sonar_changed = true;
                    }
                    Err(e) => refused("scan", &e.to_string(), &k.sonar_refused),
                }
            }
        }
        sonar_changed
    }

    /// Takes the `set_guide_path` messages: a good path waits for the
    /// chair to stop (replacing one already waiting); a bad one is refused
    /// and the old path kept.
    fn take_paths(&self, c: &Ros2Config, k: &Counters, state: &mut RunState) {
        while let Some(m) = take(&self.set_path, &k.undecodable) {
            match path_from_msg(&m, &c.frames.path) {
                Ok(p) => {
                    eprintln!(
                        "ros2: a new guide path ({} poses, {:.2} m): it replaces the old one once the chair is at rest",
                        m.poses.len(),
                        p.length_m()
                    );
                    state.pending = Some(PendingPath {
                        path: Arc::new(p),
                        answer: None,
                        asked_ns: 0,
                        source: "set_guide_path",
                    });
                    state.path_note = "a new path is waiting for the chair to stop".into();
                }
                Err(e) => {
                    state.path_note = format!("the last path was refused: {e}");
                    refused("set_guide_path", &e.to_string(), &k.path_refused);
                }
            }
        }
    }

    /// Takes the `map` messages: one in the path's frame becomes the
    /// planner's map; a refused one (a foreign frame, a size that does not
    /// match its data, …) is reported and the old map kept.
    fn take_map(&self, c: &Ros2Config, k: &Counters, state: &mut RunState) {
        while let Some(m) = take(&self.map, &k.undecodable) {
            match grid_from_msg(&m, &c.frames.path) {
                Ok(g) => {
                    let note = format!(
                        "{} × {} cells of {:.3} m in '{}'",
                        g.width(),
                        g.height(),
                        g.resolution_m(),
                        c.frames.path
                    );
                    eprintln!("ros2: map: {note} taken for planning");
                    state.planner.set_map(g);
                    state.map_note = note;
                    state.has_map = true;
                    k.maps_taken.fetch_add(1, Ordering::Relaxed);
                }
                Err(e) => {
                    let kept = match state.has_map {
                        true => "the old map is kept",
                        false => "there is still no map",
                    };
                    state.map_note = format!("the last map was refused ({e}); {kept}");
                    refused("map", &format!("{e}; {kept}"), &k.maps_refused);
                }
            }
        }
    }

    /// Takes the `goal_pose` messages: a goal in the path's frame goes to
    /// the planning thread (replacing one still waiting); a bad one is
    /// refused and the guide path kept.
    fn take_goals(&self, c: &Ros2Config, k: &Counters, state: &mut RunState) {
        while let Some(m) = take(&self.goal, &k.undecodable) {
            match goal_from_msg(&m, &c.frames.path) {
                Ok(g) => {
                    let replaced = state.planner.ask(g);
                    eprintln!(
                        "ros2: goal_pose: planning {} from the chair's pose{}",
                        goal_text(&g),
                        if replaced {
                            " (it replaces a goal not yet planned)"
                        } else {
                            ""
                        }
                    );
                    state.plan_note = format!("planning {}", goal_text(&g));
                }
                Err(e) => {
                    state.plan_note =
                        format!("the last goal was refused ({e}); the guide path is kept");
                    refused(
                        "goal_pose",
                        &format!("{e}; the guide path is kept"),
                        &k.goals_refused,
                    );
                }
            }
        }
    }

    /// Publishes the guide path and the state when each is due (at
    /// `rates.path_hz` and `rates.state_hz`).
    fn publish_due(&self, s: &NodeSetup, rs: &RosShared, state: &mut RunState) {
        let c = &s.config;
        let k = &rs.counters;
        let now = std::time::Instant::now();
        if now >= state.next_path {
            state.next_path = now + state.path_every;
            publish(
                &self.guide_path,
                path_msg(&state.path, &c.frames.path, 0.05),
                &k.publish_failures,
            );
        }
        if now >= state.next_state {
            state.next_state = now + state.state_every;
            let health = state.frames.health(stamp_ns(&crate::msgs::Time::now()));
            state.set_health(health, c);
            if let Some(st) = s.shared.latest() {
                self.publish_state(c, &st, state, rs);
            }
        }
    }

    fn publish_state(&self, c: &Ros2Config, st: &LiveState, state: &RunState, rs: &RosShared) {
        let (path, path_note) = (&state.path, &state.path_note);
        let k = &rs.counters;
        let f = &k.publish_failures;
        let s_d = st.s_d_m.clamp(0.0, path.length_m());
        let d = path.position(s_d);
        let t = path.tangent(s_d);
        publish(
            &self.desired,
            PoseStamped {
                header: Header::now(&c.frames.path),
                pose: pose_msg(d.x, d.y, t.y.atan2(t.x)),
            },
            f,
        );
        publish(
            &self.lateral,
            vector_msg(&c.frames.path, st.pose.x_m - d.x, st.pose.y_m - d.y),
            f,
        );
        publish(
            &self.feedback,
            vector_msg(&c.frames.base, st.feedback[0], st.feedback[1]),
            f,
        );
        let lvl = match st.safety {
            cwa_runtime::Safety::Fault => level::ERROR,
            cwa_runtime::Safety::Ok if state.tf_health.usable() => level::OK,
            _ => level::WARN,
        };
        let mut message = format!("{} in {} mode", st.safety.as_str(), st.mode.as_str());
        if !state.tf_health.usable() {
            message = format!("{message}; {}", state.tf_note);
        }
        let kv = |key: &str, value: String| KeyValue {
            key: key.into(),
            value,
        };
        let n = |a: &AtomicU64| a.load(Ordering::Relaxed).to_string();
        publish(
            &self.diagnostics,
            DiagnosticArray {
                header: Header::now(&c.frames.base),
                status: vec![DiagnosticStatus {
                    level: lvl,
                    name: format!("{}: elastic path controller", c.node_name),
                    message,
                    hardware_id: "cwa".into(),
                    values: vec![
                        kv("safety", st.safety.as_str().into()),
                        kv("mode", st.mode.as_str().into()),
                        kv("v_mps", format!("{:.4}", st.command.v_mps)),
                        kv("omega_radps", format!("{:.4}", st.command.omega_radps)),
                        kv("lateral_error_m", format!("{:.4}", st.lateral_error_m)),
                        kv("s_d_m", format!("{:.4}", st.s_d_m)),
                        kv(
                            "stick_age_ms",
                            st.age_ms.map_or("none".into(), |a| format!("{a:.1}")),
                        ),
                        kv("loop_rate_hz", format!("{:.1}", st.rate_hz)),
                        kv("loop_overruns", st.overruns.to_string()),
                        kv("guide_path", path_note.to_string()),
                        kv("tf", state.tf_note.clone()),
                        kv("odom_refused", n(&k.odom_refused)),
                        kv("tf_refused", n(&k.tf_refused)),
                        kv("joy_refused", n(&k.joy_refused)),
                        kv("sonar_refused", n(&k.sonar_refused)),
                        kv("path_refused", n(&k.path_refused)),
                        kv("paths_applied", n(&k.paths_applied)),
                        kv("map", state.map_note.clone()),
                        kv("plan", state.plan_note.clone()),
                        kv("maps_taken", n(&k.maps_taken)),
                        kv("maps_refused", n(&k.maps_refused)),
                        kv("goals_planned", n(&k.goals_planned)),
                        kv("goals_refused", n(&k.goals_refused)),
                        kv("undecodable", n(&k.undecodable)),
                        kv("publish_failures", n(&k.publish_failures)),
                        kv("commands_dropped", n(&k.commands_dropped)),
                    ],
                }],
            },
            f,
        );
    }
}

/// What the ROS thread keeps from one round of its loop to the next.
struct RunState {
    /// The guide path in effect.
    path: Arc<GuidePath>,
    /// A path from `set_guide_path` waiting for the chair to stop.
    pending: Option<PendingPath>,
    /// The guide path's story, for the diagnostics.
    path_note: String,
    /// The planning thread.
    planner: GoalPlanner,
    /// Whether a map has been taken.
    has_map: bool,
    /// The map's story, for the diagnostics.
    map_note: String,
    /// The last goal's story (its plan's figures or its refusal), for
    /// the diagnostics.
    plan_note: String,
    /// The ring's latest ranges.
    sonar: StampedRanges,
    /// The scan's sectors, reused.
    scan_buf: Vec<Echo>,
    /// The latest pose in the path's frame (the scenario's start before
    /// the first).
    last_pose: Pose2,
    /// The transform buffer and the node's frames.
    frames: ChairFrames,
    /// How `path → odom` stands.
    tf_health: TfHealth,
    /// [`TfHealth::describe`] of it, for the diagnostics.
    tf_note: String,
    /// The state's period.
    state_every: Duration,
    /// The guide path's period.
    path_every: Duration,
    /// When the state is next due.
    next_state: std::time::Instant,
    /// When the guide path is next due.
    next_path: std::time::Instant,
}

impl RunState {
    /// The state at the start: the scenario's path and pose, no ranges,
    /// both publications due at once.
    fn new(s: &NodeSetup, planner: GoalPlanner) -> Self {
        let c = &s.config;
        let mut sonar = StampedRanges::default();
        sonar.ranges.count = s.ring.count;
        let state_every = Duration::from_secs_f64(1.0 / c.rates.state_hz);
        let path_every = Duration::from_secs_f64(1.0 / c.rates.path_hz);
        let (next_state, next_path) = (std::time::Instant::now(), std::time::Instant::now());
        Self {
            path: s.path.clone(),
            pending: None,
            path_note: String::from("the scenario's"),
            planner,
            has_map: false,
            map_note: String::from("none yet"),
            plan_note: String::from("no goal yet"),
            sonar,
            scan_buf: Vec::new(),
            last_pose: s.start,
            frames: ChairFrames::new(c),
            tf_health: TfHealth::NotNeeded,
            tf_note: String::from("none yet"),
            state_every,
            path_every,
            next_state,
            next_path,
        }
    }

    /// Takes the health of `path → odom`: reported on stderr when it
    /// becomes unusable (naming the transform) and when it recovers.
    fn set_health(&mut self, h: TfHealth, c: &Ros2Config) {
        let note = h.describe(&c.frames.path, &c.frames.odom);
        let was = std::mem::discriminant(&self.tf_health);
        if std::mem::discriminant(&h) != was {
            if h.usable() {
                eprintln!("ros2: tf: {note}");
            } else {
                eprintln!("ros2: tf: {note}: the chair is brought to rest");
            }
        }
        self.tf_health = h;
        self.tf_note = note;
    }

    /// The planning thread's outcomes: a planned path waits for the chair
    /// to stop (replacing any path waiting), a refusal keeps the guide
    /// path; each reported on stderr and in the diagnostics.
    fn poll_plans(&mut self, k: &Counters) {
        while let Some(o) = self.planner.try_outcome() {
            let d = o.describe();
            match o {
                PlanOutcome::Planned { planned, .. } => {
                    eprintln!(
                        "ros2: goal_pose: {d}; it replaces the guide path once the chair is at rest"
                    );
                    k.goals_planned.fetch_add(1, Ordering::Relaxed);
                    self.pending = Some(PendingPath {
                        path: Arc::new(planned.path),
                        answer: None,
                        asked_ns: 0,
                        source: "goal_pose (planned)",
                    });
                    self.path_note = "a planned path is waiting for the chair to stop".into();
                }
                PlanOutcome::Refused { .. } => {
                    eprintln!("ros2: goal_pose: {d}; the guide path is kept");
                    k.goals_refused.fetch_add(1, Ordering::Relaxed);
                }
            }
            self.plan_note = d;
        }
    }

    /// A waiting path: asked for again 100 ms after each refusal (the
    /// chair still moving) until the loop applies it; then it is the guide
    /// path, published at once.
    fn poll_pending(&mut self, requests: &Sender<Request>, k: &Counters) {
        if let Some(p) = self.pending.as_mut() {
            match p.poll(requests, self.last_pose) {
                Some(Ok(())) => {
                    self.path = p.path.clone();
                    self.path_note = format!("replaced from {}", p.source);
                    eprintln!(
                        "ros2: the guide path is replaced from {} ({:.2} m), and published",
                        p.source,
                        p.path.length_m()
                    );
                    self.pending = None;
                    k.paths_applied.fetch_add(1, Ordering::Relaxed);
                    self.next_path = std::time::Instant::now();
                }
                Some(Err(e)) => {
                    self.path_note = format!("a new path is waiting: {e}");
                }
                None => {}
            }
        }
    }
}

/// A guide path from `set_guide_path` waiting for the loop to take it.
struct PendingPath {
    path: Arc<GuidePath>,
    /// Where it came from, for the diagnostics.
    source: &'static str,
    answer: Option<std::sync::mpsc::Receiver<Answer>>,
    asked_ns: u64,
}

impl PendingPath {
    /// Asks the loop (again, 100 ms after a refusal) to restart on the
    /// path from `pose`; the loop's answer, once it has come.
    fn poll(&mut self, requests: &Sender<Request>, pose: Pose2) -> Option<Answer> {
        if let Some(rx) = &self.answer {
            return match rx.try_recv() {
                Ok(a) => {
                    self.answer = None;
                    Some(a)
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => None,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    self.answer = None;
                    None
                }
            };
        }
        let now = monotonic_ns();
        if now.saturating_sub(self.asked_ns) > 100_000_000 {
            self.asked_ns = now;
            let (r, rx) = Request::ask(Change::Restart {
                path: Some(self.path.clone()),
                pose,
            });
            if requests.send(r).is_ok() {
                self.answer = Some(rx);
            }
        }
        None
    }
}

/// `odom → base_link` of an odometry message (its pose `p`, stamped as
/// it), as a `/tf` message.
fn odom_to_base(c: &Ros2Config, m: &Odometry, p: Pose2) -> TfMessage {
    let child = match m.child_frame_id.is_empty() {
        true => c.frames.base.clone(),
        false => m.child_frame_id.clone(),
    };
    TfMessage {
        transforms: vec![TransformStamped {
            header: Header {
                stamp: m.header.stamp,
                frame_id: c.frames.odom.clone(),
            },
            child_frame_id: child,
            transform: Transform {
                translation: Vector3 {
                    x: p.x_m,
                    y: p.y_m,
                    z: 0.0,
                },
                rotation: crate::msgs::geometry::Quaternion::from_yaw(p.heading_rad),
            },
        }],
    }
}

/// Reports a refused message on stderr: the first five of a topic, then
/// every hundredth.
fn refused(topic: &str, why: &str, count: &AtomicU64) {
    let n = count.fetch_add(1, Ordering::Relaxed) + 1;
    if n <= 5 || n % 100 == 0 {
        eprintln!("ros2: {topic}: message ignored ({why}); {n} so far");
    }
}
