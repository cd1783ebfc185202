//! The `track_input` executable over DDS: a test node publishes `/clock` ticks and checks the
//! `/track/irregularity` answers against the library, bit for bit; repeated ticks; parameters
//! changed at run time by a real rclpy parameter client; bad parameters; SIGTERM.
//!
//! These tests open DDS, so they only run inside a private network namespace (loopback only):
//!
//! ```text
//! unshare -rn sh -c 'ip link set lo up; ip link set lo multicast on; \
//!     WAGON_NETNS=1 exec cargo test -p track_input --test node_track_input'
//! ```
//!
//! Without `WAGON_NETNS=1` they pass as skipped. The rclpy part uses `$WAGON_PYTHON`,
//! `$WAGON_VENV/bin/python` or `<workspace>/.venv/bin/python`, and is skipped when there is none
//! (a failure with `WAGON_REQUIRE_RCLPY=1`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use track_input::TrackConfig;
use wagon_msgs::msg::{Clock, JointState, Time};
use wagon_msgs::{topics, wire};
use wagon_plant::seconds;
use wagon_ros::ros2_client::{Context, Publisher, Subscription};
use wagon_ros::{testing, RosArgs, RosEnv, WagonNode};

/// The DDS domain of these tests (the node gets it through `ROS_DOMAIN_ID`).
const DOMAIN: u16 = 41;
/// One DDS scenario at a time (same topics, two cores).
static SERIAL: Mutex<()> = Mutex::new(());

fn in_private_netns() -> bool {
    testing::in_private_netns(file!())
}

fn python() -> Option<PathBuf> {
    testing::rclpy_python(env!("CARGO_MANIFEST_DIR"))
}

/// A child process (the node, or the rclpy client), killed when dropped.
type Proc = testing::ChildProcess;

fn spawn(cmd: Command) -> Proc {
    Proc::spawn(cmd, DOMAIN)
}

fn node(args: &[&str]) -> Proc {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_track_input"));
    cmd.args(args);
    spawn(cmd)
}

/// The test's side of the lockstep: publishes `/clock`, takes `/track/irregularity`.
struct Plant {
    clock: Publisher<Clock>,
    heights: Subscription<JointState>,
    /// Every answer received, by stamp: a stamp answered twice must be answered the same.
    answers: HashMap<u64, [f64; 4]>,
    _node: WagonNode,
    _context: Context,
}

impl Plant {
    fn new() -> Plant {
        let context = RosEnv {
            domain_id: DOMAIN,
            localhost_only: false,
            security: None,
        }
        .context()
        .expect("DDS context");
        let args = RosArgs::parse(["test"]).unwrap();
        let mut node = WagonNode::new(&context, &args, "node_test_plant", &[]).unwrap();
        Plant {
            clock: node.publisher(&topics::CLOCK).unwrap(),
            heights: node.subscription(&topics::TRACK_IRREGULARITY).unwrap(),
            answers: HashMap::new(),
            _node: node,
            _context: context,
        }
    }

    /// Publishes the clock at `t_ns` (again every 0.5 s, as the plant does) until the answer
    /// stamped `t_ns` comes, at most `timeout`.
    fn ask(&mut self, t_ns: u64, timeout: Duration) -> [f64; 4] {
        let deadline = Instant::now() + timeout;
        loop {
            self.clock
                .publish(Clock {
                    clock: Time::from_nanos(t_ns),
                })
                .unwrap();
            let resend = Instant::now() + Duration::from_millis(500);
            while Instant::now() < resend {
                match self.heights.take().unwrap() {
                    Some((msg, _)) => {
                        let (stamp, h) = wire::parse_rail_heights(&msg).unwrap();
                        let first = *self.answers.entry(stamp).or_insert(h);
                        assert_eq!(first, h, "answers to the clock {stamp} ns differ");
                        if stamp == t_ns {
                            return h;
                        }
                    }
                    None => std::thread::sleep(Duration::from_micros(200)),
                }
            }
            assert!(
                Instant::now() < deadline,
                "no /track/irregularity for the clock {t_ns} ns within {timeout:?}"
            );
        }
    }
}

const MS: u64 = 1_000_000;
const S: u64 = 1_000_000_000;

fn bits(h: [f64; 4]) -> [u64; 4] {
    h.map(f64::to_bits)
}

/// Sets parameters of /track_input with rclpy's parameter client; the results as JSON.
fn rclpy_set(python: &Path, params: serde_json::Value) -> serde_json::Value {
    const SCRIPT: &str = r#"
import json, sys
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
rclpy.init()
node = Node("node_test_param_client")
client = AsyncParameterClient(node, sys.argv[1])
if not client.wait_for_services(timeout_sec=30.0):
    print(json.dumps({"error": "no parameter services"}))
    sys.exit(2)
future = client.set_parameters([Parameter(n, value=v) for n, v in json.loads(sys.argv[2])])
rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
print(json.dumps([{"successful": r.successful, "reason": r.reason} for r in future.result().results]))
"#;
    let mut cmd = Command::new(python);
    cmd.args(["-c", SCRIPT, "/track_input", &params.to_string()]);
    let mut p = spawn(cmd);
    let code = p.wait(Duration::from_secs(60));
    assert_eq!(code, Some(0), "rclpy client: {}", p.stderr());
    serde_json::from_str(p.stdout().lines().last().unwrap_or("")).unwrap()
}

