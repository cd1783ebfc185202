//! Steady-state Kalman filter of the two-bogie coach's deviation state ([`DeviationModel`]) from
//! the accelerometers the controller receives: the floor's at the front, centre and rear and the
//! two bogies'.
//!
//! Each sample is the mean acceleration over the control period that just ended, the velocity
//! change over it divided by T. So the sample y_k taken at t_k measures the previous state:
//!
//! y_k = C_v·(x̃_k⁻ − x̃_{k−1})/T = C_y·x̃_{k−1} + D_y·F_{k−1} + v_k,
//! C_y = C_v·(A_d − I)/T, D_y = C_v·B_d/T,
//!
//! x̃_k⁻ the state at t_k before the rails' jump, which only moves displacements, so exactly
//! (C_v picks the sensors' velocities). The filter therefore estimates x̃_{k−1} from y_k and then
//! predicts x̂_k = A_d·x̂_{k−1|k} + B_d·F_{k−1}, the state the regulator acts on at t_k.
//!
//! Noise model: the rail heights are unknown, entering as the state jump −S·Δr between periods
//! ([`DeviationModel`]); Δr_i = T·ṙ_i with each wheelset's rail velocity ṙ_i white and
//! independent of the others, of RMS [`KalmanNoise::rail_velocity_rms`] (a random walk of the rail
//! height: the slope PSD of the FRA and ERRI spectra is roughly flat over the wavelengths that move
//! the body, so the speed times that slope is a roughly white rail velocity). Each accelerometer
//! sample carries white noise of the RMS given, which sets how far the filter trusts it. Both
//! intensities are tuning knobs as much as physics: their ratio sets the filter's bandwidth.
//!
//! F is the force the actuators APPLIED over the period (after their force limit), not the one
//! the regulator asked for: the filter then predicts what the coach really did, and a saturated
//! actuator cannot drive the estimate, and with it the command, away from the truth. That is the
//! anti-windup of an observer-based controller.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use wagon_plant::two_bogie::BOGIE_COUNT;

use crate::deviation_model::{ACCELEROMETER_COUNT, FLOOR_POINT_COUNT};
use crate::error::{finite_input, non_negative, positive};
use crate::riccati::{solve_dare, DareSolution};
use crate::{ControlError, DeviationModel};

/// One sample of every accelerometer: the mean acceleration over the control period that just
/// ended, m/s², gravity removed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AccelerometerSamples {
    /// Car-body floor at the front (above bogie 1), centre and rear (above bogie 2).
    pub floor: [f64; FLOOR_POINT_COUNT],
    /// Front and rear bogie centres.
    pub bogie: [f64; BOGIE_COUNT],
}

impl AccelerometerSamples {
    fn vector(&self) -> nalgebra::SVector<f64, ACCELEROMETER_COUNT> {
        let [f1, f2, f3] = self.floor;
        let [b1, b2] = self.bogie;
        [f1, f2, f3, b1, b2].into()
    }
}

/// Noise intensities of the filter's model (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KalmanNoise {
    /// RMS vertical rail velocity under each wheelset, m/s (≥ 0), white at the control rate.
    pub rail_velocity_rms: f64,
    /// RMS noise of a floor accelerometer sample, m/s² (> 0).
    pub floor_accelerometer_noise: f64,
    /// RMS noise of a bogie accelerometer sample, m/s² (> 0).
    pub bogie_accelerometer_noise: f64,
}

impl Default for KalmanNoise {
    /// Tuned with [`crate::LqrWeights::default`] on the Manchester coach (`wagon_sim`'s
    /// `two_bogie_controllers` test). FRA class 4 at 40 m/s has a rail velocity of about 0.15 m/s
    /// RMS over 1 … 100 m wavelengths (slope variance k·A_v·Ω_c·[atan(Ω/Ω_c)] ≈ (3.9 mm/m)²);
    /// 0.05 m/s trusts the accelerometers less, which keeps the filter's leak of the whole
    /// coach's velocity (the slowest mode of its error) near 0.04 Hz, so an accelerometer bias
    /// stays a bounded velocity error, for 1 % more centre-floor Wb RMS than 0.2 m/s gives. The
    /// bogie accelerometer, which sees the wheelsets' high-frequency motion, is trusted less than
    /// the floor's.
    fn default() -> Self {
        Self {
            rail_velocity_rms: 0.05,
            floor_accelerometer_noise: 0.01,
            bogie_accelerometer_noise: 0.1,
        }
    }
}

