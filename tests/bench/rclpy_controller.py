"""The paper's PID controller written in rclpy, in place of the Rust pid_controller: the loop a Python
user would write (tests/bench/dds_lockstep.sh times it against the three Rust processes).

It subscribes /coach/accelerometer (sensor_msgs/Imu), integrates the mean acceleration twice with
the trapezoidal rule into a coach displacement estimate, runs the PID on it (backward-Euler
integral, backward-difference derivative, no limits: the paper's gains, as the Rust controller with
the `wagon params paper --run pid` parameters) and publishes /actuator/force_command
(geometry_msgs/WrenchStamped) stamped like the accelerometer sample, force = 2·c1 times the PID
output. The algorithm is the one of tests/python/test_nodes.py
(test_rclpy_pid_closes_the_loop_without_the_rust_controller). A re-published step (same stamp) is
answered again with the same command. All topics reliable, volatile, keep-last with an explicit
depth (100, as the nodes).

Like the Rust controller it also subscribes /wagon/state; it keeps the coach displacement of every
step (the plant's, not the estimate), so that the loop can be checked against the Rust loop, and so
that the plant's `wait_for_subscribers` starts the run once this controller listens.

    python rclpy_controller.py --steps N --trace OUT.json [--ready FILE] [--observe]

--observe: no control, only the /wagon/state trace (an observer for the Rust loop's check run),
with a /wagon/state history deep enough for every step of the run.
Exits once it has the state of step N (or after --timeout s of wall time). Opens DDS: run it only
inside a private network namespace (dds_lockstep.sh does).
"""

import argparse
import json
import resource
import sys
import time

import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

from wagon_analysis.names import ACTUATOR_FORCE_COMMAND, COACH_ACCELEROMETER, PAPER_GAINS, TOPIC_DEPTH, WAGON_STATE

KP, KI, KD = PAPER_GAINS
GAIN = 2 * 60e3  # 2·c1, N per unit of PID output (the paper coupling)
DT = 1e-3
PERIOD_NS = 1_000_000


def qos(depth=TOPIC_DEPTH):
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, required=True, help="the run's last step (duration / 1 ms)")
    ap.add_argument("--trace", required=True, help="write the coach displacement of every step here (JSON)")
    ap.add_argument("--ready", help="touch this file once the subscriptions and the publisher exist")
    ap.add_argument("--observe", action="store_true", help="only record /wagon/state, no control")
    ap.add_argument("--timeout", type=float, default=600.0)
    args = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("rclpy_observer" if args.observe else "rclpy_pid_controller")
    x_coach = [None] * (args.steps + 1)
    done = {"last": False}

    def on_state(msg):
        k = stamp_ns(msg.header) // PERIOD_NS
        if 0 <= k <= args.steps:
            x_coach[k] = msg.position[0]  # the coach is the first joint of /wagon/state
            if k == args.steps:
                done["last"] = True

    # The observer is outside the loop, which does not wait for it: a history of the whole run, so
    # that a moment of Python falling behind the Rust loop drops no step (keep-last 100 did).
    state_depth = args.steps + 1 if args.observe else TOPIC_DEPTH
    node.create_subscription(JointState, WAGON_STATE, on_state, qos(state_depth))

    if not args.observe:
        pub = node.create_publisher(WrenchStamped, ACTUATOR_FORCE_COMMAND, qos())
        s = {"v": 0.0, "x": 0.0, "a": None, "i": 0.0, "e": None, "last": -1, "u": 0.0}

        def command(imu, force):
            msg = WrenchStamped()
            msg.header.stamp = imu.header.stamp
            msg.header.frame_id = "coach"
            msg.wrench.force.z = force
            return msg

        def control(imu):
            t = stamp_ns(imu.header)
            if t <= s["last"]:
                if t == s["last"]:
                    pub.publish(command(imu, s["u"]))
                return
            a = imu.linear_acceleration.z
            if s["a"] is not None:
                v = s["v"] + 0.5 * DT * (s["a"] + a)
                s["x"] += 0.5 * DT * (s["v"] + v)
                s["v"] = v
            s["a"] = a
            e = 0.0 - s["x"]
            s["i"] += KI * e * DT
            d = 0.0 if s["e"] is None else (e - s["e"]) / DT
            s["e"] = e
            s["u"] = GAIN * (KP * e + s["i"] + KD * d)
            s["last"] = t
            pub.publish(command(imu, s["u"]))

        node.create_subscription(Imu, COACH_ACCELEROMETER, control, qos())

    if args.ready:
        open(args.ready, "w").close()
    # What rclpy.spin(node) does (one executor, spin_once in a loop), until the last step.
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + args.timeout
    try:
        while not done["last"] and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
    finally:
        with open(args.trace, "w") as f:
            rss_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            json.dump({"steps": args.steps, "x_coach": x_coach, "peak_rss_mib": rss_mib}, f)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    if not done["last"]:
        sys.exit(f"rclpy_controller.py: no /wagon/state of step {args.steps} within {args.timeout} s")


if __name__ == "__main__":
    main()
