//! The two-bogie coach in the `wagon` command (issue 14, scenarios and outputs): the built-in
//! scenarios, the table and JSON per floor position, `wagon modes --vehicle`, `wagon tune`, and
//! the refusals. No DDS.

mod common;

use std::path::Path;
use std::process::Command;

use common::{check, temp_dir, wagon};
use launch_scripts::scenario::{AnyScenario, Scenario, BUILT_IN_SCENARIOS};
use launch_scripts::two_bogie::{TwoBogieScenario, MAX_SKYHOOK_DAMPING, MIN_SKYHOOK_DAMPING};
use serde_json::Value;

fn json_of(args: &[&str]) -> Value {
    let out = Command::new(wagon()).args(args).output().unwrap();
    serde_json::from_str(&check(out, &args.join(" "))).unwrap()
}

/// stderr of a `wagon` command that must have failed.
fn refusal(args: &[&str]) -> String {
    let out = Command::new(wagon()).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{args:?} succeeded: {stderr}");
    stderr
}

fn centre_wb_rms(run: &Value) -> f64 {
    run["floor"]["centre"]["wb_rms"].as_f64().unwrap()
}

/// The built-in `two_bogie_random` over its first 20 s with one physics step per control period,
/// so that a debug build runs it in a few seconds rather than a minute. The stepping is exact
/// zero-order hold and every input is held over the control period, so the samples are those of
/// the built-in's 10 physics steps per period up to rounding.
fn quick_random_scenario() -> std::path::PathBuf {
    let dir = temp_dir("two_bogie_random");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/two_bogie_random.yaml"),
    )
    .unwrap();
    let quick = text
        .replace("physics_step: 1.0e-4", "physics_step: 1.0e-3")
        .replace("duration: 60.0", "duration: 20.0");
    assert_eq!(quick.matches("1.0e-3").count(), 2, "{quick}");
    assert!(quick.contains("duration: 20.0"), "{quick}");
    let file = dir.join("two_bogie_random.yaml");
    std::fs::write(&file, quick).unwrap();
    file
}

