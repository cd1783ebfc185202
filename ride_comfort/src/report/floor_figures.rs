//! The two-bogie coach's figures: per floor position ([`FloorFigures`]), per run
//! ([`TwoBogieFigures`]), and runs side by side ([`floor_table`]) — one definition for `wagon
//! simulate` of a two-bogie scenario, `wagon sweep` and `wagon_bag analyze` of its bag.

use serde_json::{json, Map, Value};

use super::{
    improvement_percent, Comparison, FigureTable, TableRow, TableSection, PEAK_ACCELERATION_ROW,
    RMS_ACCELERATION_ROW, SPERLING_ROW, WB_RMS_ROW, WK_RMS_ROW,
};
use crate::{peak_abs, rms, sperling_wz, weighted_rms, ComfortError, Weighting};

/// The figures of a floor position, in the order of [`FloorFigures::values`]: each as (key of
/// the JSON documents and the sweep's columns, row label of the tables).
pub const FLOOR_FIGURES: [(&str, &str); 5] = [
    ("peak_acceleration", PEAK_ACCELERATION_ROW),
    ("rms_acceleration", RMS_ACCELERATION_ROW),
    ("wk_rms", WK_RMS_ROW),
    ("wb_rms", WB_RMS_ROW),
    ("sperling_wz", SPERLING_ROW),
];

/// Comfort figures of one floor point, from its accelerometer samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FloorFigures {
    /// Peak |a|, m/s².
    pub peak_acceleration: f64,
    /// RMS of the acceleration, m/s².
    pub rms: f64,
    /// RMS of the ISO 2631-1 Wk-weighted acceleration, m/s².
    pub wk_rms: f64,
    /// RMS of the EN 12299 Wb-weighted acceleration, m/s².
    pub wb_rms: f64,
    /// Sperling's ride index Wz of the acceleration.
    pub sperling_wz: f64,
}

impl FloorFigures {
    /// The figures of `acceleration` (m/s²) sampled at `sample_rate_hz` from rest at t = 0: the
    /// weighting filters start from rest and run over the whole record.
    pub fn of(acceleration: &[f64], sample_rate_hz: f64) -> Result<Self, ComfortError> {
        Ok(Self {
            peak_acceleration: peak_abs(acceleration),
            rms: rms(acceleration),
            wk_rms: weighted_rms(acceleration, sample_rate_hz, Weighting::Wk)?,
            wb_rms: weighted_rms(acceleration, sample_rate_hz, Weighting::Wb)?,
            sperling_wz: sperling_wz(acceleration, sample_rate_hz)?,
        })
    }

    /// The figures in the order of [`FLOOR_FIGURES`].
    pub fn values(&self) -> [f64; 5] {
        [
            self.peak_acceleration,
            self.rms,
            self.wk_rms,
            self.wb_rms,
            self.sperling_wz,
        ]
    }
}

/// The figures of a two-bogie run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoBogieFigures {
    /// Front (above bogie 1), centre, rear (above bogie 2) floor.
    pub floor: [FloorFigures; 3],
    /// RMS actuator force, front and rear bogie, N.
    pub force_rms: [f64; 2],
}

impl TwoBogieFigures {
    /// The figures of a run: each floor accelerometer's samples (m/s², front, centre, rear) and
    /// each actuator's force (N, front, rear), sampled at `sample_rate_hz` from t = 0.
    pub fn of(
        floor_acceleration: [&[f64]; 3],
        actuator_forces: [&[f64]; 2],
        sample_rate_hz: f64,
    ) -> Result<Self, ComfortError> {
        let mut floor = [FloorFigures::default(); 3];
        for (figures, a) in floor.iter_mut().zip(floor_acceleration) {
            *figures = FloorFigures::of(a, sample_rate_hz)?;
        }
        Ok(Self {
            floor,
            force_rms: actuator_forces.map(rms),
        })
    }
}

/// Runs side by side (`columns`, one per run) per floor position (`floor_points`, the names of
/// [`TwoBogieFigures::floor`]'s positions) and the RMS forces of the actuators (`actuators`),
/// with the improvement of every run over the first.
pub fn floor_table(
    floor_points: &[&str; 3],
    actuators: &[&str; 2],
    columns: Vec<String>,
    figures: &[TwoBogieFigures],
) -> String {
    let mut sections: Vec<TableSection> = floor_points
        .iter()
        .enumerate()
        .map(|(point, name)| TableSection {
            name: format!("floor, {name}"),
            rows: FLOOR_FIGURES
                .iter()
                .enumerate()
                .map(|(i, (_, label))| TableRow {
                    label: (*label).to_owned(),
                    values: figures.iter().map(|f| f.floor[point].values()[i]).collect(),
                })
                .collect(),
            notes: Vec::new(),
        })
        .collect();
    sections.push(TableSection {
        name: "actuators".to_owned(),
        rows: actuators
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
        columns,
        sections,
        comparison: Comparison::EachOverFirst,
    }
    .render()
}

/// A run's figures as JSON: `floor` (each position's [`FloorFigures`] by its name in
/// `floor_points`) and `force_rms` (by the names in `actuators`).
pub fn figures_json(
    floor_points: &[&str; 3],
    actuators: &[&str; 2],
    f: &TwoBogieFigures,
) -> Map<String, Value> {
    let mut out = Map::new();
    out.insert("floor".to_owned(), floors_json(floor_points, f).into());
    let forces: Map<String, Value> = actuators
        .iter()
        .zip(f.force_rms)
        .map(|(name, v)| ((*name).to_owned(), json!(v)))
        .collect();
    out.insert("force_rms".to_owned(), forces.into());
    out
}

/// Every run's improvement over the first, in percent (positive: smaller), by run name
/// (`columns`), floor position and figure: the `improvement_percent` of the JSON documents.
pub fn improvements_json(
    floor_points: &[&str; 3],
    columns: &[String],
    figures: &[TwoBogieFigures],
) -> Map<String, Value> {
    let Some((reference, others)) = figures.split_first() else {
        return Map::new();
    };
    let reference = floors_json(floor_points, reference);
    columns
        .iter()
        .skip(1)
        .zip(others)
        .map(|(name, f)| {
            let other = floors_json(floor_points, f);
            let per_floor: Map<String, Value> = reference
                .iter()
                .map(|(point, r)| (point.clone(), improvement_of(r, &other[point])))
                .collect();
            (name.clone(), per_floor.into())
        })
        .collect()
}

fn floors_json(floor_points: &[&str; 3], f: &TwoBogieFigures) -> Map<String, Value> {
    floor_points
        .iter()
        .zip(&f.floor)
        .map(|(name, figures)| {
            let rows: Map<String, Value> = FLOOR_FIGURES
                .iter()
                .zip(figures.values())
                .map(|((key, _), v)| ((*key).to_owned(), json!(v)))
                .collect();
            ((*name).to_owned(), rows.into())
        })
        .collect()
}

/// Each figure of `other` over `reference` in percent, by the same keys.
fn improvement_of(reference: &Value, other: &Value) -> Value {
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
