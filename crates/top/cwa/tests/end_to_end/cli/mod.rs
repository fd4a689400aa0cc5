//! The `cwa` binary, run as a user would, one file a subject: `sim`
//! and `demo` (`sim`), the help (`help`), `compare`, `tune`, `plot`,
//! `serve` and the main job (`serve`), `replay`, `joystick`, `bench`,
//! `path`, `stats`, `experiment`, and here the ROS 2 commands' settings
//! (kept in this module: `.ci/run` and docs/CI.md name
//! `cli::without_ros2`).

mod bench;
mod compare;
mod experiment;
mod help;
mod joystick;
mod path;
mod plot;
mod recording;
mod replay;
mod serve;
mod sim;
mod stats;
mod tune;

use crate::support;
use crate::support::{cwa, Run};

/// A test's own folder, `cwa-cli-NAME-…` (see [`support::Scratch`]).
fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("cli", name)
}

#[cfg(feature = "ros2")]
#[test]
fn ros2_settings_are_checked_before_any_dds_starts() {
    // Every case fails validation before a participant exists, so no DDS
    // traffic is sent (these run outside a network namespace).
    let fails = |args: &[&str], needle: &str| {
        let e = cwa().args(args).fails();
        assert!(e.contains(needle), "{args:?}: {e}");
        assert!(!e.contains("node /"), "{args:?}: a node was started: {e}");
    };
    fails(&["ros2", "--set", "ros2.qos.depth=0"], "ros2.qos.depth");
    fails(
        &["ros2", "--set", "ros2.topics.cmd_vel=\"bad name\""],
        "ros2.topics.cmd_vel",
    );
    fails(
        &["ros2", "--set", "ros2.joy.axis_forward=0"],
        "ros2.joy.axis_forward",
    );
    fails(&["ros2", "--set", "ros2.nonsense=1"], "nonsense");
    fails(&["ros2", "--set", "novalue"], "expected KEY=VALUE");
    fails(
        &["ros2", "--set", "controller.gains.p=-1"],
        "controller.gains.p",
    );
    fails(&["ros2-sim", "--publish-path", "x=1,2"], "--publish-path");
    fails(&["ros2-sim", "--duration-s=-1"], "--duration-s");
    let help = cwa().args(["ros2", "--help"]).ok();
    for needle in [
        "geometry_msgs/Twist",
        "nav_msgs/Odometry",
        "sensor_msgs/Joy",
        "deadman",
        "ros2.loopback_only",
    ] {
        assert!(help.contains(needle), "ros2 --help lacks {needle}");
    }
}

/// The main job's build has no DDS stack: `cwa ros2` and `cwa ros2-sim`
/// say how to get it, and nothing starts.
#[cfg(not(feature = "ros2"))]
#[test]
fn without_ros2_the_ros2_commands_say_how_to_build_them() {
    for cmd in ["ros2", "ros2-sim"] {
        let err = cwa().args([cmd, "--set", "ros2.qos.depth=0"]).fails();
        assert!(err.contains("--features ros2"), "{cmd}: {err}");
    }
}
