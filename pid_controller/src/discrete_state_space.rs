//! The LTI controllers as discrete-time state-space systems at their control period,
//! c_{k+1} = A·c_k + B·m_k, u_k = C·c_k + D·m_k, exactly the recursions their `update` runs while
//! no limit acts: for a closed-loop frequency response (`wagon_sim::closed_loop_response`).
//!
//! Force limits, PID output limits and anti-windup are nonlinear and act only in saturation, so
//! each form here is the unsaturated controller. A constant (the PID setpoint, the LQG's static
//! equilibrium) drops out of a frequency response and is left out.
//!
//! What m and u are is the controller's own (each `discrete_state_space` says): the loop that
//! uses one maps its observations onto m.

use nalgebra::{DMatrix, DVector};
use wagon_plant::two_bogie::{BOGIE_COUNT, WHEELSET_COUNT};

use crate::error::positive;
use crate::{
    CoachMotionEstimator, ControlError, Feedback, Lqg, Lqr, ModalSkyhook, Pid, Skyhook,
    SuspensionController, ACCELEROMETER_COUNT,
};

/// c_{k+1} = A·c_k + B·m_k, u_k = C·c_k + D·m_k, one step every `period_s` s.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteStateSpace {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    /// Step of the recursion, s.
    pub period_s: f64,
}

impl DiscreteStateSpace {
    /// The system of the four matrices.
    ///
    /// # Errors
    /// [`ControlError::InvalidSetting`] (`period_s`) for a period that is not positive and finite,
    /// [`ControlError::InputLength`] naming the matrix whose shape does not fit A's and D's.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        period_s: f64,
    ) -> Result<Self, ControlError> {
        positive("period_s", period_s)?;
        let n = a.nrows();
        let shape = |name: &'static str, expected: usize, actual: usize| {
            if expected == actual {
                Ok(())
            } else {
                Err(ControlError::InputLength {
                    name,
                    expected,
                    actual,
                })
            }
        };
        shape("A (columns)", n, a.ncols())?;
        shape("B (rows)", n, b.nrows())?;
        shape("B (columns)", d.ncols(), b.ncols())?;
        shape("C (rows)", d.nrows(), c.nrows())?;
        shape("C (columns)", n, c.ncols())?;
        Ok(Self {
            a,
            b,
            c,
            d,
            period_s,
        })
    }

    /// A static gain u = D·m: no state.
    pub fn gain(d: DMatrix<f64>, period_s: f64) -> Result<Self, ControlError> {
        let (outputs, inputs) = d.shape();
        Self::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, inputs),
            DMatrix::zeros(outputs, 0),
            d,
            period_s,
        )
    }

    pub fn state_count(&self) -> usize {
        self.a.nrows()
    }

    pub fn input_count(&self) -> usize {
        self.d.ncols()
    }

    pub fn output_count(&self) -> usize {
        self.d.nrows()
    }

    /// `next` fed with this system's outputs: m → self → next → u (same period; the inputs of
    /// `next` must be as many as this system's outputs). States: this system's, then `next`'s.
    pub fn then(&self, next: &DiscreteStateSpace) -> Result<DiscreteStateSpace, ControlError> {
        if next.input_count() != self.output_count() {
            return Err(ControlError::InputLength {
                name: "inputs of the system in series",
                expected: self.output_count(),
                actual: next.input_count(),
            });
        }
        let (n1, n2) = (self.state_count(), next.state_count());
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&next.b * &self.c));
        a.view_mut((n1, n1), (n2, n2)).copy_from(&next.a);
        let mut b = DMatrix::zeros(n1 + n2, self.input_count());
        b.view_mut((0, 0), (n1, self.input_count()))
            .copy_from(&self.b);
        b.view_mut((n1, 0), (n2, self.input_count()))
            .copy_from(&(&next.b * &self.d));
        let mut c = DMatrix::zeros(next.output_count(), n1 + n2);
        c.view_mut((0, 0), (next.output_count(), n1))
            .copy_from(&(&next.d * &self.c));
        c.view_mut((0, n1), (next.output_count(), n2))
            .copy_from(&next.c);
        Self::new(a, b, c, &next.d * &self.d, self.period_s)
    }

    /// Two systems side by side: inputs [m₁; m₂], outputs [u₁; u₂], states [c₁; c₂].
    pub fn beside(&self, other: &DiscreteStateSpace) -> Result<DiscreteStateSpace, ControlError> {
        let block = |x: &DMatrix<f64>, y: &DMatrix<f64>| {
            let mut m = DMatrix::zeros(x.nrows() + y.nrows(), x.ncols() + y.ncols());
            m.view_mut((0, 0), x.shape()).copy_from(x);
            m.view_mut(x.shape(), y.shape()).copy_from(y);
            m
        };
        Self::new(
            block(&self.a, &other.a),
            block(&self.b, &other.b),
            block(&self.c, &other.c),
            block(&self.d, &other.d),
            self.period_s,
        )
    }

    /// One step from state `state` with inputs `inputs`: (next state, outputs).
    pub fn step(
        &self,
        state: &DVector<f64>,
        inputs: &DVector<f64>,
    ) -> (DVector<f64>, DVector<f64>) {
        (
            &self.a * state + &self.b * inputs,
            &self.c * state + &self.d * inputs,
        )
    }
}

