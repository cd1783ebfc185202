//! The `pid_controller` executable over DDS: a test node plays the plant's side of the lockstep
//! (coach accelerometer and `/wagon/state` out, `/actuator/force_command` in) and checks the
//! commands against `SuspensionController` called directly, bit for bit; repeated and old
//! stamps; bad samples; displacement feedback with either half first; gains changed at run
//! time by a real rclpy parameter client; bad parameters; SIGTERM.
//!
//! These tests open DDS, so they only run inside a private network namespace (loopback only):
//!
//! ```text
//! unshare -rn sh -c 'ip link set lo up; ip link set lo multicast on; \
//!     WAGON_NETNS=1 exec cargo test -p pid_controller --test node_pid_controller'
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

use pid_controller::{PidConfig, SuspensionController, SuspensionControllerConfig};
use wagon_msgs::msg::{Imu, JointState, Time, WrenchStamped};
use wagon_msgs::{topics, wire};
use wagon_ros::ros2_client::{Context, Publisher, Subscription};
use wagon_ros::{testing, RosArgs, RosEnv, WagonNode};

/// The DDS domain of these tests (the node gets it through `ROS_DOMAIN_ID`).
const DOMAIN: u16 = 42;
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
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_pid_controller"));
    cmd.args(args);
    spawn(cmd)
}

/// Sets parameters of /pid_controller with rclpy's parameter client; the results as JSON.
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
    cmd.args(["-c", SCRIPT, "/pid_controller", &params.to_string()]);
    let mut p = spawn(cmd);
    let code = p.wait(Duration::from_secs(60));
    assert_eq!(code, Some(0), "rclpy client: {}", p.stderr());
    serde_json::from_str(p.stdout().lines().last().unwrap_or("")).unwrap()
}

/// The test's side of the lockstep: publishes the coach accelerometer and `/wagon/state`,
/// takes `/actuator/force_command`.
struct Plant {
    accelerometer: Publisher<Imu>,
    state: Publisher<JointState>,
    commands: Subscription<WrenchStamped>,
    /// Every command received, by stamp: a stamp answered twice must be answered the same.
    answers: HashMap<u64, f64>,
    _node: WagonNode,
    _context: Context,
}

/// What the plant publishes for one step.
#[derive(Clone, Copy)]
struct Step {
    stamp: u64,
    acceleration: f64,
    /// Coach displacement for `/wagon/state` (`None`: not published).
    displacement: Option<f64>,
    /// Publish the state before the accelerometer.
    state_first: bool,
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
            accelerometer: node.publisher(&topics::COACH_ACCELEROMETER).unwrap(),
            state: node.publisher(&topics::WAGON_STATE).unwrap(),
            commands: node.subscription(&topics::ACTUATOR_FORCE_COMMAND).unwrap(),
            answers: HashMap::new(),
            _node: node,
            _context: context,
        }
    }

    fn publish(&self, step: Step) {
        let stamp = Time::from_nanos(step.stamp);
        let state = step.displacement.map(|x| {
            let mut d = [0.0; 6];
            d[wagon_plant::COACH] = x;
            wire::wagon_state_message(stamp, d, [0.0; 6])
        });
        let imu = wire::accelerometer_message(stamp, wire::COACH_FRAME, step.acceleration);
        if step.state_first {
            if let Some(s) = state.clone() {
                self.state.publish(s).unwrap();
            }
        }
        self.accelerometer.publish(imu).unwrap();
        if !step.state_first {
            if let Some(s) = state {
                self.state.publish(s).unwrap();
            }
        }
    }

    /// Takes the commands that arrived within `wait`; the one stamped `stamp`, if any.
    fn take(&mut self, stamp: u64, wait: Duration) -> Option<f64> {
        let until = Instant::now() + wait;
        while Instant::now() < until {
            match self.commands.take().unwrap() {
                Some((msg, _)) => {
                    let (s, force) = wire::parse_force("/actuator/force_command", &msg).unwrap();
                    let first = *self.answers.entry(s).or_insert(force);
                    assert_eq!(
                        first.to_bits(),
                        force.to_bits(),
                        "commands for the stamp {s} ns differ: {first} then {force}"
                    );
                    if s == stamp {
                        return Some(force);
                    }
                }
                None => std::thread::sleep(Duration::from_micros(200)),
            }
        }
        None
    }

    /// Publishes the step (again every 0.5 s, as the plant does) until its command comes, at
    /// most `timeout`.
    fn ask(&mut self, step: Step, timeout: Duration) -> f64 {
        let deadline = Instant::now() + timeout;
        loop {
            self.publish(step);
            if let Some(force) = self.take(step.stamp, Duration::from_millis(500)) {
                return force;
            }
            assert!(
                Instant::now() < deadline,
                "no /actuator/force_command for the stamp {} ns within {timeout:?}",
                step.stamp
            );
        }
    }
}

