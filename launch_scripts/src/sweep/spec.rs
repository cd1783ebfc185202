//! A sweep spec file: the base scenario and the axes, each a list of values or a range for one
//! dotted key of the scenario, combined as a full grid or zipped.
//!
//! ```yaml
//! base: random_track.yaml                        # a scenario file (relative to the spec) or a built-in name
//! axes:
//!   track.speed: {from: 10, to: 50, step: 10}    # a range, `to` included when it falls on a step
//!   runs.pid.controller.gains.kp: [200.0, 269.4] # a list
//! seeds: 20                                      # shorthand for the axis track.seed: 1..20
//! combine: grid                                  # or zip (every axis the same length)
//! ```
//!
//! Pure: no scenario is read here. A run of the sweep is an index into the combination
//! ([`SweepSpec::value_indices`]); nothing holds the list of all runs.

use serde::Deserialize;
use serde_yaml::{Mapping, Value};

/// How the axes combine into runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Every combination of the axes' values; the first axis varies slowest.
    #[default]
    Grid,
    /// The i-th value of every axis together; every axis has the same number of values.
    Zip,
}

impl Combine {
    pub fn name(self) -> &'static str {
        match self {
            Combine::Grid => "grid",
            Combine::Zip => "zip",
        }
    }
}

/// One axis: a dotted key of the scenario and the values it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub key: String,
    pub values: Vec<Value>,
    /// Given as `{from, to, step}` (or `seeds:`), not as a list.
    pub is_range: bool,
}

/// A parsed, checked sweep spec.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// A scenario file (relative to the spec's directory) or a built-in scenario name.
    pub base: String,
    pub axes: Vec<Axis>,
    pub combine: Combine,
    /// The number of runs (the grid's product or the zipped length).
    pub run_count: usize,
}

/// The axis key that `seeds: N` sweeps.
pub const SEED_KEY: &str = "track.seed";

/// Keys that cannot be swept, and why: the table's columns are the base scenario's runs.
const FIXED_KEYS: [(&str, &str); 2] = [
    (
        "model",
        "selects the vehicle model, and with it every column of runs.csv; sweep one model per spec",
    ),
    (
        "runs",
        "is the list of runs, whose names are the columns of runs.csv; sweep a key inside a run (runs.<name>.controller.gains.kp)",
    ),
];

/// The most values one range may give, so that a typing slip (step 1e-9) is refused before any
/// run instead of filling the disk.
pub const MAX_RANGE_VALUES: usize = 10_000_000;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    #[error("sweep spec {origin}: {message}")]
    Parse { origin: String, message: String },
    #[error("sweep spec {origin}, axis `{key}`: {reason}")]
    Axis {
        origin: String,
        key: String,
        reason: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    base: String,
    #[serde(default)]
    axes: Mapping,
    #[serde(default)]
    seeds: Option<Value>,
    #[serde(default)]
    combine: Combine,
}