/// `Ok(())` when `period_s` is the one a model-based controller was designed for.
fn designed_for(design_period: f64, period_s: f64) -> Result<(), ControlError> {
    if design_period == period_s {
        Ok(())
    } else {
        Err(ControlError::InvalidSetting {
            name: "control_period",
            expected: "the period the controller was designed for",
            value: period_s,
        })
    }
}

impl CoachMotionEstimator {
    /// The trapezoidal integrators with their leak L = 1/(1 + 2π·f_c·T) (1 without): input the
    /// accelerometer sample a_k, outputs [velocity; displacement] after the update, states
    /// [v; x; a_{k−1}]:
    /// v_k = L·(v_{k−1} + T/2·(a_{k−1} + a_k)), x_k = L·(x_{k−1} + T/2·(v_{k−1} + v_k)).
    /// The estimator's first sample only sets its starting point; from rest, with the zero first
    /// sample of a loop that starts at rest, that is this recursion with a_{−1} = 0.
    pub fn discrete_state_space(&self, period_s: f64) -> Result<DiscreteStateSpace, ControlError> {
        let t = positive("period_s", period_s)?;
        let leak = self
            .leak_cutoff_hz()
            .map_or(1.0, |f| 1.0 / (1.0 + 2.0 * std::f64::consts::PI * f * t));
        let h = 0.5 * t;
        // Rows v' and x' of [v, x, a_prev | a].
        let velocity = [leak, 0.0, leak * h, leak * h];
        let displacement = [
            leak * h + leak * h * velocity[0],
            leak,
            leak * h * velocity[2],
            leak * h * velocity[3],
        ];
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[
                velocity[0],
                velocity[1],
                velocity[2],
                displacement[0],
                displacement[1],
                displacement[2],
                0.0,
                0.0,
                0.0,
            ],
        );
        let b = DMatrix::from_column_slice(3, 1, &[velocity[3], displacement[3], 1.0]);
        let c = a.rows(0, 2).into_owned();
        let d = b.rows(0, 2).into_owned();
        DiscreteStateSpace::new(a, b, c, d, t)
    }
}

impl Pid {
    /// Input the error e_k = setpoint − measurement, output the PID output u_k, states
    /// [∫Ki·e; filtered derivative; e_{k−1}]: backward-Euler integral, backward difference
    /// low-passed with α = T/(T_f + T). Derivative-on-measurement differentiates −measurement,
    /// which differs from e by the constant setpoint: the same system. Output limits and
    /// anti-windup act only in saturation and are left out.
    pub fn discrete_state_space(&self, period_s: f64) -> Result<DiscreteStateSpace, ControlError> {
        let t = positive("period_s", period_s)?;
        let config = self.config();
        let g = config.gains;
        let alpha = t / (config.derivative_filter_time + t);
        let a = DMatrix::from_row_slice(
            3,
            3,
            &[1.0, 0.0, 0.0, 0.0, 1.0 - alpha, -alpha / t, 0.0, 0.0, 0.0],
        );
        let b = DMatrix::from_column_slice(3, 1, &[g.ki * t, alpha / t, 1.0]);
        let c = DMatrix::from_row_slice(1, 3, &[1.0, g.kd * (1.0 - alpha), -g.kd * alpha / t]);
        let d = DMatrix::from_element(1, 1, g.kp + g.ki * t + g.kd * alpha / t);
        DiscreteStateSpace::new(a, b, c, d, t)
    }
}

impl SuspensionController {
    /// Inputs [coach accelerometer sample (m/s²); coach displacement (m)], output the force
    /// command (N): estimator (for [`Feedback::Accelerometer`]; the displacement column is then
    /// zero) or the measured displacement (for [`Feedback::Displacement`]; the acceleration
    /// column is then zero), e = −measurement, PID, actuator gain.
    pub fn discrete_state_space(&self, period_s: f64) -> Result<DiscreteStateSpace, ControlError> {
        let measured = match self.config().feedback {
            Feedback::Accelerometer => {
                let displacement_only =
                    DiscreteStateSpace::gain(DMatrix::from_row_slice(1, 2, &[0.0, 1.0]), period_s)?;
                let estimator = self
                    .estimator()
                    .discrete_state_space(period_s)?
                    .then(&displacement_only)?;
                // [a, x] → a → estimator.
                DiscreteStateSpace::gain(DMatrix::from_row_slice(1, 2, &[1.0, 0.0]), period_s)?
                    .then(&estimator)?
            }
            Feedback::Displacement => {
                DiscreteStateSpace::gain(DMatrix::from_row_slice(1, 2, &[0.0, 1.0]), period_s)?
            }
        };
        let error = DiscreteStateSpace::gain(DMatrix::from_element(1, 1, -1.0), period_s)?;
        let force =
            DiscreteStateSpace::gain(DMatrix::from_element(1, 1, self.actuator_gain()), period_s)?;
        measured
            .then(&error)?
            .then(&self.pid().discrete_state_space(period_s)?)?
            .then(&force)
    }
}

