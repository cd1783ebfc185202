//! wagon_ros against real rclpy (Fast DDS) peers: messages both ways, ROS_DOMAIN_ID,
//! localhost-only discovery, following `/clock`, `/clock` with one type in the graph, and the
//! parameter services (list/get/set/describe, refusals with reasons).
//!
//! These tests open DDS, which multicasts on every interface, so they only run inside a private
//! network namespace with loopback only, and say so:
//!
//! ```text
//! unshare -rn sh -c 'ip link set lo up; ip link set lo multicast on; \
//!     WAGON_NETNS=1 exec cargo test -p wagon_ros --test rclpy_interop'
//! ```
//!
//! Without `WAGON_NETNS=1` they pass as skipped; with it, they refuse to run if any interface
//! other than loopback is visible. The rclpy peer is `tests/python/rclpy_peer.py`, run with
//! `$WAGON_PYTHON`, `$WAGON_VENV/bin/python` or `<workspace>/.venv/bin/python`
//! (`pip install -r requirements-test.txt`; `bash tests/run.sh` does all of this);
//! when that is missing they skip, unless `WAGON_REQUIRE_RCLPY=1` makes it a failure.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::Value;
use wagon_msgs::msg::{
    Clock, DiagnosticArray, DiagnosticStatus, Header, Imu, JointState, KeyValue, Time,
    WrenchStamped,
};
use wagon_msgs::topics;
use wagon_ros::ros2_client::{Context, Subscription};
use wagon_ros::{ParamDecl, RosArgs, RosEnv, WagonNode};

/// One DDS scenario at a time: they share topic names and the two cores.
static SERIAL: Mutex<()> = Mutex::new(());

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The python to run the peer with, or `None` (test skipped) with the reason printed.
fn setup() -> Option<PathBuf> {
    if !wagon_ros::testing::in_private_netns(file!()) {
        return None;
    }
    wagon_ros::testing::rclpy_python(env!("CARGO_MANIFEST_DIR"))
}

/// A running rclpy peer; killed when dropped.
struct Peer {
    child: Child,
    lines: Receiver<String>,
}

impl Peer {
    fn start(python: &Path, env: &[(&str, &str)], args: &[&str]) -> Peer {
        let script = workspace().join("tests/python/rclpy_peer.py");
        let mut cmd = Command::new(python);
        cmd.arg(script)
            .args(args)
            .env_remove("ROS_DOMAIN_ID")
            .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .env_remove("ROS_LOCALHOST_ONLY")
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        for (k, v) in env {
            cmd.env(k, v);
        }
        let mut child = cmd.spawn().expect("start the rclpy peer");
        let out = child.stdout.take().unwrap();
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Peer { child, lines: rx }
    }

    /// The next JSON line, waiting at most `timeout`.
    fn next_json(&self, timeout: Duration) -> Value {
        let line = self
            .lines
            .recv_timeout(timeout)
            .unwrap_or_else(|e| panic!("rclpy peer said nothing within {timeout:?}: {e}"));
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("peer line {line:?}: {e}"))
    }

    /// Waits for the peer to exit by itself.
    fn wait(&mut self, timeout: Duration) -> i32 {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.code().unwrap_or(-1);
            }
            assert!(
                Instant::now() < deadline,
                "rclpy peer still running after {timeout:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn context(domain: u16, localhost_only: bool) -> Context {
    RosEnv {
        domain_id: domain,
        localhost_only,
        security: None,
    }
    .context()
    .expect("DDS context")
}

fn node(ctx: &Context, name: &str) -> WagonNode {
    let args = RosArgs::parse(["test"]).unwrap();
    let mut n = WagonNode::new(ctx, &args, name, &[]).expect("node");
    let serve = n.serve_parameters().unwrap();
    std::thread::spawn(move || smol::block_on(serve));
    n
}

/// Equal JSON, numbers within 1e-12 relative (JSON float parsing may differ by an ulp).
fn assert_json_close(got: &Value, want: &Value, path: &str) {
    match (got, want) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
                "{path}: got {a}, want {b}"
            );
        }
        (Value::Object(a), Value::Object(b)) => {
            let mut ka: Vec<_> = a.keys().collect();
            let mut kb: Vec<_> = b.keys().collect();
            ka.sort();
            kb.sort();
            assert_eq!(ka, kb, "{path}: fields");
            for (k, v) in b {
                assert_json_close(&a[k], v, &format!("{path}.{k}"));
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            assert_eq!(a.len(), b.len(), "{path}: length");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert_json_close(x, y, &format!("{path}[{i}]"));
            }
        }
        _ => assert_eq!(got, want, "{path}"),
    }
}