impl SweepSpec {
    /// Parses and checks a spec: every axis a non-empty list or range of a sweepable key, zipped
    /// axes of one length. `origin` names the spec in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, SpecError> {
        let parse_error = |message: String| SpecError::Parse {
            origin: origin.to_owned(),
            message,
        };
        let file: SpecFile = serde_yaml::from_str(text).map_err(|e| parse_error(e.to_string()))?;
        let axis_error = |key: &str, reason: String| SpecError::Axis {
            origin: origin.to_owned(),
            key: key.to_owned(),
            reason,
        };
        let mut axes = Vec::new();
        for (key, values) in &file.axes {
            let Some(key) = key.as_str() else {
                return Err(parse_error(format!(
                    "axes: a key must be a dotted scenario key such as track.speed, got {}",
                    display_value(key)
                )));
            };
            check_key(key).map_err(|reason| axis_error(key, reason))?;
            let (values, is_range) =
                axis_values(values).map_err(|reason| axis_error(key, reason))?;
            axes.push(Axis {
                key: key.to_owned(),
                values,
                is_range,
            });
        }
        if let Some(seeds) = &file.seeds {
            let n = seeds.as_u64().filter(|&n| n >= 1).ok_or_else(|| {
                axis_error(
                    SEED_KEY,
                    format!(
                        "`seeds` must be a whole number of seeds ≥ 1, got {}",
                        display_value(seeds)
                    ),
                )
            })?;
            if axes.iter().any(|a| a.key == SEED_KEY) {
                return Err(axis_error(
                    SEED_KEY,
                    "is given both as an axis and by `seeds`; keep one".to_owned(),
                ));
            }
            let n = usize::try_from(n)
                .ok()
                .filter(|&n| n <= MAX_RANGE_VALUES)
                .ok_or_else(|| {
                    axis_error(
                        SEED_KEY,
                        format!("`seeds: {n}` is more than {MAX_RANGE_VALUES} values"),
                    )
                })?;
            axes.push(Axis {
                key: SEED_KEY.to_owned(),
                values: (1..=n as u64).map(Value::from).collect(),
                is_range: true,
            });
        }
        if axes.is_empty() {
            return Err(parse_error(
                "no axes: give `axes:` (a key and its values) or `seeds: N`".to_owned(),
            ));
        }
        let run_count = match file.combine {
            Combine::Grid => axes
                .iter()
                .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
                .ok_or_else(|| {
                    parse_error("the grid has more runs than fit in memory indices".to_owned())
                })?,
            Combine::Zip => {
                let first = &axes[0];
                if let Some(other) = axes.iter().find(|a| a.values.len() != first.values.len()) {
                    return Err(axis_error(
                        &other.key,
                        format!(
                            "has {} values but `{}` has {}: zipped axes must all have the same length",
                            other.values.len(),
                            first.key,
                            first.values.len()
                        ),
                    ));
                }
                first.values.len()
            }
        };
        Ok(Self {
            base: file.base,
            axes,
            combine: file.combine,
            run_count,
        })
    }

    /// The index into each axis's values of run `index` (< [`Self::run_count`]).
    pub fn value_indices(&self, index: usize) -> Vec<usize> {
        match self.combine {
            Combine::Zip => vec![index; self.axes.len()],
            Combine::Grid => {
                let mut rest = index;
                let mut indices = vec![0; self.axes.len()];
                for (slot, axis) in indices.iter_mut().zip(&self.axes).rev() {
                    let n = axis.values.len();
                    *slot = rest % n;
                    rest /= n;
                }
                indices
            }
        }
    }

    /// Each axis's key and value for run `index`.
    pub fn point(&self, index: usize) -> Vec<(&str, &Value)> {
        self.axes
            .iter()
            .zip(self.value_indices(index))
            .map(|(a, i)| (a.key.as_str(), &a.values[i]))
            .collect()
    }
}

/// Refuses keys that are not dotted names or that cannot be swept.
fn check_key(key: &str) -> Result<(), String> {
    if key.split('.').any(str::is_empty) {
        return Err("is not a dotted key (e.g. track.speed): a part between dots is empty".into());
    }
    let segments: Vec<&str> = key.split('.').collect();
    for (fixed, reason) in FIXED_KEYS {
        if key == fixed {
            return Err(format!("cannot be swept: `{fixed}` {reason}"));
        }
    }
    if segments[0] == "runs" && (segments.len() == 2 || segments.get(2) == Some(&"name")) {
        return Err(
            "cannot be swept: a run's name is a column prefix of runs.csv; sweep a key inside the run (runs.<name>.controller...)"
                .into(),
        );
    }
    Ok(())
}

/// The values of an axis: a non-empty list, or `{from, to, step}`.
fn axis_values(values: &Value) -> Result<(Vec<Value>, bool), String> {
    match values {
        Value::Sequence(list) if list.is_empty() => Err("the list of values is empty".into()),
        Value::Sequence(list) => Ok((list.clone(), false)),
        Value::Mapping(range) => range_values(range).map(|v| (v, true)),
        other => Err(format!(
            "expected a list of values or a range {{from, to, step}}, got {}",
            display_value(other)
        )),
    }
}

