use serde::{Deserialize, Serialize};

use crate::error::{finite, non_negative, positive};
use crate::ControlError;

/// Proportional, integral and derivative gains of `u = Kp·e + Ki·∫e dt + Kd·de/dt`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    pub kp: f64,
    #[serde(default)]
    pub ki: f64,
    #[serde(default)]
    pub kd: f64,
}

/// The paper's gains, as it prints them (Ziegler–Nichols on its equations, see
/// [`crate::ziegler_nichols`]): the defaults of the controller node and of the paper scenario.
pub const PAPER_GAINS: PidGains = PidGains {
    kp: 269.4,
    ki: 4397.47,
    kd: 4.1263,
};

impl PidGains {
    pub fn new(kp: f64, ki: f64, kd: f64) -> Self {
        Self { kp, ki, kd }
    }

    pub fn validate(&self) -> Result<(), ControlError> {
        finite("kp", self.kp)?;
        finite("ki", self.ki)?;
        finite("kd", self.kd)?;
        Ok(())
    }
}

/// What keeps the integral from winding up while the output is saturated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum AntiWindup {
    /// The integral keeps integrating whatever the output does; only the output is clamped.
    None,
    /// Conditional integration: while the output is saturated, the integral stops growing in the
    /// direction that drives it further into saturation (it may still unwind).
    #[default]
    Clamping,
    /// Back-calculation: the integral is driven by `(u_saturated − u_unsaturated)/tracking_time`, so
    /// it tracks the limit with time constant `tracking_time` (s). A common choice is √(Ti·Td).
    BackCalculation { tracking_time: f64 },
}

/// Which signal the derivative term differentiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DerivativeOn {
    /// de/dt: textbook PID, as in equation (6.7) of the paper.
    #[default]
    Error,
    /// −d(measurement)/dt: no derivative kick when the setpoint jumps.
    Measurement,
}

/// Settings of a [`Pid`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidConfig {
    pub gains: PidGains,
    /// Lower output limit (−∞ for none).
    pub output_min: f64,
    /// Upper output limit (+∞ for none).
    pub output_max: f64,
    pub anti_windup: AntiWindup,
    /// Time constant of the first-order low-pass on the derivative term, s (0 for none).
    pub derivative_filter_time: f64,
    pub derivative_on: DerivativeOn,
}

impl Default for PidConfig {
    fn default() -> Self {
        Self {
            gains: PidGains::default(),
            output_min: f64::NEG_INFINITY,
            output_max: f64::INFINITY,
            anti_windup: AntiWindup::default(),
            derivative_filter_time: 0.0,
            derivative_on: DerivativeOn::default(),
        }
    }
}

impl PidConfig {
    pub fn validate(&self) -> Result<(), ControlError> {
        self.gains.validate()?;
        if self.output_min.is_nan() {
            return Err(ControlError::InvalidSetting {
                name: "output_min",
                expected: "a number (−inf allowed)",
                value: self.output_min,
            });
        }
        if self.output_max.is_nan() {
            return Err(ControlError::InvalidSetting {
                name: "output_max",
                expected: "a number (+inf allowed)",
                value: self.output_max,
            });
        }
        if self.output_min > self.output_max {
            return Err(ControlError::InvertedLimits {
                min: self.output_min,
                max: self.output_max,
            });
        }
        non_negative("derivative_filter_time", self.derivative_filter_time)?;
        if let AntiWindup::BackCalculation { tracking_time } = self.anti_windup {
            positive("tracking_time", tracking_time)?;
        }
        Ok(())
    }
}

/// The three terms of the last output, for inspection and logging.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidTerms {
    pub proportional: f64,
    pub integral: f64,
    pub derivative: f64,
}

/// A discrete PID controller.
///
/// The integral is stored already multiplied by Ki (∫Ki·e dt), so changing Ki while running does not
/// make the output jump. The integral uses backward Euler (the current error counts at once), the
/// derivative a backward difference, optionally low-passed with backward-Euler discretisation. The
/// first call has no previous sample, so its derivative term is zero.
#[derive(Debug, Clone)]
pub struct Pid {
    config: PidConfig,
    integral: f64,
    previous: Option<f64>,
    derivative: f64,
    terms: PidTerms,
}