#[test]
fn answers_each_clock_tick_with_the_papers_steps() {
    if !in_private_netns() {
        return;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let _node = node(&[]);
    let mut plant = Plant::new();
    let paper = TrackConfig::paper().build().unwrap();

    // The first answer also waits for discovery.
    assert_eq!(plant.ask(0, Duration::from_secs(30)), [1.0, 0.0, 0.0, 0.0]);
    let expected = [
        (MS, [1.0, 0.0, 0.0, 0.0]),
        (5 * S - MS, [1.0, 0.0, 0.0, 0.0]),
        (5 * S, [1.0, 1.0, 0.0, 0.0]),
        (10 * S - MS, [1.0, 1.0, 0.0, 0.0]),
        (10 * S, [1.0, 1.0, 1.0, 0.0]),
        (15 * S - 1, [1.0, 1.0, 1.0, 0.0]),
        (15 * S, [1.0, 1.0, 1.0, 1.0]),
        (20 * S, [1.0, 1.0, 1.0, 1.0]),
    ];
    for (t, want) in expected {
        assert_eq!(plant.ask(t, Duration::from_secs(5)), want, "t = {t} ns");
    }
    // A repeated tick is answered again, the same; time may also go back (a pure function).
    assert_eq!(
        plant.ask(5 * S, Duration::from_secs(5)),
        [1.0, 1.0, 0.0, 0.0]
    );
    assert_eq!(plant.ask(0, Duration::from_secs(5)), [1.0, 0.0, 0.0, 0.0]);

    // One second of lockstep at 1 kHz around the second step, bit for bit with the library
    // at wagon_plant::seconds(t).
    let started = Instant::now();
    for k in 4500..5500u64 {
        let t = k * MS;
        let got = plant.ask(t, Duration::from_secs(5));
        assert_eq!(
            bits(got),
            bits(paper.rail_heights(seconds(t))),
            "t = {t} ns"
        );
    }
    let elapsed = started.elapsed();
    eprintln!(
        "1000 lockstep round trips in {elapsed:?} ({:.0} steps/s)",
        1000.0 / elapsed.as_secs_f64()
    );
}

#[test]
fn parameters_change_the_track_while_running() {
    if !in_private_netns() {
        return;
    }
    let Some(python) = python() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let _node = node(&[]);
    let mut plant = Plant::new();
    assert_eq!(plant.ask(0, Duration::from_secs(30)), [1.0, 0.0, 0.0, 0.0]);

    // kind and a key of the new kind, in one call.
    let r = rclpy_set(
        &python,
        serde_json::json!([["kind", "bump"], ["height", 0.02]]),
    );
    assert_eq!(r[0]["successful"], true, "{r}");
    assert_eq!(r[1]["successful"], true, "{r}");
    let bump: TrackConfig =
        serde_yaml::from_str("{kind: bump, height: 0.02}").expect("bump config");
    let bump = bump.build().unwrap();
    let t = 400 * MS; // leading axle 12 m along: in the bump (10..15 m at 30 m/s)
    let got = plant.ask(t, Duration::from_secs(5));
    assert_eq!(bits(got), bits(bump.rail_heights(seconds(t))));
    assert!(got[0] > 0.01 && got[2] == 0.0, "{got:?}");

    // Refused by the parameter's check, with the allowed values.
    let r = rclpy_set(
        &python,
        serde_json::json!([["fra_class", 9], ["kind", "wobbly"]]),
    );
    assert_eq!(r[0]["successful"], false, "{r}");
    assert!(
        r[0]["reason"].as_str().unwrap().contains("1..=6"),
        "{}",
        r[0]["reason"]
    );
    assert_eq!(r[1]["successful"], false, "{r}");
    assert!(r[1]["reason"]
        .as_str()
        .unwrap()
        .contains("steps, bump, sine"));

    // A double, but a set that makes no track: refused as a whole with the crate's reason, and
    // the previous track stays.
    let r = rclpy_set(&python, serde_json::json!([["length", -1.0]]));
    assert_eq!(r[0]["successful"], false, "{r}");
    assert!(
        r[0]["reason"].as_str().unwrap().contains("length"),
        "{}",
        r[0]["reason"]
    );
    let t2 = t + MS;
    assert_eq!(
        bits(plant.ask(t2, Duration::from_secs(5))),
        bits(bump.rail_heights(seconds(t2)))
    );
}

#[test]
fn bad_parameters_stop_the_node_with_a_message_naming_them() {
    if !in_private_netns() {
        return;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (args, needle) in [
        (&["-p", "kind:=wobbly"][..], "'kind'"),
        (&["-p", "fra_class:=9"], "'fra_class'"),
        (&["-p", "kind:=bump", "-p", "length:=-1.0"], "`length`"),
        (&["-p", "kind:=bump", "-p", "length:=5"], "'length'"),
        (&["-p", "kind:=measured"], "'path'"),
        (&["-p", "step_times:=[1.0]"], "'step_times'"),
    ] {
        let mut full = vec!["--ros-args"];
        full.extend_from_slice(args);
        let mut node = node(&full);
        let code = node.wait(Duration::from_secs(10));
        let err = node.stderr();
        assert!(
            matches!(code, Some(c) if c != 0),
            "{args:?}: exit {code:?}\n{err}"
        );
        let last = err.lines().last().unwrap_or("");
        assert!(
            last.starts_with("track_input: ") && last.contains(needle),
            "{args:?}: {last}"
        );
        eprintln!("{args:?} -> exit {code:?}: {last}");
    }
}

#[test]
fn sigterm_and_sigint_end_it_cleanly() {
    if !in_private_netns() {
        return;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for signal in ["-TERM", "-INT"] {
        let mut node = node(&[]);
        let mut plant = Plant::new();
        plant.ask(0, Duration::from_secs(30));
        let sent = Instant::now();
        node.signal(signal);
        let code = node.wait(Duration::from_secs(3));
        assert_eq!(code, Some(0), "after kill {signal}");
        eprintln!("kill {signal}: exit 0 after {:?}", sent.elapsed());
    }
}
