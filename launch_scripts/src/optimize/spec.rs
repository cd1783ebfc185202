//! An optimize spec file: the base scenario, the run whose figure is minimised, the parameters
//! searched (dotted scenario keys, as a sweep's axes), the seeds averaged over and the limits.
//!
//! ```yaml
//! base: ../scenarios/two_bogie_random.yaml   # a scenario file (relative to the spec) or a built-in name
//! run: skyhook                               # the run of the base scenario that is tuned
//! parameters:
//!   runs.skyhook.controller.damping: {from: 1.0e3, to: 1.0e7, scale: log}  # start: the base's value
//! seeds: 20                                  # the objective is the mean over track.seed 1..20
//! objective: floor_centre.wb_rms             # <position>.<figure> of the run's figures
//! constraints:                               # each a mean over the seeds, kept by a penalty
//!   actuator_front.force_rms: {max: 8.0e3}
//! max_iterations: 40                          # Nelder–Mead iterations
//! ```
//!
//! Pure: no scenario is read here; the base scenario judges the keys and the figure names.

use serde::Deserialize;
use serde_yaml::{Mapping, Value};

use crate::sweep::spec::{display_value, SEED_KEY};

/// How a parameter is searched between its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// Steps in the value itself.
    #[default]
    Linear,
    /// Steps in its logarithm: for a gain whose good values span decades (`from` > 0).
    Log,
}

/// One searched parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    pub key: String,
    pub from: f64,
    pub to: f64,
    /// Where the search starts; `None`: the base scenario's value, else the middle of the bounds.
    pub start: Option<f64>,
    pub scale: Scale,
}

/// A limit on the mean of one of the run's figures over the seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    /// `<position>.<figure>`, as the objective.
    pub figure: String,
    pub max: f64,
}

/// A parsed, checked optimize spec.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeSpec {
    pub base: String,
    pub run: String,
    pub parameters: Vec<Parameter>,
    pub seeds: u64,
    pub objective: String,
    pub constraints: Vec<Constraint>,
    pub max_iterations: u64,
}

