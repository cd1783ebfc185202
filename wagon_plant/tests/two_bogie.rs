//! The two-bogie coach against hand results and an independent NumPy computation.

use std::f64::consts::PI;

use nalgebra::DVector;
use wagon_plant::two_bogie::{
    TwoBogieInputs, TwoBogieModel, TwoBogieModes, VehicleParameters, ZohStepper20, ZohStepper22,
};

fn manchester() -> TwoBogieModel {
    TwoBogieModel::new(VehicleParameters::manchester()).unwrap()
}

fn with(p: VehicleParameters, name: &str, value: f64) -> VehicleParameters {
    p.with(name, value).unwrap().unwrap()
}

/// Poles of the Manchester coach (natural Hz, damping ratio), printed by
/// `wagon_plant/tests/data/two_bogie_modes.py` (NumPy `eigvals` of A built element by element,
/// no code shared with this crate), rigid car body.
const NUMPY_RIGID: [(f64, f64); 10] = [
    (1.0787196425227825, 0.13402443604750133),
    (1.3088534322104455, 0.16182188182376928),
    (7.356722602570014, 0.24237552962137),
    (7.372271632804196, 0.23840821549023616),
    (11.612101415344576, 0.12148413147620088),
    (11.612101415344576, 0.12148413147620046),
    (186.9768999814095, 0.0018921373346891936),
    (186.97689998140953, 0.0018921373346892627),
    (186.98018630283295, 0.0018827935974764355),
    (186.9801863249451, 0.0018827935327534976),
];

/// The same script with `bending_frequency_hz` = 9 (ζ = 0.02).
const NUMPY_BENDING: [(f64, f64); 11] = [
    (1.0728905135811062, 0.131778341278245),
    (1.3088534322104448, 0.16182188182376459),
    (7.356722602569993, 0.24237552962137043),
    (7.455566727035903, 0.23800180204895102),
    (8.94780184908209, 0.03629670057723643),
    (11.612101415344576, 0.12148413147619956),
    (11.612101415344576, 0.12148413147620168),
    (186.97689998140925, 0.0018921373346894017),
    (186.97689998140936, 0.0018921373346891346),
    (186.9801863249452, 0.0018827935327533876),
    (186.98018634075993, 0.0018827934871552677),
];

fn assert_poles(model: &TwoBogieModel, expected: &[(f64, f64)]) {
    let modes = TwoBogieModes::of(model);
    assert!(modes.real_poles.is_empty(), "{:?}", modes.real_poles);
    assert_eq!(modes.modes.len(), expected.len());
    for (m, &(f, zeta)) in modes.modes.iter().zip(expected) {
        let rf = (m.natural_frequency_hz / f - 1.0).abs();
        let rz = (m.damping_ratio / zeta - 1.0).abs();
        assert!(
            rf < 1e-6 && rz < 1e-6,
            "{}: {} Hz ζ {} vs {f} Hz ζ {zeta}",
            m.name,
            m.natural_frequency_hz,
            m.damping_ratio
        );
    }
}

#[test]
fn manchester_poles_agree_with_numpy() {
    assert_poles(&manchester(), &NUMPY_RIGID);
    let bending = with(VehicleParameters::manchester(), "bending_frequency_hz", 9.0);
    assert_poles(&TwoBogieModel::new(bending).unwrap(), &NUMPY_BENDING);
}

#[test]
fn manchester_modes_are_named_by_what_moves() {
    let modes = TwoBogieModes::of(&manchester());
    let names: Vec<_> = modes.modes.iter().map(|m| m.name).collect();
    for m in &modes.modes {
        println!(
            "{:<26} {:>10.4} Hz  ζ {:.4}",
            m.name, m.natural_frequency_hz, m.damping_ratio
        );
    }
    assert_eq!(&names[..2], &["car_body_bounce", "car_body_pitch"]);
    let mut bogies = names[2..6].to_vec();
    bogies.sort();
    assert_eq!(
        bogies,
        [
            "bogie_bounce_anti_phase",
            "bogie_bounce_in_phase",
            "bogie_front_pitch",
            "bogie_rear_pitch"
        ]
    );
    assert!(names[6..].iter().all(|&n| n == "wheelsets"));
    // NumPy's eigenvectors (`np.linalg.eig` in the same script) agree: at 7.3567 Hz the bogies
    // bounce against each other (with the car body pitching), at 7.3723 Hz together (bouncing).
    assert_eq!(names[2], "bogie_bounce_anti_phase");
    assert_eq!(names[3], "bogie_bounce_in_phase");
}

#[test]
fn the_symmetric_bounce_mode_does_not_pitch() {
    let modes = TwoBogieModes::of(&manchester());
    let bounce = modes.mode("car_body_bounce").unwrap();
    assert!(
        bounce.energy_shares[1] < 1e-20,
        "{:?}",
        bounce.energy_shares
    );
    assert!(bounce.shape[1].norm() < 1e-10);
    let pitch = modes.mode("car_body_pitch").unwrap();
    assert!(pitch.energy_shares[0] < 1e-20, "{:?}", pitch.energy_shares);
}

