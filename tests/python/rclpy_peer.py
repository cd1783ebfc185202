#!/usr/bin/env python3
"""A stock rclpy peer for the wagon_ros interop tests (wagon_ros/tests/rclpy_interop.rs).

Run only inside a private network namespace (the Rust test refuses to start otherwise).
Every mode ends by itself after --timeout seconds. Results are one JSON line on stdout.

  listen              subscribe (default QoS: reliable, depth 10) to /clock, /wagon/state,
                      /coach/accelerometer, /actuator/force, /ride/comfort; print the first
                      message of each as JSON and exit 0 (exit 2 on timeout)
  talk                publish a JointState on /track/irregularity and a WrenchStamped on
                      /actuator/force_command every 50 ms (prints {"ready": true} first)
  clock SEC NANOSEC   publish rosgraph_msgs/msg/Clock on /clock every 50 ms
  params NODE         as `ros2 param` does, through the standard parameter services of NODE:
                      list, get kp/coupling/use_sim_time, set kp good and bad values,
                      describe; print what each call answered
  seek NODE TOPIC     look for node NODE (fully qualified) and topic TOPIC in the graph; with
                      --expect found exit as soon as both are seen, else watch the whole time;
                      print {"node": bool, "topic": bool, "types": [types of TOPIC]}
"""

import argparse
import array
import json
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

# The wagon's names from the checkout, for a python that has not installed wagon_analysis (e.g.
# $WAGON_PYTHON); the test venv has it installed, and that copy comes first.
sys.path.append(str(Path(__file__).resolve().parents[2] / "wagon_analysis" / "src"))
from wagon_analysis.names import (
    ACTUATOR_FORCE,
    ACTUATOR_FORCE_COMMAND,
    CLOCK,
    COACH_ACCELEROMETER,
    RIDE_COMFORT,
    TRACK_IRREGULARITY,
    WAGON_STATE,
    WHEEL_NAMES,
)


def to_py(value):
    """A ROS message as plain JSON-able Python (field names as in the .msg files)."""
    if hasattr(value, "get_fields_and_field_types"):
        return {f: to_py(getattr(value, f)) for f in value.get_fields_and_field_types()}
    if isinstance(value, bytes):
        return value[0] if len(value) == 1 else list(value)
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, (list, tuple, array.array)):
        return [to_py(v) for v in value]
    return value


def emit(obj):
    print(json.dumps(obj), flush=True)


def spin_until(node, done, timeout):
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    return done()


def listen(args):
    node = Node("wagon_test_listener")
    got = {}
    topics = [
        (CLOCK, Clock),
        (WAGON_STATE, JointState),
        (COACH_ACCELEROMETER, Imu),
        (ACTUATOR_FORCE, WrenchStamped),
        (RIDE_COMFORT, DiagnosticArray),
    ]
    subs = []
    for name, ty in topics:
        def cb(msg, name=name):
            got.setdefault(name, to_py(msg))
        subs.append(node.create_subscription(ty, name, cb, 10))
    emit({"ready": True})
    ok = spin_until(node, lambda: len(got) == len(topics), args.timeout)
    emit({"received": got, "missing": [n for n, _ in topics if n not in got]})
    return 0 if ok else 2


def talk(args):
    node = Node("wagon_test_talker")
    js_pub = node.create_publisher(JointState, TRACK_IRREGULARITY, 10)
    w_pub = node.create_publisher(WrenchStamped, ACTUATOR_FORCE_COMMAND, 10)
    js = JointState()
    js.header.stamp.sec = 3
    js.header.stamp.nanosec = 500_000_000
    js.header.frame_id = "track"
    js.name = list(WHEEL_NAMES)
    js.position = [0.001, -0.002, 0.5, 0.25]
    w = WrenchStamped()
    w.header.stamp.sec = 3
    w.header.stamp.nanosec = 500_000_000
    w.header.frame_id = "bogie"
    w.wrench.force.z = -4321.0625
    w.wrench.torque.y = 0.5
    emit({"ready": True})
    deadline = time.monotonic() + args.timeout
    while time.monotonic() < deadline:
        js_pub.publish(js)
        w_pub.publish(w)
        rclpy.spin_once(node, timeout_sec=0.05)
    return 0


def clock(args):
    node = Node("wagon_test_clock")
    pub = node.create_publisher(Clock, CLOCK, 10)
    msg = Clock()
    msg.clock.sec = args.sec
    msg.clock.nanosec = args.nanosec
    emit({"ready": True})
    deadline = time.monotonic() + args.timeout
    while time.monotonic() < deadline:
        pub.publish(msg)
        rclpy.spin_once(node, timeout_sec=0.05)
    return 0


def params(args):
    from rclpy.parameter import Parameter, parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient

    node = Node("wagon_test_param_client")
    client = AsyncParameterClient(node, args.node)
    if not client.wait_for_services(timeout_sec=args.timeout):
        emit({"error": f"parameter services of {args.node} not found"})
        return 2

    def call(future):
        rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
        if not future.done():
            raise RuntimeError(f"no answer from {args.node}")
        return future.result()

    out = {}
    out["list"] = sorted(call(client.list_parameters()).result.names)
    got = call(client.get_parameters(["kp", "coupling", "use_sim_time"]))
    out["get"] = [parameter_value_to_python(v) for v in got.values]
    attempts = [
        ("kp", Parameter("kp", value=1.5)),
        ("kp_negative", Parameter("kp", value=-1.0)),
        ("kp_integer", Parameter("kp", value=2)),
        ("coupling_bad", Parameter("coupling", value="magic")),
        ("undeclared", Parameter("nope", value=1.0)),
    ]
    out["set"] = {}
    for label, param in attempts:
        r = call(client.set_parameters([param])).results[0]
        out["set"][label] = {"successful": r.successful, "reason": r.reason}
    got = call(client.get_parameters(["kp"]))
    out["kp_after"] = parameter_value_to_python(got.values[0])
    desc = call(client.describe_parameters(["kp", "use_sim_time"])).descriptors
    out["describe"] = {d.name: {"type": d.type, "description": d.description} for d in desc}
    emit(out)
    return 0


def seek(args):
    node = Node("wagon_test_seeker")
    state = {"node": False, "topic": False}

    def look():
        names = node.get_node_names_and_namespaces()
        fqns = {(ns.rstrip("/") + "/" + n) for n, ns in names}
        state["node"] = state["node"] or args.node in fqns
        topics = dict(node.get_topic_names_and_types())
        state["topic"] = state["topic"] or args.topic in topics
        return args.expect == "found" and state["node"] and state["topic"]

    spin_until(node, look, args.timeout)
    if args.settle > 0:  # let late entities (e.g. readers) show up before reporting types
        spin_until(node, lambda: False, args.settle)
    state["types"] = dict(node.get_topic_names_and_types()).get(args.topic, [])
    emit(state)
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--timeout", type=float, default=30.0)
    sub = p.add_subparsers(dest="mode", required=True)
    sub.add_parser("listen")
    sub.add_parser("talk")
    c = sub.add_parser("clock")
    c.add_argument("sec", type=int)
    c.add_argument("nanosec", type=int)
    sub.add_parser("params").add_argument("node")
    s = sub.add_parser("seek")
    s.add_argument("node")
    s.add_argument("topic")
    s.add_argument("--expect", choices=["found", "absent"], default="found")
    s.add_argument("--settle", type=float, default=0.0)
    args = p.parse_args()
    rclpy.init()
    try:
        modes = {"listen": listen, "talk": talk, "clock": clock, "params": params, "seek": seek}
        return modes[args.mode](args)
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
