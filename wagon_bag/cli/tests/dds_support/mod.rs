//! Shared by the `dds_*` tests: the `wagon_bag` executable and the rclpy peer
//! (tests/python/bag_peer.py) as child processes on a DDS domain of their own, and bag contents
//! to compare. Every test calls [`setup`] first: DDS runs only inside the private, loopback-only
//! network namespace (`WAGON_NETNS=1`, see `wagon_ros::testing`).
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::Value;
use wagon_bag::Bag;
pub use wagon_ros::testing::ChildProcess;

/// One DDS scenario at a time in a test binary: the machine has two cores and timing is checked.
pub static SERIAL: Mutex<()> = Mutex::new(());

/// The rclpy python when DDS may be opened here, else `None` (the test is skipped, with the
/// reason printed).
pub fn setup(test: &str) -> Option<PathBuf> {
    if !wagon_ros::testing::in_private_netns(test) {
        return None;
    }
    wagon_ros::testing::rclpy_python(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

pub fn workspace() -> PathBuf {
    // This crate is two levels below the workspace (wagon_bag/cli).
    wagon_ros::testing::workspace(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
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

/// A fresh directory for a test's bags.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `wagon_bag ARGS...` on `domain`.
pub fn wagon_bag(args: &[&str], domain: u16) -> ChildProcess {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_wagon_bag"));
    cmd.args(args);
    ChildProcess::spawn(cmd, domain)
}

/// `bag_peer.py ARGS...` on `domain`.
pub fn peer(python: &Path, args: &[&str], domain: u16) -> ChildProcess {
    let mut cmd = Command::new(python);
    cmd.arg(workspace().join("tests/python/bag_peer.py"))
        .args(args);
    ChildProcess::spawn(cmd, domain)
}

/// Waits until `child`'s stdout has a JSON line for which `pick` gives a value.
pub fn wait_json<T>(
    child: &ChildProcess,
    timeout: Duration,
    what: &str,
    pick: impl Fn(&Value) -> Option<T>,
) -> T {
    let deadline = Instant::now() + timeout;
    loop {
        for line in child.stdout().lines() {
            if let Ok(v) = serde_json::from_str::<Value>(line) {
                if let Some(t) = pick(&v) {
                    return t;
                }
            }
        }
        assert!(
            Instant::now() < deadline,
            "{what}: not within {timeout:?}\nstdout:\n{}\nstderr:\n{}",
            child.stdout(),
            child.stderr()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Every JSON line of `child`'s stdout.
pub fn json_lines(child: &ChildProcess) -> Vec<Value> {
    child
        .stdout()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// Waits until `child`'s stderr contains `needle`.
pub fn wait_stderr(child: &ChildProcess, needle: &str, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while !child.stderr().contains(needle) {
        assert!(
            Instant::now() < deadline,
            "no {needle:?} in the stderr within {timeout:?}:\n{}",
            child.stderr()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits for `child` to exit and asserts it exited 0.
pub fn expect_success(child: &mut ChildProcess, timeout: Duration, what: &str) {
    let code = child.wait(timeout);
    assert_eq!(
        code,
        Some(0),
        "{what}: exit {code:?}\nstdout:\n{}\nstderr:\n{}",
        child.stdout(),
        child.stderr()
    );
}

/// A message as compared between bags.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Msg {
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// The messages of a bag per topic, in log-time order.
pub fn messages_by_topic(bag: &Bag) -> BTreeMap<String, Vec<Msg>> {
    let mut out: BTreeMap<String, Vec<Msg>> = BTreeMap::new();
    for t in bag.topics() {
        out.entry(t.name.clone()).or_default();
    }
    for m in bag.messages() {
        let m = m.unwrap_or_else(|e| panic!("{}: {e}", bag.path().display()));
        out.entry(m.topic.to_string()).or_default().push(Msg {
            log_time: m.log_time,
            publish_time: m.publish_time,
            data: m.data,
        });
    }
    out
}

/// The string of a std_msgs/String message (CDR little endian).
pub fn std_string(data: &[u8]) -> String {
    #[derive(serde::Deserialize)]
    struct S {
        data: String,
    }
    wagon_ros::raw::deserialize::<S>(data)
        .unwrap_or_else(|e| panic!("not a std_msgs/String: {e}"))
        .data
}

/// The frame id of a sensor_msgs/JointState message.
pub fn joint_state_frame(data: &[u8]) -> String {
    wagon_ros::raw::deserialize::<wagon_msgs::msg::JointState>(data)
        .unwrap_or_else(|e| panic!("not a sensor_msgs/JointState: {e}"))
        .header
        .frame_id
}

/// Resident memory of a process (VmRSS and VmHWM, KiB).
pub fn memory_kib(pid: u32) -> (u64, u64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

/// tests/python/check_bag.py on a bag: what `rosbags` and `mcap` read.
pub fn python_readers(python: &Path, bag: &Path) -> Value {
    let script = workspace().join("tests/python/check_bag.py");
    let out = Command::new(python).arg(&script).arg(bag).output().unwrap();
    assert!(
        out.status.success(),
        "{} {} failed:\n{}\n{}",
        script.display(),
        bag.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Total time (µs) some task waited for a CPU (`/proc/pressure/cpu`, `some ... total=`), if
/// the kernel reports it.
pub fn cpu_pressure_total_us() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/pressure/cpu").ok()?;
    let line = text.lines().find(|l| l.starts_with("some"))?;
    line.split_whitespace()
        .find_map(|f| f.strip_prefix("total="))?
        .parse()
        .ok()
}

/// Measures how contended the CPUs were while `f` ran: the fraction of the wall time in which
/// some task was waiting for a CPU (`None` without /proc/pressure).
pub fn cpu_contention<T>(f: impl FnOnce() -> T) -> (T, Option<f64>) {
    let before = cpu_pressure_total_us();
    let start = Instant::now();
    let out = f();
    let wall_us = start.elapsed().as_micros() as f64;
    let after = cpu_pressure_total_us();
    let fraction = match (before, after) {
        (Some(a), Some(b)) if wall_us > 0.0 => Some(b.saturating_sub(a) as f64 / wall_us),
        _ => None,
    };
    (out, fraction)
}
