//! The live loop of a scenario on the simulated chair and ring
//! ([`crate::plant`]): `cwa serve` drives them in real time exactly as
//! `cwa sim` does offline (the same tick, the same plant, the same world).

use crate::error::SimError;
pub use crate::plant::{SimBase, SimSensors};

/// The one control cycle of a scenario: its path, parameters, limits,
/// mode, start, geometry, ring and obstacle force (what every loop of it
/// runs: the simulation, the studies, the replay, the live loops).
pub fn cycle_for(sc: &crate::Scenario) -> Result<cwa_runtime::Cycle, SimError> {
    let fail = |key: &str, message: String| SimError::Scenario {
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
        .map_err(|e| fail("controller", e.to_string()))
}

/// The live loop of a scenario on the simulated chair and ring, as `cwa
/// serve` runs it: the scenario's path, start, chair, controller, world,
/// sensors and obstacle force (its `[input]` and `[sim]` are not used).
pub fn sim_loop(
    sc: &crate::Scenario,
    config: cwa_runtime::live::LiveConfig,
    shared: std::sync::Arc<cwa_runtime::live::Shared>,
    requests: std::sync::mpsc::Receiver<cwa_runtime::live::Request>,
    records: Option<cwa_runtime::live::RecordSender>,
) -> Result<cwa_runtime::live::LiveLoop<SimBase, SimSensors>, SimError> {
    let max = cwa_runtime::MAX_RECORDED_SENSORS;
    if sc.sensors().count > max {
        return Err(SimError::Scenario {
            file: sc.name().to_string(),
            key: "sensors.count".into(),
            message: format!(
                "{}: a served session records at most {max} sensors",
                sc.sensors().count
            ),
        });
    }
    cwa_runtime::live::LiveLoop::new(
        cycle_for(sc)?,
        SimBase::of(sc),
        SimSensors::of(sc)?,
        config,
        shared,
        requests,
        records,
    )
    .map_err(|e| SimError::Scenario {
        file: sc.name().to_string(),
        key: "loop".into(),
        message: e.to_string(),
    })
}
