//! `wagon_bag analyze` on bags written here as the nodes publish (no DDS): the figures are those
//! of `ride_comfort::report` on the very series that went in, bit for bit, whatever the order the
//! topics interleave in; the CSV has the rows that went in; `--compare`, `--json`, `--plot`;
//! missing steps and non-wagon bags (the rosbag2 fixtures) are reported by name.

#[path = "../../tests/common/mod.rs"]
mod common;

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use ride_comfort::report::{improvements, table, BodySignals, RunFigures, TraceCsv, TraceRow};
use wagon_bag::{BagWriter, TopicSpec, WriterOptions};
use wagon_bag_analysis::{analyze_bags, analyze_to, AnalyzeError, AnalyzeOptions, BagRun, RunInfo};
use wagon_msgs::cdr::serialize;
use wagon_msgs::msg::{Clock, Time};
use wagon_msgs::topics::{self, BODY_NAMES};
use wagon_msgs::wire;

const PERIOD_NS: u64 = 1_000_000;
const STEPS: u64 = 3000;

/// What a run publishes per step.
#[derive(Debug, Clone)]
struct Run {
    name: &'static str,
    x: Vec<[f64; 6]>,
    v: Vec<[f64; 6]>,
    a: Vec<[f64; 2]>,
    rails: Vec<[f64; 4]>,
    force: Vec<f64>,
    command: Option<Vec<f64>>,
}

/// A damped response to a 1 m step at 0.5 s; `gain` scales the coach's motion (a "controlled"
/// run has a smaller one).
fn run(name: &'static str, gain: f64, controlled: bool) -> Run {
    let n = STEPS as usize + 1;
    let mut r = Run {
        name,
        x: Vec::with_capacity(n),
        v: Vec::with_capacity(n),
        a: Vec::with_capacity(n),
        rails: Vec::with_capacity(n),
        force: Vec::with_capacity(n),
        command: controlled.then(Vec::new),
    };
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let s = (t - 0.5).max(0.0);
        let w = 2.0 * std::f64::consts::PI * 1.3;
        let e = (-s / 0.25).exp();
        let on = if t >= 0.5 { 1.0 } else { 0.0 };
        let coach = on * (1.0 - e * (w * s).cos()) * gain;
        let bogie = on * (1.0 - e * (3.0 * w * s).cos());
        let mut x = [0.0; 6];
        let mut v = [0.0; 6];
        x[0] = coach;
        x[1] = bogie;
        v[0] = on * gain * e * (w * (w * s).sin() + (w * s).cos() / 0.25);
        v[1] = on * e * (3.0 * w * (3.0 * w * s).sin() + (3.0 * w * s).cos() / 0.25);
        for (i, wheel) in (2..6).enumerate() {
            x[wheel] = on * (1.0 + 0.01 * i as f64);
            v[wheel] = -0.1 * i as f64 * e;
        }
        r.x.push(x);
        r.v.push(v);
        r.a.push([
            on * gain * e * w * w * (w * s).cos() + 0.01 * (k as f64 * 0.7).sin(),
            on * e * 9.0 * w * w * (3.0 * w * s).cos() + 0.02 * (k as f64 * 1.1).sin(),
        ]);
        r.rails.push([on, on, on * 0.5, on * 0.5]);
        r.force.push(if controlled { -100.0 * coach } else { 0.0 });
        if let Some(c) = r.command.as_mut() {
            c.push(-101.0 * coach);
        }
    }
    r
}

