//! Frequency response of the linear models: `H(f) = C·(j2πf·I − A)⁻¹·B + D` from every input (the
//! rail heights, the actuator forces) to every output (the bodies' or floor points'
//! accelerations), and the response to one rail profile passed over at a speed, the wheels seeing
//! it with their delays (the wheelbase and bogie-spacing filtering).
//!
//! Each frequency is one complex LU solve of the n×n system for all inputs at once; the models
//! are small (12 to 22 states), so 2 000 frequencies take milliseconds.

use nalgebra::{Complex, DMatrix};

use crate::two_bogie::{TwoBogieModel, FLOOR_POINT_NAMES, TWO_BOGIE_INPUT_NAMES};
use crate::{PlantError, StateSpace, BODY_COUNT, BODY_NAMES, INPUT_COUNT, WHEEL_NAMES};

/// A complex number of the responses.
pub type C64 = Complex<f64>;

/// Frequencies from `low_hz` to `high_hz`, `count` of them evenly spaced on a log axis.
///
/// # Errors
/// [`PlantError::InvalidFrequencyGrid`] unless 0 < `low_hz` < `high_hz`, both finite, and
/// `count` ≥ 2.
pub fn log_frequency_grid(low_hz: f64, high_hz: f64, count: usize) -> Result<Vec<f64>, PlantError> {
    if !(low_hz.is_finite() && high_hz.is_finite() && low_hz > 0.0 && high_hz > low_hz) {
        return Err(PlantError::InvalidFrequencyGrid {
            reason: format!("needs 0 < low < high, got {low_hz} Hz to {high_hz} Hz"),
        });
    }
    if count < 2 {
        return Err(PlantError::InvalidFrequencyGrid {
            reason: format!("needs at least 2 frequencies, got {count}"),
        });
    }
    let ratio = (high_hz / low_hz).ln();
    Ok((0..count)
        .map(|i| low_hz * (ratio * i as f64 / (count - 1) as f64).exp())
        .collect())
}

/// The frequency response of a model at a grid of frequencies.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyResponse {
    pub frequency_hz: Vec<f64>,
    /// Names of the outputs (rows of each H), with their unit's quantity: `coach.acceleration`.
    pub output_names: Vec<String>,
    /// Names of the inputs (columns of each H): `rail_height.wheel_11`, `actuator_force`.
    pub input_names: Vec<String>,
    /// H at each frequency: outputs × inputs, (output unit) per (input unit).
    pub h: Vec<DMatrix<C64>>,
}

impl FrequencyResponse {
    /// The response of ẋ = A·x + B·u, y = C·x + D·u at `frequency_hz` (each finite and ≥ 0).
    ///
    /// # Errors
    /// [`PlantError::InvalidFrequencyGrid`] for a bad frequency, [`PlantError::SingularAt`] where
    /// j2πf·I − A is singular (a pole on the imaginary axis: an undamped mode or rigid motion).
    pub fn new(
        system: (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>),
        output_names: Vec<String>,
        input_names: Vec<String>,
        frequency_hz: &[f64],
    ) -> Result<FrequencyResponse, PlantError> {
        Self::at(system, output_names, input_names, frequency_hz, |f| {
            C64::new(0.0, 2.0 * std::f64::consts::PI * f)
        })
    }

