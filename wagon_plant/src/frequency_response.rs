//! Frequency response of the linear models: `H(f) = C·(j2πf·I − A)⁻¹·B + D` from every input (the
//! rail heights, the actuator forces) to every output (the bodies' or floor points'
//! accelerations), and the response to one rail profile passed over at a speed, the wheels seeing
//! it with their delays (the wheelbase and bogie-spacing filtering).
//!
//! A is reduced to Hessenberg form once; each frequency is then one O(n²) complex elimination for
//! all inputs at once, so 2 000 frequencies take milliseconds. Discrete-time systems (a closed
//! loop sampled at its control period) are evaluated on the unit circle, z = e^{j2πf·T}.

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
    ///
    /// A is brought to upper Hessenberg form H = Qᵀ·A·Q once (Laub's method), so that each
    /// frequency is one O(n²) elimination of s·I − H instead of an O(n³) LU: a closed loop with
    /// its controller (up to some fifty states) over 2 000 frequencies stays in milliseconds.
    fn at(
        system: (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>),
        output_names: Vec<String>,
        input_names: Vec<String>,
        frequency_hz: &[f64],
        point: impl Fn(f64) -> C64,
    ) -> Result<FrequencyResponse, PlantError> {
        let (a, b, c, d) = system;
        // Balanced first: Householder reflections keep errors small against the largest entry,
        // and a closed loop mixes metres, newtons and 1/T.
        let scale = balancing_scale(a);
        let balanced =
            DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * scale[j] / scale[i]);
        let b = DMatrix::from_fn(b.nrows(), b.ncols(), |i, j| b[(i, j)] / scale[i]);
        let c = DMatrix::from_fn(c.nrows(), c.ncols(), |i, j| c[(i, j)] * scale[j]);
        let (q, hessenberg) = balanced.hessenberg().unpack();
        let complex = |m: &DMatrix<f64>| m.map(|v| C64::new(v, 0.0));
        let b = complex(&(q.transpose() * b));
        let c = complex(&(c * &q));
        let d = complex(d);
        let mut h = Vec::with_capacity(frequency_hz.len());
        for &f in frequency_hz {
            if !(f.is_finite() && f >= 0.0) {
                return Err(PlantError::InvalidFrequencyGrid {
                    reason: format!("frequency {f} Hz is not a finite number >= 0"),
                });
            }
            let x = solve_shifted_hessenberg(&hessenberg, point(f), &b)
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

/// Diagonal D (powers of 2) that makes each row and column of D⁻¹·A·D of about equal norm
/// (Parlett and Reinsch, as LAPACK's gebal without the permutation).
pub(crate) fn balancing_scale(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut scale = vec![1.0; n];
    let mut converged = false;
    while !converged {
        converged = true;
        for i in 0..n {
            let (mut column, mut row) = (0.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                column += (a[(j, i)] * scale[i] / scale[j]).abs();
                row += (a[(i, j)] * scale[j] / scale[i]).abs();
            }
            if column == 0.0 || row == 0.0 {
                continue;
            }
            let (mut f, sum) = (1.0, column + row);
            let (mut c, mut r) = (column, row);
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if (c + r) < 0.95 * sum {
                converged = false;
                scale[i] *= f;
            }
        }
    }
    scale
}

/// X with (s·I − H)·X = B for upper Hessenberg H: Gaussian elimination of the one subdiagonal,
/// pivoting between neighbouring rows, then back substitution. `None` on a zero pivot (s an
/// eigenvalue of H).
fn solve_shifted_hessenberg(
    hessenberg: &DMatrix<f64>,
    s: C64,
    b: &DMatrix<C64>,
) -> Option<DMatrix<C64>> {
    let n = hessenberg.nrows();
    let mut m = DMatrix::from_fn(n, n, |i, j| {
        let v = C64::new(-hessenberg[(i, j)], 0.0);
        if i == j {
            v + s
        } else if i > j + 1 {
            C64::new(0.0, 0.0)
        } else {
            v
        }
    });
    let mut x = b.clone();
    for k in 0..n.saturating_sub(1) {
        if m[(k + 1, k)].norm() > m[(k, k)].norm() {
            m.swap_rows(k, k + 1);
            x.swap_rows(k, k + 1);
        }
        let pivot = m[(k, k)];
        if pivot.norm() == 0.0 {
            return None;
        }
        let factor = m[(k + 1, k)] / pivot;
        if factor.norm() != 0.0 {
            for j in k..n {
                let v = m[(k, j)];
                m[(k + 1, j)] -= factor * v;
            }
            for j in 0..x.ncols() {
                let v = x[(k, j)];
                x[(k + 1, j)] -= factor * v;
            }
        }
    }
    for i in (0..n).rev() {
        let pivot = m[(i, i)];
        if pivot.norm() == 0.0 {
            return None;
        }
        for j in 0..x.ncols() {
            let mut v = x[(i, j)];
            for l in i + 1..n {
                v -= m[(i, l)] * x[(l, j)];
            }
            x[(i, j)] = v / pivot;
        }
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Hessenberg elimination gives what a dense LU of s·I − A gives.
    #[test]
    fn the_hessenberg_solve_is_the_lu_solve() {
        let n = 9;
        let a = DMatrix::from_fn(n, n, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + (i == j) as u8 as f64 * -20.0
        });
        let b = DMatrix::from_fn(n, 2, |i, j| (i + 2 * j) as f64 - 4.0);
        let (q, hessenberg) = a.clone().hessenberg().unpack();
        for s in [C64::new(0.0, 3.0), C64::new(0.7, 0.7), C64::new(-1.0, 0.0)] {
            let complex = |m: &DMatrix<f64>| m.map(|v| C64::new(v, 0.0));
            let dense = (DMatrix::from_diagonal_element(n, n, s) - complex(&a))
                .lu()
                .solve(&complex(&b))
                .unwrap();
            let reduced =
                solve_shifted_hessenberg(&hessenberg, s, &complex(&(q.transpose() * &b))).unwrap();
            let x = complex(&q) * reduced;
            assert!((x - &dense).norm() < 1e-12 * dense.norm(), "{s}");
        }
    }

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