#[test]
fn every_controller_lowers_the_centre_floor_wb_rms_on_random_track() {
    let file = quick_random_scenario();
    let json = json_of(&["simulate", file.to_str().unwrap(), "--json"]);
    assert_eq!(json["duration"], 20.0);
    assert_eq!(json["model"], "two_bogie");
    let runs = json["runs"].as_array().unwrap();
    let names: Vec<_> = runs.iter().map(|r| r["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["passive", "skyhook", "modal_skyhook", "lqg"]);
    let passive = centre_wb_rms(&runs[0]);
    assert!(passive > 0.0);
    for run in &runs[1..] {
        let name = run["name"].as_str().unwrap();
        let controlled = centre_wb_rms(run);
        assert!(
            controlled < passive,
            "{name}: {controlled} vs passive {passive}"
        );
        let pct = json["improvement_percent"][name]["centre"]["wb_rms"]
            .as_f64()
            .unwrap();
        assert!((pct - 100.0 * (passive - controlled) / passive).abs() < 1e-9);
        for position in ["front", "centre", "rear"] {
            let f = &run["floor"][position];
            for key in [
                "peak_acceleration",
                "rms_acceleration",
                "wk_rms",
                "wb_rms",
                "sperling_wz",
            ] {
                assert!(f[key].as_f64().unwrap() > 0.0, "{name} {position} {key}");
            }
        }
        assert!(run["force_rms"]["front"].as_f64().unwrap() > 0.0, "{name}");
    }
    assert_eq!(runs[0]["force_rms"]["front"].as_f64(), Some(0.0));
}

#[test]
fn the_bump_scenario_runs_and_prints_a_table_per_floor_position() {
    let dir = temp_dir("two_bogie_bump");
    let (csv, plots) = (dir.join("csv"), dir.join("plots"));
    let out = Command::new(wagon())
        .args(["simulate", "two_bogie_bump", "--trace-csv"])
        .arg(&csv)
        .arg("--plot")
        .arg(&plots)
        .output()
        .unwrap();
    let text = check(out, "wagon simulate two_bogie_bump");
    for line in [
        "floor, front",
        "floor, centre",
        "floor, rear",
        "EN 12299 Wb RMS (m/s²)",
        "Sperling Wz",
        "Δ skyhook",
        "Δ modal_skyhook",
    ] {
        assert!(text.contains(line), "no `{line}` in\n{text}");
    }
    let header = text.lines().find(|l| l.contains("Δ skyhook")).unwrap();
    assert!(
        header.contains("passive") && header.contains("modal_skyhook"),
        "{header}"
    );
    let wb_rows = text.lines().filter(|l| l.contains("Wb RMS")).count();
    assert_eq!(wb_rows, 3, "{text}");

    // 6 s at 1 kHz: steps 0..=5999, each wheelset meeting the bump in turn.
    let (header, rows) = common::columns(&csv.join("passive.csv"));
    assert_eq!(
        header,
        [
            "step",
            "time",
            "rail_1",
            "rail_2",
            "rail_3",
            "rail_4",
            "a_floor_front",
            "a_floor_centre",
            "a_floor_rear",
            "force_front",
            "force_rear"
        ]
    );
    assert_eq!(rows.len(), 6_000);
    let first_up = |col: usize| rows.iter().position(|r| r[col] > 0.0).unwrap();
    assert!(first_up(2) < first_up(3) && first_up(3) < first_up(4) && first_up(4) < first_up(5));
    let peak_rail = rows.iter().map(|r| r[2]).fold(0.0, f64::max);
    assert!((peak_rail - 0.02).abs() < 1e-4, "{peak_rail}");
    assert!(rows.iter().all(|r| r[9] == 0.0 && r[10] == 0.0));

    for position in ["front", "centre", "rear"] {
        for file in [
            format!("floor_{position}_acceleration.png"),
            format!("floor_{position}_acceleration_psd.png"),
        ] {
            let path = plots.join(&file);
            assert!(std::fs::metadata(&path).unwrap().len() > 1000, "{file}");
        }
    }
}

#[test]
fn modes_of_the_manchester_coach_are_named() {
    let json = json_of(&["modes", "--vehicle", "manchester", "--json"]);
    let modes = json["modes"].as_array().unwrap();
    let frequency = |name: &str| {
        modes
            .iter()
            .find(|m| m["name"] == name)
            .unwrap_or_else(|| panic!("no {name} in {modes:?}"))["natural_frequency_hz"]
            .as_f64()
            .unwrap()
    };
    assert!((frequency("car_body_bounce") - 1.0787).abs() < 5e-5);
    assert!((frequency("car_body_pitch") - 1.3089).abs() < 5e-5);
    for m in modes {
        let (fn_, fd, zeta) = (
            m["natural_frequency_hz"].as_f64().unwrap(),
            m["damped_frequency_hz"].as_f64().unwrap(),
            m["damping_ratio"].as_f64().unwrap(),
        );
        assert!(
            (fd - fn_ * (1.0 - zeta * zeta).sqrt()).abs() < 1e-9 * fn_,
            "{m}"
        );
    }
    assert!(modes.iter().any(|m| m["name"] == "wheelsets"));

    // The scenario's vehicle is the same coach; a vehicle file overrides the preset.
    let from_scenario = json_of(&["modes", "two_bogie_random", "--json"]);
    assert_eq!(from_scenario["modes"], json["modes"]);
    let dir = temp_dir("two_bogie_modes");
    let file = dir.join("bending.yaml");
    std::fs::write(&file, "preset: manchester\nbending_frequency_hz: 9.0\n").unwrap();
    let bending = json_of(&["modes", "--vehicle", file.to_str().unwrap(), "--json"]);
    let bending_mode = bending["modes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "car_body_bending")
        .expect("a bending mode");
    assert!((bending_mode["natural_frequency_hz"].as_f64().unwrap() - 9.0).abs() < 1.0);

    let text = check(
        Command::new(wagon())
            .args(["modes", "--vehicle", "manchester"])
            .output()
            .unwrap(),
        "wagon modes --vehicle manchester",
    );
    assert!(
        text.contains("car_body_bounce") && text.contains("1.0787"),
        "{text}"
    );
    let e = refusal(&["modes", "--vehicle", "no_such_coach"]);
    assert!(
        e.contains("no_such_coach") && e.contains("manchester"),
        "{e}"
    );
}

#[test]
fn the_paper_modes_are_unchanged() {
    let json = json_of(&["modes", "--json"]);
    assert_eq!(json["coupling"], "passive");
    assert!(json["modes"][0]["body"].is_string(), "{json}");
}

const SCENARIO: &str = "model: two_bogie
name: t
duration: 2.0
physics_step: 1.0e-3
vehicle:
  preset: manchester
  secondary_damping: 30.0e3
speed: 40.0
track: { kind: random, psd: { standard: fra, class: 4 }, seed: 3 }
runs:
  - { name: passive, controller: { kind: passive } }
  - name: skyhook
    controller: { kind: skyhook, damping: 60.0e3 }
    actuator: { force_limit: 20.0e3 }
";

fn refused(text: &str) -> String {
    AnyScenario::parse(text, "coach.yaml", Path::new("."))
        .expect_err("refused")
        .to_string()
}

#[test]
fn a_two_bogie_scenario_parses_with_its_overrides() {
    let AnyScenario::TwoBogie(s) =
        AnyScenario::parse(SCENARIO, "coach.yaml", Path::new(".")).unwrap()
    else {
        panic!("not two_bogie")
    };
    assert_eq!(s.vehicle.secondary_damping, 30e3);
    assert_eq!(s.vehicle.car_body_mass, 32000.0);
    assert_eq!(s.runs[1].actuator.force_limit, Some(20e3));
    for (name, text) in BUILT_IN_SCENARIOS {
        let parsed = AnyScenario::parse(text, name, Path::new(".")).unwrap();
        assert_eq!(parsed.name(), name);
    }
}

#[test]
fn bad_keys_and_values_are_refused_by_name() {
    for (from, to, key) in [
        (
            "  secondary_damping: 30.0e3",
            "  secondary_dampng: 30.0e3",
            "secondary_dampng",
        ),
        (
            "  secondary_damping: 30.0e3",
            "  secondary_damping: -1.0",
            "secondary_damping",
        ),
        ("  preset: manchester", "  preset: tgv", "tgv"),
        ("seed: 3", "seed: 3, speed: 20.0", "track.speed"),
        (
            "seed: 3",
            "seed: 3, wheel_positions: [0, 1, 2, 3]",
            "track.wheel_positions",
        ),
        ("speed: 40.0", "speed: -4.0", "speed"),
        ("class: 4", "class: 9", "class"),
        ("damping: 60.0e3", "damping: -60.0e3", "damping"),
        ("damping: 60.0e3", "damping: 6.0e4, gain: 2", "gain"),
        ("kind: skyhook", "kind: magic", "magic"),
        (
            "{ kind: passive }",
            "{ kind: passive, damping: 1.0 }",
            "damping",
        ),
        (
            "force_limit: 20.0e3",
            "force_limit: 0.0",
            "runs[1].actuator.force_limit",
        ),
        ("force_limit: 20.0e3", "force_limt: 1.0", "force_limt"),
        ("duration: 2.0", "duration: 0.0", "duration"),
        ("duration: 2.0", "duration: 2.0\nwagon: {}", "wagon"),
        (
            "  secondary_damping: 30.0e3",
            "  bending_frequency_hz: 9.0",
            "vehicle.bending_frequency_hz",
        ),
    ] {
        let text = SCENARIO.replace(from, to);
        assert_ne!(text, SCENARIO, "{from}");
        let e = refused(&text);
        assert!(e.contains("coach.yaml") && e.contains(key), "{key}: {e}");
    }
}

#[test]
fn a_bad_vehicle_key_in_a_file_is_refused_by_wagon_simulate() {
    let dir = temp_dir("two_bogie_bad_vehicle");
    let file = dir.join("typo.yaml");
    std::fs::write(
        &file,
        SCENARIO.replace("secondary_damping:", "secondary_dampng:"),
    )
    .unwrap();
    let e = refusal(&["simulate", file.to_str().unwrap()]);
    assert!(
        e.contains("typo.yaml") && e.contains("secondary_dampng"),
        "{e}"
    );
}

#[test]
fn run_and_params_refuse_a_two_bogie_scenario() {
    for command in ["run", "params"] {
        let e = refusal(&[command, "two_bogie_random"]);
        assert!(
            e.contains("two_bogie") && e.contains("only in process") && e.contains("model"),
            "{command}: {e}"
        );
    }
    let e = Scenario::parse(SCENARIO, "coach.yaml", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("coach.yaml") && e.contains("only in process"),
        "{e}"
    );
    // And a paper scenario is not read as a two-bogie one.
    let paper = BUILT_IN_SCENARIOS[0].1;
    assert!(TwoBogieScenario::parse(paper, "paper", Path::new(".")).is_err());
}

#[test]
fn tune_finds_a_skyhook_gain_better_than_passive_and_its_neighbours() {
    let dir = temp_dir("two_bogie_tune");
    let file = dir.join("short.yaml");
    std::fs::write(&file, SCENARIO.replace("duration: 2.0", "duration: 3.0")).unwrap();
    let json = json_of(&["tune", file.to_str().unwrap(), "--json"]);
    let damping = json["skyhook_damping"].as_f64().unwrap();
    let best = json["centre_wb_rms"].as_f64().unwrap();
    assert!(
        best < json["passive_centre_wb_rms"].as_f64().unwrap(),
        "{json}"
    );
    assert!(
        (MIN_SKYHOOK_DAMPING..=MAX_SKYHOOK_DAMPING / 1.2).contains(&damping),
        "{json}"
    );
    // The minimum is a minimum: 20 % either way is no better.
    for factor in [0.8, 1.2] {
        let other = SCENARIO
            .replace("duration: 2.0", "duration: 3.0")
            .replace("damping: 60.0e3", &format!("damping: {}", damping * factor));
        std::fs::write(&file, other).unwrap();
        let sim = json_of(&["simulate", file.to_str().unwrap(), "--json"]);
        let wb = centre_wb_rms(&sim["runs"][1]);
        assert!(wb >= best * (1.0 - 1e-6), "×{factor}: {wb} < {best}");
    }
}

/// `wagon simulate --json --bag DIR` of [`quick_random_scenario`], DIR a fresh `name`: the JSON
/// document and DIR.
fn simulated_with_bags(name: &str) -> (Value, std::path::PathBuf) {
    let scenario = quick_random_scenario();
    let dir = temp_dir(name);
    let simulated = json_of(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--json",
        "--bag",
        dir.to_str().unwrap(),
    ]);
    (simulated, dir)
}

/// `wagon simulate TWO_BOGIE --bag DIR` writes each run as a bag of the coach's topics, one
/// message per step on each (the force commands only for a controlled run) and `/ride/comfort`
/// once per whole sim second reached; its centre-floor accelerometer is the in-process run's, sample for
/// sample, so `wagon comfort` of that topic gives the table's Wb RMS.
#[test]
fn the_bag_of_a_two_bogie_run_holds_the_run() {
    use wagon_msgs::two_bogie::{
        ACTUATOR_FORCE_COMMANDS, CAR_BODY_ACCELEROMETERS, TWO_BOGIE_TOPICS,
    };
    let (simulated, dir) = simulated_with_bags("two_bogie_bag");
    for run in simulated["runs"].as_array().unwrap() {
        let name = run["name"].as_str().unwrap();
        let bag_path = dir.join(name).join("bag");
        let bag = wagon_bag::Bag::open(&bag_path).unwrap();
        let mut counts = std::collections::BTreeMap::<String, usize>::new();
        for m in bag.messages() {
            *counts.entry(m.unwrap().topic.to_string()).or_default() += 1;
        }
        let controlled = name != "passive";
        for t in TWO_BOGIE_TOPICS {
            // Steps 0 … 19 999 (t = 0 … 19.999 s): `/ride/comfort` at t = 1 … 19 s.
            let expected = if t.name == "/ride/comfort" {
                19
            } else if !controlled && ACTUATOR_FORCE_COMMANDS.iter().any(|c| c.name == t.name) {
                0
            } else {
                20_000
            };
            assert_eq!(
                counts.get(t.name).copied().unwrap_or(0),
                expected,
                "{name} {}",
                t.name
            );
        }
        let comfort = json_of(&[
            "comfort",
            bag_path.to_str().unwrap(),
            "--topic",
            CAR_BODY_ACCELEROMETERS[1].name,
            "--json",
        ]);
        assert_eq!(comfort["comfort"]["samples"], 20_000, "{name}");
        let vertical = comfort["comfort"]["axes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["axis"] == "vertical")
            .unwrap()
            .clone();
        let from_bag = vertical["en_12299_rms_m_s2"].as_f64().unwrap();
        let table = centre_wb_rms(run);
        assert!(
            ((from_bag - table) / table).abs() < 1e-12,
            "{name}: the bag's centre floor gives Wb {from_bag}, the table {table}"
        );
    }
}

/// `wagon_bag analyze` of two-bogie bags prints `wagon simulate`'s figures per floor position,
/// bit for bit (the same series through the same code), and refuses what does not apply to
/// the model, naming it.
#[test]
fn wagon_bag_analyze_of_two_bogie_bags_gives_the_simulated_figures() {
    let (simulated, dir) = simulated_with_bags("two_bogie_analyze");
    let runs = simulated["runs"].as_array().unwrap();
    let (first, last) = (&runs[0], runs.last().unwrap());
    let bag = |run: &Value| {
        dir.join(run["name"].as_str().unwrap())
            .join("bag")
            .to_string_lossy()
            .into_owned()
    };
    let wagon_bag = common::bin_dir().join("wagon_bag");
    let analyze = |args: &[&str]| {
        Command::new(&wagon_bag)
            .arg("analyze")
            .args(args)
            .output()
            .unwrap()
    };
    let analyzed: Value = serde_json::from_str(&check(
        analyze(&["--json", &bag(first), "--compare", &bag(last)]),
        "wagon_bag analyze --json",
    ))
    .unwrap();
    let analyzed_runs = analyzed["runs"].as_array().unwrap();
    for (from_bag, simulated) in analyzed_runs.iter().zip([first, last]) {
        assert_eq!(from_bag["name"], simulated["name"]);
        assert_eq!(
            from_bag["floor"], simulated["floor"],
            "{}",
            simulated["name"]
        );
        assert_eq!(from_bag["force_rms"], simulated["force_rms"]);
    }
    let name = last["name"].as_str().unwrap();
    assert_eq!(
        analyzed["improvement_percent"][name],
        simulated["improvement_percent"][name]
    );
    assert_eq!(analyzed["bags"][0]["steps"], 20_000);

    let table = check(analyze(&[&bag(first), "--compare", &bag(last)]), "analyze");
    for point in wagon_plant::two_bogie::FLOOR_POINT_NAMES {
        assert!(table.contains(&format!("floor, {point}")), "{table}");
    }

    let refused = analyze(&[&bag(first), "--csv", dir.to_str().unwrap()]);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--csv"));
}
