use nalgebra::{DMatrix, SMatrix, SVector};

use super::{
    TwoBogieModel, TwoBogieResponse, BOGIE_COUNT, FLEXIBLE_STATE_COUNT, RIGID_STATE_COUNT,
    TWO_BOGIE_INPUT_COUNT, TWO_BOGIE_INPUT_NAMES, WHEELSET_COUNT,
};
use crate::PlantError;

/// Inputs held over a step: rail height under each wheelset 1..4 (m) and each bogie's actuator
/// force, front then rear (N, positive pushes the car body up and the bogie down).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TwoBogieInputs {
    pub rail_heights: [f64; WHEELSET_COUNT],
    pub actuator_forces: [f64; BOGIE_COUNT],
}

impl TwoBogieInputs {
    /// u in input order.
    pub fn vector(&self) -> [f64; TWO_BOGIE_INPUT_COUNT] {
        let [r1, r2, r3, r4] = self.rail_heights;
        let [f1, f2] = self.actuator_forces;
        [r1, r2, r3, r4, f1, f2]
    }

    fn validate(&self) -> Result<(), PlantError> {
        for (name, value) in TWO_BOGIE_INPUT_NAMES.into_iter().zip(self.vector()) {
            if !value.is_finite() {
                return Err(PlantError::NonFiniteInput { name, value });
            }
        }
        Ok(())
    }
}

/// Exact zero-order-hold stepper of an N-state two-bogie model with a fixed step: x[k+1] =
/// A_d·x[k] + B_d·u[k]. Fixed-size so that the product is unrolled and vectorised.
pub type ZohStepper20 = TwoBogieStepper<RIGID_STATE_COUNT>;
/// The stepper of the model with car-body bending.
pub type ZohStepper22 = TwoBogieStepper<FLEXIBLE_STATE_COUNT>;

/// The two-bogie coach integrated in time by exact zero-order hold, starting at rest in static
/// equilibrium on level track.
#[derive(Debug, Clone)]
pub struct TwoBogieStepper<const N: usize> {
    model: TwoBogieModel,
    step: f64,
    ad: SMatrix<f64, N, N>,
    bd: SMatrix<f64, N, TWO_BOGIE_INPUT_COUNT>,
    state: SVector<f64, N>,
    last_inputs: TwoBogieInputs,
    steps_taken: u64,
}

impl<const N: usize> TwoBogieStepper<N> {
    /// Discretises `model` for steps of `step` seconds; N must be its state count (20 rigid, 22
    /// with bending).
    pub fn new(model: TwoBogieModel, step: f64) -> Result<Self, PlantError> {
        if model.state_count() != N {
            return Err(PlantError::StateCount {
                expected: N,
                actual: model.state_count(),
            });
        }
        if !(step.is_finite() && step > 0.0) {
            return Err(PlantError::InvalidStep {
                name: "physics_step",
                reason: "must be a positive finite number",
                value: step,
            });
        }
        let (ad, bd) = zero_order_hold(&model.a, &model.b, step);
        Ok(Self {
            model,
            step,
            ad: SMatrix::from_iterator(ad.iter().copied()),
            bd: SMatrix::from_iterator(bd.iter().copied()),
            state: SVector::zeros(),
            last_inputs: TwoBogieInputs::default(),
            steps_taken: 0,
        })
    }

    pub fn model(&self) -> &TwoBogieModel {
        &self.model
    }

    /// Physics step, s.
    pub fn step_size(&self) -> f64 {
        self.step
    }

    /// A_d and B_d.
    pub fn discrete(&self) -> (&SMatrix<f64, N, N>, &SMatrix<f64, N, TWO_BOGIE_INPUT_COUNT>) {
        (&self.ad, &self.bd)
    }

    pub fn steps_taken(&self) -> u64 {
        self.steps_taken
    }

    /// Simulation time, s.
    pub fn time(&self) -> f64 {
        self.steps_taken as f64 * self.step
    }

    /// The raw state [z; ż].
    pub fn state(&self) -> &[f64; N] {
        &self.state.data.0[0]
    }

    /// Advances `count` steps with `inputs` held over all of them. Non-finite inputs are refused
    /// and leave the state untouched.
    pub fn advance(&mut self, inputs: &TwoBogieInputs, count: u32) -> Result<(), PlantError> {
        inputs.validate()?;
        // Held inputs: B_d·u is the same every step, so it is formed once.
        let bu = self.bd * SVector::<f64, TWO_BOGIE_INPUT_COUNT>::from(inputs.vector());
        let mut x = self.state;
        for _ in 0..count {
            x = zoh_step(&self.ad, &x, &bu);
        }
        self.state = x;
        self.last_inputs = *inputs;
        self.steps_taken += u64::from(count);
        Ok(())
    }

