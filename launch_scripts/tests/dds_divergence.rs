//! The plant's divergence guard over DDS: an unstable loop (the paper's gains on the physical
//! coupling, docs/DESIGN.md) run as three node processes in lockstep, with `on_divergence` stop
//! and passive, against `wagon simulate`'s in-process run of the same scenario, whose guard names
//! the step the loop passes a bound.
//!
//! These open DDS, so they run only inside the private network namespace of tests/run.sh
//! (WAGON_NETNS=1 and loopback as the only interface); elsewhere they print a notice and pass.

mod common;

use std::path::Path;
use std::process::Command;

use common::{bin_dir, columns, temp_dir, wagon};

/// The paper's gains on the physical coupling: unstable, past 10 m at t ≈ 5.7 s.
const UNSTABLE: &str = "name: unstable\nduration: 7.0\ntrack: {kind: steps}\nruns:\n  - name: pid\n    coupling: physical\n    controller: {gains: {kp: 269.4, ki: 4397.47, kd: 4.1263}}\n";

/// The scenario file, and the step and body at which `wagon simulate` says the loop diverged.
fn unstable_scenario(dir: &Path) -> (std::path::PathBuf, u64, String) {
    let scenario = dir.join("unstable.yaml");
    std::fs::write(&scenario, UNSTABLE).unwrap();
    let out = Command::new(wagon())
        .arg("simulate")
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(!out.status.success(), "wagon simulate ran an unstable loop");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    // "... the closed loop is unstable: bogie displacement 1.003e1 m beyond the bound ±10 m at
    // step 5741 (t = 5.741 s); ..."
    let after = err
        .split("the closed loop is unstable: ")
        .nth(1)
        .unwrap_or_else(|| panic!("{err}"));
    let body = after.split_whitespace().next().unwrap().to_owned();
    let step: u64 = after
        .split("at step ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{err}"));
    (scenario, step, body)
}

fn wagon_run(
    scenario: &Path,
    dir: &Path,
    on_divergence: &str,
    domain: &str,
) -> std::process::Output {
    Command::new(wagon())
        .arg("run")
        .arg(scenario)
        .args([
            "--no-record",
            "--on-divergence",
            on_divergence,
            "--trace-csv",
        ])
        .arg(dir.join("trace"))
        .arg("--out")
        .arg(dir.join("out"))
        .env("ROS_DOMAIN_ID", domain)
        .env("WAGON_BIN_DIR", bin_dir())
        .output()
        .unwrap()
}

#[test]
fn an_unstable_loop_stops_the_plant_at_the_step_it_diverges() {
    require_netns!();
    let dir = temp_dir("divergence_stop");
    let (scenario, step, body) = unstable_scenario(&dir);
    let out = wagon_run(&scenario, &dir, "stop", "35");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("`wagon_plant` exited with exit status: 1"),
        "{err}"
    );
    let log = std::fs::read_to_string(dir.join("out/pid/wagon_plant.log")).unwrap();
    // The same step as in process: the crossing is caught by the first sample past the bound.
    let line = format!("the closed loop diverged: {body} displacement");
    assert!(
        log.contains(&line) && log.contains(&format!("at step {step} (t = ")),
        "expected `{line} ... at step {step}` in the plant's log:\n{log}"
    );
    assert!(log.contains("on_divergence: stop"), "{log}");
    assert!(log.contains("ERROR"), "not logged as an error:\n{log}");
}

#[test]
fn on_divergence_passive_drops_the_force_and_completes_the_run() {
    require_netns!();
    let dir = temp_dir("divergence_passive");
    let (scenario, step, body) = unstable_scenario(&dir);
    let out = wagon_run(&scenario, &dir, "passive", "36");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let log = std::fs::read_to_string(dir.join("out/pid/wagon_plant.log")).unwrap();
    assert_eq!(
        log.matches("the closed loop diverged: ").count(),
        1,
        "logged once:\n{log}"
    );
    assert!(
        log.contains(&format!("{body} displacement"))
            && log.contains(&format!("at step {step} (t = ")),
        "{log}"
    );
    let (header, rows) = columns(&dir.join("trace/pid.csv"));
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (k, force, command) = (at("step"), at("applied_force"), at("force_command"));
    assert_eq!(rows.len(), 7001, "every step of the run");
    let (before, after): (Vec<_>, Vec<_>) = rows.iter().partition(|r| (r[k] as u64) < step);
    assert_eq!(after.len() as u64, 7001 - step);
    assert!(
        before.iter().any(|r| r[force] != 0.0),
        "the actuator never pushed"
    );
    assert!(
        after.iter().all(|r| r[force] == 0.0),
        "force after step {step}: {:?}",
        after.iter().find(|r| r[force] != 0.0)
    );
    // The controller still commands (it does not know); the plant does not apply it.
    assert!(after.iter().any(|r| r[command] != 0.0));
    // Passive from there, the motion decays: the last coach displacement is back within 10 m.
    let x = at("x_coach");
    assert!(rows.last().unwrap()[x].abs() < 10.0, "{:?}", rows.last());
}
