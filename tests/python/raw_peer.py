#!/usr/bin/env python3
"""A stock rclpy peer for the wagon_ros::raw interop tests (wagon_ros/tests/raw_interop.rs).

Run only inside a private network namespace (the Rust test refuses to start otherwise).
Every mode ends by itself after --timeout seconds. Output is JSON lines on stdout.

  talk PREFIX          publish std_msgs/String "hello N" (+ N % 4 "!") on PREFIX/chatter and
                       a sensor_msgs/JointState (frame "joint N" + N % 4 "!") on PREFIX/joints
                       every 100 ms (default QoS: reliable, volatile, depth 10); print
                       {"ready": true}, then per message {"topic", "key" (data / frame_id),
                       "stamp_ns" (the clock at publish)}
  rawsub PREFIX        as `ros2 bag record` takes messages: raw (serialized) subscriptions to
                       PREFIX/chatter and PREFIX/joints; print {"ready": true}, then per
                       message {"topic", "key", "hex" (the bytes rmw hands over)}
  listen TOPIC         subscribe std_msgs/String on TOPIC (reliable, depth 10); print
                       {"ready": true}, then {"data": ...} per new distinct message; exit 0
                       after --want distinct messages (exit 2 on timeout)
  offer PREFIX         publish std_msgs/String on PREFIX/best_effort (best effort, volatile,
                       depth 3) and on PREFIX/reliable7 (reliable, transient local, depth 7,
                       deadline 1.5 s, lifespan 2.25 s, automatic liveliness, lease 3 s)
  pubinfo TOPIC...     as rosbag2 sees publishers: wait until every TOPIC has a publisher,
                       print {TOPIC: [{node, namespace, type, type_hash, qos}]}
  nodeinfo NODE TOPIC  as `ros2 node info` does: watch node NODE (fully qualified) until it
                       lists a subscription on TOPIC; print {"found", "subscriptions",
                       "publishers"}
"""

import argparse
import json
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String


def emit(obj):
    print(json.dumps(obj), flush=True)


def spin_until(node, done, timeout):
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    return done()


def talk(args):
    node = Node("wagon_raw_talker")
    chatter_topic = args.prefix + "/chatter"
    joints_topic = args.prefix + "/joints"
    chatter = node.create_publisher(String, chatter_topic, 10)
    joints = node.create_publisher(JointState, joints_topic, 10)
    emit({"ready": True})
    deadline = time.monotonic() + args.timeout
    n = 0
    while time.monotonic() < deadline:
        # Lengths vary with n, so CDR bodies end on every alignment.
        s = String()
        s.data = f"hello {n}" + "!" * (n % 4)
        chatter.publish(s)
        emit({"topic": chatter_topic, "key": s.data,
              "stamp_ns": node.get_clock().now().nanoseconds})
        js = JointState()
        now = node.get_clock().now()
        js.header.stamp = now.to_msg()
        js.header.frame_id = f"joint {n}" + "!" * (n % 4)
        js.name = ["coach", "bogie"]
        js.position = [0.5 * n, -1.25]
        js.velocity = [float(n)]
        joints.publish(js)
        emit({"topic": joints_topic, "key": js.header.frame_id, "stamp_ns": now.nanoseconds})
        n += 1
        tick = time.monotonic() + 0.1
        while time.monotonic() < tick:
            rclpy.spin_once(node, timeout_sec=max(0.0, tick - time.monotonic()))
    return 0


def rawsub(args):
    node = Node("wagon_raw_rawsub")
    chatter_topic = args.prefix + "/chatter"
    joints_topic = args.prefix + "/joints"
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)

    def cb(topic, ty):
        def f(b):
            m = deserialize_message(b, ty)
            key = m.data if ty is String else m.header.frame_id
            emit({"topic": topic, "key": key, "hex": bytes(b).hex()})
        return f

    node.create_subscription(String, chatter_topic, cb(chatter_topic, String), qos, raw=True)
    node.create_subscription(JointState, joints_topic, cb(joints_topic, JointState), qos,
                             raw=True)
    emit({"ready": True})
    spin_until(node, lambda: False, args.timeout)
    return 0


