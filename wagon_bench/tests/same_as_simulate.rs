//! The loop that `wagon_bench closed-loop` times is `wagon simulate paper`'s PID run: same model,
//! track, controller and order of operations, so the same coach displacement to the last bit.

use launch_scripts::scenario::Scenario;
use launch_scripts::simulate::simulate_run;
use wagon_bench::{PaperLoop, PAPER_DURATION};
use wagon_plant::COACH;

#[test]
fn benchmarked_loop_is_the_paper_scenarios_pid_run() {
    let scenario = Scenario::load("paper").unwrap();
    let run = scenario.runs.iter().find(|r| r.name == "pid").unwrap();
    let reference = simulate_run(&scenario, run).unwrap().displacement(COACH);
    assert_eq!(scenario.duration, PAPER_DURATION);
    let bench = PaperLoop::new().coach_displacement(PAPER_DURATION);
    assert_eq!(bench.len(), reference.len());
    for (k, (a, b)) in bench.iter().zip(&reference).enumerate() {
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "step {k}: bench {a}, wagon simulate {b}"
        );
    }
}

#[test]
fn the_exported_model_is_the_scenarios() {
    let scenario = Scenario::load("paper").unwrap();
    let run = scenario.runs.iter().find(|r| r.name == "pid").unwrap();
    let model = scenario.model(run).unwrap();
    let paper = PaperLoop::new();
    assert_eq!(model, paper.model);
    assert_eq!(scenario.clock().unwrap(), paper.clock);
    assert_eq!(
        scenario.controller_config(run).unwrap(),
        Some(paper.controller)
    );
}