/// Both floor estimators: inputs [a_front; a_rear], outputs [v_front; v_rear].
fn floor_velocities(
    leak_cutoff_hz: f64,
    period_s: f64,
) -> Result<DiscreteStateSpace, ControlError> {
    let velocity_only =
        DiscreteStateSpace::gain(DMatrix::from_row_slice(1, 2, &[1.0, 0.0]), period_s)?;
    let one = CoachMotionEstimator::new(Some(leak_cutoff_hz))?
        .discrete_state_space(period_s)?
        .then(&velocity_only)?;
    one.beside(&one)
}

impl Skyhook {
    /// Inputs the floor accelerometer samples above the bogies [front; rear] (m/s²), outputs
    /// the actuator forces [front; rear] (N): leaky integrators, then −c_sky. The force limit is
    /// left out.
    pub fn discrete_state_space(&self, period_s: f64) -> Result<DiscreteStateSpace, ControlError> {
        let c = self.config();
        floor_velocities(c.leak_cutoff_hz, period_s)?.then(&DiscreteStateSpace::gain(
            DMatrix::from_diagonal_element(BOGIE_COUNT, BOGIE_COUNT, -c.damping),
            period_s,
        )?)
    }
}

impl ModalSkyhook {
    /// As [`Skyhook::discrete_state_space`], with the bounce/pitch split and recombination as
    /// one 2 × 2 gain on the velocities.
    pub fn discrete_state_space(&self, period_s: f64) -> Result<DiscreteStateSpace, ControlError> {
        let c = self.config();
        let two_lc = 2.0 * c.bogie_half_spacing;
        let bounce = -0.25 * c.bounce_damping;
        let pitch = -c.pitch_damping / (two_lc * two_lc);
        let gain = DMatrix::from_row_slice(
            2,
            2,
            &[
                bounce + pitch,
                bounce - pitch,
                bounce - pitch,
                bounce + pitch,
            ],
        );
        floor_velocities(c.leak_cutoff_hz, period_s)?
            .then(&DiscreteStateSpace::gain(gain, period_s)?)
    }
}

impl Lqr {
    /// Inputs [plant state (n); rail heights under wheelsets 1..4 (m)], outputs the forces
    /// [front; rear] (N): F = −K·(x − S·r), no state. `period_s` must be the design period.
    pub fn discrete_state_space(&self, period_s: f64) -> Result<DiscreteStateSpace, ControlError> {
        let model = self.model();
        designed_for(model.control_period, period_s)?;
        let k = &self.design().gain;
        let n = model.state_count();
        let mut d = DMatrix::zeros(BOGIE_COUNT, n + WHEELSET_COUNT);
        d.columns_mut(0, n).copy_from(&(-k));
        d.columns_mut(n, WHEELSET_COUNT)
            .copy_from(&(k * &model.static_response));
        DiscreteStateSpace::gain(d, period_s)
    }
}

