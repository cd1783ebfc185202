//! A two-bogie scenario run in process: each run's record, its figures per floor position, the
//! comparison table, the JSON document and the per-step CSV.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

pub use ride_comfort::report::FLOOR_FIGURES;
use ride_comfort::report::{figures_json, floor_table, improvements_json};
use ride_comfort::ComfortError;
use serde_json::{json, Map, Value};
use wagon_plant::two_bogie::FLOOR_POINT_NAMES;
use wagon_sim::{TwoBogieFigures, TwoBogieRecord};

use super::{TwoBogieRunConfig, TwoBogieScenario};
use crate::scenario::ScenarioError;

pub use wagon_msgs::two_bogie::ACTUATOR_NAMES;

/// The samples of one run.
#[derive(Debug, Clone)]
pub struct TwoBogieTrace {
    pub run: TwoBogieRunConfig,
    pub record: TwoBogieRecord,
}

/// Runs every run of a scenario in process, all on the same track.
pub fn simulate_two_bogie(
    scenario: &TwoBogieScenario,
) -> Result<Vec<TwoBogieTrace>, ScenarioError> {
    let track = scenario.build_track()?;
    scenario
        .runs
        .iter()
        .map(|run| {
            let record = scenario.record(run, track.clone())?;
            Ok(TwoBogieTrace {
                run: run.clone(),
                record,
            })
        })
        .collect()
}

/// The figures of each run, in the scenario's order.
pub fn figures(traces: &[TwoBogieTrace]) -> Result<Vec<TwoBogieFigures>, ComfortError> {
    traces.iter().map(|t| t.record.figures()).collect()
}

/// Runs side by side per floor position (front, centre, rear) and the actuator forces, with the
/// improvement of every run over the first.
pub fn table(traces: &[TwoBogieTrace], figures: &[TwoBogieFigures]) -> String {
    let columns = traces.iter().map(|t| t.run.name.clone()).collect();
    floor_table(&FLOOR_POINT_NAMES, &ACTUATOR_NAMES, columns, figures)
}

/// The JSON document of `wagon simulate --json`: the scenario, each run's controller and figures
/// per floor position, and every run's improvement over the first.
pub fn document(
    scenario: &TwoBogieScenario,
    traces: &[TwoBogieTrace],
    figures: &[TwoBogieFigures],
) -> Result<Value, serde_json::Error> {
    let runs = traces
        .iter()
        .zip(figures)
        .map(|(t, f)| {
            let mut run = Map::new();
            run.insert("name".to_owned(), json!(t.run.name));
            run.insert(
                "controller".to_owned(),
                serde_json::to_value(&t.run.controller)?,
            );
            run.insert("force_limit".to_owned(), json!(t.run.actuator.force_limit));
            run.extend(figures_json(&FLOOR_POINT_NAMES, &ACTUATOR_NAMES, f));
            Ok(Value::Object(run))
        })
        .collect::<Result<Vec<_>, serde_json::Error>>()?;
    let columns: Vec<String> = traces.iter().map(|t| t.run.name.clone()).collect();
    let improvements = improvements_json(&FLOOR_POINT_NAMES, &columns, figures);
    let vehicle: Map<String, Value> = scenario
        .vehicle
        .entries()
        .iter()
        .map(|(key, _, value)| ((*key).to_owned(), json!(value)))
        .collect();
    Ok(json!({
        "scenario": scenario.name,
        "model": "two_bogie",
        "duration": scenario.duration,
        "control_period": scenario.control_period,
        "physics_step": scenario.physics_step,
        "speed": scenario.speed,
        "vehicle": vehicle,
        "runs": runs,
        "improvement_percent": improvements,
    }))
}

/// Writes every step of a run as CSV: `step,time`, the rail height under each wheelset
/// (`rail_1`..`rail_4`, m), each floor accelerometer sample (`a_floor_front`, `…_centre`,
/// `…_rear`, m/s²) and each actuator force (`force_front`, `force_rear`, N); values round-trip
/// exact (`{:?}`).
pub fn write_csv(trace: &TwoBogieTrace, path: &Path) -> std::io::Result<()> {
    let annotate = |e: std::io::Error| {
        std::io::Error::new(
            e.kind(),
            format!("cannot write trace {}: {e}", path.display()),
        )
    };
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(annotate)?);
    let r = &trace.record;
    let mut header = String::from("step,time");
    for i in 1..=r.rail_heights.len() {
        let _ = write!(header, ",rail_{i}");
    }
    for name in FLOOR_POINT_NAMES {
        let _ = write!(header, ",a_floor_{name}");
    }
    for name in ACTUATOR_NAMES {
        let _ = write!(header, ",force_{name}");
    }
    writeln!(out, "{header}").map_err(annotate)?;
    for (k, time) in r.time.iter().enumerate() {
        let mut line = format!("{k},{time:?}");
        for v in r
            .rail_heights
            .iter()
            .chain(&r.floor_acceleration)
            .chain(&r.actuator_forces)
            .map(|series| series[k])
        {
            let _ = write!(line, ",{v:?}");
        }
        writeln!(out, "{line}").map_err(annotate)?;
    }
    out.flush().map_err(annotate)
}