/// What to leave out or add when writing a bag.
#[derive(Debug, Clone, Default)]
struct Faults {
    /// (topic, step) not written.
    drop: Vec<(&'static str, u64)>,
    /// Steps of which nothing is written.
    drop_steps: Vec<u64>,
    /// A second coach sample for this step, with another value.
    duplicate_coach: Option<u64>,
    custom_data: Option<BTreeMap<String, String>>,
}

fn info(r: &Run) -> RunInfo {
    RunInfo {
        scenario: Some("synthetic".into()),
        run: r.name.into(),
        coupling: Some(
            if r.command.is_some() {
                "paper"
            } else {
                "passive"
            }
            .into(),
        ),
        settle_after: Some(0.5),
        settling_band: Some(0.05),
        control_period: Some(1e-3),
        physics_step: Some(1e-4),
        duration: Some(3.0),
    }
}

/// Writes `r` as the nodes publish it, the topics interleaved as they arrive at a recorder: the
/// state lags the accelerometers by a step, the force command comes first.
fn write_bag(dir: &Path, r: &Run, faults: &Faults) {
    let custom_data = faults
        .custom_data
        .clone()
        .unwrap_or_else(|| info(r).to_custom_data());
    let mut w = BagWriter::create(
        dir,
        WriterOptions {
            custom_data,
            chunk_size: 64 * 1024,
            ..WriterOptions::default()
        },
    )
    .unwrap();
    let mut log = common::T0;
    let mut put = |w: &mut BagWriter, topic: &'static str, k: u64, data: Vec<u8>| {
        if faults.drop.contains(&(topic, k)) || faults.drop_steps.contains(&k) {
            return;
        }
        let info = topics::topic_info(topic).unwrap();
        let id = w.add_topic(TopicSpec::wagon(&info)).unwrap();
        log += 1_000;
        w.write(id, log, log - 100, &data).unwrap();
    };
    let state = |k: u64| {
        let k = k as usize;
        serialize(&wire::wagon_state_message(
            Time::from_nanos(k as u64 * PERIOD_NS),
            r.x[k],
            r.v[k],
        ))
        .unwrap()
    };
    for k in 0..=STEPS {
        let t = Time::from_nanos(k * PERIOD_NS);
        let i = k as usize;
        put(&mut w, "/clock", k, serialize(&Clock { clock: t }).unwrap());
        if let Some(c) = &r.command {
            put(
                &mut w,
                "/actuator/force_command",
                k,
                serialize(&wire::force_message(t, c[i])).unwrap(),
            );
        }
        put(
            &mut w,
            "/coach/accelerometer",
            k,
            serialize(&wire::accelerometer_message(
                t,
                wire::COACH_FRAME,
                r.a[i][0],
            ))
            .unwrap(),
        );
        if faults.duplicate_coach == Some(k) {
            put(
                &mut w,
                "/coach/accelerometer",
                k,
                serialize(&wire::accelerometer_message(t, wire::COACH_FRAME, 1e6)).unwrap(),
            );
        }
        put(
            &mut w,
            "/track/irregularity",
            k,
            serialize(&wire::rail_heights_message(t, r.rails[i])).unwrap(),
        );
        if k > 0 {
            put(&mut w, "/wagon/state", k - 1, state(k - 1));
        }
        put(
            &mut w,
            "/bogie/accelerometer",
            k,
            serialize(&wire::accelerometer_message(
                t,
                wire::BOGIE_FRAME,
                r.a[i][1],
            ))
            .unwrap(),
        );
        put(
            &mut w,
            "/actuator/force",
            k,
            serialize(&wire::force_message(t, r.force[i])).unwrap(),
        );
    }
    put(&mut w, "/wagon/state", STEPS, state(STEPS));
    w.finish().unwrap();
}

/// The figures of `r` computed directly from its series.
fn direct_figures(r: &Run, settle_after: f64, band: f64) -> RunFigures {
    let col = |f: &dyn Fn(usize) -> f64| (0..=STEPS as usize).map(f).collect::<Vec<f64>>();
    let series: Vec<(&str, [Vec<f64>; 3])> = [("coach", 0), ("bogie", 1)]
        .iter()
        .map(|&(name, b)| {
            (
                name,
                [
                    col(&|k| r.x[k][b]),
                    col(&|k| r.v[k][b]),
                    col(&|k| r.a[k][b]),
                ],
            )
        })
        .collect();
    let bodies: Vec<BodySignals<'_>> = series
        .iter()
        .map(|(name, [x, v, a])| BodySignals {
            name,
            displacement: x,
            velocity: v,
            acceleration: a,
            sample_rate: 1.0 / (PERIOD_NS as f64 / 1e9),
        })
        .collect();
    let coupling = if r.command.is_some() {
        "paper"
    } else {
        "passive"
    };
    RunFigures::new(r.name, coupling, &bodies, settle_after, band).unwrap()
}

