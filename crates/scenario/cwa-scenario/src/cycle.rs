//! The one control cycle a scenario configures: what every loop of it
//! runs (the simulation, the studies, the replay, the live loops on the
//! simulated chair and on a robot).

use crate::error::ScenarioError;
use crate::Scenario;

/// The control cycle of `sc`: its path, parameters, limits, mode, start,
/// geometry, ring and obstacle force, built into a
/// [`cwa_control::Controller`] inside a [`cwa_runtime::Cycle`]. An error
/// names the scenario and the field the controller refused.
pub fn cycle_for(sc: &Scenario) -> Result<cwa_runtime::Cycle, ScenarioError> {
    let fail = |key: &str, message: String| ScenarioError::Invalid {
        file: sc.name().to_string(),
        key: key.to_string(),
        message,
    };
    let controller = cwa_control::Controller::new(
        std::sync::Arc::new(sc.path().clone()),
        sc.params(),
        sc.limits(),
        sc.mode(),
        sc.start(),
    )
    .and_then(|c| c.with_geometry(sc.geometry()))
    .map_err(|e| fail(&e.field, e.message))?;
    cwa_runtime::Cycle::new(controller, sc.sensors(), sc.obstacle_force())
        .map_err(|e| crate::toml_error::part(sc.name(), "controller", e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use cwa_control::{Mode, Pose2};
    use cwa_path::GuidePath;

    #[test]
    fn a_scenario_builds_its_cycle_with_its_mode_parameters_and_limits() {
        let path = GuidePath::from_xy(&[[0.0, 0.0], [2.0, 0.0], [4.0, 0.0], [6.0, 0.0]]).unwrap();
        let sc = Scenario::new(
            "t",
            path,
            Pose2::new(0.0, 0.3, 0.0),
            "chair",
            Mode::Constrained,
        )
        .unwrap();
        let cycle = cycle_for(&sc).unwrap();
        assert_eq!(cycle.controller().mode(), Mode::Constrained);
        assert_eq!(*cycle.controller().params(), sc.params());
        assert_eq!(*cycle.controller().limits(), sc.limits());
    }
}