def listen(args):
    node = Node("wagon_raw_listener")
    seen = []

    def cb(msg):
        if msg.data not in seen:
            seen.append(msg.data)
            emit({"data": msg.data})

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    node.create_subscription(String, args.topic, cb, qos)
    emit({"ready": True})
    ok = spin_until(node, lambda: len(seen) >= args.want, args.timeout)
    return 0 if ok else 2


def offer(args):
    node = Node("wagon_raw_offerer")
    be = QoSProfile(depth=3, history=HistoryPolicy.KEEP_LAST,
                    reliability=ReliabilityPolicy.BEST_EFFORT,
                    durability=DurabilityPolicy.VOLATILE)
    rel = QoSProfile(depth=7, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     deadline=Duration(seconds=1, nanoseconds=500_000_000),
                     lifespan=Duration(seconds=2, nanoseconds=250_000_000),
                     liveliness=LivelinessPolicy.AUTOMATIC,
                     liveliness_lease_duration=Duration(seconds=3))
    p1 = node.create_publisher(String, args.prefix + "/best_effort", be)
    p2 = node.create_publisher(String, args.prefix + "/reliable7", rel)
    emit({"ready": True})
    deadline = time.monotonic() + args.timeout
    while time.monotonic() < deadline:
        s = String()
        s.data = "offer"
        p1.publish(s)
        p2.publish(s)
        rclpy.spin_once(node, timeout_sec=0.1)
    return 0


def qos_json(q):
    return {
        "history": int(q.history),
        "depth": q.depth,
        "reliability": int(q.reliability),
        "durability": int(q.durability),
        "deadline_ns": q.deadline.nanoseconds,
        "lifespan_ns": q.lifespan.nanoseconds,
        "liveliness": int(q.liveliness),
        "lease_ns": q.liveliness_lease_duration.nanoseconds,
    }


def pubinfo(args):
    node = Node("wagon_raw_pubinfo")
    infos = {}

    def look():
        for t in args.topics:
            infos[t] = node.get_publishers_info_by_topic(t)
        return all(infos[t] for t in args.topics)

    spin_until(node, look, args.timeout)
    out = {}
    for t in args.topics:
        out[t] = []
        for i in infos.get(t, []):
            h = i.topic_type_hash
            out[t].append({
                "node": i.node_name,
                "namespace": i.node_namespace,
                "type": i.topic_type,
                "type_hash": f"RIHS{h.version:02d}_{bytes(h.value).hex()}",
                "qos": qos_json(i.qos_profile),
            })
    emit(out)
    return 0


def nodeinfo(args):
    node = Node("wagon_raw_nodeinfo")
    ns, _, name = args.node.rpartition("/")
    ns = ns or "/"
    state = {"found": False, "subscriptions": [], "publishers": []}

    def look():
        try:
            subs = node.get_subscriber_names_and_types_by_node(name, ns)
            pubs = node.get_publisher_names_and_types_by_node(name, ns)
        except Exception:  # node not (yet) known
            return False
        state["subscriptions"] = sorted(t for t, _ in subs)
        state["publishers"] = sorted(t for t, _ in pubs)
        state["found"] = args.topic in state["subscriptions"]
        return state["found"]

    spin_until(node, look, args.timeout)
    emit(state)
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--timeout", type=float, default=30.0)
    sub = p.add_subparsers(dest="mode", required=True)
    sub.add_parser("talk").add_argument("prefix")
    sub.add_parser("rawsub").add_argument("prefix")
    li = sub.add_parser("listen")
    li.add_argument("topic")
    li.add_argument("--want", type=int, default=1)
    sub.add_parser("offer").add_argument("prefix")
    sub.add_parser("pubinfo").add_argument("topics", nargs="+")
    ni = sub.add_parser("nodeinfo")
    ni.add_argument("node")
    ni.add_argument("topic")
    args = p.parse_args()
    rclpy.init()
    try:
        modes = {"talk": talk, "rawsub": rawsub, "listen": listen, "offer": offer, "pubinfo": pubinfo,
                 "nodeinfo": nodeinfo}
        return modes[args.mode](args)
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
