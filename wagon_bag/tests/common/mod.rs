//! Shared by the integration tests: CDR messages as ros2-client sends them, a sample bag, the
//! rosbag2 fixtures.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use wagon_bag::{BagWriter, Compression, TopicId, TopicSpec, WriterOptions};
use wagon_msgs::msg::{
    Clock, DiagnosticArray, DiagnosticStatus, Header, Imu, JointState, KeyValue, Time,
    WrenchStamped,
};
use wagon_msgs::topics;

/// The serialized payload a subscriber receives from ros2-client: the CDR little-endian
/// encapsulation header (00 01 00 00), then the CDR serialization (`wagon_msgs::cdr`, byte for
/// byte RustDDS's, as `wagon_ros`'s unit tests check).
pub fn cdr<M: serde::Serialize>(msg: &M) -> Vec<u8> {
    wagon_msgs::cdr::serialize(msg).expect("CDR serialization")
}

/// The workspace root: the crate's directory or the first above it with `Cargo.lock` (this module
/// is shared by `wagon_bag`'s tests and those of the crates under it, `analysis/`, `cli/`).
pub fn workspace() -> PathBuf {
    let mut dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    while !dir.join("Cargo.lock").is_file() && dir.pop() {}
    dir
}

/// The rosbag2 fixtures (`../shared/fixtures/rosbag2` beside the checkout), or `None` with a
/// printed notice.
pub fn fixtures() -> Option<PathBuf> {
    let dir = workspace().join("../shared/fixtures/rosbag2");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipped: the rosbag2 fixtures are not at {} (../shared/fixtures beside the checkout)",
            dir.display()
        );
        None
    }
}

/// Receive time of sample message `k` (ns since the epoch).
pub const T0: u64 = 1_700_000_000_000_000_000;
pub const STEP_NS: u64 = 1_000_000;

pub fn log_time(k: u64) -> u64 {
    T0 + k * STEP_NS
}

pub fn publish_time(k: u64) -> u64 {
    log_time(k) - 50_000
}

/// What the sample bag holds, to compare with.
#[derive(Debug, Clone)]
pub struct Written {
    /// (topic, log time, publish time, data) in write order.
    pub messages: Vec<(String, u64, u64, Vec<u8>)>,
    pub steps: u64,
    /// Message counts at which a chunk was finished while writing (the data chunks are
    /// `messages[0..b0]`, `messages[b0..b1]`, ..., and the rest, finished at the end).
    pub boundaries: Vec<usize>,
}

impl Written {
    /// The message ranges of the data chunks, in file order (the last one finished at the end).
    pub fn chunk_ranges(&self) -> Vec<std::ops::Range<usize>> {
        let mut out = Vec::new();
        let mut a = 0;
        for &b in &self.boundaries {
            out.push(a..b);
            a = b;
        }
        if a < self.messages.len() {
            out.push(a..self.messages.len());
        }
        out
    }
}

impl Written {
    pub fn count(&self, topic: &str) -> usize {
        self.messages.iter().filter(|m| m.0 == topic).count()
    }
}

/// The topics of the sample recording: the wagon topics and a std_msgs/String.
pub fn add_sample_topics(w: &mut BagWriter) -> Vec<TopicId> {
    let mut ids = Vec::new();
    for info in [
        topics::CLOCK.info(),
        topics::WAGON_STATE.info(),
        topics::COACH_ACCELEROMETER.info(),
        topics::ACTUATOR_FORCE.info(),
        topics::RIDE_COMFORT.info(),
    ] {
        ids.push(w.add_topic(TopicSpec::wagon(&info)).unwrap());
    }
    ids.push(
        w.add_topic(
            TopicSpec::new("/chatter", "std_msgs/msg/String", "string data\n")
                .with_qos(vec![wagon_bag::Qos::reliable_volatile(10)]),
        )
        .unwrap(),
    );
    ids
}

/// The messages of step `k` (sim time k ms): (topic, CDR), in the order they are written.
// `k % 10`: this module is shared by crates whose MSRV (1.85) has no `is_multiple_of`.
#[allow(clippy::manual_is_multiple_of)]
pub fn step_messages(k: u64) -> Vec<(&'static str, Vec<u8>)> {
    let t = Time::from_step(k, STEP_NS);
    let names: Vec<String> = topics::BODY_NAMES.iter().map(|n| n.to_string()).collect();
    let x = k as f64 * 1e-3;
    let mut out = vec![
        ("/clock", cdr(&Clock { clock: t })),
        (
            "/wagon/state",
            cdr(&JointState {
                header: Header::new(t, "track"),
                name: names,
                position: (0..6).map(|i| x + i as f64).collect(),
                velocity: (0..6).map(|i| -x * i as f64).collect(),
                effort: vec![],
            }),
        ),
        (
            "/coach/accelerometer",
            cdr(&Imu::vertical_accelerometer(
                Header::new(t, "coach"),
                -0.25 + x,
            )),
        ),
        (
            "/actuator/force",
            cdr(&WrenchStamped::force_z(Header::new(t, "coach"), 100.0 * x)),
        ),
    ];
    if k % 10 == 0 {
        out.push((
            "/ride/comfort",
            cdr(&DiagnosticArray {
                header: Header::new(t, ""),
                status: vec![DiagnosticStatus {
                    level: DiagnosticStatus::OK,
                    name: "ride_comfort".into(),
                    message: "running".into(),
                    hardware_id: "coach".into(),
                    values: vec![KeyValue::new("wz", format!("{:.3}", 1.0 + x))],
                }],
            }),
        ));
        #[derive(serde::Serialize)]
        struct Str {
            data: String,
        }
        out.push((
            "/chatter",
            cdr(&Str {
                data: format!("Hello World: {k}"),
            }),
        ));
    }
    out
}

/// The messages of steps `steps`, as written: (topic, log time, publish time, data).
pub fn expected_messages(steps: std::ops::Range<u64>) -> Vec<(String, u64, u64, Vec<u8>)> {
    let mut out = Vec::new();
    for k in steps {
        for (topic, data) in step_messages(k) {
            out.push((topic.to_string(), log_time(k), publish_time(k), data));
        }
    }
    out
}

/// Writes the sample bag (`steps` steps) into `dir` and finishes it.
pub fn write_sample(dir: &Path, steps: u64, compression: Compression, chunk_size: u64) -> Written {
    let mut w = BagWriter::create(
        dir,
        WriterOptions {
            compression,
            chunk_size,
            flush_interval: None,
            ..WriterOptions::default()
        },
    )
    .unwrap();
    let written = write_steps(&mut w, 0..steps);
    w.finish().unwrap();
    written
}

pub fn write_steps(w: &mut BagWriter, steps: std::ops::Range<u64>) -> Written {
    if w.topic_id("/clock").is_none() {
        add_sample_topics(w);
    }
    let mut messages = Vec::new();
    let mut boundaries = Vec::new();
    let mut flushed = w.flushed_message_count();
    let n = steps.end;
    for k in steps {
        for (topic, data) in step_messages(k) {
            let id = w.topic_id(topic).unwrap();
            w.write(id, log_time(k), publish_time(k), &data).unwrap();
            messages.push((topic.to_string(), log_time(k), publish_time(k), data));
            if w.flushed_message_count() != flushed {
                flushed = w.flushed_message_count();
                boundaries.push(flushed as usize);
            }
        }
    }
    Written {
        messages,
        steps: n,
        boundaries,
    }
}