/// The CSV of `r` as `wagon simulate --trace-csv` writes such a run.
fn direct_csv(path: &Path, r: &Run) {
    let mut csv = TraceCsv::create(path, &BODY_NAMES).unwrap();
    for k in 0..=STEPS as usize {
        let mut a = [f64::NAN; 6];
        a[0] = r.a[k][0];
        a[1] = r.a[k][1];
        csv.write_row(&TraceRow {
            step: k as u64,
            time: k as f64 * PERIOD_NS as f64 / 1e9,
            displacement: &r.x[k],
            velocity: &r.v[k],
            acceleration: &a,
            rail_heights: &r.rails[k],
            force_command: r.command.as_ref().map_or(0.0, |c| c[k]),
            applied_force: r.force[k],
        })
        .unwrap();
    }
    csv.finish().unwrap();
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

fn output(a: &AnalyzeOptions) -> Result<String, AnalyzeError> {
    let mut out = Vec::new();
    analyze_to(a, &mut out)?;
    Ok(String::from_utf8(out).unwrap())
}

fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn figures_and_csv_are_those_of_the_series_that_went_in() {
    let tmp = scratch();
    let r = run("passive", 1.0, false);
    let bag = tmp.path().join("passive");
    write_bag(&bag, &r, &Faults::default());

    let b = BagRun::open(&bag).unwrap();
    assert_eq!(b.info, info(&r));
    assert_eq!(b.period_ns, PERIOD_NS);
    let csv = tmp.path().join("passive.csv");
    let data = b.read(Some(&csv)).unwrap();
    assert_eq!(data.rows, STEPS + 1);
    assert_eq!((data.first_step, data.last_step), (Some(0), Some(STEPS)));
    assert_eq!((data.refused, data.duplicates, data.late), (0, 0, 0));
    assert!(data.notes().is_empty(), "{:?}", data.notes());
    // Settling from the bag's metadata (0.5 s, ±0.05 m).
    let got = data.figures(0.5, 0.05).unwrap();
    assert_eq!(got, direct_figures(&r, 0.5, 0.05));
    assert!(got.body("coach").unwrap().settling_time.is_some());
    // The CSV is the one `wagon simulate --trace-csv` writes for these samples, byte for byte.
    let want = tmp.path().join("want.csv");
    direct_csv(&want, &r);
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        std::fs::read_to_string(&want).unwrap()
    );

    // The command: the bag's own settling parameters, the same table.
    let text = output(&args(&bag)).unwrap();
    assert!(
        text.contains("run `passive` of scenario synthetic, coupling passive"),
        "{text}"
    );
    assert!(
        text.contains(
            "3001 steps of 0.001 s, t = 0 s to 3 s; settling after t = 0.5 s within ±0.05 m"
        ),
        "{text}"
    );
    assert!(
        text.ends_with(&table(&[direct_figures(&r, 0.5, 0.05)])),
        "{text}"
    );
    // --settle-after and --band override the bag's.
    let mut a = args(&bag);
    a.settle_after = Some(0.0);
    a.band = Some(0.2);
    let (runs, _) = analyze_bags(&a).unwrap();
    assert_eq!(runs[0].figures, direct_figures(&r, 0.0, 0.2));
    assert_ne!(runs[0].figures, direct_figures(&r, 0.5, 0.05));
}