#[test]
fn rust_publishers_reach_rclpy() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = context(0, false);
    let mut n = node(&ctx, "wagon_test_publisher");
    let clock_pub = n.publisher(&topics::CLOCK).unwrap();
    let state_pub = n.publisher(&topics::WAGON_STATE).unwrap();
    let imu_pub = n.publisher(&topics::COACH_ACCELEROMETER).unwrap();
    let force_pub = n.publisher(&topics::ACTUATOR_FORCE).unwrap();
    let comfort_pub = n.publisher(&topics::RIDE_COMFORT).unwrap();

    let stamp = Time::from_step(12_345, 1_000_000); // 12.345 s
    let clock = Clock {
        clock: Time {
            sec: 7,
            nanosec: 123_456_789,
        },
    };
    let state = JointState {
        header: Header::new(stamp, "wagon"),
        name: topics::BODY_NAMES.iter().map(|s| s.to_string()).collect(),
        position: vec![0.1, -0.2, 0.3, 0.4, 0.5, 0.6],
        velocity: vec![1.5, -2.25, 3.0, 4.0, 5.0, 6.0],
        effort: vec![],
    };
    let mut imu = Imu::vertical_accelerometer(Header::new(stamp, "coach"), -9.876_543_21);
    imu.linear_acceleration_covariance = [0.5, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.25];
    let mut force = WrenchStamped::force_z(Header::new(stamp, "coach"), 1234.5);
    force.wrench.torque.x = 0.25;
    let comfort = DiagnosticArray {
        header: Header::new(stamp, ""),
        status: vec![
            DiagnosticStatus {
                level: DiagnosticStatus::WARN,
                name: "ride/coach".into(),
                message: "fairly uncomfortable".into(),
                hardware_id: "wagon".into(),
                values: vec![
                    KeyValue::new("wz", "3.1"),
                    KeyValue::new("iso_wk_rms", "0.62"),
                ],
            },
            DiagnosticStatus {
                level: DiagnosticStatus::OK,
                name: "ride/bogie".into(),
                ..DiagnosticStatus::default()
            },
        ],
    };

    let mut peer = Peer::start(&python, &[], &["--timeout", "40", "listen"]);
    assert_eq!(peer.next_json(Duration::from_secs(40))["ready"], true);
    let deadline = Instant::now() + Duration::from_secs(45);
    while peer.child.try_wait().unwrap().is_none() && Instant::now() < deadline {
        clock_pub.publish(clock).unwrap();
        state_pub.publish(state.clone()).unwrap();
        imu_pub.publish(imu.clone()).unwrap();
        force_pub.publish(force.clone()).unwrap();
        comfort_pub.publish(comfort.clone()).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    let result = peer.next_json(Duration::from_secs(5));
    assert_eq!(
        peer.wait(Duration::from_secs(5)),
        0,
        "missing: {}",
        result["missing"]
    );
    let got = &result["received"];
    assert_json_close(
        &got["/clock"],
        &serde_json::to_value(clock).unwrap(),
        "clock",
    );
    assert_json_close(
        &got["/wagon/state"],
        &serde_json::to_value(&state).unwrap(),
        "state",
    );
    assert_json_close(
        &got["/coach/accelerometer"],
        &serde_json::to_value(&imu).unwrap(),
        "imu",
    );
    assert_json_close(
        &got["/actuator/force"],
        &serde_json::to_value(&force).unwrap(),
        "force",
    );
    assert_json_close(
        &got["/ride/comfort"],
        &serde_json::to_value(&comfort).unwrap(),
        "comfort",
    );
    // Spot checks, in case the structs and the .msg files agree on a wrong order.
    assert_eq!(got["/clock"]["clock"]["nanosec"], 123_456_789);
    assert_eq!(
        got["/coach/accelerometer"]["orientation_covariance"][0],
        -1.0
    );
    assert_eq!(got["/coach/accelerometer"]["orientation"]["w"], 1.0);
    assert_eq!(got["/ride/comfort"]["status"][0]["level"], 1);
    assert_eq!(got["/wagon/state"]["header"]["stamp"]["sec"], 12);
    assert_eq!(
        got["/wagon/state"]["header"]["stamp"]["nanosec"],
        345_000_000
    );
}

