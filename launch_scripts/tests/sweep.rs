//! `wagon sweep`: the runs a spec gives, rows equal to separate `wagon simulate` runs, the inputs
//! refused before any run, resuming after lost rows and a torn last line, a failed run as a row,
//! shards merged into the whole sweep, a SIGINT that finishes the runs under way. No DDS.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{assert_figure, check, temp_dir, wagon};
use launch_scripts::sweep::spec::{Combine, SweepSpec};
use serde_json::Value as Json;
use serde_yaml::Value;

/// The paper coach on random track, 6 s (more than one EN 12299 window) to keep the test short.
fn paper_random_base(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_random.yaml"),
    )
    .unwrap();
    let path = dir.join("base.yaml");
    std::fs::write(&path, text.replace("duration: 20.0", "duration: 6.0")).unwrap();
    path
}

fn sweep(args: &[&str]) -> Output {
    Command::new(wagon())
        .arg("sweep")
        .args(args)
        .output()
        .unwrap()
}

fn write_spec(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("spec.yaml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The table as header and rows keyed by run index.
fn table(path: &Path) -> (Vec<String>, BTreeMap<usize, Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = launch_scripts::sweep::table::split(lines.next().unwrap());
    let mut rows = BTreeMap::new();
    for line in lines {
        let fields = launch_scripts::sweep::table::split(line);
        let index: usize = fields[0].parse().unwrap();
        assert!(rows.insert(index, fields).is_none(), "run {index} twice");
    }
    (header, rows)
}

#[test]
fn grid_and_zip_give_every_combination_once() {
    let grid = SweepSpec::parse(
        "base: paper\naxes:\n  track.speed: {from: 10, to: 50, step: 20}\n  runs.pid.controller.gains.kp: [1.0, 2.0]\nseeds: 3\n",
        "grid.yaml",
    )
    .unwrap();
    assert_eq!(grid.combine, Combine::Grid);
    assert_eq!(grid.run_count, 3 * 2 * 3);
    assert_eq!(grid.axes[2].key, "track.seed");
    let mut seen = std::collections::BTreeSet::new();
    for i in 0..grid.run_count {
        let point: Vec<String> = grid
            .point(i)
            .iter()
            .map(|(_, v)| serde_yaml::to_string(v).unwrap())
            .collect();
        assert!(seen.insert(point), "run {i} repeats a combination");
    }
    let last = grid.point(grid.run_count - 1);
    assert_eq!(last[0].1, &Value::from(50));
    assert_eq!(last[1].1, &Value::from(2.0));
    assert_eq!(last[2].1, &Value::from(3));
    assert_eq!(
        grid.point(1)[2].1,
        &Value::from(2),
        "the last axis varies fastest"
    );

    let zip = SweepSpec::parse(
        "base: paper\ncombine: zip\naxes:\n  track.speed: [10.0, 20.0, 30.0]\n  track.seed: {from: 5, to: 7, step: 1}\n",
        "zip.yaml",
    )
    .unwrap();
    assert_eq!(zip.run_count, 3);
    assert_eq!(zip.point(2)[0].1, &Value::from(30.0));
    assert_eq!(zip.point(2)[1].1, &Value::from(7));
}

/// Every figure of every run of `wagon simulate --json` of a scenario file, by column name.
fn simulate_figures(scenario: &Path) -> BTreeMap<String, Option<f64>> {
    let out = check(
        Command::new(wagon())
            .args(["simulate", scenario.to_str().unwrap(), "--json"])
            .output()
            .unwrap(),
        "wagon simulate",
    );
    let doc: Json = serde_json::from_str(&out).unwrap();
    let mut figures = BTreeMap::new();
    for run in doc["runs"].as_array().unwrap() {
        for (body, values) in run["bodies"].as_object().unwrap() {
            for (key, value) in values.as_object().unwrap() {
                if value.is_number() || value.is_null() {
                    let name = format!("{}.{body}.{key}", run["name"].as_str().unwrap());
                    figures.insert(name, value.as_f64());
                }
            }
        }
    }
    figures
}

#[test]
fn rows_are_the_figures_of_separate_simulate_runs() {
    let dir = temp_dir("sweep_rows");
    let base = paper_random_base(&dir);
    let spec = write_spec(
        &dir,
        "base: base.yaml\naxes:\n  track.speed: [20.0, 40.0]\nseeds: 2\n",
    );
    let out = dir.join("out");
    let json = check(
        sweep(&[
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
            "--jobs",
            "2",
        ]),
        "wagon sweep",
    );
    let summary: Json = serde_json::from_str(&json).unwrap();
    assert_eq!(summary["runs"], 4);
    assert_eq!(summary["failed"], 0);
    assert_eq!(summary["jobs"], 2);
    let (header, rows) = table(&out.join("runs.csv"));
    assert_eq!(
        &header[..4],
        ["index", "track.speed", "track.seed", "status"]
    );
    assert_eq!(rows.len(), 4);
    let base_text = std::fs::read_to_string(&base).unwrap();
    for (index, row) in &rows {
        assert_eq!(row[3], "ok", "run {index}");
        let speed: f64 = row[1].parse().unwrap();
        let seed: u64 = row[2].parse().unwrap();
        assert_eq!((speed, seed), ([20.0, 40.0][index / 2], [1, 2][index % 2]));
        // The same scenario written by hand, run alone.
        let mut tree: Value = serde_yaml::from_str(&base_text).unwrap();
        tree["track"]["speed"] = Value::from(speed);
        tree["track"]["seed"] = Value::from(seed);
        let alone = dir.join(format!("alone_{index}.yaml"));
        std::fs::write(&alone, serde_yaml::to_string(&tree).unwrap()).unwrap();
        let expected = simulate_figures(&alone);
        assert_eq!(expected.len(), header.len() - 4, "one column per figure");
        for (name, value) in header[4..].iter().zip(&row[4..]) {
            let got = (!value.is_empty()).then(|| value.parse::<f64>().unwrap());
            assert_eq!(got, expected[name], "run {index}, {name}");
        }
    }
    // Two speeds and two seeds: each value's mean is over the other axis's two runs.
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let lines: Vec<Vec<String>> = summary
        .lines()
        .map(launch_scripts::sweep::table::split)
        .collect();
    assert_eq!(lines.len(), 1 + 4);
    let column = lines[0]
        .iter()
        .position(|c| c == "pid.coach.wb_rms.mean")
        .unwrap();
    let wb = |i: usize| -> f64 {
        let c = header.iter().position(|c| c == "pid.coach.wb_rms").unwrap();
        rows[&i][c].parse().unwrap()
    };
    let mean: f64 = lines[1][column].parse().unwrap();
    assert_eq!(
        (lines[1][0].as_str(), lines[1][1].as_str()),
        ("track.speed", "20.0")
    );
    assert_eq!(mean, (wb(0) + wb(1)) / 2.0);
    assert!(
        std::fs::read_to_string(out.join("spec.sha256"))
            .unwrap()
            .trim()
            .len()
            == 64
    );
    assert_eq!(
        std::fs::read_to_string(out.join("spec.yaml")).unwrap(),
        std::fs::read_to_string(&spec).unwrap()
    );
}

#[test]
fn bad_inputs_are_refused_before_any_run() {
    let dir = temp_dir("sweep_bad");
    paper_random_base(&dir);
    let out = dir.join("out");
    for (spec, needle) in [
        (
            "base: base.yaml\naxes: {track.sped: [1.0]}\n",
            "`track.sped`",
        ),
        (
            "base: base.yaml\naxes: {wagon.coach_mas: [1.0]}\n",
            "`wagon.coach_mas`",
        ),
        (
            "base: base.yaml\naxes: {track.speed: []}\n",
            "the list of values is empty",
        ),
        (
            "base: base.yaml\naxes: {track.speed: {from: 50, to: 10, step: 10}}\n",
            "the range is empty",
        ),
        (
            "base: base.yaml\naxes: {track.speed: {from: 10, to: 50, step: 0}}\n",
            "`step` must be > 0",
        ),
        (
            "base: base.yaml\naxes: {track.seed: [one]}\n",
            "axis `track.seed` = one",
        ),
        (
            "base: base.yaml\naxes: {track.psd.class: [4, 9]}\n",
            "axis `track.psd.class` = 9",
        ),
        (
            "base: base.yaml\ncombine: zip\naxes: {track.speed: [10.0, 20.0], track.seed: [1]}\n",
            "zipped axes",
        ),
        (
            "base: base.yaml\naxes: {runs.lqg.controller.gains.kp: [1.0]}\n",
            "no element `lqg`",
        ),
        (
            "base: nowhere.yaml\naxes: {track.speed: [1.0]}\n",
            "nowhere.yaml",
        ),
    ] {
        let spec_path = write_spec(&dir, spec);
        let result = sweep(&[spec_path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&result.stderr);
        assert!(!result.status.success(), "{spec}: accepted");
        assert!(
            err.contains(needle) && err.contains("spec.yaml"),
            "{spec}: {err}"
        );
        assert!(!out.exists(), "{spec}: a run started");
    }
    // An existing directory: refused without --resume, and with it when another spec wrote it.
    let first = write_spec(&dir, "base: base.yaml\naxes: {track.speed: [20.0]}\n");
    check(
        sweep(&[first.to_str().unwrap(), "--out", out.to_str().unwrap()]),
        "first sweep",
    );
    let again = sweep(&[first.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success() && err.contains("--resume"), "{err}");
    let other = dir.join("other.yaml");
    std::fs::write(&other, "base: base.yaml\naxes: {track.speed: [30.0]}\n").unwrap();
    let resumed = sweep(&[
        other.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
    ]);
    let err = String::from_utf8_lossy(&resumed.stderr);
    assert!(!resumed.status.success(), "another spec resumed");
    assert!(
        err.contains("another sweep")
            && err.contains("other.yaml")
            && err.contains("out/spec.yaml"),
        "{err}"
    );
}

#[test]
fn resume_runs_each_missing_index_once_with_the_same_figures() {
    let dir = temp_dir("sweep_resume");
    paper_random_base(&dir);
    let spec = write_spec(
        &dir,
        "base: base.yaml\naxes:\n  track.speed: [20.0, 30.0, 40.0]\nseeds: 2\n",
    );
    let out = dir.join("out");
    let args = [
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ];
    check(sweep(&args), "wagon sweep");
    let runs = out.join("runs.csv");
    let (_, complete) = table(&runs);
    assert_eq!(complete.len(), 6);
    let original = std::fs::read_to_string(&runs).unwrap();
    let lines: Vec<&str> = original.lines().collect();

    // Two rows lost (the first two to finish: the rows are in completion order, so which
    // indices they are varies), then the last row torn in the middle (a SIGKILL while writing it).
    let mut damaged = format!("{}\n", lines[0]);
    for line in &lines[3..lines.len() - 1] {
        damaged += &format!("{line}\n");
    }
    let last = lines[lines.len() - 1];
    damaged += &last[..last.len() / 2];
    std::fs::write(&runs, &damaged).unwrap();
    let mut resume_args = args.to_vec();
    resume_args.push("--resume");
    resume_args.push("--json");
    let json = check(sweep(&resume_args), "wagon sweep --resume");
    let summary: Json = serde_json::from_str(&json).unwrap();
    assert_eq!(summary["already_done"], 3);
    assert_eq!(summary["run_now"], 3);
    assert_eq!(summary["dropped_partial_line"], true);
    let (_, resumed) = table(&runs);
    assert_eq!(resumed, complete, "every index once, the same figures");

    // Nothing missing: a second resume runs nothing and keeps the table.
    let json = check(sweep(&resume_args), "wagon sweep --resume again");
    let summary: Json = serde_json::from_str(&json).unwrap();
    assert_eq!(summary["run_now"], 0);
    assert_eq!(table(&runs).1, complete);
}

#[test]
fn a_failing_run_is_a_row_with_its_error() {
    let dir = temp_dir("sweep_failing");
    paper_random_base(&dir);
    // Kp far above the ultimate gain of the paper coupling (`wagon tune`: Ku ≈ 448).
    let spec = write_spec(
        &dir,
        "base: base.yaml\naxes:\n  runs.pid.controller.gains.kp: [269.4, 100000.0]\n",
    );
    let out = dir.join("out");
    let json = check(
        sweep(&[
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]),
        "wagon sweep",
    );
    let summary: Json = serde_json::from_str(&json).unwrap();
    assert_eq!(
        (summary["runs"].as_u64(), summary["failed"].as_u64()),
        (Some(2), Some(1))
    );
    let (header, rows) = table(&out.join("runs.csv"));
    assert_eq!(rows[&0][2], "ok");
    let status = &rows[&1][2];
    assert!(
        status.contains("unstable") && status.contains("`pid`"),
        "{status}"
    );
    // The unstable run has no figures; the passive run of the same point has its own, the
    // same as in the point that did not fail.
    for (i, name) in header.iter().enumerate().skip(3) {
        if name.starts_with("pid.") {
            assert!(rows[&1][i].is_empty(), "{name} = {:?}", rows[&1][i]);
        } else {
            assert_eq!(rows[&1][i], rows[&0][i], "{name}");
        }
    }
    assert!(!rows[&1][header
        .iter()
        .position(|c| c == "passive.coach.wb_rms")
        .unwrap()]
    .is_empty());
}

#[test]
fn shards_merge_into_the_rows_of_the_whole_sweep() {
    let dir = temp_dir("sweep_shards");
    paper_random_base(&dir);
    let spec = write_spec(
        &dir,
        "base: base.yaml\naxes:\n  track.speed: [20.0, 40.0]\nseeds: 3\n",
    );
    let spec = spec.to_str().unwrap();
    let path = |name: &str| dir.join(name).to_str().unwrap().to_owned();
    check(sweep(&[spec, "--out", &path("whole")]), "the whole sweep");
    for k in 1..=3 {
        let out = check(
            sweep(&[
                spec,
                "--out",
                &path(&format!("shard{k}")),
                "--shard",
                &format!("{k}/3"),
            ]),
            "a shard",
        );
        assert!(out.contains(&format!("shard {k}/3 of 6: 2 runs")), "{out}");
    }
    let (_, shard1) = table(&dir.join("shard1").join("runs.csv"));
    assert_eq!(shard1.keys().copied().collect::<Vec<_>>(), [0, 3]);

    let refused = |args: &[&str], wanted: &str, out: &str| {
        let o = sweep(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && stderr.contains(wanted),
            "{args:?}: {stderr}"
        );
        assert!(!dir.join(out).exists(), "{args:?} made {out}");
    };
    let (s1, s2, s3) = (path("shard1"), path("shard2"), path("shard3"));
    refused(
        &[spec, "--out", &path("merged"), "--merge", &s1, &s2],
        "2 of 6 runs are in none of the shards (runs 2, 5)",
        "merged",
    );
    refused(
        &[
            spec,
            "--out",
            &path("merged"),
            "--merge",
            &s1,
            &s2,
            &s3,
            &s1,
        ],
        "run 0 is in both",
        "merged",
    );
    let o = sweep(&[spec, "--out", &s1, "--resume", "--shard", "2/3"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && stderr.contains("holds shard 1/3 of this sweep, not shard 2/3"),
        "{stderr}"
    );

    check(
        sweep(&[spec, "--out", &path("merged"), "--merge", &s1, &s2, &s3]),
        "the merge",
    );
    let (whole_header, whole) = table(&dir.join("whole").join("runs.csv"));
    let (merged_header, merged) = table(&dir.join("merged").join("runs.csv"));
    assert_eq!(merged_header, whole_header);
    assert_eq!(merged, whole, "the merged rows are the whole sweep's");
    assert!(dir.join("merged").join("summary.csv").is_file());
    assert!(dir.join("merged").join("runs.parquet").is_file());
}

#[test]
fn an_interrupted_sweep_finishes_its_runs_under_way_and_resumes() {
    let dir = temp_dir("sweep_interrupted");
    paper_random_base(&dir);
    // 60 runs of 6 s one at a time: long enough to be stopped after the first rows.
    let spec = write_spec(&dir, "base: base.yaml\nseeds: 60\n");
    let out = dir.join("out");
    let child = Command::new(wagon())
        .args([
            "sweep",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "1",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let runs = out.join("runs.csv");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::fs::read_to_string(&runs).map_or(0, |t| t.lines().count()) < 3 {
        assert!(std::time::Instant::now() < deadline, "no rows in 60 s");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("interrupted:") && stderr.contains("continue with --resume"),
        "{stderr}"
    );
    let text = std::fs::read_to_string(&runs).unwrap();
    assert!(text.ends_with('\n'), "a partial line was left");
    let (_, before) = table(&runs);
    assert!(
        before.len() >= 2 && before.len() < 60,
        "{} rows",
        before.len()
    );
    assert!(
        stderr.contains(&format!("{} of 60 runs are in", before.len())),
        "the message counts the rows: {stderr}"
    );

    let json = check(
        sweep(&[
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--resume",
            "--json",
        ]),
        "the resumed sweep",
    );
    let summary: Json = serde_json::from_str(&json).unwrap();
    assert_eq!(summary["already_done"], before.len());
    let (_, after) = table(&runs);
    assert_eq!(after.len(), 60);
    for (index, row) in &before {
        assert_eq!(&after[index], row, "run {index} changed");
    }
}

/// `wagon sweep SPEC --plot DIR --json` of a paper_random spec: the directory, the figures'
/// directory and the summary.
fn sweep_with_plot(name: &str, spec_text: &str) -> (PathBuf, PathBuf, Json) {
    let dir = temp_dir(name);
    paper_random_base(&dir);
    let spec = write_spec(&dir, spec_text);
    let figures = dir.join("figures");
    let json = check(
        sweep(&[
            spec.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
            "--plot",
            figures.to_str().unwrap(),
            "--json",
        ]),
        &format!("wagon sweep --plot of {spec_text:?}"),
    );
    (dir, figures, serde_json::from_str(&json).unwrap())
}

#[test]
fn plot_draws_the_comfort_figure_against_each_swept_quantity() {
    let (dir, figures, summary) = sweep_with_plot(
        "sweep_plot",
        "base: base.yaml\naxes:\n  track.speed: [20.0, 30.0, 40.0]\nseeds: 3\n",
    );
    let drawn = figures.join("coach_wb_rms_vs_track_speed.png");
    assert_eq!(summary["figures"], serde_json::json!([drawn]));
    // The passive and PID lines in the first two colours.
    assert_figure(&drawn);

    let seeds_only = write_spec(&dir, "base: base.yaml\nseeds: 2\n");
    let out = check(
        sweep(&[
            seeds_only.to_str().unwrap(),
            "--out",
            dir.join("seeds").to_str().unwrap(),
            "--plot",
            dir.join("none").to_str().unwrap(),
        ]),
        "wagon sweep --plot of the seeds alone",
    );
    assert!(
        out.contains("(no figure: only the seeds are swept)"),
        "{out}"
    );
    assert!(!dir.join("none").exists());
}

/// The colours of a PNG that each cover more than `fraction` of it, white (the background) aside.
fn large_areas(path: &Path, fraction: f64) -> usize {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let mut counts: BTreeMap<[u8; 3], usize> = BTreeMap::new();
    for p in buf.chunks_exact(3) {
        *counts.entry([p[0], p[1], p[2]]).or_default() += 1;
    }
    let pixels = (info.width * info.height) as f64;
    counts
        .iter()
        .filter(|(c, n)| **c != [255, 255, 255] && **n as f64 > fraction * pixels)
        .count()
}

#[test]
fn plot_draws_a_heat_map_of_each_two_swept_quantities_per_run() {
    let (_, figures, summary) = sweep_with_plot(
        "sweep_heat_map",
        "base: base.yaml\naxes:\n  track.speed: [20.0, 40.0]\n  runs.pid.controller.gains.kp: [240.0, 269.4]\nseeds: 2\n",
    );
    let heat_map = |run: &str| {
        figures.join(format!(
            "coach_wb_rms_{run}_over_track_speed_and_runs_pid_controller_gains_kp.png"
        ))
    };
    let expected = serde_json::json!([
        figures.join("coach_wb_rms_vs_track_speed.png"),
        figures.join("coach_wb_rms_vs_runs_pid_controller_gains_kp.png"),
        heat_map("passive"),
        heat_map("pid"),
    ]);
    assert_eq!(summary["figures"], expected);
    // A cell per pair of values, in the colour of its mean: the PID's four differ; the passive
    // coach ignores the PID's gain, so its map has one colour per speed.
    assert_eq!(large_areas(&heat_map("pid"), 0.03), 4);
    assert_eq!(large_areas(&heat_map("passive"), 0.03), 2);
}