impl KalmanNoise {
    /// Checks every intensity, naming the one that is wrong.
    pub fn validate(&self) -> Result<(), ControlError> {
        non_negative("rail_velocity_rms", self.rail_velocity_rms)?;
        positive("floor_accelerometer_noise", self.floor_accelerometer_noise)?;
        positive("bogie_accelerometer_noise", self.bogie_accelerometer_noise)?;
        Ok(())
    }
}

/// See the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct CoachKalmanFilter {
    model: DeviationModel,
    noise: KalmanNoise,
    /// C_y (5 × n) and D_y (5 × 2).
    measurement: (DMatrix<f64>, DMatrix<f64>),
    /// L (n × 5): x̂_{k−1|k} = x̂_{k−1} + L·(y_k − C_y·x̂_{k−1} − D_y·F_{k−1}).
    gain: DMatrix<f64>,
    /// The steady-state Riccati solution: P, the covariance of x̂_k's error.
    design: DareSolution,
    /// The update and the prediction folded into one step, see [`Transition`].
    transition: Transition,
    /// x̂_k, the deviation state predicted for the current control step.
    estimate: DVector<f64>,
    /// Where x̂_{k+1} is formed before it replaces x̂_k.
    next_estimate: DVector<f64>,
}

/// x̂_{k+1} = A_d(x̂_k + L(y − C_y·x̂_k − D_y·F)) + B_d·F = Φ·x̂_k + Γ_y·y + Γ_F·F with
/// Φ = A_d(I − L·C_y), Γ_y = A_d·L, Γ_F = B_d − A_d·L·D_y: one n × n product a step instead of
/// three, and no allocation.
#[derive(Debug, Clone, PartialEq)]
struct Transition {
    state: DMatrix<f64>,
    samples: DMatrix<f64>,
    forces: DMatrix<f64>,
}

impl Transition {
    fn new(
        model: &DeviationModel,
        measurement: &(DMatrix<f64>, DMatrix<f64>),
        gain: &DMatrix<f64>,
    ) -> Self {
        let (cy, dy) = measurement;
        let n = model.state_count();
        let ad_gain = &model.ad * gain;
        Self {
            state: &model.ad * (DMatrix::identity(n, n) - gain * cy),
            forces: &model.bd - &ad_gain * dy,
            samples: ad_gain,
        }
    }
}

impl CoachKalmanFilter {
    /// The filter of `model` under `noise`, its estimate at rest.
    pub fn new(model: DeviationModel, noise: KalmanNoise) -> Result<Self, ControlError> {
        let t = model.control_period;
        let n = model.state_count();
        let cy = &model.sensor_velocity * (&model.ad - DMatrix::identity(n, n)) / t;
        let dy = &model.sensor_velocity * &model.bd / t;
        let (gain, design) = design(&model, &cy, &noise)?;
        let measurement = (cy, dy);
        Ok(Self {
            transition: Transition::new(&model, &measurement, &gain),
            estimate: DVector::zeros(n),
            next_estimate: DVector::zeros(n),
            model,
            noise,
            measurement,
            gain,
            design,
        })
    }

    pub fn model(&self) -> &DeviationModel {
        &self.model
    }

    pub fn noise(&self) -> &KalmanNoise {
        &self.noise
    }

    /// L and the Riccati solution (P in `x`).
    pub fn design(&self) -> (&DMatrix<f64>, &DareSolution) {
        (&self.gain, &self.design)
    }

    /// Φ, Γ_y and Γ_F of x̂_{k+1} = Φ·x̂_k + Γ_y·y_k + Γ_F·F_{k−1}: the filter's recursion.
    pub(crate) fn transition_matrices(&self) -> (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>) {
        let t = &self.transition;
        (&t.state, &t.samples, &t.forces)
    }

