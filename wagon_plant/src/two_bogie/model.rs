use nalgebra::{DMatrix, DVector};

use super::{BendingMode, VehicleParameters};
use crate::PlantError;

/// Names of the degrees of freedom of the flexible car body, in state order.
pub const FLEXIBLE_DOF_NAMES: [&str; 11] = [
    "car_body_bounce",
    "car_body_pitch",
    "car_body_bending",
    "bogie_front_bounce",
    "bogie_front_pitch",
    "bogie_rear_bounce",
    "bogie_rear_pitch",
    "wheelset_1",
    "wheelset_2",
    "wheelset_3",
    "wheelset_4",
];

/// Index of `car_body_bending` in [`FLEXIBLE_DOF_NAMES`]: every degree of freedom after it is one
/// index lower in the rigid model.
pub const BENDING_DOF_INDEX: usize = 2;

/// Names of the degrees of freedom of the rigid car body, in state order: [`FLEXIBLE_DOF_NAMES`]
/// without `car_body_bending`.
pub const RIGID_DOF_NAMES: [&str; 10] = without_bending(FLEXIBLE_DOF_NAMES);

const fn without_bending(flexible: [&'static str; 11]) -> [&'static str; 10] {
    let mut rigid = [""; 10];
    let mut i = 0;
    while i < flexible.len() {
        if i != BENDING_DOF_INDEX {
            rigid[i - (i > BENDING_DOF_INDEX) as usize] = flexible[i];
        }
        i += 1;
    }
    rigid
}

/// States of the rigid model: 10 displacements then 10 velocities.
pub const RIGID_STATE_COUNT: usize = 2 * RIGID_DOF_NAMES.len();
/// States of the flexible model: 11 displacements then 11 velocities.
pub const FLEXIBLE_STATE_COUNT: usize = 2 * FLEXIBLE_DOF_NAMES.len();

/// Number of wheelsets, each with its rail height input.
pub const WHEELSET_COUNT: usize = 4;
/// Number of bogies, each with its secondary actuator.
pub const BOGIE_COUNT: usize = 2;
/// Inputs: the four rail heights (m) under wheelsets 1..4, then the two actuator forces (N).
pub const TWO_BOGIE_INPUT_COUNT: usize = WHEELSET_COUNT + BOGIE_COUNT;
/// Names of the inputs, in input order.
pub const TWO_BOGIE_INPUT_NAMES: [&str; TWO_BOGIE_INPUT_COUNT] = [
    "rail_height.wheelset_1",
    "rail_height.wheelset_2",
    "rail_height.wheelset_3",
    "rail_height.wheelset_4",
    "actuator_force.bogie_front",
    "actuator_force.bogie_rear",
];

/// Continuous-time model of the two-bogie coach, M·z̈ + C·ż + K·z = E·r + G·F, and its state
/// space ẋ = A·x + B·u with x = [z; ż], u = [r1..r4, F1, F2].
///
/// z is in [`RIGID_DOF_NAMES`] or [`FLEXIBLE_DOF_NAMES`] order (m for bounce, wheelsets and the
/// bending coordinate; rad for pitch, positive front end up). r are the rail heights under
/// wheelsets 1..4 (m), F the actuator forces of the front and rear bogie (N, positive pushes the car
/// body up and the bogie down).
///
/// Every spring or damper is one element between two points; its extension is δ = g·z for a row
/// g, so it adds k·gᵀg to K (c·gᵀg to C), and a force pair along it acts as F·gᵀ. The elements are
/// the secondary suspension of bogie i (car-body floor above x_i minus bogie centre), the primary of
/// wheelset j (bogie point z_bi ± l_b·θ_bi minus wheelset) and the contact of wheelset j
/// (wheelset minus rail, the rail's side going to E).
#[derive(Debug, Clone, PartialEq)]
pub struct TwoBogieModel {
    pub parameters: VehicleParameters,
    /// The bending mode, when `bending_frequency_hz` > 0.
    pub bending: Option<BendingMode>,
    /// Mass matrix M (diagonal: masses kg, pitch inertias kg·m², bending modal mass kg).
    pub mass: DMatrix<f64>,
    /// Damping matrix C.
    pub damping: DMatrix<f64>,
    /// Stiffness matrix K.
    pub stiffness: DMatrix<f64>,
    /// E: generalised force per metre of rail height under each wheelset (dofs × 4), N/m.
    pub rail_input: DMatrix<f64>,
    /// G: generalised force per newton of each actuator (dofs × 2).
    pub force_input: DMatrix<f64>,
    /// A (2·dofs × 2·dofs).
    pub a: DMatrix<f64>,
    /// B (2·dofs × 6): the rail heights, then the actuator forces.
    pub b: DMatrix<f64>,
}

impl TwoBogieModel {
    /// Builds the matrices of a vehicle, refusing an impossible one.
    pub fn new(parameters: VehicleParameters) -> Result<Self, PlantError> {
        parameters.validate()?;
        let p = parameters;
        let bending = p.has_bending().then(|| BendingMode::new(p.car_body_length));
        let mut model = Self {
            parameters,
            bending,
            mass: DMatrix::zeros(0, 0),
            damping: DMatrix::zeros(0, 0),
            stiffness: DMatrix::zeros(0, 0),
            rail_input: DMatrix::zeros(0, 0),
            force_input: DMatrix::zeros(0, 0),
            a: DMatrix::zeros(0, 0),
            b: DMatrix::zeros(0, 0),
        };
        let n = model.dof_count();
        let mut m = DMatrix::zeros(n, n);
        let mut c = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        let mut e = DMatrix::zeros(n, WHEELSET_COUNT);
        let mut g = DMatrix::zeros(n, BOGIE_COUNT);

        m[(0, 0)] = p.car_body_mass;
        m[(1, 1)] = p.car_body_pitch_inertia;
        if let Some(q) = model.bending_index() {
            // ∫φ² = L makes the modal mass the car-body mass.
            let omega = 2.0 * std::f64::consts::PI * p.bending_frequency_hz;
            m[(q, q)] = p.car_body_mass;
            k[(q, q)] = p.car_body_mass * omega * omega;
            c[(q, q)] = 2.0 * p.bending_damping_ratio * p.car_body_mass * omega;
        }
        for bogie in 0..BOGIE_COUNT {
            m[(
                model.bogie_bounce_index(bogie),
                model.bogie_bounce_index(bogie),
            )] = p.bogie_mass;
            m[(
                model.bogie_pitch_index(bogie),
                model.bogie_pitch_index(bogie),
            )] = p.bogie_pitch_inertia;
            let row = model.secondary_row(bogie);
            add_element(&mut k, &row, p.secondary_stiffness);
            add_element(&mut c, &row, p.secondary_damping);
            g.set_column(bogie, &row);
        }
        for wheelset in 0..WHEELSET_COUNT {
            let w = model.wheelset_index(wheelset);
            m[(w, w)] = p.wheelset_mass;
            let row = model.primary_row(wheelset);
            add_element(&mut k, &row, p.primary_stiffness);
            add_element(&mut c, &row, p.primary_damping);
            k[(w, w)] += p.contact_stiffness;
            e[(w, wheelset)] = p.contact_stiffness;
        }

        let inv_m = DMatrix::from_diagonal(&m.diagonal().map(|v| 1.0 / v));
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n)).copy_from(&(-&inv_m * &k));
        a.view_mut((n, n), (n, n)).copy_from(&(-&inv_m * &c));
        let mut b = DMatrix::zeros(2 * n, TWO_BOGIE_INPUT_COUNT);
        b.view_mut((n, 0), (n, WHEELSET_COUNT))
            .copy_from(&(&inv_m * &e));
        b.view_mut((n, WHEELSET_COUNT), (n, BOGIE_COUNT))
            .copy_from(&(&inv_m * &g));
        model.mass = m;
        model.damping = c;
        model.stiffness = k;
        model.rail_input = e;
        model.force_input = g;
        model.a = a;
        model.b = b;
        Ok(model)
    }

    /// Degrees of freedom: 10 rigid, 11 with bending.
    pub fn dof_count(&self) -> usize {
        self.dof_names().len()
    }

    /// States: twice the degrees of freedom.
    pub fn state_count(&self) -> usize {
        2 * self.dof_count()
    }

    /// Names of the degrees of freedom in state order.
    pub fn dof_names(&self) -> &'static [&'static str] {
        if self.bending.is_some() {
            &FLEXIBLE_DOF_NAMES
        } else {
            &RIGID_DOF_NAMES
        }
    }

    /// Index of the degree of freedom called `name`.
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.dof_names().iter().position(|&n| n == name)
    }

    /// Index of the bending coordinate q, if the car body bends.
    pub fn bending_index(&self) -> Option<usize> {
        self.bending.map(|_| BENDING_DOF_INDEX)
    }

    fn offset(&self) -> usize {
        usize::from(self.bending.is_some())
    }

    /// Index of bogie `bogie`'s bounce (0 front, 1 rear).
    pub fn bogie_bounce_index(&self, bogie: usize) -> usize {
        2 + self.offset() + 2 * bogie
    }

    /// Index of bogie `bogie`'s pitch (0 front, 1 rear).
    pub fn bogie_pitch_index(&self, bogie: usize) -> usize {
        self.bogie_bounce_index(bogie) + 1
    }

    /// Index of wheelset `wheelset` (0..4 for wheelsets 1..4).
    pub fn wheelset_index(&self, wheelset: usize) -> usize {
        6 + self.offset() + wheelset
    }

    /// x of bogie `bogie`'s centre: +l_c front, −l_c rear, m.
    pub fn bogie_position(&self, bogie: usize) -> f64 {
        if bogie == 0 {
            self.parameters.bogie_half_spacing
        } else {
            -self.parameters.bogie_half_spacing
        }
    }

    /// The bogie carrying wheelset `wheelset`, and the wheelset's x relative to the bogie centre, m.
    pub fn wheelset_mounting(&self, wheelset: usize) -> (usize, f64) {
        let lb = self.parameters.half_wheelbase;
        (
            wheelset / 2,
            if wheelset.is_multiple_of(2) { lb } else { -lb },
        )
    }

    /// Row g with g·z the car-body floor displacement at x (m forward of the centre):
    /// z_c + x·θ_c + φ(x)·q.
    pub fn floor_row(&self, x: f64) -> DVector<f64> {
        let mut row = DVector::zeros(self.dof_count());
        row[0] = 1.0;
        row[1] = x;
        if let (Some(q), Some(mode)) = (self.bending_index(), self.bending) {
            row[q] = mode.shape(x);
        }
        row
    }

    /// Row of the secondary suspension's extension of bogie `bogie`: floor above it minus bogie.
    pub fn secondary_row(&self, bogie: usize) -> DVector<f64> {
        let mut row = self.floor_row(self.bogie_position(bogie));
        row[self.bogie_bounce_index(bogie)] -= 1.0;
        row
    }

    /// Row of the primary suspension's extension of wheelset `wheelset`: bogie point minus wheelset.
    pub fn primary_row(&self, wheelset: usize) -> DVector<f64> {
        let (bogie, s) = self.wheelset_mounting(wheelset);
        let mut row = DVector::zeros(self.dof_count());
        row[self.bogie_bounce_index(bogie)] = 1.0;
        row[self.bogie_pitch_index(bogie)] = s;
        row[self.wheelset_index(wheelset)] = -1.0;
        row
    }

    /// ẋ = A·x + B·u.
    pub fn derivative(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        &self.a * x + &self.b * u
    }
}