#[test]
fn compare_and_json_give_the_improvement_of_the_second_bag() {
    let tmp = scratch();
    let passive = run("passive", 1.0, false);
    let pid = run("pid", 0.25, true);
    write_bag(&tmp.path().join("passive"), &passive, &Faults::default());
    write_bag(&tmp.path().join("pid"), &pid, &Faults::default());
    let direct = [
        direct_figures(&passive, 0.5, 0.05),
        direct_figures(&pid, 0.5, 0.05),
    ];

    let mut a = args(&tmp.path().join("passive"));
    a.compare = Some(tmp.path().join("pid"));
    a.csv = Some(tmp.path().join("csv"));
    let text = output(&a).unwrap();
    let t = table(&direct);
    assert!(text.contains(&t), "{text}\n---\n{t}");
    assert!(t.lines().next().unwrap().contains("pid (paper)"));
    let peak = t.lines().find(|l| l.contains("peak |x| (m)")).unwrap();
    assert!(peak.ends_with("+75.0 %"), "{peak}");
    assert!(text.contains("Samples written:"), "{text}");
    let want = tmp.path().join("want.csv");
    direct_csv(&want, &pid);
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("csv/pid.csv")).unwrap(),
        std::fs::read_to_string(&want).unwrap()
    );

    a.json = true;
    a.csv = None;
    let v: serde_json::Value = serde_json::from_str(&output(&a).unwrap()).unwrap();
    assert_eq!(
        v["improvement_percent"],
        serde_json::to_value(improvements(&direct)).unwrap()
    );
    for (i, f) in direct.iter().enumerate() {
        let run = &v["runs"][i];
        assert_eq!(run["name"], f.run.as_str());
        assert_eq!(run["coupling"], f.coupling.as_str());
        for (body, figures) in &f.bodies {
            assert_eq!(run["bodies"][body], serde_json::to_value(figures).unwrap());
        }
    }
    assert_eq!(v["bags"][1]["steps"], STEPS + 1);
    assert_eq!(
        v["bags"][1]["topics"]["/actuator/force_command"]["messages"],
        STEPS + 1
    );
    assert!(v["bags"][0]["topics"]["/actuator/force_command"].is_null());
}

