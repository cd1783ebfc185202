//! The in-process simulation: plant, track and controller composed directly, no DDS.
//!
//! The loop itself is [`wagon_sim::ClosedLoop`] (the one the benchmark driver runs too): each
//! control step k follows the lockstep protocol of the nodes:
//! 1. the plant reports its motion at t_k (accelerations from the inputs of the step that ended);
//! 2. the track gives the rail heights at t_k and the controller turns the coach accelerometer
//!    sample of step k into the force command of step k;
//! 3. the plant integrates from t_k to t_{k+1} with both held.
//!
//! The nodes do the same over DDS, so a run over DDS gives these samples exactly. This module
//! builds the loop of a scenario's run and keeps its samples ([`RunTrace`]).

use std::path::Path;

use ride_comfort::report::{
    improvements, trace_columns, BodySignals, RunFigures, TraceCsv, TraceRow, REPORTED_BODIES,
};
use ride_comfort::ComfortError;
use serde_json::json;
use wagon_plant::{StepClock, BODY_NAMES};

/// What every node publishes for one control step ([`wagon_sim::Step`]).
pub use wagon_sim::Step as Sample;

use crate::scenario::{RunConfig, Scenario, ScenarioError};

/// The samples of one run.
#[derive(Debug, Clone)]
pub struct RunTrace {
    pub run: RunConfig,
    pub clock: StepClock,
    pub samples: Vec<Sample>,
}

impl RunTrace {
    /// Sampling rate of the trace, Hz.
    pub fn sample_rate(&self) -> f64 {
        1.0 / self.clock.period()
    }

    pub fn displacement(&self, body: usize) -> Vec<f64> {
        self.samples
            .iter()
            .map(|s| s.motion.displacement[body])
            .collect()
    }

    pub fn velocity(&self, body: usize) -> Vec<f64> {
        self.samples
            .iter()
            .map(|s| s.motion.velocity[body])
            .collect()
    }

    pub fn acceleration(&self, body: usize) -> Vec<f64> {
        self.samples
            .iter()
            .map(|s| s.motion.acceleration[body])
            .collect()
    }

    /// The coach's and the bogie's series, for [`RunFigures`].
    fn body_series(&self) -> Vec<(usize, [Vec<f64>; 3])> {
        REPORTED_BODIES
            .iter()
            .map(|&name| {
                let body = BODY_NAMES
                    .iter()
                    .position(|&n| n == name)
                    .expect("the reported bodies are wagon bodies");
                (
                    body,
                    [
                        self.displacement(body),
                        self.velocity(body),
                        self.acceleration(body),
                    ],
                )
            })
            .collect()
    }

    /// The figures of the reported bodies (`ride_comfort::report`); settling from `settle_after`
    /// s within ±`band` m.
    pub fn figures(&self, settle_after: f64, band: f64) -> Result<RunFigures, ComfortError> {
        let series = self.body_series();
        let bodies: Vec<BodySignals<'_>> = series
            .iter()
            .map(|(body, [x, v, a])| BodySignals {
                name: BODY_NAMES[*body],
                displacement: x,
                velocity: v,
                acceleration: a,
                sample_rate: self.sample_rate(),
            })
            .collect();
        RunFigures::new(
            self.run.name.clone(),
            self.run.coupling.name(),
            &bodies,
            settle_after,
            band,
        )
    }

    /// Writes every sample as CSV ([`TraceCsv`]: values printed round-trip exact; NaN where a
    /// value was not published, such as wheel accelerations over DDS).
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let mut csv = TraceCsv::create(path, &BODY_NAMES)?;
        for s in &self.samples {
            csv.write_row(&trace_row(s))?;
        }
        csv.finish()
    }

    /// Every sample as a table with the CSV's columns ([`trace_columns`]).
    pub fn table(&self) -> TraceTable {
        let mut table = TraceTable::new(trace_columns(&BODY_NAMES));
        for s in &self.samples {
            let row = trace_row(s);
            table.push_row(std::iter::once(row.step as f64).chain(row.values()));
        }
        table
    }
}

/// A sample as a row of the trace CSV.
fn trace_row(s: &Sample) -> TraceRow<'_> {
    TraceRow {
        step: s.step,
        time: s.time,
        displacement: &s.motion.displacement,
        velocity: &s.motion.velocity,
        acceleration: &s.motion.acceleration,
        rail_heights: &s.rail_heights,
        force_command: s.force_command,
        applied_force: s.applied_force,
    }
}

/// A run's samples in columns, row-major: what `--trace-csv` writes, for the Python binding.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceTable {
    pub columns: Vec<String>,
    /// `rows × columns.len()` values, row after row.
    pub values: Vec<f64>,
}

impl TraceTable {
    pub fn new(columns: Vec<String>) -> Self {
        TraceTable {
            columns,
            values: Vec::new(),
        }
    }

    /// Appends a row; it must have one value per column.
    pub fn push_row(&mut self, row: impl IntoIterator<Item = f64>) {
        let before = self.values.len();
        self.values.extend(row);
        debug_assert_eq!(self.values.len() - before, self.columns.len());
    }

    pub fn rows(&self) -> usize {
        self.values.len() / self.columns.len().max(1)
    }
}

/// Runs one run of a scenario in process ([`Scenario::closed_loop`]).
pub fn simulate_run(scenario: &Scenario, run: &RunConfig) -> Result<RunTrace, ScenarioError> {
    let mut closed_loop = scenario.closed_loop(run)?;
    let clock = *closed_loop.clock();
    let samples = closed_loop
        .collect_steps()
        .map_err(|e| scenario.loop_error(run, e))?;
    Ok(RunTrace {
        run: run.clone(),
        clock,
        samples,
    })
}

/// Runs every run of a scenario in process.
pub fn simulate(scenario: &Scenario) -> Result<Vec<RunTrace>, ScenarioError> {
    scenario
        .runs
        .iter()
        .map(|run| simulate_run(scenario, run))
        .collect()
}

/// The JSON document of `wagon simulate --json` (and of the Python binding's `simulate`): the
/// scenario's steps, each run's coupling, gains and figures per body, and every run's improvement
/// over the first.
pub fn document(
    scenario: &Scenario,
    figures: &[RunFigures],
) -> Result<serde_json::Value, Box<dyn std::error::Error + Send + Sync>> {
    let runs = figures
        .iter()
        .zip(&scenario.runs)
        .map(|(f, run)| {
            let controller = scenario.controller_config(run)?;
            let bodies = f
                .bodies
                .iter()
                .map(|(n, b)| Ok((n.clone(), serde_json::to_value(b)?)))
                .collect::<Result<serde_json::Map<_, _>, serde_json::Error>>()?;
            Ok(json!({
                "name": run.name,
                "coupling": run.coupling.name(),
                "gains": controller.map(|c| c.pid.gains),
                "bodies": bodies,
            }))
        })
        .collect::<Result<Vec<_>, Box<dyn std::error::Error + Send + Sync>>>()?;
    Ok(json!({
        "scenario": scenario.name,
        "duration": scenario.duration,
        "control_period": scenario.control_period,
        "physics_step": scenario.physics_step,
        "runs": runs,
        "improvement_percent": serde_json::to_value(improvements(figures))?,
    }))
}
