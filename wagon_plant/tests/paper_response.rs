//! The passive response to a unit step under one wheel, against the figures of the paper
//! (Figs. 6.5–6.10) as recomputed in docs/DESIGN.md section 2.

use wagon_plant::{
    Actuator, Coupling, Integrator, ModalAnalysis, Plant, PlantInputs, StateSpace, WagonParameters,
    BOGIE, COACH,
};

const PHYSICS_STEP: f64 = 1e-4;
const SAMPLE_EVERY: u32 = 10;

struct Peaks {
    coach_displacement: f64,
    bogie_displacement: f64,
    coach_velocity: f64,
    bogie_velocity: f64,
    coach_acceleration: f64,
    final_coach: f64,
}

fn unit_step_under_wheel_11(coupling: Coupling, actuator: Actuator, force: f64) -> (Peaks, Plant) {
    let model = StateSpace::new(WagonParameters::default(), coupling).unwrap();
    let mut plant = Plant::new(model, actuator, PHYSICS_STEP).unwrap();
    let inputs = PlantInputs {
        rail_heights: [1.0, 0.0, 0.0, 0.0],
        force_command: force,
    };
    let mut peaks = Peaks {
        coach_displacement: 0.0,
        bogie_displacement: 0.0,
        coach_velocity: 0.0,
        bogie_velocity: 0.0,
        coach_acceleration: 0.0,
        final_coach: 0.0,
    };
    for _ in 0..5_000 {
        plant.advance(&inputs, SAMPLE_EVERY).unwrap();
        let m = plant.motion();
        peaks.coach_displacement = peaks.coach_displacement.max(m.displacement[COACH].abs());
        peaks.bogie_displacement = peaks.bogie_displacement.max(m.displacement[BOGIE].abs());
        peaks.coach_velocity = peaks.coach_velocity.max(m.velocity[COACH].abs());
        peaks.bogie_velocity = peaks.bogie_velocity.max(m.velocity[BOGIE].abs());
        peaks.coach_acceleration = peaks.coach_acceleration.max(m.acceleration[COACH].abs());
        peaks.final_coach = m.displacement[COACH];
    }
    (peaks, plant)
}

fn assert_within(what: &str, value: f64, expected: f64, relative: f64) {
    assert!(
        ((value - expected) / expected).abs() <= relative,
        "{what}: {value} is not within {}% of {expected}",
        relative * 100.0
    );
}

#[test]
fn passive_unit_step_matches_the_paper() {
    let (p, plant) = unit_step_under_wheel_11(Coupling::Passive, Actuator::default(), 0.0);
    assert_eq!(plant.integrator(), Integrator::ZeroOrderHold);
    assert_within("peak |x1|", p.coach_displacement, 0.4616, 0.01);
    assert_within("peak |x2|", p.bogie_displacement, 0.3432, 0.01);
    assert_within("peak |ẋ1|", p.coach_velocity, 3.781, 0.01);
    assert_within("peak |ẋ2|", p.bogie_velocity, 22.04, 0.01);
    assert_within("peak |ẍ1|", p.coach_acceleration, 157.7, 0.01);
}

#[test]
fn passive_unit_step_settles_to_the_static_solution() {
    let (p, plant) = unit_step_under_wheel_11(Coupling::Passive, Actuator::default(), 0.0);
    assert!(
        (p.final_coach - 0.25).abs() < 1e-3,
        "coach settles to {}",
        p.final_coach
    );
    let expected = WagonParameters::default().static_displacements([1.0, 0.0, 0.0, 0.0]);
    let m = plant.motion();
    for (body, (got, want)) in m.displacement.iter().zip(expected).enumerate() {
        assert!(
            (got - want).abs() < 1e-3,
            "body {body}: {got} vs static {want}"
        );
    }
    // The analytic static solution is the equilibrium of the model itself: A·x + B·u = 0.
    let model = plant.model();
    let mut x = nalgebra::SVector::<f64, 12>::zeros();
    for (i, v) in expected.iter().enumerate() {
        x[i] = *v;
    }
    let u = nalgebra::SVector::<f64, 5>::new(1.0, 0.0, 0.0, 0.0, 0.0);
    assert!(model.derivative(&x, &u).norm() < 1e-9);
}

#[test]
fn passive_modes_match_the_paper() {
    let model = StateSpace::new(WagonParameters::default(), Coupling::Passive).unwrap();
    let modes = ModalAnalysis::of(&model);
    let coach = modes.mode_of("coach").expect("coach bounce mode");
    let bogie = modes.mode_of("bogie").expect("bogie bounce mode");
    assert_within("coach bounce", coach.natural_frequency_hz, 2.467, 0.01);
    assert_within("coach damping ratio", coach.damping_ratio, 0.065, 0.01);
    assert_within("bogie bounce", bogie.natural_frequency_hz, 19.42, 0.01);
}

#[test]
fn physical_coupling_without_force_is_the_passive_model() {
    let (passive, a) = unit_step_under_wheel_11(Coupling::Passive, Actuator::default(), 0.0);
    let (physical, b) = unit_step_under_wheel_11(Coupling::Physical, Actuator::default(), 0.0);
    assert_eq!(a.state(), b.state());
    assert_eq!(passive.coach_acceleration, physical.coach_acceleration);
}