    /// x̂_k: the deviation state predicted for the current step.
    pub fn estimate(&self) -> &DVector<f64> {
        &self.estimate
    }

    /// New noise intensities, the gain recomputed and the estimate kept; on an error the old
    /// ones stay.
    pub fn retune(&mut self, noise: KalmanNoise) -> Result<(), ControlError> {
        let (gain, design) = design(&self.model, &self.measurement.0, &noise)?;
        self.transition = Transition::new(&self.model, &self.measurement, &gain);
        self.gain = gain;
        self.design = design;
        self.noise = noise;
        Ok(())
    }

    /// Takes step k's samples (over the period that just ended) and the forces the actuators
    /// applied over that period (N, front then rear); returns x̂_k.
    pub fn update(
        &mut self,
        samples: &AccelerometerSamples,
        applied_forces: [f64; BOGIE_COUNT],
    ) -> Result<&DVector<f64>, ControlError> {
        finite_input("floor_acceleration", &samples.floor)?;
        finite_input("bogie_acceleration", &samples.bogie)?;
        finite_input("applied_forces", &applied_forces)?;
        let t = &self.transition;
        let y = samples.vector();
        let u = nalgebra::Vector2::from(applied_forces);
        self.next_estimate.gemv(1.0, &t.state, &self.estimate, 0.0);
        self.next_estimate.gemv(1.0, &t.samples, &y, 1.0);
        self.next_estimate.gemv(1.0, &t.forces, &u, 1.0);
        std::mem::swap(&mut self.estimate, &mut self.next_estimate);
        Ok(&self.estimate)
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.estimate.fill(0.0);
    }
}

/// L = P·C_yᵀ(C_y·P·C_yᵀ + V)⁻¹ with P from the dual DARE (A_dᵀ, C_yᵀ, Q_w, V).
fn design(
    model: &DeviationModel,
    cy: &DMatrix<f64>,
    noise: &KalmanNoise,
) -> Result<(DMatrix<f64>, DareSolution), ControlError> {
    noise.validate()?;
    let rail_step = noise.rail_velocity_rms * model.control_period;
    let process =
        &model.static_response * model.static_response.transpose() * (rail_step * rail_step);
    let measurement = DMatrix::from_diagonal(&DVector::from_iterator(
        ACCELEROMETER_COUNT,
        std::iter::repeat_n(noise.floor_accelerometer_noise, FLOOR_POINT_COUNT)
            .chain(std::iter::repeat_n(
                noise.bogie_accelerometer_noise,
                BOGIE_COUNT,
            ))
            .map(|s| s * s),
    ));
    let design = solve_dare(
        &model.ad.transpose(),
        &cy.transpose(),
        &process,
        &measurement,
        None,
    )?;
    let p = &design.x;
    let innovation_covariance = cy * p * cy.transpose() + &measurement;
    let gain_transposed = innovation_covariance
        .cholesky()
        .ok_or(ControlError::NotPositiveDefinite {
            matrix: "c p c' + v",
        })?
        .solve(&(cy * p));
    Ok((gain_transposed.transpose(), design))
}

#[cfg(test)]
mod tests {
    use super::*;
    use wagon_plant::two_bogie::{TwoBogieModel, VehicleParameters};

    fn filter() -> CoachKalmanFilter {
        let model = TwoBogieModel::new(VehicleParameters::manchester()).unwrap();
        CoachKalmanFilter::new(
            DeviationModel::new(&model, 1e-3).unwrap(),
            KalmanNoise::default(),
        )
        .unwrap()
    }