impl Lqg {
    /// Inputs [accelerometer samples (floor front, centre, rear, bogie front, rear; m/s²);
    /// forces applied over the last period (front, rear; N)], outputs the forces [front; rear]
    /// (N), state the Kalman estimate x̂: x̂_{k+1} = Φ·x̂_k + Γ_y·y_k + Γ_F·F_{k−1},
    /// F_k = −K·x̂_{k+1}. `period_s` must be the design period.
    pub fn discrete_state_space(&self, period_s: f64) -> Result<DiscreteStateSpace, ControlError> {
        designed_for(self.model().control_period, period_s)?;
        let (phi, gamma_y, gamma_f) = self.filter().transition_matrices();
        let k = &self.regulator().gain;
        let n = phi.nrows();
        let mut b = DMatrix::zeros(n, ACCELEROMETER_COUNT + BOGIE_COUNT);
        b.columns_mut(0, ACCELEROMETER_COUNT).copy_from(gamma_y);
        b.columns_mut(ACCELEROMETER_COUNT, BOGIE_COUNT)
            .copy_from(gamma_f);
        let c = -(k * phi);
        let d = -(k * &b);
        DiscreteStateSpace::new(phi.clone(), b, c, d, period_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        AccelerometerSamples, LqgConfig, ModalSkyhookConfig, PidConfig, PidGains, SkyhookConfig,
        SuspensionControllerConfig,
    };
    use wagon_plant::two_bogie::{TwoBogieModel, VehicleParameters};

    const T: f64 = 1e-3;

    /// Inputs that exercise every state: two incommensurate sines, zero at step 0 as the
    /// loop's first accelerometer sample is (the coach starts at rest).
    fn signal(k: usize, channel: usize) -> f64 {
        let k = k as f64;
        let c = (channel + 1) as f64;
        (0.031 * k * c).sin() + 0.5 * (0.0077 * k + 0.3 * c).sin() - 0.5 * (0.3 * c).sin()
    }

    /// Runs `form` and `update` side by side from rest on the same inputs; the worst output
    /// difference relative to the largest output.
    fn worst_difference(
        form: &DiscreteStateSpace,
        mut update: impl FnMut(&DVector<f64>) -> DVector<f64>,
        steps: usize,
    ) -> f64 {
        let mut state = DVector::zeros(form.state_count());
        let (mut worst, mut largest) = (0.0f64, 0.0f64);
        for k in 0..steps {
            let m = DVector::from_fn(form.input_count(), |i, _| signal(k, i));
            let (next, u) = form.step(&state, &m);
            state = next;
            let expected = update(&m);
            worst = worst.max((&u - &expected).amax());
            largest = largest.max(expected.amax());
        }
        assert!(largest > 0.0);
        worst / largest
    }

    #[test]
    fn the_suspension_controller_is_its_state_space() {
        for (feedback, leak, filter) in [
            (Feedback::Accelerometer, None, 0.0),
            (Feedback::Accelerometer, Some(0.2), 0.004),
            (Feedback::Displacement, None, 0.002),
        ] {
            let config = SuspensionControllerConfig {
                pid: PidConfig {
                    gains: PidGains::new(269.4, 4397.47, 4.1263),
                    derivative_filter_time: filter,
                    ..PidConfig::default()
                },
                feedback,
                leak_cutoff_hz: leak,
                ..SuspensionControllerConfig::default()
            };
            let mut controller = SuspensionController::new(config, 1000.0).unwrap();
            let form = controller.discrete_state_space(T).unwrap();
            let worst = worst_difference(
                &form,
                |m| DVector::from_element(1, controller.update(m[0], Some(m[1]), T).unwrap()),
                3000,
            );
            assert!(worst < 1e-12, "{feedback:?} {leak:?} {filter}: {worst}");
        }
    }

    #[test]
    fn the_skyhooks_are_their_state_spaces() {
        let mut skyhook = Skyhook::new(SkyhookConfig::default()).unwrap();
        let form = skyhook.discrete_state_space(T).unwrap();
        let worst = worst_difference(
            &form,
            |m| DVector::from_column_slice(&skyhook.update([m[0], m[1]], T).unwrap()),
            3000,
        );
        assert!(worst < 1e-12, "{worst}");
        let mut modal = ModalSkyhook::new(ModalSkyhookConfig::default()).unwrap();
        let form = modal.discrete_state_space(T).unwrap();
        let worst = worst_difference(
            &form,
            |m| DVector::from_column_slice(&modal.update([m[0], m[1]], T).unwrap()),
            3000,
        );
        assert!(worst < 1e-12, "{worst}");
    }

    #[test]
    fn the_lqg_is_its_state_space() {
        let model = TwoBogieModel::new(VehicleParameters::manchester()).unwrap();
        let mut lqg = Lqg::new(&model, T, LqgConfig::default()).unwrap();
        let form = lqg.discrete_state_space(T).unwrap();
        let worst = worst_difference(
            &form,
            |m| {
                let samples = AccelerometerSamples {
                    floor: [m[0], m[1], m[2]],
                    bogie: [m[3], m[4]],
                };
                DVector::from_column_slice(&lqg.update(&samples, [m[5], m[6]]).unwrap())
            },
            2000,
        );
        assert!(worst < 1e-9, "{worst}");
        let err = lqg.discrete_state_space(2e-3).unwrap_err();
        assert!(err.to_string().contains("control_period"), "{err}");
    }

    #[test]
    fn mismatched_shapes_are_refused_by_name() {
        let err = DiscreteStateSpace::new(
            DMatrix::zeros(2, 2),
            DMatrix::zeros(3, 1),
            DMatrix::zeros(1, 2),
            DMatrix::zeros(1, 1),
            T,
        )
        .unwrap_err();
        assert!(err.to_string().contains("B (rows)"), "{err}");
        let err = DiscreteStateSpace::gain(DMatrix::zeros(1, 1), 0.0).unwrap_err();
        assert!(err.to_string().contains("period_s"), "{err}");
    }
}