/// Bogies and wheelsets held by very stiff primary and contact springs: the car body alone on the
/// two secondary suspensions, bounce √(2k_s/m_c) and pitch √(2k_s·l_c²/I_c). Damping does not
/// change |λ| of a single-DOF pole, so the tolerance only covers the primary's 1e-7 compliance.
#[test]
fn locked_bogies_leave_the_textbook_car_body_frequencies() {
    let mut p = VehicleParameters::manchester();
    p = with(p, "primary_stiffness", 1e13);
    p = with(p, "contact_stiffness", 1e14);
    let modes = TwoBogieModes::of(&TwoBogieModel::new(p).unwrap());
    let (ks, mc, ic, lc): (f64, f64, f64, f64) = (0.86e6, 32000.0, 1.97e6, 9.5);
    let bounce = (2.0 * ks / mc).sqrt() / (2.0 * PI);
    let pitch = (2.0 * ks * lc * lc / ic).sqrt() / (2.0 * PI);
    let got = |name| modes.mode(name).unwrap().natural_frequency_hz;
    assert!(
        (got("car_body_bounce") / bounce - 1.0).abs() < 1e-5,
        "{} vs {bounce}",
        got("car_body_bounce")
    );
    assert!(
        (got("car_body_pitch") / pitch - 1.0).abs() < 1e-5,
        "{} vs {pitch}",
        got("car_body_pitch")
    );
}

/// 1 mm of rail under every wheelset: after 40 s (the slowest mode decays as e^-1.3t) every body
/// stands 1 mm higher, nothing pitches and no suspension is deflected.
#[test]
fn a_uniform_rail_lift_raises_every_body() {
    let mut s = ZohStepper20::new(manchester(), 1e-3).unwrap();
    let inputs = TwoBogieInputs {
        rail_heights: [1e-3; 4],
        actuator_forces: [0.0; 2],
    };
    s.advance(&inputs, 40_000).unwrap();
    let r = s.response();
    for (i, name) in s.model().dof_names().iter().enumerate() {
        let expected = if name.ends_with("pitch") { 0.0 } else { 1e-3 };
        assert!(
            (r.displacement[i] - expected).abs() < 1e-12,
            "{name}: {}",
            r.displacement[i]
        );
        assert!(r.velocity[i].abs() < 1e-12, "{name}");
    }
    for f in r.floor {
        assert!((f.displacement - 1e-3).abs() < 1e-12);
    }
    assert!(r.secondary_deflection.iter().all(|d| d.abs() < 1e-12));
}

/// 10 kN in the front actuator: the steady state is K⁻¹·G·F; the rigid car body on two secondary
/// springs is statically determinate, so the front secondary extends by F/k_s and the rear not at all.
#[test]
fn an_actuator_force_deflects_as_k_inverse_says() {
    for bending in [0.0, 9.0] {
        let model = TwoBogieModel::new(with(
            VehicleParameters::manchester(),
            "bending_frequency_hz",
            bending,
        ))
        .unwrap();
        let n = model.dof_count();
        let force = 1e4;
        let expected = model
            .stiffness
            .clone()
            .lu()
            .solve(&(model.force_input.column(0) * force))
            .unwrap();
        let inputs = TwoBogieInputs {
            rail_heights: [0.0; 4],
            actuator_forces: [force, 0.0],
        };
        let (state, response) = if bending > 0.0 {
            let mut s = ZohStepper22::new(model.clone(), 1e-3).unwrap();
            s.advance(&inputs, 40_000).unwrap();
            (s.state().to_vec(), s.response())
        } else {
            let mut s = ZohStepper20::new(model.clone(), 1e-3).unwrap();
            s.advance(&inputs, 40_000).unwrap();
            (s.state().to_vec(), s.response())
        };
        let got = DVector::from_column_slice(&state[..n]);
        assert!(
            (&got - &expected).amax() < 1e-9 * expected.amax(),
            "{got} vs {expected}"
        );
        if bending == 0.0 {
            assert!((response.secondary_deflection[0] - force / 0.86e6).abs() < 1e-12);
            assert!(response.secondary_deflection[1].abs() < 1e-12);
        }
        // The force pair is internal: each wheelset carries its share of nothing.
        let contact: f64 = (0..4).map(|j| got[model.wheelset_index(j)]).sum();
        assert!(contact.abs() < 1e-15, "{contact}");
    }
}

#[test]
fn the_bending_mode_shows_at_its_frequency() {
    for f in [8.0, 9.0, 12.0] {
        let p = with(VehicleParameters::manchester(), "bending_frequency_hz", f);
        let modes = TwoBogieModes::of(&TwoBogieModel::new(p).unwrap());
        let bending = modes.mode("car_body_bending").expect("a bending mode");
        let relative = (bending.natural_frequency_hz / f - 1.0).abs();
        assert!(relative < 0.03, "{f} Hz: {}", bending.natural_frequency_hz);
        assert!(bending.energy_shares[2] > 0.5);
    }
}

/// The floor rows: bounce + x·pitch (+ φ(x)·bending), so the response's floor points are the
/// DOF displacements seen through the geometry.
#[test]
fn floor_motion_follows_the_geometry() {
    let p = with(VehicleParameters::manchester(), "bending_frequency_hz", 9.0);
    let model = TwoBogieModel::new(p).unwrap();
    let mut x = vec![0.0; 22];
    x[0] = 1e-3;
    x[1] = 2e-4;
    x[2] = 5e-4;
    x[11 + 1] = 1e-2;
    let u = [0.0; 6];
    let r = wagon_plant::two_bogie::TwoBogieResponse::of(&model, &x, &u);
    let phi = model.bending.unwrap().shape(9.5);
    assert!((r.floor[0].displacement - (1e-3 + 9.5 * 2e-4 + phi * 5e-4)).abs() < 1e-15);
    assert!((r.floor[2].displacement - (1e-3 - 9.5 * 2e-4 + phi * 5e-4)).abs() < 1e-15);
    assert!((r.floor[1].velocity).abs() < 1e-15);
    assert!((r.floor[0].velocity - 9.5e-2).abs() < 1e-15);
    // Nothing else is displaced, so each bogie's secondary is extended by the floor above it.
    assert_eq!(r.secondary_deflection[0], r.floor[0].displacement);
    let a = &model.a * DVector::from_column_slice(&x);
    assert_eq!(r.bogie_acceleration[0], a[11 + model.bogie_bounce_index(0)]);
}