/// Takes from `sub` until a message arrives or `deadline`.
fn take_until<M: wagon_msgs::RosMessage>(sub: &Subscription<M>, deadline: Instant) -> Option<M> {
    while Instant::now() < deadline {
        if let Ok(Some((m, _))) = sub.take() {
            return Some(m);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

#[test]
fn rclpy_publishers_reach_rust() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = context(0, false);
    let mut n = node(&ctx, "wagon_test_subscriber");
    let rails = n.subscription(&topics::TRACK_IRREGULARITY).unwrap();
    let command = n.subscription(&topics::ACTUATOR_FORCE_COMMAND).unwrap();
    let peer = Peer::start(&python, &[], &["--timeout", "40", "talk"]);
    assert_eq!(peer.next_json(Duration::from_secs(40))["ready"], true);
    let deadline = Instant::now() + Duration::from_secs(30);
    let js = take_until(&rails, deadline).expect("JointState from rclpy");
    let w = take_until(&command, deadline).expect("WrenchStamped from rclpy");
    let stamp = Time {
        sec: 3,
        nanosec: 500_000_000,
    };
    assert_eq!(
        js,
        JointState {
            header: Header::new(stamp, "track"),
            name: topics::WHEEL_NAMES.iter().map(|s| s.to_string()).collect(),
            position: vec![0.001, -0.002, 0.5, 0.25],
            velocity: vec![],
            effort: vec![],
        }
    );
    let mut want = WrenchStamped::force_z(Header::new(stamp, "bogie"), -4321.0625);
    want.wrench.torque.y = 0.5;
    assert_eq!(w, want);
}

/// Whether the rclpy peer (with `py_env`) sees `fqn` and `topic`.
fn rclpy_sees(
    python: &Path,
    py_env: &[(&str, &str)],
    fqn: &str,
    topic: &str,
    expect: &str,
    secs: u32,
) -> Value {
    let mut v = rclpy_seek(python, py_env, fqn, topic, expect, secs, 0);
    v.as_object_mut().unwrap().remove("types");
    v
}

/// Runs the peer's `seek` mode: what it saw of node `fqn` and `topic`.
fn rclpy_seek(
    python: &Path,
    py_env: &[(&str, &str)],
    fqn: &str,
    topic: &str,
    expect: &str,
    secs: u32,
    settle: u32,
) -> Value {
    let timeout = secs.to_string();
    let settle_s = settle.to_string();
    let mut peer = Peer::start(
        python,
        py_env,
        &[
            "--timeout",
            &timeout,
            "seek",
            fqn,
            topic,
            "--expect",
            expect,
            "--settle",
            &settle_s,
        ],
    );
    let v = peer.next_json(Duration::from_secs(u64::from(secs + settle) + 20));
    assert_eq!(peer.wait(Duration::from_secs(10)), 0);
    v
}

#[test]
fn domain_id_is_honoured() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let on7 = [("ROS_DOMAIN_ID", "7")];

    // Through the same code path as the environment.
    let env7 = RosEnv::from_lookup(|k| (k == "ROS_DOMAIN_ID").then(|| "7".to_string())).unwrap();
    assert_eq!(env7.domain_id, 7);
    let ctx7 = env7.context().unwrap();
    assert_eq!(ctx7.domain_id(), 7);
    let mut n7 = node(&ctx7, "wagon_domain_probe");
    let _p7 = n7.publisher(&topics::WAGON_STATE).unwrap();
    let seen = rclpy_sees(
        &python,
        &on7,
        "/wagon_domain_probe",
        "/wagon/state",
        "found",
        30,
    );
    assert_eq!(
        seen,
        serde_json::json!({"node": true, "topic": true}),
        "rclpy on 7 sees us on 7"
    );
    drop(_p7);
    drop(n7);
    drop(ctx7);

    // A topic of its own on 8, so that what rclpy on 7 still remembers of the probe on 7 (until
    // that participant's lease runs out) cannot be mistaken for the probe on 8.
    let ctx8 = context(8, false);
    let mut n8 = node(&ctx8, "wagon_domain_probe8");
    let _p8 = n8.publisher(&topics::BOGIE_ACCELEROMETER).unwrap();
    let seen = rclpy_sees(
        &python,
        &on7,
        "/wagon_domain_probe8",
        "/bogie/accelerometer",
        "absent",
        8,
    );
    assert_eq!(
        seen,
        serde_json::json!({"node": false, "topic": false}),
        "rclpy on 7 must not see us on 8"
    );
    // ... while a peer on 8 does (so the absence above is not a broken seek).
    let seen = rclpy_sees(
        &python,
        &[("ROS_DOMAIN_ID", "8")],
        "/wagon_domain_probe8",
        "/bogie/accelerometer",
        "found",
        30,
    );
    assert_eq!(seen, serde_json::json!({"node": true, "topic": true}));
}

#[test]
fn localhost_only_talks_to_rclpy_localhost() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let env = RosEnv::from_lookup(|k| match k {
        "ROS_DOMAIN_ID" => Some("9".to_string()),
        "ROS_AUTOMATIC_DISCOVERY_RANGE" => Some("LOCALHOST".to_string()),
        _ => None,
    })
    .unwrap();
    assert!(env.localhost_only);
    let ctx = env.context().unwrap();
    let mut n = node(&ctx, "wagon_localhost_probe");
    let _p = n.publisher(&topics::WAGON_STATE).unwrap();
    let py_env = [
        ("ROS_DOMAIN_ID", "9"),
        ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
    ];
    let seen = rclpy_sees(
        &python,
        &py_env,
        "/wagon_localhost_probe",
        "/wagon/state",
        "found",
        30,
    );
    assert_eq!(seen, serde_json::json!({"node": true, "topic": true}));
}

