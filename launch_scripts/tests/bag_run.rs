//! `wagon run paper` records a bag per run, and the bags alone give `wagon simulate paper`'s
//! figures through `wagon_bag analyze` (JSON values equal, the same table and improvement column,
//! the same samples as CSV, the paper's figures as PNG); the Python bag readers (`rosbags`,
//! `mcap` + `mcap_ros2`) decode every message to what the nodes published; `--no-record` gives
//! the same table without a bag.
//!
//! These open DDS, so they run only inside the private network namespace of tests/run.sh
//! (WAGON_NETNS=1 and loopback as the only interface); elsewhere they print a notice and pass.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use common::{assert_figure, assert_same_rows, bin_dir, check, columns, temp_dir, wagon};
use serde_json::Value;
use wagon_bag_analysis::{analyze_bags, analyze_to, AnalyzeOptions, BagRun};

const STEPS: u64 = 20_000;

/// `wagon simulate paper` and `wagon run paper`, once for all the tests here.
struct Paper {
    dir: PathBuf,
    simulated_text: String,
    simulated_json: Value,
    run_text: String,
    run_stderr: String,
}

impl Paper {
    fn out(&self) -> PathBuf {
        self.dir.join("out")
    }

    fn bag(&self, run: &str) -> PathBuf {
        self.out().join(run).join("bag")
    }

    fn simulated_csv(&self, run: &str) -> PathBuf {
        self.dir.join("simulated").join(format!("{run}.csv"))
    }
}

fn paper() -> &'static Paper {
    static PAPER: OnceLock<Paper> = OnceLock::new();
    PAPER.get_or_init(|| {
        let dir = temp_dir("bag_run_paper");
        let simulate = |args: &[&str]| {
            check(
                Command::new(wagon())
                    .args(["simulate", "paper"])
                    .args(args)
                    .output()
                    .unwrap(),
                "wagon simulate paper",
            )
        };
        let simulated_text = simulate(&[]);
        let simulated_json = serde_json::from_str(&simulate(&["--json"])).unwrap();
        simulate(&["--trace-csv", dir.join("simulated").to_str().unwrap()]);
        let out = Command::new(wagon())
            .args(["run", "paper", "--out"])
            .arg(dir.join("out"))
            .env("ROS_DOMAIN_ID", "70")
            .env("WAGON_BIN_DIR", bin_dir())
            .output()
            .unwrap();
        let run_stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let run_text = check(out, "wagon run paper");
        Paper {
            dir,
            simulated_text,
            simulated_json,
            run_text,
            run_stderr,
        }
    })
}

fn args(bag: &Path) -> AnalyzeOptions {
    AnalyzeOptions {
        bag: bag.to_owned(),
        compare: None,
        plot: None,
        csv: None,
        settle_after: None,
        band: None,
        comfort_window: ride_comfort::DEFAULT_COMFORT_WINDOW_S,
        json: false,
    }
}

fn analyze(a: &AnalyzeOptions) -> String {
    let mut out = Vec::new();
    analyze_to(a, &mut out).unwrap_or_else(|e| panic!("analyze {}: {e}", a.bag.display()));
    String::from_utf8(out).unwrap()
}

#[test]
fn wagon_run_leaves_a_bag_per_run_and_prints_the_table_of_wagon_simulate() {
    require_netns!();
    let p = paper();
    for run in ["passive", "pid"] {
        let bag = p.bag(run);
        assert!(bag.join("metadata.yaml").is_file(), "{}", bag.display());
        // Every topic of the run, one message per step: /clock, the rails, the state, both
        // accelerometers, the applied force and, controlled, the command; and /ride/comfort once
        // per second. A step the plant re-published while its peers started is there twice.
        let topics = if run == "pid" { 7 } else { 6 };
        let line = p
            .run_stderr
            .lines()
            .find(|l| l.contains(&format!("{run}: recorded ")))
            .unwrap_or_else(|| panic!("no `recorded` line for {run}: {}", p.run_stderr));
        let numbers: Vec<u64> = line
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        let b = wagon_bag::Bag::open(&bag).unwrap();
        let repeats: u64 = distinct_messages(&bag)
            .iter()
            .map(|(t, m)| b.topic(t).unwrap().message_count - m.len() as u64)
            .sum();
        assert_eq!(
            numbers[..2],
            [topics * (STEPS + 1) + 20 + repeats, topics + 1],
            "{line}"
        );
        assert!(
            p.run_stderr.contains(&bag.display().to_string()),
            "{}",
            p.run_stderr
        );
        let b = BagRun::open(&bag).unwrap();
        assert_eq!(b.info.scenario.as_deref(), Some("paper"));
        assert_eq!(b.info.run, run);
        assert_eq!(
            b.info.coupling.as_deref(),
            Some(if run == "pid" { "paper" } else { "passive" })
        );
        assert_eq!(b.info.settle_after, Some(15.0));
        assert_eq!(b.info.settling_band, Some(0.02));
        assert_eq!(b.info.control_period, Some(1e-3));
        assert_eq!(b.period_ns, 1_000_000);
    }
    assert!(
        p.run_stderr.contains("wagon_bag analyze ") && p.run_stderr.contains("--compare"),
        "{}",
        p.run_stderr
    );
    let table = common::table(&p.run_text);
    assert!(table.contains("pid (paper)"), "{}", p.run_text);
    assert_eq!(common::table(&p.simulated_text), table);
}

