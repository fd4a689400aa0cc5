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
    /// DDS or ROS 2 refused a part (the participant, the node, a topic):
    /// which, and the refusal of ros2-client or RustDDS kept as the cause.
    #[error("ROS 2: {what}: {source}")]
    Dds {
        /// The part, e.g. `topic /cmd_vel`.
        what: String,
        /// The DDS or ROS 2 error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
    /// A thread of the node (its DDS loop, its planner) could not be made.
    #[error("ROS 2: a thread of the node could not start")]
    Thread(#[source] std::io::Error),
    /// The node did not report ready in time.
    #[error("ROS 2: the node did not start within {within_s} s")]
    NotStarted {
        /// The wait, s.
        within_s: u64,
    },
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
