#!/usr/bin/env python3
"""A stock rclpy peer for the `wagon_bag record` / `wagon_bag play` tests (wagon_bag/cli/tests/dds_*.rs).

Run only inside a private network namespace (the Rust tests refuse to start otherwise). Every mode
ends by itself after --timeout seconds. Output is JSON lines on stdout.

  publish PREFIX       publish, from one timer at --rate-hz (default 100), for --duration seconds:
                         PREFIX/joints  sensor_msgs/JointState every tick   (reliable, depth 10)
                         PREFIX/status  std_msgs/String every 2nd tick      (best effort, depth 10)
                         PREFIX/chatter std_msgs/String every 5th tick      (reliable, depth 10)
                       Before the first message it waits (at most --wait-subscribers seconds)
                       until every publisher has a subscriber, then prints {"ready": true}; at
                       the end {"sent": {topic: count}} (messages handed to rclpy's publish).
  listen TOPIC         subscribe std_msgs/String on TOPIC (reliable, volatile, depth 100); print
                       {"ready": true}, then {"data", "t_ns" (monotonic clock at the callback)}
                       per message; exit 0 after --want messages, 2 on timeout.
  graph NODE           as `ros2 node info` and `ros2 param list` do: wait until node NODE (fully
                       qualified) lists a subscription on --want-topic (if given), then call its
                       list_parameters service; print {"found", "subscriptions", "parameters"}.
"""

import argparse
import json
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String


def emit(obj):
    print(json.dumps(obj), flush=True)


def qos(reliable, depth=10):
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


def publish(args):
    node = Node("bag_test_publisher")
    prefix = args.name.rstrip("/")
    pubs = {
        f"{prefix}/joints": node.create_publisher(JointState, f"{prefix}/joints", qos(True)),
        f"{prefix}/status": node.create_publisher(String, f"{prefix}/status", qos(False)),
        f"{prefix}/chatter": node.create_publisher(String, f"{prefix}/chatter", qos(True)),
    }
    deadline = time.monotonic() + args.wait_subscribers
    while time.monotonic() < deadline and any(
        p.get_subscription_count() == 0 for p in pubs.values()
    ):
        rclpy.spin_once(node, timeout_sec=0.02)
    emit(
        {
            "ready": True,
            "subscribers": {t: p.get_subscription_count() for t, p in pubs.items()},
        }
    )
    sent = {t: 0 for t in pubs}
    tick = [0]

    def on_tick():
        k = tick[0]
        tick[0] += 1
        js = JointState()
        js.header.stamp = node.get_clock().now().to_msg()
        js.header.frame_id = f"tick {k}"
        js.name = ["coach", "bogie"]
        js.position = [0.001 * k, -0.002 * k]
        js.velocity = [float(k), float(-k)]
        pubs[f"{prefix}/joints"].publish(js)
        sent[f"{prefix}/joints"] += 1
        if k % 2 == 0:
            pubs[f"{prefix}/status"].publish(String(data=f"status {k // 2}"))
            sent[f"{prefix}/status"] += 1
        if k % 5 == 0:
            pubs[f"{prefix}/chatter"].publish(String(data=f"chatter {k // 5}" + "!" * (k % 4)))
            sent[f"{prefix}/chatter"] += 1

    timer = node.create_timer(1.0 / args.rate_hz, on_tick)
    end = time.monotonic() + args.duration
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.005)
    timer.cancel()
    # Let reliable retransmissions finish before the publishers go.
    linger = time.monotonic() + 1.0
    while time.monotonic() < linger:
        rclpy.spin_once(node, timeout_sec=0.05)
    emit({"sent": sent})
    return 0


def listen(args):
    node = Node("bag_test_listener")
    got = []

    def on_message(msg):
        got.append(msg.data)
        emit({"data": msg.data, "t_ns": time.monotonic_ns()})

    node.create_subscription(String, args.name, on_message, qos(True, 100))
    emit({"ready": True})
    deadline = time.monotonic() + args.timeout
    while len(got) < args.want and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    return 0 if len(got) >= args.want else 2


def graph(args):
    from rcl_interfaces.srv import ListParameters

    node = Node("bag_test_graph")
    namespace, _, name = args.name.rpartition("/")
    namespace = namespace or "/"
    deadline = time.monotonic() + args.timeout
    subs = []
    found = False
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
        if (name, namespace) in node.get_node_names_and_namespaces():
            subs = [
                t
                for t, _ in node.get_subscriber_names_and_types_by_node(name, namespace)
            ]
            if not args.want_topic or args.want_topic in subs:
                found = True
                break
    parameters = None
    if found:
        client = node.create_client(ListParameters, f"{args.name}/list_parameters")
        if client.wait_for_service(timeout_sec=max(1.0, deadline - time.monotonic())):
            future = client.call_async(ListParameters.Request())
            rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
            if future.result() is not None:
                parameters = sorted(future.result().result.names)
    emit({"found": found, "subscriptions": sorted(subs), "parameters": parameters})
    return 0 if found and parameters is not None else 2


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mode", choices=["publish", "listen", "graph"])
    parser.add_argument("name", help="topic prefix (publish), topic (listen) or node (graph)")
    parser.add_argument("--want-topic", default="")
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--duration", type=float, default=2.0)
    parser.add_argument("--wait-subscribers", type=float, default=20.0)
    parser.add_argument("--want", type=int, default=10)
    parser.add_argument("--rate-hz", type=float, default=100.0)
    args = parser.parse_args()
    rclpy.init()
    try:
        return {"publish": publish, "listen": listen, "graph": graph}[args.mode](args)
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
