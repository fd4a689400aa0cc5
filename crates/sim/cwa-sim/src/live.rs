//! The live loop of a scenario on the simulated chair and ring
//! ([`crate::plant`]): `cwa serve` drives them in real time exactly as
//! `cwa sim` does offline (the same tick, the same plant, the same world).

use crate::error::SimError;
pub use crate::plant::{SimBase, SimSensors};
use cwa_scenario::{cycle_for, Scenario, ScenarioError};

/// The live loop of a scenario on the simulated chair and ring, as `cwa
/// serve` runs it: the scenario's path, start, chair, controller, world,
/// sensors and obstacle force (its `[input]` and `[sim]` are not used).
pub fn sim_loop(
    sc: &Scenario,
    config: cwa_runtime::live::LiveConfig,
    shared: std::sync::Arc<cwa_runtime::live::Shared>,
    requests: std::sync::mpsc::Receiver<cwa_runtime::live::Request>,
    records: Option<cwa_runtime::live::RecordSender>,
) -> Result<cwa_runtime::live::LiveLoop<SimBase, SimSensors>, SimError> {
    let max = cwa_runtime::MAX_RECORDED_SENSORS;
    if sc.sensors().count > max {
        return Err(ScenarioError::Invalid {
            file: sc.name().to_string(),
            key: "sensors.count".into(),
            message: format!(
                "{}: a served session records at most {max} sensors",
                sc.sensors().count
            ),
        }
        .into());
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
    .map_err(SimError::Loop)
}