#[test]
fn analyze_of_the_bags_gives_the_figures_of_wagon_simulate_exactly() {
    require_netns!();
    let p = paper();
    let mut a = args(&p.bag("passive"));
    a.compare = Some(p.bag("pid"));
    a.json = true;
    let analysed: Value = serde_json::from_str(&analyze(&a)).unwrap();
    let simulated = &p.simulated_json;
    for i in 0..2 {
        let (got, want) = (&analysed["runs"][i], &simulated["runs"][i]);
        assert_eq!(got["name"], want["name"]);
        assert_eq!(got["coupling"], want["coupling"]);
        assert!(want["bodies"]["coach"]["peak_displacement"].is_f64());
        // Every figure equal to the last bit (JSON numbers are printed round-trip exact and
        // read back with serde_json's float_roundtrip).
        assert_eq!(got["bodies"], want["bodies"], "run {i}");
        assert_eq!(analysed["bags"][i]["steps"], STEPS + 1);
        assert_eq!(analysed["bags"][i]["first_step"], 0);
        assert_eq!(analysed["bags"][i]["refused"], 0);
    }
    assert!(
        simulated["improvement_percent"]["coach"]["peak_displacement"]
            .as_f64()
            .is_some_and(|v| v > 90.0)
    );
    assert_eq!(
        analysed["improvement_percent"],
        simulated["improvement_percent"]
    );

    // The text: the same table with the same improvement column.
    a.json = false;
    let text = analyze(&a);
    assert_eq!(
        common::table(&text),
        common::table(&p.simulated_text),
        "{text}"
    );
    let improvement: Vec<&str> = text
        .lines()
        .filter(|l| l.ends_with('%'))
        .map(|l| l.rsplit("  ").next().unwrap().trim())
        .collect();
    // Ten figures per body (peaks, RMS, settling, Wk, Sperling, Wb, Cc_z, N_MV), two bodies.
    assert_eq!(improvement.len(), 20, "{text}");
    assert!(improvement.contains(&"+95.8 %"), "{improvement:?}");

    // One bag alone: its own column.
    let alone = analyze(&args(&p.bag("pid")));
    assert!(
        alone.contains("run `pid` of scenario paper, coupling paper"),
        "{alone}"
    );
    assert!(
        alone.contains(
            "20001 steps of 0.001 s, t = 0 s to 20 s; settling after t = 15 s within ±0.02 m"
        ),
        "{alone}"
    );
    assert!(!alone.contains("improvement"), "{alone}");

    // The `wagon_bag` executable prints what the library does, if it has `analyze`.
    let exe = bin_dir().join("wagon_bag");
    let has_analyze = Command::new(&exe)
        .arg("--help")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("analyze"));
    if has_analyze {
        let out = check(
            Command::new(&exe)
                .arg("analyze")
                .arg(&a.bag)
                .arg("--compare")
                .arg(p.bag("pid"))
                .output()
                .unwrap(),
            "wagon_bag analyze",
        );
        assert_eq!(out, text);
    } else {
        eprintln!("note: {} has no `analyze` subcommand (yet)", exe.display());
    }
}

#[test]
fn analyze_csv_has_the_samples_of_wagon_simulate() {
    require_netns!();
    let p = paper();
    let dir = temp_dir("bag_run_csv");
    let mut a = args(&p.bag("passive"));
    a.compare = Some(p.bag("pid"));
    a.csv = Some(dir.clone());
    analyze(&a);
    for run in ["passive", "pid"] {
        let got = dir.join(format!("{run}.csv"));
        assert_same_rows(&p.simulated_csv(run), &got, STEPS as usize + 1, run);
    }
}