const MS: u64 = 1_000_000;

/// The coach accelerometer of step k: a 2.5 Hz oscillation, m/s².
fn acceleration(k: u64) -> f64 {
    3.0 * (2.0 * std::f64::consts::PI * 2.5 * k as f64 * 1e-3).sin() + 0.2
}

fn step(k: u64) -> Step {
    Step {
        stamp: k * MS,
        acceleration: acceleration(k),
        displacement: None,
        state_first: false,
    }
}

/// The paper's controller, as the in-process simulation builds it.
fn paper() -> SuspensionController {
    let config = SuspensionControllerConfig {
        pid: PidConfig {
            gains: pid_controller::PAPER_GAINS,
            ..PidConfig::default()
        },
        ..SuspensionControllerConfig::default()
    };
    SuspensionController::new(
        config,
        wagon_plant::WagonParameters::default().secondary_damping,
    )
    .unwrap()
}

/// dt of the in-process simulation.
fn dt() -> f64 {
    wagon_plant::StepClock::new(1e-3, 1e-4).unwrap().period()
}

#[test]
fn one_command_per_step_as_the_library_computes_it() {
    if !in_private_netns() {
        return;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let node = node(&[]);
    let mut plant = Plant::new();
    let mut reference = paper();

    // The first step also waits for discovery (and is re-sent meanwhile: no double update).
    let want = reference.update(acceleration(0), None, dt()).unwrap();
    let got = plant.ask(step(0), Duration::from_secs(30));
    assert_eq!(got.to_bits(), want.to_bits(), "step 0: {got} vs {want}");

    let started = Instant::now();
    for k in 1..1000u64 {
        let want = reference.update(acceleration(k), None, dt()).unwrap();
        let got = plant.ask(step(k), Duration::from_secs(5));
        assert_eq!(got.to_bits(), want.to_bits(), "step {k}: {got} vs {want}");
        if k == 500 {
            // The plant repeats the step: the same command again, the controller untouched
            // (the next steps would differ otherwise).
            plant.answers.remove(&step(k).stamp);
            let again = plant.ask(step(k), Duration::from_secs(5));
            assert_eq!(again.to_bits(), want.to_bits());
            // An old stamp, even with another value: no answer.
            plant.publish(Step {
                acceleration: 99.0,
                ..step(k - 10)
            });
            plant.answers.remove(&step(k - 10).stamp);
            assert_eq!(
                plant.take(step(k - 10).stamp, Duration::from_millis(300)),
                None
            );
        }
        if k == 700 {
            // A sample the wire refuses (not finite) does not reach the controller: no
            // command until the good sample of the same stamp comes.
            plant.publish(Step {
                acceleration: f64::NAN,
                ..step(k + 1)
            });
            assert_eq!(
                plant.take(step(k + 1).stamp, Duration::from_millis(300)),
                None
            );
        }
    }
    let elapsed = started.elapsed();
    eprintln!(
        "999 lockstep round trips in {elapsed:?} ({:.0} steps/s)",
        999.0 / elapsed.as_secs_f64()
    );
    let log = node.stderr();
    assert!(
        log.contains("WARN") && log.contains("linear_acceleration.z` is not finite"),
        "{log}"
    );
}

#[test]
fn displacement_feedback_takes_both_halves_in_any_order() {
    if !in_private_netns() {
        return;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let node = node(&["--ros-args", "-p", "feedback:=displacement"]);
    let mut plant = Plant::new();
    let mut reference = SuspensionController::new(
        SuspensionControllerConfig {
            feedback: pid_controller::Feedback::Displacement,
            ..*paper().config()
        },
        60e3,
    )
    .unwrap();
    for k in 0..300u64 {
        let x = 1e-3 * (k as f64 * 0.02).sin();
        let s = Step {
            displacement: Some(x),
            state_first: k % 2 == 0,
            ..step(k)
        };
        let want = reference.update(acceleration(k), Some(x), dt()).unwrap();
        let timeout = Duration::from_secs(if k == 0 { 30 } else { 5 });
        let got = plant.ask(s, timeout);
        assert_eq!(got.to_bits(), want.to_bits(), "step {k}: {got} vs {want}");
    }
    // Without its /wagon/state a step is not answered.
    plant
        .accelerometer
        .publish(wire::accelerometer_message(
            Time::from_nanos(300 * MS),
            wire::COACH_FRAME,
            0.0,
        ))
        .unwrap();
    assert_eq!(plant.take(300 * MS, Duration::from_millis(300)), None);
    // The plant's repeat of it is reported.
    let repeat = Step {
        acceleration: 0.0,
        displacement: None,
        ..step(300)
    };
    plant.publish(repeat);
    assert_eq!(plant.take(300 * MS, Duration::from_millis(300)), None);
    let log = node.stderr();
    assert!(log.contains("still no /wagon/state"), "{log}");
}

#[test]
fn gains_change_while_running_and_keep_the_state() {
    if !in_private_netns() {
        return;
    }
    let Some(python) = python() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let node = node(&[]);
    let mut plant = Plant::new();
    let mut reference = paper();
    let mut k = 0;
    let mut run = |plant: &mut Plant, reference: &mut SuspensionController, n: u64| {
        for _ in 0..n {
            let want = reference.update(acceleration(k), None, dt()).unwrap();
            let got = plant.ask(step(k), Duration::from_secs(30));
            assert_eq!(got.to_bits(), want.to_bits(), "step {k}: {got} vs {want}");
            k += 1;
        }
    };
    run(&mut plant, &mut reference, 50);

    let r = rclpy_set(
        &python,
        serde_json::json!([
            ["kp", 100.0],
            ["output_limit", 0.05],
            ["anti_windup", "back_calculation"]
        ]),
    );
    for i in 0..3 {
        assert_eq!(r[i]["successful"], true, "{r}");
    }
    let mut pid = *reference.pid().config();
    pid.gains.kp = 100.0;
    pid.output_min = -0.05;
    pid.output_max = 0.05;
    pid.anti_windup = pid_controller::AntiWindup::BackCalculation {
        tracking_time: 0.01,
    };
    reference.set_pid(pid).unwrap();
    run(&mut plant, &mut reference, 50);

    // Refused, with the reason naming the parameter and the allowed range.
    let r = rclpy_set(
        &python,
        serde_json::json!([["kp", "abc"], ["output_limit", -1.0], ["feedback", "gps"]]),
    );
    for i in 0..3 {
        assert_eq!(r[i]["successful"], false, "{r}");
    }
    assert!(r[0]["reason"].as_str().unwrap().contains("'kp'"), "{r}");
    assert!(r[1]["reason"].as_str().unwrap().contains(">= 0"), "{r}");
    assert!(
        r[2]["reason"]
            .as_str()
            .unwrap()
            .contains("accelerometer, displacement"),
        "{r}"
    );
    run(&mut plant, &mut reference, 20);
    assert!(
        node.stderr().contains("PID settings now"),
        "{}",
        node.stderr()
    );
}

#[test]
fn bad_parameters_stop_the_node_with_a_message_naming_them() {
    if !in_private_netns() {
        return;
    }
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (args, needle) in [
        (&["-p", "kp:=-abc"][..], "'kp'"),
        (&["-p", "ki:=.inf"], "'ki'"),
        (
            &["-p", "anti_windup:=magic"],
            "none, clamping, back_calculation",
        ),
        (&["-p", "tracking_time:=0.0"], "'tracking_time'"),
        (&["-p", "control_period:=0.0"], "'control_period'"),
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
            last.starts_with("pid_controller: ") && last.contains(needle),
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
        plant.ask(step(0), Duration::from_secs(30));
        let sent = Instant::now();
        node.signal(signal);
        let code = node.wait(Duration::from_secs(3));
        assert_eq!(code, Some(0), "after kill {signal}");
        eprintln!("kill {signal}: exit 0 after {:?}", sent.elapsed());
    }
}