/// Decodes a PNG into (width, height, RGB bytes).
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Checks that `path` is a figure of the right size with something drawn in two colours (two
/// runs overlaid): mostly white, a few percent drawn, many colours (anti-aliased text).
pub fn assert_figure(path: &Path) {
    let (w, h, rgb) = decode_png(path);
    assert_eq!(
        (w, h),
        (wagon_plot::WIDTH, wagon_plot::HEIGHT),
        "{}",
        path.display()
    );
    let pixels: Vec<[u8; 3]> = rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect();
    let drawn = pixels.iter().filter(|p| **p != [255, 255, 255]).count();
    let fraction = drawn as f64 / pixels.len() as f64;
    assert!(
        (0.02..0.6).contains(&fraction),
        "{}: {:.1} % drawn",
        path.display(),
        100.0 * fraction
    );
    let colours: HashSet<_> = pixels.iter().collect();
    assert!(
        colours.len() > 20,
        "{}: {} colours",
        path.display(),
        colours.len()
    );
    // The first two runs' line colours (wagon_plot's palette) are both there.
    for colour in [[31, 119, 180], [214, 39, 40]] {
        let n = pixels.iter().filter(|p| **p == colour).count();
        assert!(n > 100, "{}: {n} pixels of {colour:?}", path.display());
    }
}

#[test]
fn plot_writes_the_papers_figures_of_both_bags() {
    let tmp = scratch();
    write_bag(
        &tmp.path().join("passive"),
        &run("passive", 1.0, false),
        &Faults::default(),
    );
    write_bag(
        &tmp.path().join("pid"),
        &run("pid", 0.25, true),
        &Faults::default(),
    );
    let mut a = args(&tmp.path().join("passive"));
    a.compare = Some(tmp.path().join("pid"));
    a.plot = Some(tmp.path().join("figures"));
    let text = output(&a).unwrap();
    let (_, written) = analyze_bags(&a).unwrap();
    assert_eq!(written.len(), 7);
    for p in &written {
        assert!(text.contains(&p.display().to_string()), "{text}");
        assert_figure(p);
    }
    assert!(written
        .iter()
        .any(|p| p.ends_with(wagon_plot::COACH_ACCELERATION_PSD)));
}

#[test]
fn missing_steps_are_named_and_stop_the_figures() {
    let tmp = scratch();
    let r = run("pid", 0.25, true);

    let one = tmp.path().join("one");
    write_bag(
        &one,
        &r,
        &Faults {
            drop: vec![("/coach/accelerometer", 37), ("/track/irregularity", 40)],
            ..Faults::default()
        },
    );
    let e = output(&args(&one)).unwrap_err().to_string();
    assert!(
        e.contains(
            "/coach/accelerometer has no message for 1 step(s), the first step 37 (t = 0.037 s)"
        ),
        "{e}"
    );
    assert!(e.contains(&one.display().to_string()), "{e}");
    // The rails only fill the CSV: a note, not an error, when the figures are otherwise fine.
    let rails_only = tmp.path().join("rails");
    write_bag(
        &rails_only,
        &r,
        &Faults {
            drop: vec![("/track/irregularity", 40)],
            ..Faults::default()
        },
    );
    let data = BagRun::open(&rails_only).unwrap().read(None).unwrap();
    data.figures(0.5, 0.05).unwrap();
    assert!(
        data.notes()
            .iter()
            .any(|n| n.contains("/track/irregularity has no message for 1 step(s)")),
        "{:?}",
        data.notes()
    );

    // A whole step missing (every topic) counts for every topic.
    let step = tmp.path().join("step");
    write_bag(
        &step,
        &r,
        &Faults {
            drop_steps: vec![1234],
            ..Faults::default()
        },
    );
    let data = BagRun::open(&step).unwrap().read(None).unwrap();
    assert_eq!(data.rows, STEPS);
    let e = data.figures(0.5, 0.05).unwrap_err().to_string();
    assert!(
        e.contains("/wagon/state has no message for 1 step(s), the first step 1234"),
        "{e}"
    );

    // A duplicate: the first sample is used, and it is noted.
    let dup = tmp.path().join("dup");
    write_bag(
        &dup,
        &r,
        &Faults {
            duplicate_coach: Some(10),
            ..Faults::default()
        },
    );
    let data = BagRun::open(&dup).unwrap().read(None).unwrap();
    assert_eq!(data.duplicates, 1);
    assert_eq!(
        data.figures(0.5, 0.05).unwrap(),
        direct_figures(&r, 0.5, 0.05)
    );
}

#[test]
fn without_metadata_the_period_is_the_stamps_and_settling_the_defaults() {
    let tmp = scratch();
    let r = run("pid", 0.25, true);
    let bag = tmp.path().join("plain");
    write_bag(
        &bag,
        &r,
        &Faults {
            custom_data: Some(BTreeMap::new()),
            ..Faults::default()
        },
    );
    let b = BagRun::open(&bag).unwrap();
    assert_eq!(b.info, RunInfo::named("plain"));
    assert_eq!(b.period_ns, PERIOD_NS);
    let text = output(&args(&bag)).unwrap();
    assert!(text.contains("Bag "), "{text}");
    assert!(
        text.contains("settling after t = 0 s within ±0.02 m"),
        "{text}"
    );
    // No coupling known: the column is the run's name alone.
    let mut f = direct_figures(&r, 0.0, 0.02);
    f.run = "plain".into();
    f.coupling = "plain".into();
    assert!(text.ends_with(&table(&[f])), "{text}");

    // A number that does not parse is named.
    let bad = tmp.path().join("bad");
    write_bag(
        &bad,
        &r,
        &Faults {
            custom_data: Some(BTreeMap::from([(
                "settle_after".to_string(),
                "soon".to_string(),
            )])),
            ..Faults::default()
        },
    );
    let e = BagRun::open(&bad).unwrap_err().to_string();
    assert!(e.contains("custom_data `settle_after` is `soon`"), "{e}");
}

#[test]
fn a_bag_of_other_topics_says_which_are_missing() {
    let tmp = scratch();
    // A bag with a wagon topic of the wrong type and a topic of its own.
    let bag = tmp.path().join("other");
    let mut w = BagWriter::create(&bag, WriterOptions::default()).unwrap();
    let chatter = w
        .add_topic(TopicSpec::new(
            "/chatter",
            "std_msgs/msg/String",
            "string data\n",
        ))
        .unwrap();
    let wrong = w
        .add_topic(TopicSpec::new(
            "/wagon/state",
            "std_msgs/msg/String",
            "string data\n",
        ))
        .unwrap();
    w.write(chatter, 1, 1, &[0, 1, 0, 0, 1, 0, 0, 0, 0])
        .unwrap();
    w.write(wrong, 2, 2, &[0, 1, 0, 0, 1, 0, 0, 0, 0]).unwrap();
    w.finish().unwrap();
    let e = BagRun::open(&bag).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, AnalyzeError::NotAWagonRun { .. }), "{text}");
    assert!(text.contains("not a bag of a wagon run"), "{text}");
    assert!(
        text.contains("no messages of /coach/accelerometer (sensor_msgs/msg/Imu), /bogie/accelerometer (sensor_msgs/msg/Imu), which the figures need"),
        "{text}"
    );
    assert!(
        text.contains("/wagon/state has type std_msgs/msg/String, not sensor_msgs/msg/JointState"),
        "{text}"
    );
    assert!(
        text.contains("the bag has topics /chatter (std_msgs/msg/String, 1 message(s))"),
        "{text}"
    );

    // rosbag2's own bags (talker, cdr_test, test_bag_for_seek).
    let Some(fx) = common::fixtures() else { return };
    let mut seen = 0;
    for entry in std::fs::read_dir(&fx).unwrap() {
        let dir = entry.unwrap().path();
        if !dir.join("metadata.yaml").is_file() {
            continue;
        }
        seen += 1;
        let e = output(&args(&dir)).unwrap_err();
        let text = e.to_string();
        match &e {
            AnalyzeError::NotAWagonRun { missing, .. } => {
                assert_eq!(
                    missing,
                    &[
                        "/wagon/state",
                        "/coach/accelerometer",
                        "/bogie/accelerometer"
                    ],
                    "{text}"
                );
            }
            other => panic!("{}: {other}", dir.display()),
        }
        assert!(text.contains(&dir.display().to_string()), "{text}");
        assert!(
            text.contains("/wagon/state (sensor_msgs/msg/JointState)"),
            "{text}"
        );
        assert!(text.contains("the bag has topics "), "{text}");
    }
    assert!(seen >= 3, "{seen} fixtures");
}