    /// The response now, accelerations from the inputs of the last step (the left limit).
    pub fn response(&self) -> TwoBogieResponse {
        TwoBogieResponse::of(&self.model, self.state(), &self.last_inputs.vector())
    }
}

/// A_d·x + B_d·u, column by column over fixed-size arrays: the loops have constant bounds, so the
/// compiler unrolls and vectorises them without nalgebra's generic product overhead.
#[inline]
fn zoh_step<const N: usize>(
    ad: &SMatrix<f64, N, N>,
    x: &SVector<f64, N>,
    bu: &SVector<f64, N>,
) -> SVector<f64, N> {
    let a = &ad.data.0;
    let x = &x.data.0[0];
    let mut y = bu.data.0[0];
    for j in 0..N {
        for i in 0..N {
            y[i] += a[j][i] * x[j];
        }
    }
    SVector::from(y)
}

/// A_d = e^{A·h} and B_d = ∫₀ʰ e^{A·τ}dτ·B from the exponential of [[A, B], [0, 0]]·h (Van Loan),
/// as [`crate::Plant`] does for the one-bogie model, at any size.
pub fn zero_order_hold(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut augmented = DMatrix::zeros(n + m, n + m);
    augmented.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    augmented.view_mut((0, n), (n, m)).copy_from(&(b * h));
    let e = augmented.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::two_bogie::VehicleParameters;

    fn stepper(h: f64) -> ZohStepper20 {
        ZohStepper20::new(
            TwoBogieModel::new(VehicleParameters::manchester()).unwrap(),
            h,
        )
        .unwrap()
    }

    #[test]
    fn the_size_must_match_the_model() {
        let flexible = VehicleParameters::manchester()
            .with("bending_frequency_hz", 9.0)
            .unwrap()
            .unwrap();
        let err = ZohStepper20::new(TwoBogieModel::new(flexible).unwrap(), 1e-3).unwrap_err();
        assert!(err.to_string().contains("bending_frequency_hz"), "{err}");
        assert!(ZohStepper22::new(TwoBogieModel::new(flexible).unwrap(), 1e-3).is_ok());
        let err = ZohStepper20::new(
            TwoBogieModel::new(VehicleParameters::manchester()).unwrap(),
            0.0,
        )
        .unwrap_err();
        assert!(err.to_string().contains("physics_step"), "{err}");
    }

    #[test]
    fn non_finite_inputs_are_refused_by_name() {
        let mut s = stepper(1e-3);
        let mut inputs = TwoBogieInputs::default();
        inputs.actuator_forces[1] = f64::NAN;
        let err = s.advance(&inputs, 1).unwrap_err();
        assert!(
            err.to_string().contains("actuator_force.bogie_rear"),
            "{err}"
        );
        assert_eq!(s.steps_taken(), 0);
    }

    #[test]
    fn the_hand_product_is_nalgebras() {
        let mut s = stepper(1e-4);
        let (ad, bd) = (*s.discrete().0, *s.discrete().1);
        let inputs = TwoBogieInputs {
            rail_heights: [1e-3, -2e-3, 0.5e-3, 0.0],
            actuator_forces: [1e3, -5e2],
        };
        let u = SVector::<f64, 6>::from(inputs.vector());
        let mut x = SVector::<f64, 20>::zeros();
        for _ in 0..100 {
            x = ad * x + bd * u;
        }
        s.advance(&inputs, 100).unwrap();
        // The same sums, except that B_d·u starts the accumulation rather than ending it.
        let error = (SVector::<f64, 20>::from(*s.state()) - x).abs().max();
        assert!(error < 1e-14 * x.amax(), "{error} of {}", x.amax());
    }

    /// The exact ZOH agrees with a fine RK4 of the continuous model.
    #[test]
    fn zero_order_hold_matches_the_continuous_model() {
        let mut s = stepper(1e-3);
        let inputs = TwoBogieInputs {
            rail_heights: [1e-3, 0.0, 0.0, 0.0],
            actuator_forces: [0.0, 2e3],
        };
        s.advance(&inputs, 50).unwrap();
        let model = s.model().clone();
        let u = nalgebra::DVector::from_column_slice(&inputs.vector());
        let mut x = nalgebra::DVector::zeros(20);
        let h = 1e-5;
        for _ in 0..5_000 {
            let k1 = model.derivative(&x, &u);
            let k2 = model.derivative(&(&x + &k1 * (h / 2.0)), &u);
            let k3 = model.derivative(&(&x + &k2 * (h / 2.0)), &u);
            let k4 = model.derivative(&(&x + &k3 * h), &u);
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        for i in 0..20 {
            let scale = x.amax();
            assert!(
                (s.state()[i] - x[i]).abs() < 1e-8 * scale,
                "state {i}: {} vs {}",
                s.state()[i],
                x[i]
            );
        }
    }
}
