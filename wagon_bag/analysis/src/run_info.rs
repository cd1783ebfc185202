//! Which run a bag holds: [`RunInfo`], from and to `metadata.yaml` `custom_data` ([`keys`]).

use super::*;

/// The `custom_data` keys `wagon run` writes into a bag's `metadata.yaml`.
pub mod keys {
    pub const SCENARIO: &str = "scenario";
    pub const RUN: &str = "run";
    pub const COUPLING: &str = "coupling";
    pub const SETTLE_AFTER: &str = "settle_after";
    pub const SETTLING_BAND: &str = "settling_band";
    pub const CONTROL_PERIOD: &str = "control_period";
    pub const PHYSICS_STEP: &str = "physics_step";
    pub const DURATION: &str = "duration";
}

/// What a bag says about the run it holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunInfo {
    pub scenario: Option<String>,
    /// The run's name (the bag's name when the metadata does not say).
    pub run: String,
    pub coupling: Option<String>,
    /// Settling is measured from this sim time on, s.
    pub settle_after: Option<f64>,
    /// Half-width of the settling band, m.
    pub settling_band: Option<f64>,
    /// Control (sampling) period, s.
    pub control_period: Option<f64>,
    pub physics_step: Option<f64>,
    /// Sim time the run covers, s.
    pub duration: Option<f64>,
}

impl RunInfo {
    /// A run named `run`, nothing else known.
    pub fn named(run: impl Into<String>) -> RunInfo {
        RunInfo {
            run: run.into(),
            ..RunInfo::default()
        }
    }

    /// The entries for `metadata.yaml` `custom_data` (numbers printed round-trip exact).
    pub fn to_custom_data(&self) -> BTreeMap<String, String> {
        let mut out = BTreeMap::new();
        out.insert(keys::RUN.to_owned(), self.run.clone());
        for (k, v) in [
            (keys::SCENARIO, &self.scenario),
            (keys::COUPLING, &self.coupling),
        ] {
            if let Some(v) = v {
                out.insert(k.to_owned(), v.clone());
            }
        }
        for (k, v) in [
            (keys::SETTLE_AFTER, self.settle_after),
            (keys::SETTLING_BAND, self.settling_band),
            (keys::CONTROL_PERIOD, self.control_period),
            (keys::PHYSICS_STEP, self.physics_step),
            (keys::DURATION, self.duration),
        ] {
            if let Some(v) = v {
                out.insert(k.to_owned(), format!("{v:?}"));
            }
        }
        out
    }

    /// From `custom_data`; `fallback_run` names the run when it does not. A number that does not
    /// parse is an error naming its key.
    pub fn from_custom_data(
        data: &BTreeMap<String, String>,
        fallback_run: &str,
    ) -> std::result::Result<RunInfo, String> {
        let text = |k: &str| data.get(k).filter(|v| !v.is_empty()).cloned();
        let number = |k: &str| -> std::result::Result<Option<f64>, String> {
            match data.get(k) {
                None => Ok(None),
                Some(v) => match v.trim().parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(Some(x)),
                    _ => Err(format!(
                        "metadata.yaml custom_data `{k}` is `{v}`, not a finite number"
                    )),
                },
            }
        };
        Ok(RunInfo {
            scenario: text(keys::SCENARIO),
            run: text(keys::RUN).unwrap_or_else(|| fallback_run.to_owned()),
            coupling: text(keys::COUPLING),
            settle_after: number(keys::SETTLE_AFTER)?,
            settling_band: number(keys::SETTLING_BAND)?,
            control_period: number(keys::CONTROL_PERIOD)?,
            physics_step: number(keys::PHYSICS_STEP)?,
            duration: number(keys::DURATION)?,
        })
    }

    /// The label of the table's column header: the coupling, else the run's name.
    pub fn coupling_label(&self) -> String {
        self.coupling.clone().unwrap_or_else(|| self.run.clone())
    }
}

/// The control period in whole ns of `seconds`, as `wagon_plant::StepClock` requires it.
pub fn period_ns_of(seconds: f64) -> std::result::Result<u64, String> {
    let ns = (seconds * 1e9).round();
    if !(seconds.is_finite() && seconds > 0.0) || (ns - seconds * 1e9).abs() > 1e-3 || ns < 1.0 {
        return Err(format!(
            "control period {seconds} s is not a positive whole number of nanoseconds"
        ));
    }
    Ok(ns as u64)
}