/// `{from, to, step}`: from, from + step, … up to `to` (included when it falls on a step, to
/// within 1e-9 of a step). Whole numbers throughout give whole numbers (a seed, a track class);
/// otherwise each value is `from + i·step`, not a running sum.
fn range_values(range: &Mapping) -> Result<Vec<Value>, String> {
    for key in range.keys() {
        if !matches!(key.as_str(), Some("from" | "to" | "step")) {
            return Err(format!(
                "unknown range key {}: a range is {{from, to, step}}",
                display_value(key)
            ));
        }
    }
    let get = |name: &str| -> Result<&Value, String> {
        range
            .get(name)
            .ok_or_else(|| format!("the range has no `{name}`: a range is {{from, to, step}}"))
    };
    let (from, to, step) = (get("from")?, get("to")?, get("step")?);
    let number = |name: &str, v: &Value| -> Result<f64, String> {
        v.as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("range `{name}` must be a number, got {}", display_value(v)))
    };
    let (f, t, s) = (
        number("from", from)?,
        number("to", to)?,
        number("step", step)?,
    );
    if s <= 0.0 {
        return Err(format!("range `step` must be > 0, got {s}"));
    }
    if t < f {
        return Err(format!(
            "the range is empty: `to` ({t}) is below `from` ({f})"
        ));
    }
    let steps = ((t - f) / s + 1e-9).floor();
    if steps + 1.0 > MAX_RANGE_VALUES as f64 {
        return Err(format!(
            "the range has {} values, more than {MAX_RANGE_VALUES}",
            steps + 1.0
        ));
    }
    let count = steps as usize + 1;
    if let (Some(f), Some(_), Some(s)) = (from.as_i64(), to.as_i64(), step.as_i64()) {
        return Ok((0..count as i64).map(|i| Value::from(f + i * s)).collect());
    }
    Ok((0..count).map(|i| Value::from(f + i as f64 * s)).collect())
}

/// A YAML value on one line: a string as itself, anything else as compact JSON.
pub fn display_value(value: &Value) -> String {
    match value {
        Value::String(s) => s.clone(),
        Value::Number(n) => n.to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Null => "null".to_owned(),
        other => serde_json::to_string(other).unwrap_or_else(|_| format!("{other:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SweepSpec, SpecError> {
        SweepSpec::parse(text, "t.yaml")
    }

    #[test]
    fn integer_range_gives_integers_and_float_range_includes_to() {
        let s = parse("base: paper\naxes:\n  a: {from: 1, to: 7, step: 3}\n  b: {from: 0.1, to: 0.3, step: 0.1}\n").unwrap();
        assert_eq!(
            s.axes[0].values,
            vec![Value::from(1), Value::from(4), Value::from(7)]
        );
        assert_eq!(s.axes[1].values.len(), 3);
        assert!(s.axes[1].values[0].is_f64());
        assert_eq!(s.run_count, 9);
    }

    #[test]
    fn grid_first_axis_slowest() {
        let s = parse("base: paper\naxes:\n  a: [1, 2]\n  b: [x, y, z]\n").unwrap();
        assert_eq!(s.value_indices(0), vec![0, 0]);
        assert_eq!(s.value_indices(1), vec![0, 1]);
        assert_eq!(s.value_indices(5), vec![1, 2]);
    }

    #[test]
    fn refused_inputs_name_the_key() {
        for (text, needle) in [
            (
                "base: p\naxes: {a: []}\n",
                "`a`: the list of values is empty",
            ),
            (
                "base: p\naxes: {a: {from: 2, to: 1, step: 1}}\n",
                "is empty",
            ),
            (
                "base: p\naxes: {a: {from: 1, to: 2, step: 0}}\n",
                "`step` must be > 0",
            ),
            (
                "base: p\naxes: {a: {from: x, to: 2, step: 1}}\n",
                "`from` must be a number",
            ),
            ("base: p\naxes: {a: 3}\n", "expected a list"),
            (
                "base: p\naxes: {model: [paper]}\n",
                "`model`: cannot be swept",
            ),
            ("base: p\naxes: {runs.pid.name: [x]}\n", "cannot be swept"),
            (
                "base: p\ncombine: zip\naxes: {a: [1, 2], b: [1]}\n",
                "`b`: has 1 values",
            ),
            ("base: p\nseeds: 0\n", "`track.seed`"),
            ("base: p\n", "no axes"),
            ("base: p\nseed: 3\n", "unknown field `seed`"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("t.yaml"), "{text}: {e}");
        }
    }
}