#[test]
fn analyze_plot_draws_the_papers_figures_from_the_bags() {
    require_netns!();
    let p = paper();
    let dir = temp_dir("bag_run_plot");
    let mut a = args(&p.bag("passive"));
    a.compare = Some(p.bag("pid"));
    a.plot = Some(dir.clone());
    let (_, written) = analyze_bags(&a).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "coach_displacement.png",
            "bogie_displacement.png",
            "coach_velocity.png",
            "bogie_velocity.png",
            "coach_acceleration.png",
            "bogie_acceleration.png",
            "coach_acceleration_psd.png",
        ]
    );
    for path in &written {
        assert!(path.starts_with(&dir));
        assert_figure(path);
    }
}

#[test]
fn the_python_readers_decode_every_message_as_the_nodes_published_it() {
    require_netns!();
    // The test venv (tests/run.sh) has the bag readers beside rclpy.
    let Some(py) = wagon_ros::testing::rclpy_python(env!("CARGO_MANIFEST_DIR")) else {
        return;
    };
    let p = paper();
    let dir = temp_dir("bag_run_python");
    let values = dir.join("pid.jsonl");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/python/check_bag.py");
    let out = check(
        Command::new(py)
            .arg(&script)
            .arg(p.bag("pid"))
            .arg("--values")
            .arg(&values)
            .output()
            .unwrap(),
        "check_bag.py",
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    let topics = [
        ("/clock", "rosgraph_msgs/msg/Clock"),
        ("/track/irregularity", "sensor_msgs/msg/JointState"),
        ("/wagon/state", "sensor_msgs/msg/JointState"),
        ("/coach/accelerometer", "sensor_msgs/msg/Imu"),
        ("/bogie/accelerometer", "sensor_msgs/msg/Imu"),
        ("/actuator/force_command", "geometry_msgs/msg/WrenchStamped"),
        ("/actuator/force", "geometry_msgs/msg/WrenchStamped"),
    ];
    let r = &v["rosbags"];
    let m = &v["mcap"];
    // Per topic the messages in the bag: one per step, and a step the plant re-published while its
    // peers started twice (the same bytes).
    let counts: BTreeMap<String, u64> = {
        let b = wagon_bag::Bag::open(p.bag("pid")).unwrap();
        b.topics()
            .iter()
            .map(|t| (t.name.clone(), t.message_count))
            .collect()
    };
    for (topic, distinct) in distinct_messages(&p.bag("pid")) {
        let expected = if topic == "/ride/comfort" {
            20
        } else {
            STEPS + 1
        };
        assert_eq!(distinct.len() as u64, expected, "{topic}");
    }
    let total: u64 = counts.values().sum();
    assert_eq!(r["message_count"], total);
    assert_eq!(m["statistics"]["message_count"], total);
    assert_eq!(m["profile"], "ros2");
    assert_eq!(m["log_time_ordered"], true);
    for (topic, ty) in topics {
        let count = counts[topic];
        assert_eq!(r["topics"][topic]["type"], ty, "{topic}");
        assert_eq!(r["topics"][topic]["count"], count, "{topic}");
        assert_eq!(r["read_counts"][topic], count, "{topic}");
        assert_eq!(m["counts"][topic], count, "{topic}");
        assert_eq!(m["channels"][topic]["schema"], ty, "{topic}");
        let agree = &r["values"][topic];
        assert_eq!(agree["decoded"], count, "{topic}");
        assert_eq!(
            agree["differ"], 0,
            "rosbags and mcap_ros2 disagree on {topic}: {agree:#}"
        );
    }
    assert_eq!(
        m["metadata_records"]["rosbag2"]["serialized_metadata"]
            .as_str()
            .map(|s| s.contains("settle_after: \"15.0\"")),
        Some(true)
    );

    // Every message against the samples of `wagon simulate --trace-csv` for the same run.
    let (header, want) = columns(&p.simulated_csv("pid"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let bodies = wagon_msgs::topics::BODY_NAMES;
    let text = std::fs::read_to_string(&values).unwrap();
    let mut seen: BTreeMap<String, u64> = BTreeMap::new();
    for line in text.lines() {
        let entry: Value = serde_json::from_str(line).unwrap();
        let topic = entry["topic"].as_str().unwrap();
        if topic == "/ride/comfort" {
            continue; // ride_comfort_at_the_end_equals_analyze_of_the_bag
        }
        let msg = &entry["msg"];
        // The step from the message's own stamp; a re-published step's second copy is skipped.
        let t = if topic == "/clock" {
            &msg["clock"]
        } else {
            &msg["header"]["stamp"]
        };
        let ns = t["sec"].as_u64().unwrap() * 1_000_000_000 + t["nanosec"].as_u64().unwrap();
        let k = ns / 1_000_000;
        let next = seen.entry(topic.to_owned()).or_default();
        if k < *next {
            continue;
        }
        assert_eq!(k, *next, "{topic}: a step missing before step {k}");
        *next += 1;
        let row = &want[k as usize];
        let stamp = serde_json::json!({"sec": ns / 1_000_000_000, "nanosec": ns % 1_000_000_000});
        let f = |v: &Value| v.as_f64().unwrap_or_else(|| panic!("{topic} {k}: {v}"));
        match topic {
            "/clock" => assert_eq!(msg["clock"], stamp, "{topic} {k}"),
            "/wagon/state" => {
                assert_eq!(msg["header"]["stamp"], stamp, "{topic} {k}");
                assert_eq!(msg["header"]["frame_id"], "track");
                assert_eq!(msg["name"], serde_json::json!(bodies), "{topic} {k}");
                for (i, body) in bodies.iter().enumerate() {
                    assert_eq!(
                        f(&msg["position"][i]),
                        row[col(&format!("x_{body}"))],
                        "{topic} {k} x_{body}"
                    );
                    assert_eq!(
                        f(&msg["velocity"][i]),
                        row[col(&format!("v_{body}"))],
                        "{topic} {k} v_{body}"
                    );
                }
                assert_eq!(msg["effort"], serde_json::json!([]));
            }
            "/coach/accelerometer" | "/bogie/accelerometer" => {
                let body = if topic.starts_with("/coach") {
                    "coach"
                } else {
                    "bogie"
                };
                assert_eq!(msg["header"]["stamp"], stamp, "{topic} {k}");
                assert_eq!(msg["header"]["frame_id"], body);
                assert_eq!(
                    f(&msg["linear_acceleration"]["z"]),
                    row[col(&format!("a_{body}"))],
                    "{topic} {k}"
                );
                assert_eq!(f(&msg["linear_acceleration"]["x"]), 0.0);
                // Orientation and angular velocity not measured (-1 as REP 145 says).
                assert_eq!(f(&msg["orientation_covariance"][0]), -1.0);
            }
            "/actuator/force" | "/actuator/force_command" => {
                let c = if topic.ends_with("command") {
                    "force_command"
                } else {
                    "applied_force"
                };
                assert_eq!(msg["header"]["stamp"], stamp, "{topic} {k}");
                assert_eq!(msg["header"]["frame_id"], "coach");
                assert_eq!(f(&msg["wrench"]["force"]["z"]), row[col(c)], "{topic} {k}");
            }
            "/track/irregularity" => {
                assert_eq!(msg["header"]["stamp"], stamp, "{topic} {k}");
                assert_eq!(msg["header"]["frame_id"], "track");
                for (i, rail) in ["rail_11", "rail_12", "rail_21", "rail_22"]
                    .iter()
                    .enumerate()
                {
                    assert_eq!(f(&msg["position"][i]), row[col(rail)], "{topic} {k} {rail}");
                }
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    for (topic, _) in topics {
        assert_eq!(seen.get(topic), Some(&(STEPS + 1)), "{topic}");
    }
}

#[test]
fn no_record_gives_the_same_table_and_samples_without_a_bag() {
    require_netns!();
    let dir = temp_dir("bag_run_no_record");
    let scenario = dir.join("short.yaml");
    std::fs::write(
        &scenario,
        "name: short\nduration: 2.0\nsettle_after: 1.0\ntrack: {kind: steps, step_times: [0.0, 0.3, 0.6, 0.9]}\nruns:\n  - {name: passive, coupling: passive}\n  - name: pid\n    coupling: paper\n    controller: {gains: {kp: 269.4, ki: 4397.47, kd: 4.1263}, feedback: accelerometer}\n",
    )
    .unwrap();
    let simulated = check(
        Command::new(wagon())
            .arg("simulate")
            .arg(&scenario)
            .arg("--trace-csv")
            .arg(dir.join("simulated"))
            .output()
            .unwrap(),
        "wagon simulate short",
    );
    let out = Command::new(wagon())
        .arg("run")
        .arg(&scenario)
        .arg("--no-record")
        .arg("--out")
        .arg(dir.join("out"))
        .arg("--trace-csv")
        .arg(dir.join("dds"))
        .env("ROS_DOMAIN_ID", "71")
        .env("WAGON_BIN_DIR", bin_dir())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let over_dds = check(out, "wagon run short --no-record");
    assert!(!stderr.contains("recorded"), "{stderr}");
    for run in ["passive", "pid"] {
        assert!(
            !dir.join("out").join(run).join("bag").exists(),
            "{run}: a bag"
        );
        let csv = format!("{run}.csv");
        let (simulated, dds) = (dir.join("simulated"), dir.join("dds"));
        assert_same_rows(&simulated.join(&csv), &dds.join(&csv), 2001, run);
    }
    assert!(
        common::table(&over_dds).contains("pid (paper)"),
        "{over_dds}"
    );
    assert_eq!(common::table(&simulated), common::table(&over_dds));
}

/// `/ride/comfort` as recorded: one message per second of sim time (t = 1 … 20 s), and its last
/// figures equal `wagon_bag analyze`'s running comfort over the same window of the same bag.
#[test]
fn ride_comfort_at_the_end_equals_analyze_of_the_bag() {
    require_netns!();
    use wagon_msgs::msg::DiagnosticArray;
    let p = paper();
    for run in ["passive", "pid"] {
        let bag_path = p.bag(run);
        let bag = wagon_bag::Bag::open(&bag_path).unwrap();
        let options = wagon_bag::ReadOptions {
            topics: Some(["/ride/comfort".to_owned()].into()),
            ..Default::default()
        };
        let published: Vec<(u64, Vec<(String, ride_comfort::WindowComfort)>)> = bag
            .messages_with(options)
            .map(|m| {
                let m: DiagnosticArray = wagon_ros::raw::deserialize(&m.unwrap().data).unwrap();
                wagon_msgs::wire::parse_ride_comfort(&m).unwrap()
            })
            .collect();
        let stamps: Vec<u64> = published.iter().map(|(s, _)| *s).collect();
        assert_eq!(
            stamps,
            (1..=20).map(|s| s * 1_000_000_000).collect::<Vec<u64>>(),
            "{run}"
        );
        let (_, last) = published.last().unwrap();
        let (runs, _) = analyze_bags(&args(&bag_path)).unwrap();
        let analysed = &runs[0].running_comfort;
        assert_eq!(last.len(), 2, "{run}: coach and bogie");
        for ((body, live), (name, bag_figures)) in last.iter().zip(analysed) {
            assert_eq!(body, name);
            assert_eq!(
                live.samples, 5_000,
                "{run} {body}: a full 5 s window at 1 kHz"
            );
            assert_eq!(live.label, bag_figures.label, "{run} {body}");
            let pairs = [
                (live.weighted_rms_wk, bag_figures.weighted_rms_wk),
                (live.weighted_rms_wb, bag_figures.weighted_rms_wb),
                (
                    live.continuous_comfort_cc_z,
                    bag_figures.continuous_comfort_cc_z,
                ),
                (live.sperling_wz.unwrap(), bag_figures.sperling_wz.unwrap()),
                (live.peak, bag_figures.peak),
                (live.rms, bag_figures.rms),
                (live.window_s, bag_figures.window_s),
            ];
            for (a, b) in pairs {
                assert!(
                    a > 0.0 && ((a - b) / b).abs() <= 1e-6,
                    "{run} {body}: {a} vs {b}"
                );
            }
        }
    }
}

/// Per topic the messages of a bag with a re-published step's second copy (the same bytes right
/// after the first) left out.
fn distinct_messages(path: &Path) -> BTreeMap<String, Vec<Vec<u8>>> {
    let bag = wagon_bag::Bag::open(path).unwrap();
    let mut out: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
    for m in bag.messages() {
        let m = m.unwrap();
        let list = out.entry(m.topic.to_string()).or_default();
        if list.last() != Some(&m.data) {
            list.push(m.data);
        }
    }
    out
}

/// `wagon simulate paper --bag` writes the bags `wagon run paper` records: per topic the same
/// messages, byte for byte, in the same order (a step the plant re-sent while its peers were
/// still starting is in the run's bag twice, identical; it is counted once here).
#[test]
fn simulate_bag_holds_the_messages_of_the_run_byte_for_byte() {
    require_netns!();
    let p = paper();
    let simulated = p.dir.join("simulated_bags");
    check(
        Command::new(wagon())
            .args(["simulate", "paper", "--bag"])
            .arg(&simulated)
            .output()
            .unwrap(),
        "wagon simulate paper --bag",
    );
    for run in ["passive", "pid"] {
        let from_run = distinct_messages(&p.bag(run));
        let from_simulate = distinct_messages(&simulated.join(run).join("bag"));
        assert_eq!(
            from_run.keys().collect::<Vec<_>>(),
            from_simulate.keys().collect::<Vec<_>>(),
            "{run}"
        );
        for (topic, messages) in &from_run {
            let other = &from_simulate[topic];
            assert_eq!(messages.len(), other.len(), "{run} {topic}");
            let first_difference = messages.iter().zip(other).position(|(a, b)| a != b);
            assert_eq!(first_difference, None, "{run} {topic}");
        }
    }
}
