//! A two-bogie scenario run in process: each run's record, its figures per floor position, the
//! comparison table, the JSON document and the per-step CSV.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use ride_comfort::report::{
    improvement_percent, Comparison, FigureTable, TableRow, TableSection, PEAK_ACCELERATION_ROW,
    RMS_ACCELERATION_ROW, SPERLING_ROW, WB_RMS_ROW, WK_RMS_ROW,
};
use ride_comfort::ComfortError;
use serde_json::{json, Map, Value};
use wagon_plant::two_bogie::FLOOR_POINT_NAMES;
use wagon_sim::{FloorFigures, TwoBogieFigures, TwoBogieRecord};

use super::{TwoBogieRunConfig, TwoBogieScenario};
use crate::scenario::ScenarioError;

/// The actuators, front and rear bogie, as the table and the CSV name them.
pub const ACTUATOR_NAMES: [&str; 2] = ["front", "rear"];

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

/// The figures of a floor position, in the order of [`floor_values`]: each as (key of the JSON
/// document and the sweep's columns, row label of the table).
pub const FLOOR_FIGURES: [(&str, &str); 5] = [
    ("peak_acceleration", PEAK_ACCELERATION_ROW),
    ("rms_acceleration", RMS_ACCELERATION_ROW),
    ("wk_rms", WK_RMS_ROW),
    ("wb_rms", WB_RMS_ROW),
    ("sperling_wz", SPERLING_ROW),
];

/// A floor position's figures in the order of [`FLOOR_FIGURES`].
pub fn floor_values(f: &FloorFigures) -> [f64; 5] {
    [
        f.peak_acceleration,
        f.rms,
        f.wk_rms,
        f.wb_rms,
        f.sperling_wz,
    ]
}

/// Runs side by side per floor position (front, centre, rear) and the actuator forces, with the
/// improvement of every run over the first.
pub fn table(traces: &[TwoBogieTrace], figures: &[TwoBogieFigures]) -> String {
    let mut sections: Vec<TableSection> = FLOOR_POINT_NAMES
        .iter()
        .enumerate()
        .map(|(point, name)| {
            let values = figures
                .iter()
                .map(|f| floor_values(&f.floor[point]))
                .collect::<Vec<_>>();
            TableSection {
                name: format!("floor, {name}"),
                rows: FLOOR_FIGURES
                    .iter()
                    .enumerate()
                    .map(|(i, (_, label))| TableRow {
                        label: (*label).to_owned(),
                        values: values.iter().map(|v| v[i]).collect(),
                    })
                    .collect(),
                notes: Vec::new(),
            }
        })
        .collect();
    sections.push(TableSection {
        name: "actuators".to_owned(),
        rows: ACTUATOR_NAMES
            .iter()
            .enumerate()
            .map(|(b, name)| TableRow {
                label: format!("RMS force, {name} (N)"),
                values: figures.iter().map(|f| f.force_rms[b]).collect(),
            })
            .collect(),
        notes: Vec::new(),
    });
    FigureTable {
        columns: traces.iter().map(|t| t.run.name.clone()).collect(),
        sections,
        comparison: Comparison::EachOverFirst,
    }
    .render()
}

/// The figures of one floor position as a JSON object.
fn floor_json(f: &FloorFigures) -> Value {
    FLOOR_FIGURES
        .iter()
        .zip(floor_values(f))
        .map(|((key, _), value)| ((*key).to_owned(), json!(value)))
        .collect::<Map<_, _>>()
        .into()
}

/// Each figure of `other` over `reference` in percent, by the same keys.
fn improvement_json(reference: &Value, other: &Value) -> Value {
    let (Some(reference), Some(other)) = (reference.as_object(), other.as_object()) else {
        return Value::Null;
    };
    reference
        .iter()
        .filter_map(|(key, r)| {
            let pct = improvement_percent(r.as_f64()?, other.get(key)?.as_f64()?);
            Some((key.clone(), json!(pct)))
        })
        .collect::<Map<_, _>>()
        .into()
}

/// The JSON document of `wagon simulate --json`: the scenario, each run's controller and figures
/// per floor position, and every run's improvement over the first.
pub fn document(
    scenario: &TwoBogieScenario,
    traces: &[TwoBogieTrace],
    figures: &[TwoBogieFigures],
) -> Result<Value, serde_json::Error> {
    let floors = |f: &TwoBogieFigures| -> Map<String, Value> {
        FLOOR_POINT_NAMES
            .iter()
            .zip(&f.floor)
            .map(|(name, f)| ((*name).to_owned(), floor_json(f)))
            .collect()
    };
    let runs = traces
        .iter()
        .zip(figures)
        .map(|(t, f)| {
            Ok(json!({
                "name": t.run.name,
                "controller": serde_json::to_value(&t.run.controller)?,
                "force_limit": t.run.actuator.force_limit,
                "floor": floors(f),
                "force_rms": ACTUATOR_NAMES.iter().zip(f.force_rms).map(|(n, v)| ((*n).to_owned(), json!(v))).collect::<Map<_, _>>(),
            }))
        })
        .collect::<Result<Vec<_>, serde_json::Error>>()?;
    let improvements: Map<String, Value> = match figures.split_first() {
        Some((reference, others)) => traces[1..]
            .iter()
            .zip(others)
            .map(|(t, f)| {
                let (reference, other) = (floors(reference), floors(f));
                let per_floor: Map<String, Value> = reference
                    .iter()
                    .map(|(name, r)| (name.clone(), improvement_json(r, &other[name])))
                    .collect();
                (t.run.name.clone(), per_floor.into())
            })
            .collect(),
        None => Map::new(),
    };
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