#[test]
fn paper_coupling_without_force_is_not_the_passive_model() {
    // (6.11)–(6.12) tie the secondary damper to absolute velocities, so even with f = 0 the paper's
    // equations describe a different wagon (documented in docs/DESIGN.md).
    let (passive, _) = unit_step_under_wheel_11(Coupling::Passive, Actuator::default(), 0.0);
    let (paper, _) = unit_step_under_wheel_11(Coupling::Paper, Actuator::default(), 0.0);
    assert!((paper.coach_displacement - passive.coach_displacement).abs() > 0.01);
}

#[test]
fn rk4_agrees_with_the_exact_map_when_limits_never_bind() {
    let loose = Actuator {
        force_limit: Some(1e12),
        ..Actuator::default()
    };
    let (exact, _) = unit_step_under_wheel_11(Coupling::Physical, Actuator::default(), 2_000.0);
    let (rk4, plant) = unit_step_under_wheel_11(Coupling::Physical, loose, 2_000.0);
    assert_eq!(plant.integrator(), Integrator::RungeKutta4);
    assert_within(
        "peak |x1|",
        rk4.coach_displacement,
        exact.coach_displacement,
        1e-6,
    );
    assert_within(
        "peak |ẍ1|",
        rk4.coach_acceleration,
        exact.coach_acceleration,
        1e-6,
    );
}

#[test]
fn force_limit_and_lag_shape_the_applied_force() {
    let limited = Actuator {
        force_limit: Some(500.0),
        bandwidth_hz: Some(5.0),
        ..Actuator::default()
    };
    let model = StateSpace::new(WagonParameters::default(), Coupling::Physical).unwrap();
    let mut plant = Plant::new(model, limited, PHYSICS_STEP).unwrap();
    let command = PlantInputs {
        rail_heights: [0.0; 4],
        force_command: 10_000.0,
    };
    // After one lag time constant (1/(2π·5 Hz) ≈ 31.8 ms) the internal force is ~63 % of the command,
    // well past the limit, so the applied force is the limit.
    plant.advance(&command, 10).unwrap();
    let early = plant.applied_force();
    assert!(early > 0.0 && early < 500.0, "lagged force {early}");
    plant.advance(&command, 318).unwrap();
    assert_eq!(plant.applied_force(), 500.0);
}

#[test]
fn stroke_limit_holds_the_deflection() {
    let stroke = Actuator {
        stroke_limit: Some(0.01),
        ..Actuator::default()
    };
    let model = StateSpace::new(WagonParameters::default(), Coupling::Physical).unwrap();
    let mut plant = Plant::new(model, stroke, PHYSICS_STEP).unwrap();
    // A large steady force would extend the suspension by F/(2·k1) = 0.1 m without the limit.
    let command = PlantInputs {
        rail_heights: [0.0; 4],
        force_command: 1.16e6,
    };
    plant.advance(&command, 20_000).unwrap();
    let m = plant.motion();
    let deflection = m.displacement[COACH] - m.displacement[BOGIE];
    assert!(
        deflection < 0.0101 && deflection > 0.009,
        "deflection {deflection}"
    );
}

#[test]
fn non_finite_inputs_are_refused_and_leave_the_state_alone() {
    let model = StateSpace::new(WagonParameters::default(), Coupling::Physical).unwrap();
    let mut plant = Plant::new(model, Actuator::default(), PHYSICS_STEP).unwrap();
    let bad = PlantInputs {
        rail_heights: [0.0, f64::NAN, 0.0, 0.0],
        force_command: 0.0,
    };
    let err = plant.step(&bad).unwrap_err();
    assert!(err.to_string().contains("wheel_12"), "{err}");
    let bad = PlantInputs {
        force_command: f64::INFINITY,
        ..PlantInputs::default()
    };
    assert!(plant
        .step(&bad)
        .unwrap_err()
        .to_string()
        .contains("force_command"));
    assert_eq!(plant.steps_taken(), 0);
    assert!(plant.state().iter().all(|&v| v == 0.0));
}

#[test]
fn bad_step_sizes_are_refused() {
    let model = StateSpace::new(WagonParameters::default(), Coupling::Passive).unwrap();
    for bad in [0.0, -1e-4, f64::NAN] {
        let err = Plant::new(model.clone(), Actuator::default(), bad).unwrap_err();
        assert!(err.to_string().contains("physics_step"), "{err}");
    }
}

#[test]
fn reconfigure_keeps_the_motion_and_changes_the_dynamics() {
    let model = StateSpace::new(WagonParameters::default(), Coupling::Physical).unwrap();
    let mut plant = Plant::new(model.clone(), Actuator::default(), PHYSICS_STEP).unwrap();
    let bump = PlantInputs {
        rail_heights: [0.01, 0.0, 0.0, 0.0],
        force_command: 0.0,
    };
    plant.advance(&bump, 100).unwrap();
    let before = *plant.state();
    let limited = Actuator {
        force_limit: Some(10.0),
        ..Actuator::default()
    };
    plant.reconfigure(model, limited).unwrap();
    assert_eq!(*plant.state(), before);
    assert_eq!(plant.integrator(), Integrator::RungeKutta4);
    assert_eq!(plant.steps_taken(), 100);
    let bad = Actuator {
        force_limit: Some(-1.0),
        ..Actuator::default()
    };
    let model = plant.model().clone();
    assert!(plant.reconfigure(model, bad).is_err());
    assert_eq!(plant.actuator().force_limit, Some(10.0));
}
