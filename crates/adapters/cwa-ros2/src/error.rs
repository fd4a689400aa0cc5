//! Errors of the ROS 2 layer.

use thiserror::Error;

/// What went wrong.
#[derive(Debug, Error)]
pub enum Ros2Error {
    /// A setting out of range: names the field (`ros2.topics.cmd_vel`).
    #[error("{field}: {message}")]
    Config {
        /// The field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// DDS or ROS 2 could not start (participant, node, topic).
    #[error("ROS 2: {0}")]
    Dds(String),
    /// The simulated base refused a step (a non-finite pose).
    #[error("the simulated base refused a step")]
    Base(#[source] cwa_runtime::BaseError),
    /// A scenario or a file it names that is not valid, or a file that
    /// cannot be read.
    #[error(transparent)]
    Scenario(#[from] cwa_scenario::ScenarioError),
    /// The simulated robot's failure (feature `sim`).
    #[cfg(feature = "sim")]
    #[error(transparent)]
    Sim(#[from] cwa_sim::SimError),
}