/// Seeds averaged over when the spec says nothing.
pub const DEFAULT_SEEDS: u64 = 20;
/// Nelder–Mead iterations (each 1 to n + 2 evaluations of a run per seed) when the spec says nothing.
pub const DEFAULT_MAX_ITERATIONS: u64 = 40;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("optimize spec {origin}: {message}")]
pub struct SpecError {
    pub origin: String,
    pub message: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    base: String,
    run: String,
    parameters: Mapping,
    #[serde(default)]
    seeds: Option<u64>,
    #[serde(default)]
    objective: Option<String>,
    #[serde(default)]
    constraints: Mapping,
    #[serde(default)]
    max_iterations: Option<u64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterFile {
    from: f64,
    to: f64,
    #[serde(default)]
    start: Option<f64>,
    #[serde(default)]
    scale: Scale,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConstraintFile {
    max: f64,
}

impl OptimizeSpec {
    /// Parses and checks a spec: at least one parameter, each with finite bounds `from < to`
    /// (and `from > 0` on a log scale) and a start inside them; seeds and iterations ≥ 1.
    /// `default_objective` is the model's (`BaseScenario::comfort_figure`), used when the spec
    /// names none; `origin` names the spec in errors.
    pub fn parse(text: &str, origin: &str, default_objective: &str) -> Result<Self, SpecError> {
        let error = |message: String| SpecError {
            origin: origin.to_owned(),
            message,
        };
        let file: SpecFile = serde_yaml::from_str(text).map_err(|e| error(e.to_string()))?;
        let mut parameters = Vec::new();
        for (key, value) in &file.parameters {
            let key = key.as_str().ok_or_else(|| {
                error(format!(
                    "parameters: a key must be a dotted scenario key such as runs.pid.controller.gains.kp, got {}",
                    display_value(key)
                ))
            })?;
            let parameter = parse_parameter(key, value)
                .map_err(|reason| error(format!("parameter `{key}`: {reason}")))?;
            parameters.push(parameter);
        }
        if parameters.is_empty() {
            return Err(error(
                "no parameters: give `parameters:` (a key and {from, to})".to_owned(),
            ));
        }
        let mut constraints = Vec::new();
        for (figure, value) in &file.constraints {
            let figure = figure.as_str().ok_or_else(|| {
                error(format!(
                    "constraints: a key must be a figure such as actuator_front.force_rms, got {}",
                    display_value(figure)
                ))
            })?;
            let limit: ConstraintFile = serde_yaml::from_value(value.clone())
                .map_err(|e| error(format!("constraint `{figure}`: {e} (write {{max: VALUE}})")))?;
            if !(limit.max.is_finite() && limit.max > 0.0) {
                return Err(error(format!(
                    "constraint `{figure}`: max must be a finite number > 0, got {}",
                    limit.max
                )));
            }
            constraints.push(Constraint {
                figure: figure.to_owned(),
                max: limit.max,
            });
        }
        let seeds = file.seeds.unwrap_or(DEFAULT_SEEDS);
        if seeds == 0 {
            return Err(error(format!(
                "`seeds` must be ≥ 1 ({SEED_KEY} 1..N), got 0"
            )));
        }
        let max_iterations = file.max_iterations.unwrap_or(DEFAULT_MAX_ITERATIONS);
        if max_iterations == 0 {
            return Err(error("`max_iterations` must be ≥ 1, got 0".to_owned()));
        }
        Ok(Self {
            base: file.base,
            run: file.run,
            parameters,
            seeds,
            objective: file
                .objective
                .unwrap_or_else(|| default_objective.to_owned()),
            constraints,
            max_iterations,
        })
    }
}

fn parse_parameter(key: &str, value: &Value) -> Result<Parameter, String> {
    if key == SEED_KEY || key.split('.').next() == Some("model") {
        return Err(
            "is not a continuous parameter (the seeds are `seeds:`, the model is the base's)"
                .to_owned(),
        );
    }
    let file: ParameterFile = serde_yaml::from_value(value.clone())
        .map_err(|e| format!("{e} (write {{from: LOW, to: HIGH}}, optionally start and scale)"))?;
    if !(file.from.is_finite() && file.to.is_finite() && file.from < file.to) {
        return Err(format!(
            "the bounds must be finite with from < to, got from {} to {}",
            file.from, file.to
        ));
    }
    if file.scale == Scale::Log && file.from <= 0.0 {
        return Err(format!(
            "a log scale needs from > 0, got from {}",
            file.from
        ));
    }
    if let Some(start) = file.start {
        if !(file.from..=file.to).contains(&start) {
            return Err(format!(
                "start {start} is outside the bounds [{}, {}]",
                file.from, file.to
            ));
        }
    }
    Ok(Parameter {
        key: key.to_owned(),
        from: file.from,
        to: file.to,
        start: file.start,
        scale: file.scale,
    })
}

impl Parameter {
    /// The value at `u` ∈ [0, 1] of the search's unit interval (linear or logarithmic).
    pub fn value_at(&self, u: f64) -> f64 {
        match self.scale {
            Scale::Linear => self.from + u * (self.to - self.from),
            Scale::Log => (self.from.ln() + u * (self.to.ln() - self.from.ln())).exp(),
        }
    }

    /// The inverse of [`Self::value_at`], clamped to [0, 1].
    pub fn unit_of(&self, value: f64) -> f64 {
        let u = match self.scale {
            Scale::Linear => (value - self.from) / (self.to - self.from),
            Scale::Log => (value.ln() - self.from.ln()) / (self.to.ln() - self.from.ln()),
        };
        u.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<OptimizeSpec, SpecError> {
        OptimizeSpec::parse(text, "test.yaml", "floor_centre.wb_rms")
    }

    #[test]
    fn defaults_fill_what_the_spec_leaves_out() {
        let spec = parse(
            "base: two_bogie_random\nrun: skyhook\nparameters:\n  runs.skyhook.controller.damping: {from: 1.0e3, to: 1.0e7, scale: log}\n",
        )
        .unwrap();
        assert_eq!(spec.objective, "floor_centre.wb_rms");
        assert_eq!(spec.seeds, DEFAULT_SEEDS);
        assert_eq!(spec.max_iterations, DEFAULT_MAX_ITERATIONS);
        assert_eq!(spec.parameters[0].scale, Scale::Log);
        assert_eq!(spec.parameters[0].start, None);
    }

    #[test]
    fn log_scale_maps_the_unit_interval_onto_the_decades() {
        let p = Parameter {
            key: "k".into(),
            from: 1e3,
            to: 1e7,
            start: None,
            scale: Scale::Log,
        };
        assert!((p.value_at(0.5) - 1e5).abs() < 1e-6);
        assert!((p.unit_of(1e6) - 0.75).abs() < 1e-12);
        assert_eq!(p.unit_of(1e9), 1.0);
    }

    #[test]
    fn refused_inputs_name_what_is_wrong() {
        let base = "base: b\nrun: r\n";
        for (tail, wanted) in [
            ("parameters: {}\n", "no parameters"),
            (
                "parameters:\n  k: {from: 2, to: 1}\n",
                "parameter `k`: the bounds",
            ),
            (
                "parameters:\n  k: {from: 0, to: 1, scale: log}\n",
                "parameter `k`: a log scale",
            ),
            (
                "parameters:\n  k: {from: 0, to: 1, start: 3}\n",
                "parameter `k`: start 3",
            ),
            (
                "parameters:\n  track.seed: {from: 0, to: 1}\n",
                "parameter `track.seed`",
            ),
            ("parameters:\n  k: [1, 2]\n", "parameter `k`:"),
            (
                "parameters:\n  k: {from: 0, to: 1}\nseeds: 0\n",
                "`seeds` must be ≥ 1",
            ),
            (
                "parameters:\n  k: {from: 0, to: 1}\nconstraints:\n  a.force_rms: {max: -1}\n",
                "constraint `a.force_rms`",
            ),
            (
                "parameters:\n  k: {from: 0, to: 1}\nspeed: 3\n",
                "unknown field `speed`",
            ),
        ] {
            let e = parse(&format!("{base}{tail}")).unwrap_err().to_string();
            assert!(e.contains("test.yaml") && e.contains(wanted), "{tail}: {e}");
        }
    }
}
