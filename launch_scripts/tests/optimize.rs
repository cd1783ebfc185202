//! `wagon optimize`: the optimum it reports beats a grid of the same parameter on the same seeds,
//! the tuned scenario it writes gives that optimum again through `wagon sweep`, and a spec it
//! cannot run is refused before any run, naming what is wrong. No DDS.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{check, temp_dir, wagon};
use serde_json::Value as Json;

const SEEDS: usize = 2;
const DAMPING_KEY: &str = "runs.skyhook.controller.damping";

/// The Manchester coach of `two_bogie_random` for 8 s (more than one EN 12299 window), its
/// skyhook run alone with the other runs kept as baselines.
fn two_bogie_base(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/two_bogie_random.yaml"),
    )
    .unwrap();
    let path = dir.join("base.yaml");
    std::fs::write(&path, text.replace("duration: 60.0", "duration: 8.0")).unwrap();
    path
}

fn wagon_in(args: &[&str]) -> Output {
    Command::new(wagon()).args(args).output().unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// `column` of a sweep's runs.csv per run, in run order (the seed the fastest axis).
fn sweep_column(runs_csv: &Path, column: &str) -> Vec<f64> {
    use launch_scripts::sweep::table::split;
    let text = std::fs::read_to_string(runs_csv).unwrap();
    let mut lines = text.lines();
    let header = split(lines.next().unwrap());
    let c = header.iter().position(|h| h == column).unwrap();
    let status = header.iter().position(|h| h == "status").unwrap();
    let mut rows: Vec<(usize, f64)> = lines
        .map(|line| {
            let fields = split(line);
            assert_eq!(fields[status], "ok", "{line}");
            (fields[0].parse().unwrap(), fields[c].parse().unwrap())
        })
        .collect();
    rows.sort_by_key(|r| r.0);
    rows.into_iter().map(|r| r.1).collect()
}

/// The mean over each run of `SEEDS` consecutive values, summed in seed order as the optimizer
/// sums them.
fn seed_means(values: &[f64]) -> Vec<f64> {
    values
        .chunks(SEEDS)
        .map(|seeds| seeds.iter().sum::<f64>() / SEEDS as f64)
        .collect()
}

#[test]
fn optimum_beats_a_grid_and_the_tuned_scenario_gives_it_again() {
    let dir = temp_dir("optimize-grid");
    let base = two_bogie_base(&dir);
    let spec = write(
        &dir,
        "spec.yaml",
        &format!(
            "base: {}\nrun: skyhook\nparameters:\n  {DAMPING_KEY}: {{from: 1.0e3, to: 1.0e7, scale: log}}\nseeds: {SEEDS}\nmax_iterations: 25\n",
            base.display()
        ),
    );
    let tuned = dir.join("tuned.yaml");
    let out = check(
        wagon_in(&[
            "optimize",
            spec.to_str().unwrap(),
            "--out",
            tuned.to_str().unwrap(),
            "--json",
        ]),
        "wagon optimize",
    );
    let result: Json = serde_json::from_str(&out).unwrap();
    let best = result["best"]["objective"].as_f64().unwrap();
    let best_damping = result["best"]["values"][DAMPING_KEY].as_f64().unwrap();
    let start = result["start"]["objective"].as_f64().unwrap();
    // The start is the base scenario's 60 kN·s/m.
    assert_eq!(
        result["start"]["values"][DAMPING_KEY].as_f64(),
        Some(60.0e3)
    );
    assert!(
        best < start,
        "best {best} is no better than the start {start}"
    );
    assert_eq!(result["baselines"]["skyhook"].as_f64(), Some(start));
    assert!(result["baselines"]["passive"].as_f64().unwrap() > start);

    // The tuned file, swept over its own seeds, gives the reported objective.
    let again = write(
        &dir,
        "again.yaml",
        &format!("base: {}\nseeds: {SEEDS}\n", tuned.display()),
    );
    check(
        wagon_in(&[
            "sweep",
            again.to_str().unwrap(),
            "--out",
            dir.join("again").to_str().unwrap(),
        ]),
        "wagon sweep of the tuned scenario",
    );
    let column = "skyhook.floor_centre.wb_rms";
    let again = seed_means(&sweep_column(&dir.join("again/runs.csv"), column));
    assert_eq!(again, [best], "the tuned scenario's mean {column}");

    // No value of a grid over the bounds does better on the same seeds.
    let grid: Vec<String> = (0..=8)
        .map(|i| format!("{:?}", 10f64.powf(3.0 + 0.5 * i as f64)))
        .collect();
    let grid_spec = write(
        &dir,
        "grid.yaml",
        &format!(
            "base: {}\naxes:\n  {DAMPING_KEY}: [{}]\nseeds: {SEEDS}\n",
            base.display(),
            grid.join(", ")
        ),
    );
    check(
        wagon_in(&[
            "sweep",
            grid_spec.to_str().unwrap(),
            "--out",
            dir.join("grid").to_str().unwrap(),
        ]),
        "wagon sweep of the grid",
    );
    let grid_means = seed_means(&sweep_column(&dir.join("grid/runs.csv"), column));
    let grid_best = grid_means.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        best <= grid_best * (1.0 + 1e-3),
        "optimum {best} at {best_damping} N·s/m is worse than the grid's best {grid_best} (grid {grid_means:?})"
    );
}

#[test]
fn refused_specs_name_what_is_wrong_and_write_nothing() {
    let dir = temp_dir("optimize-refused");
    let base = two_bogie_base(&dir);
    let tuned = dir.join("tuned.yaml");
    for (body, wanted) in [
        (
            "run: pid\nparameters:\n  runs.pid.controller.damping: {from: 1, to: 2}\n",
            "has no run `pid` (its runs: passive, skyhook, modal_skyhook, lqg)",
        ),
        (
            &format!("run: skyhook\nobjective: floor_centre.comfort\nparameters:\n  {DAMPING_KEY}: {{from: 1, to: 2}}\n"),
            "the objective `floor_centre.comfort` is not a figure of run `skyhook`; its figures are floor_front.peak_acceleration",
        ),
        (
            "run: skyhook\nparameters:\n  runs.skyhook.controller.dampin: {from: 1, to: 2}\n",
            "parameter `runs.skyhook.controller.dampin`: refused by the scenario",
        ),
        (
            &format!("run: skyhook\nparameters:\n  {DAMPING_KEY}: {{from: 1, to: 2}}\n"),
            "the base scenario's value 60000 is outside the bounds [1, 2]; give `start`",
        ),
        (
            &format!("run: skyhook\nparameters:\n  {DAMPING_KEY}: {{from: 1, to: 2}}\nconstraints:\n  actuator_front.force: {{max: 1}}\n"),
            "the constraint `actuator_front.force` is not a figure",
        ),
    ] {
        let spec = write(&dir, "spec.yaml", &format!("base: {}\n{body}", base.display()));
        let out = wagon_in(&["optimize", spec.to_str().unwrap(), "--out", tuned.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{body}: accepted");
        assert!(stderr.contains(wanted), "{body}: {stderr}");
        assert!(stderr.contains("spec.yaml"), "{body}: the spec is not named: {stderr}");
        assert!(!tuned.exists(), "{body}: wrote {}", tuned.display());
    }
}