impl Pid {
    pub fn new(config: PidConfig) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self {
            config,
            integral: 0.0,
            previous: None,
            derivative: 0.0,
            terms: PidTerms::default(),
        })
    }

    pub fn config(&self) -> &PidConfig {
        &self.config
    }

    /// Replaces the settings while running; the integral and derivative memory are kept.
    pub fn set_config(&mut self, config: PidConfig) -> Result<(), ControlError> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    pub fn set_gains(&mut self, gains: PidGains) -> Result<(), ControlError> {
        self.set_config(PidConfig {
            gains,
            ..self.config
        })
    }

    /// Forgets the integral and the derivative history.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.previous = None;
        self.derivative = 0.0;
        self.terms = PidTerms::default();
    }

    pub fn terms(&self) -> PidTerms {
        self.terms
    }

    /// Output for `error` = setpoint − measurement, `dt` seconds after the previous call.
    /// The derivative acts on the error whatever [`PidConfig::derivative_on`] says; use
    /// [`Pid::compute_from`] for derivative-on-measurement.
    pub fn compute(&mut self, error: f64, dt: f64) -> Result<f64, ControlError> {
        self.update(error, error, dt)
    }

    /// Output for a setpoint and a measurement, honouring [`PidConfig::derivative_on`].
    pub fn compute_from(
        &mut self,
        setpoint: f64,
        measurement: f64,
        dt: f64,
    ) -> Result<f64, ControlError> {
        let differentiated = match self.config.derivative_on {
            DerivativeOn::Error => setpoint - measurement,
            DerivativeOn::Measurement => -measurement,
        };
        self.update(setpoint - measurement, differentiated, dt)
    }

    fn update(&mut self, error: f64, differentiated: f64, dt: f64) -> Result<f64, ControlError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::InvalidTimeStep(dt));
        }
        for (name, value) in [("error", error), ("derivative input", differentiated)] {
            if !value.is_finite() {
                return Err(ControlError::NonFiniteInput { name, value });
            }
        }
        let PidConfig {
            gains,
            output_min,
            output_max,
            anti_windup,
            derivative_filter_time,
            ..
        } = self.config;

        let raw_derivative = match self.previous {
            Some(previous) => (differentiated - previous) / dt,
            None => 0.0,
        };
        self.previous = Some(differentiated);
        let alpha = dt / (derivative_filter_time + dt);
        self.derivative += alpha * (raw_derivative - self.derivative);

        let proportional = gains.kp * error;
        let derivative = gains.kd * self.derivative;
        let candidate_integral = self.integral + gains.ki * error * dt;
        let unsaturated = proportional + candidate_integral + derivative;
        let saturated = unsaturated.clamp(output_min, output_max);

        self.integral = match anti_windup {
            AntiWindup::None => candidate_integral,
            AntiWindup::Clamping => {
                let pushing_further = (unsaturated > output_max && error * gains.ki > 0.0)
                    || (unsaturated < output_min && error * gains.ki < 0.0);
                if pushing_further {
                    self.integral
                } else {
                    candidate_integral
                }
            }
            AntiWindup::BackCalculation { tracking_time } => {
                candidate_integral + (saturated - unsaturated) * dt / tracking_time
            }
        };
        self.terms = PidTerms {
            proportional,
            integral: self.integral,
            derivative,
        };
        Ok((proportional + self.integral + derivative).clamp(output_min, output_max))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pid(gains: PidGains) -> Pid {
        Pid::new(PidConfig {
            gains,
            ..PidConfig::default()
        })
        .unwrap()
    }

    #[test]
    fn terms_follow_the_textbook_law() {
        let mut c = pid(PidGains::new(2.0, 10.0, 0.5));
        let dt = 0.01;
        assert!((c.compute(1.0, dt).unwrap() - (2.0 + 0.1)).abs() < 1e-12);
        // error ramps by 0.1 per step: derivative 10/s.
        let u = c.compute(1.1, dt).unwrap();
        assert!((u - (2.2 + 0.1 + 0.11 + 0.5 * 10.0)).abs() < 1e-12, "{u}");
    }

    #[test]
    fn output_is_clamped_and_clamping_stops_windup() {
        let config = PidConfig {
            gains: PidGains::new(1.0, 100.0, 0.0),
            output_min: -1.0,
            output_max: 1.0,
            ..PidConfig::default()
        };
        let mut clamped = Pid::new(config).unwrap();
        let mut wound = Pid::new(PidConfig {
            anti_windup: AntiWindup::None,
            ..config
        })
        .unwrap();
        for _ in 0..100 {
            assert_eq!(clamped.compute(0.5, 0.01).unwrap(), 1.0);
            assert_eq!(wound.compute(0.5, 0.01).unwrap(), 1.0);
        }
        // After the error reverses, the clamped controller leaves saturation at once; the wound-up one
        // stays pinned at the limit while its integral unwinds.
        assert!(clamped.compute(-0.5, 0.01).unwrap() < 1.0);
        assert_eq!(wound.compute(-0.5, 0.01).unwrap(), 1.0);
    }

    #[test]
    fn back_calculation_tracks_the_limit() {
        let mut c = Pid::new(PidConfig {
            gains: PidGains::new(1.0, 100.0, 0.0),
            output_min: -1.0,
            output_max: 1.0,
            anti_windup: AntiWindup::BackCalculation {
                tracking_time: 0.01,
            },
            ..PidConfig::default()
        })
        .unwrap();
        for _ in 0..1000 {
            c.compute(0.5, 0.001).unwrap();
        }
        // Steady state: Ki·e = −(u_sat − u)/Tt ⇒ the unsaturated output sits just above the limit.
        let t = c.terms();
        let unsaturated = t.proportional + t.integral;
        assert!(unsaturated > 1.0 && unsaturated < 1.6, "{unsaturated}");
    }

    #[test]
    fn derivative_on_measurement_has_no_setpoint_kick() {
        let config = PidConfig {
            gains: PidGains::new(0.0, 0.0, 1.0),
            derivative_on: DerivativeOn::Measurement,
            ..PidConfig::default()
        };
        let mut on_measurement = Pid::new(config).unwrap();
        let mut on_error = Pid::new(PidConfig {
            derivative_on: DerivativeOn::Error,
            ..config
        })
        .unwrap();
        on_measurement.compute_from(0.0, 0.0, 0.01).unwrap();
        on_error.compute_from(0.0, 0.0, 0.01).unwrap();
        assert_eq!(on_measurement.compute_from(1.0, 0.0, 0.01).unwrap(), 0.0);
        assert_eq!(on_error.compute_from(1.0, 0.0, 0.01).unwrap(), 100.0);
    }

    #[test]
    fn derivative_filter_smooths_a_step() {
        let mut c = Pid::new(PidConfig {
            gains: PidGains::new(0.0, 0.0, 1.0),
            derivative_filter_time: 0.09,
            ..PidConfig::default()
        })
        .unwrap();
        c.compute(0.0, 0.01).unwrap();
        // Raw derivative of the step is 100/s; filtered with α = 0.01/(0.09 + 0.01) = 0.1.
        assert!((c.compute(1.0, 0.01).unwrap() - 10.0).abs() < 1e-9);
    }

    #[test]
    fn bad_settings_and_inputs_are_named() {
        let err = Pid::new(PidConfig {
            gains: PidGains::new(f64::NAN, 0.0, 0.0),
            ..PidConfig::default()
        })
        .unwrap_err();
        assert!(err.to_string().contains("kp"), "{err}");
        let err = Pid::new(PidConfig {
            output_min: 1.0,
            output_max: -1.0,
            ..PidConfig::default()
        })
        .unwrap_err();
        assert!(err.to_string().contains("output_min"), "{err}");
        let mut c = pid(PidGains::new(1.0, 0.0, 0.0));
        assert!(c.compute(f64::NAN, 0.01).is_err());
        assert!(c.compute(1.0, 0.0).is_err());
    }
}
