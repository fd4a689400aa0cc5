//! The Elastic Path Controller as a ROS 2 node, over the pure-Rust
//! `ros2-client` (RustDDS): no ROS installation is needed, and any ROS 2
//! system (Humble, Jazzy) on the same DDS domain talks to it.
//!
//! - [`msgs`]: the standard messages, field for field as their IDL;
//! - [`config`]: the node's settings (the scenario's `[ros2]` table);
//! - [`convert`]: messages to the controller's inputs and back, pure;
//! - [`tf_buffer`]: tf2's transform tree in the plane, pure and
//!   clock-free; [`frames`]: the chair's pose in the path's frame from it
//!   (REP 105: `map → odom → base_link`, docs/ROS2.md "Frames");
//! - [`map_convert`]: `/map` and `goal_pose` to the planner's grid and
//!   pose; [`goal_planner`]: the planning thread (a goal planned on the
//!   map from the chair's pose, docs/ROS2.md "Maps and goals");
//! - [`node`]: the live loop's ROS 2 [`Base`](cwa_runtime::Base),
//!   [`Sensors`](cwa_runtime::Sensors) and stick: `cwa ros2`;
//! - `sim` (feature `sim`): the simulator standing in for the robot:
//!   `cwa ros2-sim`. Without it the node depends on no simulator.
//!
//! DDS discovery multicasts on every interface by default; with
//! `loopback_only` (the default) the participant uses 127.0.0.1 only, and
//! the tests run every participant inside a network namespace that holds
//! nothing but loopback.

pub mod config;
pub mod convert;
mod dds;
mod error;
pub mod frames;
pub mod goal_planner;
pub mod map_convert;
pub mod msgs;
pub mod node;
#[cfg(feature = "sim")]
pub mod sim;
pub mod tf_buffer;

pub use config::Ros2Config;
pub use error::Ros2Error;
