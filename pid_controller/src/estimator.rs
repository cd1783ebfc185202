use crate::error::positive;
use crate::ControlError;

/// Coach velocity (m/s) and displacement (m) from the coach accelerometer (m/s², dynamic, gravity
/// removed), by trapezoidal integration.
///
/// An accelerometer cannot tell a slow drift from a real displacement, so pure integration of a
/// biased or noisy signal wanders off; an optional high-pass leak (cut-off in Hz) bleeds the
/// integrators back towards zero at that rate. Leave it off to reproduce the paper, where the
/// simulated accelerometer is perfect.
#[derive(Debug, Clone, PartialEq)]
pub struct CoachMotionEstimator {
    leak_cutoff_hz: Option<f64>,
    previous_acceleration: Option<f64>,
    velocity: f64,
    displacement: f64,
}

impl CoachMotionEstimator {
    pub fn new(leak_cutoff_hz: Option<f64>) -> Result<Self, ControlError> {
        if let Some(f) = leak_cutoff_hz {
            positive("leak_cutoff_hz", f)?;
        }
        Ok(Self {
            leak_cutoff_hz,
            previous_acceleration: None,
            velocity: 0.0,
            displacement: 0.0,
        })
    }

    /// Integrates one accelerometer sample taken `dt` after the previous one; returns
    /// (velocity, displacement). The first sample only sets the starting point: the wagon starts
    /// at rest.
    pub fn update(&mut self, acceleration: f64, dt: f64) -> Result<(f64, f64), ControlError> {
        if !acceleration.is_finite() {
            return Err(ControlError::NonFiniteInput {
                name: "acceleration",
                value: acceleration,
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::InvalidTimeStep(dt));
        }
        if let Some(previous) = self.previous_acceleration {
            let leak = self
                .leak_cutoff_hz
                .map_or(1.0, |f| 1.0 / (1.0 + 2.0 * std::f64::consts::PI * f * dt));
            let velocity = leak * (self.velocity + 0.5 * dt * (previous + acceleration));
            self.displacement = leak * (self.displacement + 0.5 * dt * (self.velocity + velocity));
            self.velocity = velocity;
        }
        self.previous_acceleration = Some(acceleration);
        Ok((self.velocity, self.displacement))
    }

    /// Cut-off of the high-pass leak, Hz (`None`: pure integration).
    pub fn leak_cutoff_hz(&self) -> Option<f64> {
        self.leak_cutoff_hz
    }

    pub fn velocity(&self) -> f64 {
        self.velocity
    }

    pub fn displacement(&self) -> f64 {
        self.displacement
    }

    pub fn reset(&mut self) {
        self.previous_acceleration = None;
        self.velocity = 0.0;
        self.displacement = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoidal_integration_of_a_sine_recovers_the_motion() {
        let omega = 2.0 * std::f64::consts::PI * 2.0;
        let dt = 1e-3;
        let mut e = CoachMotionEstimator::new(None).unwrap();
        // x = 1 − cos(ωt) starts at rest: v = ω sin(ωt), a = ω² cos(ωt).
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let t = k as f64 * dt;
            let (_, x) = e.update(omega * omega * (omega * t).cos(), dt).unwrap();
            worst = worst.max((x - (1.0 - (omega * t).cos())).abs());
        }
        assert!(worst < 1e-3, "displacement error {worst}");
    }

    #[test]
    fn leak_removes_drift_from_a_bias() {
        let dt = 1e-3;
        let mut pure = CoachMotionEstimator::new(None).unwrap();
        let mut leaky = CoachMotionEstimator::new(Some(0.1)).unwrap();
        for _ in 0..20_000 {
            pure.update(0.01, dt).unwrap();
            leaky.update(0.01, dt).unwrap();
        }
        assert!(pure.displacement() > 1.0);
        assert!(
            leaky.displacement().abs() < 0.05,
            "{}",
            leaky.displacement()
        );
    }

    #[test]
    fn bad_input_is_refused() {
        let mut e = CoachMotionEstimator::new(None).unwrap();
        assert!(e.update(f64::NAN, 1e-3).is_err());
        assert!(CoachMotionEstimator::new(Some(-1.0)).is_err());
    }
}