    /// Runs the discrete plant from a bounced, pitched and deflected state, the actuators pushing,
    /// without rail motion or sensor noise, with the filter started at rest; returns the error of
    /// the estimate relative to the initial one after each of `checkpoints` steps.
    fn estimate_error(noise: KalmanNoise, checkpoints: &[usize]) -> Vec<f64> {
        let model = TwoBogieModel::new(VehicleParameters::manchester()).unwrap();
        let m = DeviationModel::new(&model, 1e-3).unwrap();
        let mut f = CoachKalmanFilter::new(m.clone(), noise).unwrap();
        let mut truth = DVector::zeros(20);
        truth[0] = 0.01;
        truth[1] = -2e-3;
        truth[2] = -5e-3;
        truth[10] = 0.05;
        truth[13] = -0.02;
        let initial_error = (f.estimate() - &truth).norm();
        let mut forces = [0.0; 2];
        let mut errors = Vec::new();
        for k in 1..=*checkpoints.iter().max().unwrap_or(&0) {
            let next = &m.ad * &truth + &m.bd * DVector::from_column_slice(&forces);
            // The sample of the period that ends now, as the loop forms it.
            let y = (&m.sensor_velocity * (&next - &truth)) / m.control_period;
            let samples = AccelerometerSamples {
                floor: [y[0], y[1], y[2]],
                bogie: [y[3], y[4]],
            };
            truth = next;
            let error = (f.update(&samples, forces).unwrap() - &truth).norm();
            if checkpoints.contains(&k) {
                errors.push(error / initial_error);
            }
            forces = [
                2e3 * (k as f64 * 0.01).sin(),
                -1e3 * (k as f64 * 0.03).cos(),
            ];
        }
        errors
    }

    /// With sensors trusted little against the rail, the filter's slowest error mode decays in
    /// about 0.45 s (spectral radius 0.9978 at 1 ms): after 8 s the error is gone.
    #[test]
    fn the_estimate_converges_to_the_true_state() {
        let noise = KalmanNoise {
            rail_velocity_rms: 0.01,
            floor_accelerometer_noise: 0.1,
            bogie_accelerometer_noise: 0.1,
        };
        let errors = estimate_error(noise, &[1000, 8000]);
        assert!(errors[0] < 0.5 && errors[1] < 1e-6, "{errors:?}");
    }

    /// The default filter trusts its accelerometers more: the uniform velocity of the whole coach,
    /// which only their integral shows, leaks out slowly (the Kalman gain's own version of the
    /// skyhook's high-pass leak), everything else fast.
    #[test]
    fn the_default_estimate_converges_too() {
        let errors = estimate_error(KalmanNoise::default(), &[2000, 20000]);
        assert!(
            errors[1] < 0.05 && errors[1] < errors[0] / 20.0,
            "{errors:?}"
        );
    }

    #[test]
    fn the_filter_is_stable_and_retunable() {
        let mut f = filter();
        let (gain, design) = f.design();
        let m = f.model();
        let n = m.state_count();
        let cy = &m.sensor_velocity * (&m.ad - DMatrix::identity(n, n)) / m.control_period;
        // Error dynamics of the prediction: e_{k+1} = A_d(I − L·C_y)e_k.
        let error_dynamics = &m.ad * (DMatrix::identity(n, n) - gain * &cy);
        let rho = crate::riccati::spectral_radius(&error_dynamics);
        assert!(rho < 1.0, "{rho}");
        assert!(design.x.iter().all(|v| v.is_finite()));
        let before = gain.norm();
        f.retune(KalmanNoise {
            floor_accelerometer_noise: 1.0,
            bogie_accelerometer_noise: 1.0,
            ..KalmanNoise::default()
        })
        .unwrap();
        // Noisier sensors are trusted less.
        assert!(f.design().0.norm() < before);
        let err = f
            .retune(KalmanNoise {
                floor_accelerometer_noise: 0.0,
                ..KalmanNoise::default()
            })
            .unwrap_err();
        assert!(
            err.to_string().contains("floor_accelerometer_noise"),
            "{err}"
        );
        assert_eq!(f.noise().floor_accelerometer_noise, 1.0);
        let err = f
            .update(
                &AccelerometerSamples {
                    bogie: [f64::NAN, 0.0],
                    ..AccelerometerSamples::default()
                },
                [0.0; 2],
            )
            .unwrap_err();
        assert!(err.to_string().contains("bogie_acceleration"), "{err}");
    }
}
