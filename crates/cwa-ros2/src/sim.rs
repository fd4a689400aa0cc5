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

use crate::config::{Distro, Ros2Config, SonarSource};
use crate::convert::{command_from_twist, pose_msg};
use crate::dds::{publish, take, types, Publisher, RosNode, Subscription};
use crate::error::Ros2Error;
use crate::msgs::geometry::{
    PoseWithCovariance, Twist, TwistStamped, TwistWithCovariance, Vector3,
};
use crate::msgs::nav::Odometry;
use crate::msgs::sensor::{Joy, LaserScan, Range, RangeHumble};
use crate::msgs::Header;
use cwa_control::{Command, Pose2};
use cwa_link::input::script::{AtEnd, Script};
use cwa_sim::Scenario;
use cwa_world::UltrasonicRing;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The physics step, s.
pub const SIM_DT_S: f64 = 0.01;

/// A command older than this is not followed, s.
pub const CMD_TIMEOUT_S: f64 = 0.5;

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
    /// The pose at the end.
    pub pose: Pose2,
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

/// Runs the simulator (see the module docs).
pub fn run_sim(s: SimSetup) -> Result<SimOutcome, Ros2Error> {
    let c = &s.config;
    let t = &c.topics;
    if !(s.odom_hz.is_finite() && (1.0..=100.0).contains(&s.odom_hz)) {
        return Err(Ros2Error::Config {
            field: "--odom-hz".into(),
            message: format!("must be in [1, 100], got {}", s.odom_hz),
        });
    }
    let mut node = RosNode::new(c, &format!("{}_sim", c.node_name))?;
    let (rel, srel) = (c.qos.reliable, c.qos.sensors_reliable);
    let cmd = if c.twist_stamped {
        CmdSub::Stamped(node.subscription(&t.cmd_vel, types::TWIST_STAMPED, rel)?)
    } else {
        CmdSub::Plain(node.subscription(&t.cmd_vel, types::TWIST, rel)?)
    };
    let odom_pub: Publisher<Odometry> = node.publisher(&t.odom, types::ODOMETRY, srel)?;
    let path_pub: Option<Publisher<crate::msgs::nav::Path>> = if s.paths.is_empty() {
        None
    } else {
        Some(node.publisher(&t.set_guide_path, types::PATH, rel)?)
    };
    let mut paths_sent = 0usize;
    let joy_pub: Option<Publisher<Joy>> = match &s.joy_script {
        Some(_) => Some(node.publisher(&t.joy, types::JOY, srel)?),
        None => None,
    };
    let sc = &s.scenario;
    let world = sc.world().clone();
    let ring_params = sc.sensors();
    let names: Vec<String> = (0..ring_params.count)
        .map(|i| format!("{}{i:02}", t.range_prefix))
        .collect();
    let ranges = match (c.sonar, c.distro, world.is_empty()) {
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
    };
    let mut ring = UltrasonicRing::new(ring_params).map_err(|e| Ros2Error::Config {
        field: "sensors".into(),
        message: e.to_string(),
    })?;
    let p = sc.params();
    let failures = AtomicU64::new(0);
    let bad = AtomicU64::new(0);
    let mut pose = sc.start();
    let mut command = Command::default();
    let mut command_at: Option<Instant> = None;
    let mut out = SimOutcome {
        steps: 0,
        commands: 0,
        commands_refused: 0,
        pose,
    };
    let started = Instant::now();
    let odom_every = (1.0 / (s.odom_hz * SIM_DT_S)).round().max(1.0) as u64;
    let joy_every = s.joy_script.as_ref().map_or(1, |j| {
        (1.0 / (j.rate_hz * SIM_DT_S)).round().max(1.0) as u64
    });
    loop {
        let k = out.steps;
        let t_s = k as f64 * SIM_DT_S;
        if s.stop.load(Ordering::Relaxed) || s.duration_s.is_some_and(|d| t_s >= d) {
            break;
        }
        // The latest cmd_vel.
        let mut on = |tw: &Twist, out: &mut SimOutcome| match command_from_twist(tw) {
            Ok(cm) => {
                command = cm;
                command_at = Some(Instant::now());
                out.commands += 1;
            }
            Err(e) => {
                out.commands_refused += 1;
                if out.commands_refused <= 5 {
                    eprintln!("ros2-sim: cmd_vel ignored ({e})");
                }
            }
        };
        match &cmd {
            CmdSub::Plain(sub) => {
                while let Some(m) = take(sub, &bad) {
                    on(&m, &mut out);
                }
            }
            CmdSub::Stamped(sub) => {
                while let Some(m) = take(sub, &bad) {
                    on(&m.twist, &mut out);
                }
            }
        }
        let fresh = command_at.is_some_and(|at| at.elapsed().as_secs_f64() <= CMD_TIMEOUT_S);
        let applied = if fresh { command } else { Command::default() };
        if k % odom_every == 0 {
            let header = Header::now(&c.frames.odom);
            publish(
                &odom_pub,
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
                },
                &failures,
            );
        }
        if ring.update(t_s, &world, pose.position_in_world(), pose.heading_rad) {
            publish_ring(&ranges, &ring, pose, &world, c, &failures);
        }
        if let (Some(j), Some(jp)) = (&s.joy_script, &joy_pub) {
            if k % joy_every == 0 {
                let (fx, fy) = if t_s < j.duration_s {
                    Some(j.at(t_s))
                } else {
                    match j.at_end {
                        AtEnd::Neutral => Some((0.0, 0.0)),
                        AtEnd::Hold => Some(j.at(j.duration_s)),
                        AtEnd::Silent | AtEnd::Disconnect => None,
                    }
                }
                .map_or((f64::NAN, f64::NAN), |v| v);
                if fx.is_finite() {
                    let map = &c.joy;
                    let n = map.axis_forward.max(map.axis_sideways) + 1;
                    let mut axes = vec![0.0f32; n];
                    axes[map.axis_forward] = (fx / p.stick.fx_max * map.scale_forward) as f32;
                    axes[map.axis_sideways] = (fy / p.stick.fy_max * map.scale_sideways) as f32;
                    let mut buttons = vec![0i32; (map.deadman_button.max(0) + 1) as usize];
                    if map.deadman_button >= 0 {
                        buttons[map.deadman_button as usize] = 1;
                    }
                    publish(
                        jp,
                        Joy {
                            header: Header::now(&c.frames.base),
                            axes,
                            buttons,
                        },
                        &failures,
                    );
                }
            }
        }
        if let Some(pp) = &path_pub {
            while let Some((at, pts)) = s.paths.get(paths_sent) {
                if *at > t_s {
                    break;
                }
                let header = Header::now(&c.frames.odom);
                let poses = pts
                    .iter()
                    .map(|p| crate::msgs::geometry::PoseStamped {
                        header: header.clone(),
                        pose: pose_msg(p[0], p[1], 0.0),
                    })
                    .collect();
                publish(pp, crate::msgs::nav::Path { header, poses }, &failures);
                eprintln!(
                    "ros2-sim: published a path of {} poses at {t_s:.2} s",
                    pts.len()
                );
                paths_sent += 1;
            }
        }
        pose = cwa_sim::unicycle::integrate(pose, applied, SIM_DT_S);
        out.steps += 1;
        out.pose = pose;
        // Absolute deadlines: step k + 1 at its time.
        let next = started + Duration::from_secs_f64((k + 1) as f64 * SIM_DT_S);
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    Ok(out)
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
