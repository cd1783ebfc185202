//! `wagon modes`: the natural frequencies and damping ratios of the paper model (per coupling)
//! or of a two-bogie coach (every named mode), as the JSON document that `--json` prints and the
//! Python binding returns.

use serde_json::{json, Value};
use wagon_plant::two_bogie::{TwoBogieModel, TwoBogieModes, VehicleParameters};
use wagon_plant::{Coupling, ModalAnalysis, PlantError, StateSpace, WagonParameters};

use crate::frf::{is_scenario_text, load_vehicle};
use crate::scenario::{AnyScenario, BUILT_IN_SCENARIOS};

/// The modes of the paper model with `coupling`.
pub fn paper_modes(
    wagon: WagonParameters,
    coupling: Coupling,
) -> Result<ModalAnalysis, PlantError> {
    Ok(ModalAnalysis::of(&StateSpace::new(wagon, coupling)?))
}

/// The document of the paper model's modes: `coupling`, and per mode its dominant `body`, the
/// natural and damped frequencies (Hz) and the damping ratio.
pub fn paper_modes_document(coupling: Coupling, modes: &ModalAnalysis) -> Value {
    let list: Vec<_> = modes
        .modes
        .iter()
        .map(|m| {
            json!({
                "body": m.dominant_body,
                "natural_frequency_hz": m.natural_frequency_hz,
                "damped_frequency_hz": m.damped_frequency_hz,
                "damping_ratio": m.damping_ratio,
            })
        })
        .collect();
    json!({"coupling": coupling.name(), "modes": list})
}

/// The modes of a two-bogie coach.
pub fn vehicle_modes(vehicle: &VehicleParameters) -> Result<TwoBogieModes, PlantError> {
    Ok(TwoBogieModes::of(&TwoBogieModel::new(*vehicle)?))
}

/// The document of a two-bogie coach's modes: the `vehicle` as named (`origin`), per mode its
/// `name`, frequencies (Hz) and damping ratio, and the real poles (1/s) of overdamped motions.
pub fn vehicle_modes_document(origin: &str, modes: &TwoBogieModes) -> Value {
    let list: Vec<_> = modes
        .modes
        .iter()
        .map(|m| {
            json!({
                "name": m.name,
                "natural_frequency_hz": m.natural_frequency_hz,
                "damped_frequency_hz": m.damped_frequency_hz,
                "damping_ratio": m.damping_ratio,
            })
        })
        .collect();
    json!({"vehicle": origin, "modes": list, "real_poles": modes.real_poles})
}

/// The modes of whatever `source` names, as a document: a two-bogie vehicle (a preset,
/// `manchester` or `paper_coach`, or a vehicle file), or a scenario (built in or a file) of
/// either model, the paper model's with `coupling`.
pub fn document(source: &str, coupling: Coupling) -> Result<Value, Box<dyn std::error::Error>> {
    let built_in = BUILT_IN_SCENARIOS.iter().any(|(n, _)| *n == source);
    let scenario_file =
        !built_in && std::fs::read_to_string(source).is_ok_and(|text| is_scenario_text(&text));
    if !built_in && !scenario_file {
        let vehicle = load_vehicle(source, "")?;
        return Ok(vehicle_modes_document(source, &vehicle_modes(&vehicle)?));
    }
    Ok(match AnyScenario::load(source)? {
        AnyScenario::Paper(s) => paper_modes_document(coupling, &paper_modes(s.wagon, coupling)?),
        AnyScenario::TwoBogie(s) => {
            vehicle_modes_document(&format!("scenario {}", s.name), &vehicle_modes(&s.vehicle)?)
        }
    })
}
