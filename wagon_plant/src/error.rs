use thiserror::Error;

/// What can be wrong with a plant's configuration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlantError {
    /// A physical parameter is not a positive, finite number.
    #[error("parameter `{name}` must be a positive finite number ({unit}), got {value}")]
    InvalidParameter {
        name: &'static str,
        unit: &'static str,
        value: f64,
    },
    /// An actuator setting is out of range.
    #[error("actuator setting `{name}` {reason}, got {value}")]
    InvalidActuator {
        name: &'static str,
        reason: &'static str,
        value: f64,
    },
    /// A step size is not positive and finite, or the control period is not a whole number of physics steps.
    #[error("step size `{name}` {reason}, got {value} s")]
    InvalidStep {
        name: &'static str,
        reason: &'static str,
        value: f64,
    },
    /// A vehicle parameter is out of its physical range (other than not being positive), or the
    /// vehicle's geometry is impossible.
    #[error("vehicle parameter `{name}` {reason}, got {value}")]
    InvalidVehicle {
        name: &'static str,
        reason: &'static str,
        value: f64,
    },
    /// A vehicle description gives no preset and leaves a parameter out.
    #[error("vehicle parameter `{name}` is missing and no `preset` gives it")]
    MissingParameter { name: &'static str },
    /// A fixed-size stepper was asked to hold a model with a different number of states.
    #[error("a {expected}-state stepper cannot hold a {actual}-state model (`bending_frequency_hz` > 0 adds 2 states)")]
    StateCount { expected: usize, actual: usize },
    /// A divergence guard's bound is not positive.
    #[error("divergence bound `{name}` {reason}, got {value}")]
    InvalidDivergenceBound {
        name: &'static str,
        reason: &'static str,
        value: f64,
    },
    /// An input to the plant is not finite.
    #[error("plant input `{name}` must be finite, got {value}")]
    NonFiniteInput { name: &'static str, value: f64 },
    /// A frequency grid that cannot be evaluated.
    #[error("frequency grid: {reason}")]
    InvalidFrequencyGrid { reason: String },
    /// The model has a pole on the imaginary axis at this frequency (an undamped mode).
    #[error(
        "the response is unbounded at {frequency_hz} Hz: the model has an undamped mode there"
    )]
    SingularAt { frequency_hz: f64 },
    /// The rail inputs and delays of a profile response do not match the model.
    #[error("profile response: {reason}")]
    InvalidProfileInputs { reason: String },
}
