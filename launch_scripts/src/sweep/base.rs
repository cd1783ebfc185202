//! The base scenario of a sweep: its YAML value tree, the figure columns its runs give, and one
//! run of the sweep — the axes' values set in the tree ([`super::overrides::set`]), the result
//! parsed by the scenario's own parser and simulated in process as `wagon simulate` does.

use std::path::{Path, PathBuf};

use ride_comfort::report::{BODY_FIGURES, REPORTED_BODIES};
use serde_yaml::Value;
use wagon_plant::two_bogie::FLOOR_POINT_NAMES;

use super::overrides;
use super::spec::{display_value, Axis};
use crate::scenario::{read_scenario, AnyScenario, Scenario};
use crate::simulate::simulate_run;
use crate::two_bogie::{TwoBogieScenario, ACTUATOR_NAMES, FLOOR_FIGURES};

/// A base scenario, read once.
#[derive(Debug, Clone)]
pub struct BaseScenario {
    /// The scenario's text as read (for the spec's hash).
    pub text: String,
    /// Where it came from (a path, or `name (built in)`).
    pub origin: String,
    base_dir: PathBuf,
    tree: Value,
    /// The base scenario itself, parsed.
    pub scenario: AnyScenario,
}

/// What one run of the sweep gives: `ok` or the errors, and every figure column (`None` where
/// a run failed or a figure does not exist, such as a settling time never reached).
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    pub errors: Vec<String>,
    pub figures: Vec<Option<f64>>,
}

impl BaseScenario {
    /// `base` as a spec names it: a file relative to `spec_dir` when there is one, else a
    /// built-in scenario name.
    pub fn load(base: &str, spec_dir: &Path) -> Result<Self, String> {
        let file = spec_dir.join(base);
        let name = if file.is_file() {
            file.display().to_string()
        } else {
            base.to_owned()
        };
        let (text, origin, base_dir) = read_scenario(&name).map_err(|e| {
            format!("base {base}: not a file next to the spec nor a built-in scenario: {e}")
        })?;
        let tree: Value = serde_yaml::from_str(&text).map_err(|e| format!("{origin}: {e}"))?;
        let scenario = AnyScenario::parse(&text, &origin, &base_dir).map_err(|e| e.to_string())?;
        Ok(Self {
            text,
            origin,
            base_dir,
            tree,
            scenario,
        })
    }

    /// The base scenario with its run `name` alone: what an optimizer evaluates.
    pub fn only_run(&self, name: &str) -> Result<Self, String> {
        let mut tree = self.tree.clone();
        let Some(Value::Sequence(runs)) = tree.get_mut("runs") else {
            return Err(format!("{}: has no list of runs", self.origin));
        };
        let names: Vec<String> = runs
            .iter()
            .filter_map(|r| r.get("name").and_then(Value::as_str).map(str::to_owned))
            .collect();
        runs.retain(|r| r.get("name").and_then(Value::as_str) == Some(name));
        if runs.is_empty() {
            return Err(format!(
                "{} has no run `{name}` (its runs: {})",
                self.origin,
                names.join(", ")
            ));
        }
        let text = serde_yaml::to_string(&tree).map_err(|e| e.to_string())?;
        let scenario =
            AnyScenario::parse(&text, &self.origin, &self.base_dir).map_err(|e| e.to_string())?;
        Ok(Self {
            text,
            origin: self.origin.clone(),
            base_dir: self.base_dir.clone(),
            tree,
            scenario,
        })
    }

    /// The names of the scenario's runs, in its order.
    pub fn run_names(&self) -> Vec<String> {
        match &self.scenario {
            AnyScenario::Paper(s) => s.runs.iter().map(|r| r.name.clone()).collect(),
            AnyScenario::TwoBogie(s) => s.runs.iter().map(|r| r.name.clone()).collect(),
        }
    }