/// Adds an element of stiffness (or damping) `value` whose extension is `row`·z: value·rowᵀ·row.
fn add_element(matrix: &mut DMatrix<f64>, row: &DVector<f64>, value: f64) {
    *matrix += row * row.transpose() * value;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::two_bogie::VehiclePreset;

    fn manchester() -> TwoBogieModel {
        TwoBogieModel::new(VehicleParameters::manchester()).unwrap()
    }

    #[test]
    fn mass_matrix_is_the_bodies() {
        let m = manchester();
        let expected = [
            32000.0, 1.97e6, 2615.0, 1476.0, 2615.0, 1476.0, 1813.0, 1813.0, 1813.0, 1813.0,
        ];
        assert_eq!(
            m.mass,
            DMatrix::from_diagonal(&DVector::from_row_slice(&expected))
        );
    }

    /// K written out by hand from the geometry (ks, kp, kh; lc = 9.5, lb = 1.28), rigid car body,
    /// order [zc, θc, zb1, θb1, zb2, θb2, zw1..zw4].
    #[test]
    fn stiffness_matrix_is_the_hand_derived_one() {
        let m = manchester();
        let (ks, kp, kh, lc, lb) = (0.86e6, 2.4e6, 2.5e9, 9.5, 1.28);
        #[rustfmt::skip]
        let expected = DMatrix::from_row_slice(10, 10, &[
            2.0 * ks, 0.0, -ks, 0.0, -ks, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 2.0 * ks * lc * lc, -ks * lc, 0.0, ks * lc, 0.0, 0.0, 0.0, 0.0, 0.0,
            -ks, -ks * lc, ks + 2.0 * kp, 0.0, 0.0, 0.0, -kp, -kp, 0.0, 0.0,
            0.0, 0.0, 0.0, 2.0 * kp * lb * lb, 0.0, 0.0, -kp * lb, kp * lb, 0.0, 0.0,
            -ks, ks * lc, 0.0, 0.0, ks + 2.0 * kp, 0.0, 0.0, 0.0, -kp, -kp,
            0.0, 0.0, 0.0, 0.0, 0.0, 2.0 * kp * lb * lb, 0.0, 0.0, -kp * lb, kp * lb,
            0.0, 0.0, -kp, -kp * lb, 0.0, 0.0, kp + kh, 0.0, 0.0, 0.0,
            0.0, 0.0, -kp, kp * lb, 0.0, 0.0, 0.0, kp + kh, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0, -kp, -kp * lb, 0.0, 0.0, kp + kh, 0.0,
            0.0, 0.0, 0.0, 0.0, -kp, kp * lb, 0.0, 0.0, 0.0, kp + kh,
        ]);
        let error = (&m.stiffness - &expected).abs().max();
        assert!(error < 1e-6, "K differs by {error}:\n{}", m.stiffness);
        // C has the same pattern with the dampers and no contact term.
        let (cs, cp) = (40e3, 8e3);
        assert_eq!(m.damping[(0, 0)], 2.0 * cs);
        assert!((m.damping[(1, 1)] - 2.0 * cs * lc * lc).abs() < 1e-6);
        assert!((m.damping[(1, 4)] - cs * lc).abs() < 1e-9);
        assert!((m.damping[(3, 6)] + cp * lb).abs() < 1e-9);
        assert_eq!(m.damping[(6, 6)], cp);
        assert_eq!(m.damping[(2, 2)], cs + 2.0 * cp);
    }

    #[test]
    fn inputs_enter_through_the_contact_and_the_actuators() {
        let m = manchester();
        let mut e = DMatrix::zeros(10, 4);
        for j in 0..4 {
            e[(6 + j, j)] = 2.5e9;
        }
        assert_eq!(m.rail_input, e);
        // Front actuator: +F on the car body at +lc (bounce and pitch), −F on the front bogie.
        assert_eq!(
            m.force_input.column(0).as_slice(),
            &[1.0, 9.5, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            m.force_input.column(1).as_slice(),
            &[1.0, -9.5, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        );
        // The pair is internal: no net vertical force on the vehicle.
        for col in 0..2 {
            let net: f64 = [0, 2, 4].iter().map(|&i| m.force_input[(i, col)]).sum();
            assert_eq!(net, 0.0);
        }
    }

    #[test]
    fn a_symmetric_vehicle_has_no_bounce_pitch_coupling() {
        for preset in [VehiclePreset::Manchester, VehiclePreset::PaperCoach] {
            let m = TwoBogieModel::new(VehicleParameters::preset(preset)).unwrap();
            for matrix in [&m.stiffness, &m.damping] {
                assert_eq!(matrix[(0, 1)], 0.0);
                assert_eq!(matrix[(1, 0)], 0.0);
                // Each bogie bounces without pitching itself.
                for bogie in 0..2 {
                    let (z, t) = (m.bogie_bounce_index(bogie), m.bogie_pitch_index(bogie));
                    assert_eq!(matrix[(z, t)], 0.0);
                }
                assert_eq!(matrix, &matrix.transpose());
            }
        }
    }

    #[test]
    fn the_index_helpers_agree_with_the_names_in_both_models() {
        assert_eq!(FLEXIBLE_DOF_NAMES[BENDING_DOF_INDEX], "car_body_bending");
        let mut rigid = FLEXIBLE_DOF_NAMES.to_vec();
        rigid.remove(BENDING_DOF_INDEX);
        assert_eq!(rigid, RIGID_DOF_NAMES);
        for bending_hz in [0.0, 9.0] {
            let p = VehicleParameters::manchester()
                .with("bending_frequency_hz", bending_hz)
                .unwrap()
                .unwrap();
            let m = TwoBogieModel::new(p).unwrap();
            let named = |name: &str| m.dof_index(name).unwrap();
            for (bogie, side) in ["front", "rear"].into_iter().enumerate() {
                assert_eq!(
                    m.bogie_bounce_index(bogie),
                    named(&format!("bogie_{side}_bounce"))
                );
                assert_eq!(
                    m.bogie_pitch_index(bogie),
                    named(&format!("bogie_{side}_pitch"))
                );
            }
            for wheelset in 0..WHEELSET_COUNT {
                assert_eq!(
                    m.wheelset_index(wheelset),
                    named(&format!("wheelset_{}", wheelset + 1))
                );
            }
            assert_eq!(
                m.bending_index(),
                (bending_hz > 0.0).then(|| named("car_body_bending"))
            );
        }
    }

    #[test]
    fn bending_adds_one_coordinate_coupled_through_the_bogie_points() {
        let p = VehicleParameters::manchester()
            .with("bending_frequency_hz", 9.0)
            .unwrap()
            .unwrap();
        let m = TwoBogieModel::new(p).unwrap();
        assert_eq!(m.dof_count(), 11);
        assert_eq!(m.state_count(), 22);
        assert_eq!(m.dof_index("car_body_bending"), Some(2));
        assert_eq!(m.dof_index("wheelset_4"), Some(10));
        let phi = BendingMode::new(25.0).shape(9.5);
        let omega = 2.0 * std::f64::consts::PI * 9.0;
        let ks = 0.86e6;
        assert_eq!(m.mass[(2, 2)], 32000.0);
        assert!(
            (m.stiffness[(2, 2)] - (32000.0 * omega * omega + 2.0 * ks * phi * phi)).abs() < 1e-3
        );
        // Symmetric mode: φ(+lc) = φ(−lc), so it couples to bounce but not to pitch.
        assert!((m.stiffness[(0, 2)] - 2.0 * ks * phi).abs() < 1e-6);
        assert!(m.stiffness[(1, 2)].abs() < 1e-6);
        assert!((m.stiffness[(2, 3)] + ks * phi).abs() < 1e-6);
        assert!(
            (m.damping[(2, 2)] - (2.0 * 0.02 * 32000.0 * omega + 2.0 * 40e3 * phi * phi)).abs()
                < 1e-6
        );
    }

    #[test]
    fn the_state_space_is_made_of_m_c_k() {
        let m = manchester();
        let n = 10;
        let minv = m.mass.clone().try_inverse().unwrap();
        assert_eq!(m.a.view((0, n), (n, n)), DMatrix::<f64>::identity(n, n));
        assert!(
            (m.a.view((n, 0), (n, n)) + &minv * &m.stiffness)
                .abs()
                .max()
                < 1e-9
        );
        assert!((m.a.view((n, n), (n, n)) + &minv * &m.damping).abs().max() < 1e-12);
        assert!(
            (m.b.view((n, 0), (n, 4)) - &minv * &m.rail_input)
                .abs()
                .max()
                < 1e-9
        );
        assert!(m.b.view((0, 0), (n, 6)).iter().all(|&v| v == 0.0));
    }
}
