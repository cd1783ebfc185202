use crate::PlantError;

/// The control-period grid on which every node samples, stamps and steps.
///
/// Step k happens at k·period exactly, counted in integer nanoseconds, and converted to seconds by a
/// single correctly rounded division. Every front end (in-process, each node over DDS, a bag reader)
/// derives times from this one function, so a step input at t = 5 s falls on the same sample
/// everywhere and stamps match between nodes bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepClock {
    period_ns: u64,
    substeps: u32,
}

impl StepClock {
    /// A grid of `control_period` seconds, each divided into physics steps of `physics_step` seconds.
    /// The control period must be a whole number of nanoseconds and of physics steps.
    pub fn new(control_period: f64, physics_step: f64) -> Result<Self, PlantError> {
        for (name, value) in [
            ("control_period", control_period),
            ("physics_step", physics_step),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(PlantError::InvalidStep {
                    name,
                    reason: "must be a positive finite number",
                    value,
                });
            }
        }
        let period_ns = (control_period * 1e9).round();
        if (period_ns - control_period * 1e9).abs() > 1e-3 || period_ns < 1.0 {
            return Err(PlantError::InvalidStep {
                name: "control_period",
                reason: "must be a whole number of nanoseconds",
                value: control_period,
            });
        }
        let ratio = control_period / physics_step;
        let substeps = ratio.round();
        if (ratio - substeps).abs() > 1e-9 * ratio || substeps < 1.0 || substeps > u32::MAX as f64 {
            return Err(PlantError::InvalidStep {
                name: "physics_step",
                reason: "must divide control_period into a whole number of steps",
                value: physics_step,
            });
        }
        Ok(Self {
            period_ns: period_ns as u64,
            substeps: substeps as u32,
        })
    }

    /// Control period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Control period, s.
    pub fn period(&self) -> f64 {
        self.period_ns as f64 / 1e9
    }

    /// Physics steps per control period.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// The physics step that divides the period exactly, s.
    pub fn physics_step(&self) -> f64 {
        self.period() / self.substeps as f64
    }

    /// Stamp of step k, ns since the start of the simulation.
    pub fn stamp_ns(&self, k: u64) -> u64 {
        k * self.period_ns
    }

    /// Time of step k, s.
    pub fn time(&self, k: u64) -> f64 {
        seconds(self.stamp_ns(k))
    }

    /// Step index of a stamp, if the stamp lies on the grid.
    pub fn step_of(&self, stamp_ns: u64) -> Option<u64> {
        stamp_ns
            .is_multiple_of(self.period_ns)
            .then(|| stamp_ns / self.period_ns)
    }

    /// Number of steps after step 0 needed to cover `duration` seconds (the last step is at or just
    /// past `duration`).
    pub fn steps_for(&self, duration: f64) -> u64 {
        (duration * 1e9 / self.period_ns as f64 - 1e-9)
            .ceil()
            .max(0.0) as u64
    }
}

/// Seconds of a nanosecond stamp, by one correctly rounded division.
pub fn seconds(stamp_ns: u64) -> f64 {
    stamp_ns as f64 / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_times_are_exact_at_round_values() {
        let clock = StepClock::new(1e-3, 1e-4).unwrap();
        assert_eq!(clock.substeps(), 10);
        assert_eq!(clock.time(5000), 5.0);
        assert_eq!(clock.time(15_000), 15.0);
        assert_eq!(clock.steps_for(20.0), 20_000);
        assert_eq!(clock.step_of(5_000_000_000), Some(5000));
        assert_eq!(clock.step_of(5_000_000_001), None);
    }

    #[test]
    fn inconsistent_steps_are_refused() {
        assert!(StepClock::new(1e-3, 3e-4)
            .unwrap_err()
            .to_string()
            .contains("physics_step"));
        assert!(StepClock::new(0.0, 1e-4)
            .unwrap_err()
            .to_string()
            .contains("control_period"));
        assert!(StepClock::new(1e-3, f64::NAN).is_err());
    }
}
