//! The paper's control loop: Ziegler–Nichols on the `paper` coupling and the PID with the paper's gains.

use pid_controller::ziegler_nichols::{find_ultimate_point, TuningRule};
use pid_controller::{PidConfig, PidGains, SuspensionController, SuspensionControllerConfig};
use wagon_plant::{Actuator, Coupling, Plant, PlantInputs, StateSpace, WagonParameters, COACH};

fn paper_model() -> StateSpace {
    StateSpace::new(WagonParameters::default(), Coupling::Paper).unwrap()
}

fn actuator_gain() -> f64 {
    2.0 * WagonParameters::default().secondary_damping
}

#[test]
fn tuner_finds_the_papers_ultimate_gain_and_period() {
    let point = find_ultimate_point(&paper_model(), actuator_gain(), 1e7).unwrap();
    assert!(
        (point.ultimate_gain - 448.0).abs() / 448.0 < 0.01,
        "Ku = {}",
        point.ultimate_gain
    );
    assert!(
        (point.ultimate_period - 0.1254).abs() / 0.1254 < 0.02,
        "Tu = {}",
        point.ultimate_period
    );
}

/// Coach displacement under the proportional loop at `kp`, sampled every 1 ms for `seconds`,
/// after a brief push that sets the coach moving. The loop uses the true displacement, continuously
/// in spirit: the plant's 0.1 ms steps with the command updated every 0.1 ms.
fn proportional_response(kp: f64, seconds: f64) -> Vec<f64> {
    let mut plant = Plant::new(paper_model(), Actuator::default(), 1e-4).unwrap();
    let gain = actuator_gain();
    let mut trace = Vec::new();
    let mut x1 = 0.0;
    for k in 0..(seconds * 1e4) as usize {
        let push = if k < 200 { 2e5 } else { 0.0 };
        let inputs = PlantInputs {
            rail_heights: [0.0; 4],
            force_command: push + gain * kp * (0.0 - x1),
        };
        plant.step(&inputs).unwrap();
        x1 = plant.motion().displacement[COACH];
        if k % 10 == 9 {
            trace.push(x1);
        }
    }
    trace
}

/// Largest |x1| over the last quarter of the trace against the second quarter.
fn envelope_ratio(trace: &[f64]) -> f64 {
    let q = trace.len() / 4;
    let peak = |s: &[f64]| s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    peak(&trace[3 * q..]) / peak(&trace[q..2 * q])
}

#[test]
fn simulated_loop_oscillates_at_the_ultimate_point_as_the_tuner_says() {
    let point = find_ultimate_point(&paper_model(), actuator_gain(), 1e7).unwrap();
    // Below Ku the oscillation dies away, above it grows: the time domain agrees with the poles.
    assert!(envelope_ratio(&proportional_response(0.95 * point.ultimate_gain, 4.0)) < 0.9);
    assert!(envelope_ratio(&proportional_response(1.05 * point.ultimate_gain, 4.0)) > 1.1);
    // The period at Ku, from upward zero crossings, matches Tu.
    let trace = proportional_response(point.ultimate_gain, 4.0);
    let crossings: Vec<usize> = (1..trace.len())
        .filter(|&k| trace[k - 1] < 0.0 && trace[k] >= 0.0)
        .collect();
    assert!(crossings.len() > 10, "no sustained oscillation");
    let period = (crossings[crossings.len() - 1] - crossings[2]) as f64
        / (crossings.len() - 3) as f64
        * 1e-3;
    assert!(
        (period - point.ultimate_period).abs() / point.ultimate_period < 0.02,
        "{period} vs {}",
        point.ultimate_period
    );
}

#[test]
fn tuner_says_so_when_there_is_no_ultimate_gain() {
    // A gain search capped below Ku finds nothing and says how far it looked.
    let err = find_ultimate_point(&paper_model(), actuator_gain(), 100.0).unwrap_err();
    assert!(err.to_string().contains("100"), "{err}");
}

fn peaks_over_unit_step(coupling: Coupling, gains: Option<PidGains>) -> (f64, f64) {
    let model = StateSpace::new(WagonParameters::default(), coupling).unwrap();
    let mut plant = Plant::new(model, Actuator::default(), 1e-4).unwrap();
    let mut controller = gains.map(|gains| {
        SuspensionController::new(
            SuspensionControllerConfig {
                pid: PidConfig {
                    gains,
                    ..PidConfig::default()
                },
                ..SuspensionControllerConfig::default()
            },
            WagonParameters::default().secondary_damping,
        )
        .unwrap()
    });
    let (mut peak_x, mut peak_a) = (0.0f64, 0.0f64);
    let mut force = 0.0;
    for _ in 0..5000 {
        let m = plant.motion();
        if let Some(c) = controller.as_mut() {
            force = c.update(m.acceleration[COACH], None, 1e-3).unwrap();
        }
        plant
            .advance(
                &PlantInputs {
                    rail_heights: [1.0, 0.0, 0.0, 0.0],
                    force_command: force,
                },
                10,
            )
            .unwrap();
        let m = plant.motion();
        peak_x = peak_x.max(m.displacement[COACH].abs());
        peak_a = peak_a.max(m.acceleration[COACH].abs());
    }
    (peak_x, peak_a)
}

#[test]
fn papers_gains_lower_coach_peaks_against_passive() {
    let (passive_x, passive_a) = peaks_over_unit_step(Coupling::Passive, None);
    let (pid_x, pid_a) = peaks_over_unit_step(Coupling::Paper, Some(pid_controller::PAPER_GAINS));
    assert!(pid_x < passive_x, "peak x1 {pid_x} vs passive {passive_x}");
    assert!(pid_a < passive_a, "peak a1 {pid_a} vs passive {passive_a}");
}

#[test]
fn rule_table_from_the_tuned_point() {
    let point = find_ultimate_point(&paper_model(), actuator_gain(), 1e7).unwrap();
    let pid = TuningRule::ClassicPid.gains(point);
    assert!((pid.kp - 0.6 * point.ultimate_gain).abs() < 1e-9);
    assert!((pid.ki - 1.2 * point.ultimate_gain / point.ultimate_period).abs() < 1e-6);
    assert!((pid.kd - 0.075 * point.ultimate_gain * point.ultimate_period).abs() < 1e-9);
}