#[test]
fn follows_clock_from_rclpy() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = context(0, false);
    let args = RosArgs::parse(["test", "--ros-args", "-p", "use_sim_time:=true"]).unwrap();
    let mut n = WagonNode::new(&ctx, &args, "wagon_clock_follower", &[]).unwrap();
    assert!(n.use_sim_time());
    let (clock, follow) = n.follow_clock().unwrap();
    let serve = n.serve_parameters().unwrap();
    std::thread::spawn(move || {
        let ex = smol::Executor::new();
        ex.spawn(serve).detach();
        smol::block_on(ex.run(follow));
    });
    assert_eq!(clock.now(), None);
    let peer = Peer::start(
        &python,
        &[],
        &["--timeout", "40", "clock", "42", "500000000"],
    );
    assert_eq!(peer.next_json(Duration::from_secs(40))["ready"], true);
    let want = Time {
        sec: 42,
        nanosec: 500_000_000,
    };
    let got = smol::block_on(async {
        use futures::FutureExt;
        futures::select! {
            t = clock.wait_until(want).fuse() => Some(t),
            _ = smol::Timer::after(Duration::from_secs(30)).fuse() => None,
        }
    });
    assert_eq!(got, Some(want), "clock from rclpy");
    assert_eq!(clock.now().unwrap().to_secs_f64(), 42.5);
}

#[test]
fn parameter_services_serve_rclpy() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = context(0, false);
    let decls = [
        ParamDecl::new("kp", 269.4, "proportional gain").check(|v| match v.as_f64() {
            Some(x) if x >= 0.0 => Ok(()),
            _ => Err("must be >= 0".to_string()),
        }),
        ParamDecl::new("coupling", "physical", "physical | paper").check(|v| match v.as_str() {
            Some("physical" | "paper") => Ok(()),
            _ => Err("must be physical or paper".to_string()),
        }),
    ];
    let args = RosArgs::parse(["test", "--ros-args", "-p", "coupling:=paper"]).unwrap();
    let mut n = WagonNode::new(&ctx, &args, "wagon_param_probe", &decls).unwrap();
    let serve = n.serve_parameters().unwrap();
    std::thread::spawn(move || smol::block_on(serve));

    let mut peer = Peer::start(
        &python,
        &[],
        &["--timeout", "30", "params", "/wagon_param_probe"],
    );
    let out = peer.next_json(Duration::from_secs(60));
    assert_eq!(peer.wait(Duration::from_secs(10)), 0, "{out}");
    assert_eq!(
        out["list"],
        serde_json::json!(["coupling", "kp", "use_sim_time"])
    );
    assert_eq!(out["get"], serde_json::json!([269.4, "paper", false]));
    let set = &out["set"];
    assert_eq!(set["kp"]["successful"], true, "{set}");
    for (label, reason) in [
        ("kp_negative", "must be >= 0"),
        ("kp_integer", "double"),
        ("coupling_bad", "physical or paper"),
        ("undeclared", "nope"),
    ] {
        assert_eq!(set[label]["successful"], false, "{label}: {set}");
        let r = set[label]["reason"].as_str().unwrap();
        assert!(
            r.to_lowercase().contains(reason),
            "{label}: reason {r:?} should say {reason:?}"
        );
    }
    assert_eq!(out["kp_after"], 1.5);
    assert_eq!(
        out["describe"]["kp"],
        serde_json::json!({"type": 3, "description": "proportional gain"})
    );
    assert_eq!(out["describe"]["use_sim_time"]["type"], 1);
    assert_eq!(
        n.param_f64("kp"),
        Some(1.5),
        "the node sees the value set remotely"
    );
}

/// With a wagon node following and publishing `/clock`, the ROS graph shows `/clock` with the
/// one standard type (ros2-client's spinner would add `builtin_interfaces/msg/Time`, and
/// `ros2 topic echo` / `ros2 bag record` refuse a topic with two types).
#[test]
fn clock_has_one_type_in_the_graph() {
    let Some(python) = setup() else { return };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = context(0, false);
    let mut n = node(&ctx, "wagon_clock_probe");
    let publisher = n.publisher(&topics::CLOCK).unwrap();
    let (_clock, follow) = n.follow_clock().unwrap();
    std::thread::spawn(move || smol::block_on(follow));
    publisher.publish(Clock::default()).unwrap();
    let seen = rclpy_seek(&python, &[], "/wagon_clock_probe", "/clock", "found", 30, 3);
    assert_eq!(
        seen,
        serde_json::json!({"node": true, "topic": true, "types": ["rosgraph_msgs/msg/Clock"]})
    );
}
