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

use ride_comfort::report::{BodySignals, RunFigures, TraceCsv, TraceRow, REPORTED_BODIES};
use ride_comfort::ComfortError;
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
            let m = &s.motion;
            csv.write_row(&TraceRow {
                step: s.step,
                time: s.time,
                displacement: &m.displacement,
                velocity: &m.velocity,
                acceleration: &m.acceleration,
                rail_heights: &s.rail_heights,
                force_command: s.force_command,
                applied_force: s.applied_force,
            })?;
        }
        csv.finish()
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