    /// The figure a study looks at first, `<position>.<figure>`: EN 12299's Wb-weighted RMS
    /// acceleration of the centre floor (two-bogie) or of the coach (paper).
    pub fn comfort_figure(&self) -> &'static str {
        match &self.scenario {
            AnyScenario::Paper(_) => "coach.wb_rms",
            AnyScenario::TwoBogie(_) => "floor_centre.wb_rms",
        }
    }

    /// The base scenario's tree, as read (before any override).
    pub fn tree(&self) -> &Value {
        &self.tree
    }

    /// The figure columns of `runs.csv`: `<run>.<position>.<figure>` for every run of the
    /// scenario, position and figure of its model's table.
    pub fn figure_columns(&self) -> Vec<String> {
        let mut columns = Vec::new();
        match &self.scenario {
            AnyScenario::Paper(s) => {
                for run in &s.runs {
                    for body in REPORTED_BODIES {
                        for (key, _) in BODY_FIGURES {
                            columns.push(format!("{}.{body}.{key}", run.name));
                        }
                    }
                }
            }
            AnyScenario::TwoBogie(s) => {
                for run in &s.runs {
                    for point in FLOOR_POINT_NAMES {
                        for (key, _) in FLOOR_FIGURES {
                            columns.push(format!("{}.floor_{point}.{key}", run.name));
                        }
                    }
                    for actuator in ACTUATOR_NAMES {
                        columns.push(format!("{}.actuator_{actuator}.force_rms", run.name));
                    }
                }
            }
        }
        columns
    }

    /// The scenario's tree with each (key, value) set.
    pub fn tree_with(&self, point: &[(&str, &Value)]) -> Result<Value, String> {
        let mut tree = self.tree.clone();
        for (key, value) in point {
            overrides::set(&mut tree, key, (*value).clone())
                .map_err(|e| format!("`{key}`: {e}"))?;
        }
        Ok(tree)
    }

    /// The scenario with each (key, value) set, parsed; `origin` names it in errors.
    pub fn with(&self, point: &[(&str, &Value)], origin: &str) -> Result<AnyScenario, String> {
        let text = serde_yaml::to_string(&self.tree_with(point)?).map_err(|e| e.to_string())?;
        AnyScenario::parse(&text, origin, &self.base_dir).map_err(|e| e.to_string())
    }

    /// Refuses, before any run, an axis whose key or values the scenario's parser refuses: each
    /// listed value and the first, second and last value of a range, set alone in the base.
    pub fn check_axes(&self, axes: &[Axis]) -> Result<(), String> {
        for axis in axes {
            let n = axis.values.len();
            let mut checked: Vec<usize> = if axis.is_range {
                vec![0, 1.min(n - 1), n - 1]
            } else {
                (0..n).collect()
            };
            checked.dedup();
            for i in checked {
                let value = &axis.values[i];
                self.with(&[(&axis.key, value)], &self.origin)
                    .map_err(|e| {
                        format!(
                            "axis `{}` = {}: refused by the scenario: {e}",
                            axis.key,
                            display_value(value)
                        )
                    })?;
            }
        }
        Ok(())
    }

    /// Runs one point of the sweep: each of the scenario's runs in turn, a failed run leaving
    /// its columns empty and its error in the result.
    pub fn run(&self, point: &[(&str, &Value)], origin: &str) -> PointResult {
        let width = self.figure_columns_len();
        let mut result = PointResult {
            errors: Vec::new(),
            figures: Vec::with_capacity(width),
        };
        match self.with(point, origin) {
            Err(e) => {
                result.errors.push(e);
                result.figures.resize(width, None);
            }
            Ok(AnyScenario::Paper(s)) => run_paper(&s, &mut result),
            Ok(AnyScenario::TwoBogie(s)) => run_two_bogie(&s, &mut result),
        }
        result
    }

    fn figure_columns_len(&self) -> usize {
        match &self.scenario {
            AnyScenario::Paper(s) => s.runs.len() * REPORTED_BODIES.len() * BODY_FIGURES.len(),
            AnyScenario::TwoBogie(s) => {
                s.runs.len()
                    * (FLOOR_POINT_NAMES.len() * FLOOR_FIGURES.len() + ACTUATOR_NAMES.len())
            }
        }
    }
}

/// A figure as a column value: NaN (a figure the run has not) is an empty field.
fn present(value: f64) -> Option<f64> {
    (!value.is_nan()).then_some(value)
}

fn run_paper(scenario: &Scenario, result: &mut PointResult) {
    let width = REPORTED_BODIES.len() * BODY_FIGURES.len();
    for run in &scenario.runs {
        let figures = simulate_run(scenario, run)
            .map_err(|e| e.to_string())
            .and_then(|trace| {
                trace
                    .figures(scenario.settle_after, scenario.settling_band)
                    .map_err(|e| format!("run `{}`: {e}", run.name))
            });
        match figures {
            Ok(f) => {
                for body in REPORTED_BODIES {
                    match f.body(body) {
                        Some(b) => result.figures.extend(b.values().map(present)),
                        None => result.figures.extend([None; BODY_FIGURES.len()]),
                    }
                }
            }
            Err(e) => {
                result.errors.push(e);
                result.figures.extend(std::iter::repeat_n(None, width));
            }
        }
    }
}

fn run_two_bogie(scenario: &TwoBogieScenario, result: &mut PointResult) {
    let width = FLOOR_POINT_NAMES.len() * FLOOR_FIGURES.len() + ACTUATOR_NAMES.len();
    let track = match scenario.build_track() {
        Ok(t) => t,
        Err(e) => {
            result.errors.push(e.to_string());
            result
                .figures
                .extend(std::iter::repeat_n(None, width * scenario.runs.len()));
            return;
        }
    };
    for run in &scenario.runs {
        let figures = scenario
            .record(run, track.clone())
            .map_err(|e| e.to_string())
            .and_then(|record| {
                record
                    .figures()
                    .map_err(|e| format!("run `{}`: {e}", run.name))
            });
        match figures {
            Ok(f) => {
                for floor in &f.floor {
                    result.figures.extend(floor.values().map(present));
                }
                result.figures.extend(f.force_rms.map(present));
            }
            Err(e) => {
                result.errors.push(e);
                result.figures.extend(std::iter::repeat_n(None, width));
            }
        }
    }
}