    /// The response of the discrete-time x_{k+1} = A·x_k + B·u_k, y_k = C·x_k + D·u_k, one step
    /// every `period_s` s, at `frequency_hz`: C·(z·I − A)⁻¹·B + D at z = e^{j2πf·T}, from a
    /// sampled sine input to the sampled sine output (periodic in f with period 1/T).
    ///
    /// # Errors
    /// As [`FrequencyResponse::new`] (a pole on the unit circle is singular), and
    /// [`PlantError::InvalidFrequencyGrid`] for a period that is not positive and finite.
    pub fn of_discrete(
        system: (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>),
        period_s: f64,
        output_names: Vec<String>,
        input_names: Vec<String>,
        frequency_hz: &[f64],
    ) -> Result<FrequencyResponse, PlantError> {
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(PlantError::InvalidFrequencyGrid {
                reason: format!("sample period {period_s} s is not a positive finite number"),
            });
        }
        Self::at(system, output_names, input_names, frequency_hz, |f| {
            let phase = 2.0 * std::f64::consts::PI * f * period_s;
            C64::new(phase.cos(), phase.sin())
        })
    }

    /// C·(s·I − A)⁻¹·B + D at s = `point(f)` for each frequency.
    fn at(
        system: (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>),
        output_names: Vec<String>,
        input_names: Vec<String>,
        frequency_hz: &[f64],
        point: impl Fn(f64) -> C64,
    ) -> Result<FrequencyResponse, PlantError> {
        let (a, b, c, d) = system;
        let n = a.nrows();
        let complex = |m: &DMatrix<f64>| m.map(|v| C64::new(v, 0.0));
        let (a, b, c, d) = (complex(a), complex(b), complex(c), complex(d));
        let mut h = Vec::with_capacity(frequency_hz.len());
        for &f in frequency_hz {
            if !(f.is_finite() && f >= 0.0) {
                return Err(PlantError::InvalidFrequencyGrid {
                    reason: format!("frequency {f} Hz is not a finite number >= 0"),
                });
            }
            let system = DMatrix::from_diagonal_element(n, n, point(f)) - &a;
            let x = system
                .lu()
                .solve(&b)
                .ok_or(PlantError::SingularAt { frequency_hz: f })?;
            h.push(&c * x + &d);
        }
        Ok(FrequencyResponse {
            frequency_hz: frequency_hz.to_vec(),
            output_names,
            input_names,
            h,
        })
    }

    /// Output and input names of [`FrequencyResponse::of_paper`]: each body's acceleration; the
    /// four rail heights, then the actuator force.
    pub fn paper_names() -> (Vec<String>, Vec<String>) {
        let outputs = BODY_NAMES
            .iter()
            .map(|b| format!("{b}.acceleration"))
            .collect();
        let inputs = WHEEL_NAMES
            .iter()
            .map(|w| format!("rail_height.{w}"))
            .chain(std::iter::once("actuator_force".to_string()))
            .collect();
        (outputs, inputs)
    }

    /// Output and input names of [`FrequencyResponse::of_two_bogie`]: the floor acceleration at
    /// front, centre and rear and each bogie's; the four rail heights, then the two actuator
    /// forces.
    pub fn two_bogie_names() -> (Vec<String>, Vec<String>) {
        let outputs = FLOOR_POINT_NAMES
            .iter()
            .map(|p| format!("car_body.{p}.acceleration"))
            .chain(["bogie_front", "bogie_rear"].map(|b| format!("{b}.acceleration")))
            .collect();
        let inputs = TWO_BOGIE_INPUT_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect();
        (outputs, inputs)
    }

    /// The paper model's response: from the four rail heights and the actuator force to the
    /// acceleration of each of its six bodies.
    pub fn of_paper(model: &StateSpace, frequency_hz: &[f64]) -> Result<Self, PlantError> {
        let n = BODY_COUNT;
        let a = DMatrix::from_fn(2 * n, 2 * n, |i, j| model.a[(i, j)]);
        let b = DMatrix::from_fn(2 * n, INPUT_COUNT, |i, j| model.b[(i, j)]);
        // The accelerations are the lower half of ẋ = A·x + B·u.
        let c = a.rows(n, n).into_owned();
        let d = b.rows(n, n).into_owned();
        let (outputs, inputs) = Self::paper_names();
        FrequencyResponse::new((&a, &b, &c, &d), outputs, inputs, frequency_hz)
    }

    /// The two-bogie coach's response: from the four rail heights and the two actuator forces to
    /// the floor acceleration at front, centre and rear and each bogie's bounce acceleration.
    pub fn of_two_bogie(model: &TwoBogieModel, frequency_hz: &[f64]) -> Result<Self, PlantError> {
        let n = model.dof_count();
        let lc = model.parameters.bogie_half_spacing;
        let accelerations_a = model.a.rows(n, n);
        let accelerations_b = model.b.rows(n, n);
        let mut rows: Vec<nalgebra::DVector<f64>> =
            [lc, 0.0, -lc].iter().map(|&x| model.floor_row(x)).collect();
        for bogie in 0..2 {
            let mut row = nalgebra::DVector::zeros(n);
            row[model.bogie_bounce_index(bogie)] = 1.0;
            rows.push(row);
        }
        let c = DMatrix::from_fn(rows.len(), 2 * n, |o, j| {
            rows[o].dot(&accelerations_a.column(j))
        });
        let d = DMatrix::from_fn(rows.len(), model.b.ncols(), |o, j| {
            rows[o].dot(&accelerations_b.column(j))
        });
        let (outputs, inputs) = Self::two_bogie_names();
        FrequencyResponse::new((&model.a, &model.b, &c, &d), outputs, inputs, frequency_hz)
    }

    /// The response of every output to one rail profile under the wheels `rail_inputs` (columns
    /// of H), wheel i seeing it `delays_s[i]` after the first: Σᵢ H[:, i]·e^(−j2πf·τᵢ), per
    /// frequency (outputs long).
    ///
    /// # Errors
    /// [`PlantError::InvalidProfileInputs`] if `rail_inputs` and `delays_s` differ in length, a
    /// column is not one of H's or a delay is not finite.
    pub fn profile_response(
        &self,
        rail_inputs: &[usize],
        delays_s: &[f64],
    ) -> Result<Vec<Vec<C64>>, PlantError> {
        let refuse = |reason: String| PlantError::InvalidProfileInputs { reason };
        if rail_inputs.len() != delays_s.len() {
            return Err(refuse(format!(
                "{} rail inputs but {} delays",
                rail_inputs.len(),
                delays_s.len()
            )));
        }
        if let Some(&i) = rail_inputs.iter().find(|&&i| i >= self.input_names.len()) {
            return Err(refuse(format!(
                "input {i}: the model has {} inputs",
                self.input_names.len()
            )));
        }
        if let Some(tau) = delays_s.iter().find(|t| !t.is_finite()) {
            return Err(refuse(format!("delay {tau} s is not finite")));
        }
        Ok(self
            .frequency_hz
            .iter()
            .zip(&self.h)
            .map(|(&f, h)| {
                (0..h.nrows())
                    .map(|o| {
                        rail_inputs
                            .iter()
                            .zip(delays_s)
                            .map(|(&i, &tau)| {
                                let phase = -2.0 * std::f64::consts::PI * f * tau;
                                h[(o, i)] * C64::new(phase.cos(), phase.sin())
                            })
                            .sum()
                    })
                    .collect()
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x_{k+1} = a·x_k + u_k, y_k = x_k: H(z) = 1/(z − a), checked against the sampled sine it
    /// settles to.
    #[test]
    fn a_discrete_first_order_system_is_one_over_z_minus_a() {
        let (a, period, f) = (0.9, 1e-2, 3.0);
        let m = |v: f64| DMatrix::from_element(1, 1, v);
        let response = FrequencyResponse::of_discrete(
            (&m(a), &m(1.0), &m(1.0), &m(0.0)),
            period,
            vec!["y".into()],
            vec!["u".into()],
            &[f],
        )
        .unwrap();
        let omega_t = 2.0 * std::f64::consts::PI * f * period;
        let z = C64::new(omega_t.cos(), omega_t.sin());
        let expected = C64::new(1.0, 0.0) / (z - a);
        assert!((response.h[0][(0, 0)] - expected).norm() < 1e-12);
        // Driven by cos(ω·k·T) from rest, y settles to Re(H·e^{jωkT}).
        let mut x = 0.0;
        for k in 0..2000 {
            let y = x;
            x = a * x + (omega_t * k as f64).cos();
            if k == 1999 {
                let settled = (expected * C64::new(0.0, omega_t * k as f64).exp()).re;
                assert!((y - settled).abs() < 1e-9, "{y} vs {settled}");
            }
        }
        let err = FrequencyResponse::of_discrete(
            (&m(a), &m(1.0), &m(1.0), &m(0.0)),
            0.0,
            vec![],
            vec![],
            &[f],
        )
        .unwrap_err();
        assert!(err.to_string().contains("sample period"), "{err}");
    }
}