/// The `wagon_bag` executable (crate `wagon_bag_cli`), if this build has it: next to the test's
/// `deps/` directory, where `cargo test --workspace` builds it.
fn wagon_bag_exe() -> Option<PathBuf> {
    let exe = std::env::current_exe()
        .ok()?
        .parent()?
        .parent()?
        .join(format!("wagon_bag{}", std::env::consts::EXE_SUFFIX));
    if !exe.is_file() {
        eprintln!("skipped: no {} (build wagon_bag_cli)", exe.display());
        return None;
    }
    let help = Command::new(&exe).arg("--help").output().ok()?;
    if String::from_utf8_lossy(&help.stdout).contains("analyze") {
        Some(exe)
    } else {
        eprintln!("skipped: {} has no `analyze` subcommand yet", exe.display());
        None
    }
}

#[test]
fn the_executable_prints_what_the_library_does() {
    let Some(exe) = wagon_bag_exe() else { return };
    let tmp = scratch();
    write_bag(
        &tmp.path().join("passive"),
        &run("passive", 1.0, false),
        &Faults::default(),
    );
    write_bag(
        &tmp.path().join("pid"),
        &run("pid", 0.25, true),
        &Faults::default(),
    );
    let mut a = args(&tmp.path().join("passive"));
    a.compare = Some(tmp.path().join("pid"));
    let out = Command::new(&exe)
        .arg("analyze")
        .arg(&a.bag)
        .arg("--compare")
        .arg(a.compare.as_ref().unwrap())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(String::from_utf8(out.stdout).unwrap(), output(&a).unwrap());
    let out = Command::new(&exe)
        .arg("analyze")
        .arg(tmp.path().join("nothing"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nothing"));
}
