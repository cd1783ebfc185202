"""Security (issue 6, item 7): what ROS_DOMAIN_ID separates, and what it does not.

DDS without DDS Security authenticates nobody: any participant on the same domain and network can
publish on the plant's input topics. These tests show both sides with a forger in rclpy that does
its worst (answers every /clock it hears with a forged rail height and force command for that
very step, and floods forged ones for every step of the run blindly):

* on another ROS_DOMAIN_ID it hears no /clock at all, and a lockstep run next to it is the clean
  run, every state bit for bit `wagon simulate`'s, with no message refused by the plant;
* on the same domain (the control, so that the first test can fail) its messages reach the plant:
  the run is no longer the clean one, or the plant refused the forgeries (counted on /diagnostics).

(That the nodes of another domain cannot be *seen* is test_nodes.py's
test_nodes_on_another_domain_are_invisible; another host with the localhost setting is
launch_scripts/tests/dds_run.rs, localhost_only_nodes_are_invisible_from_another_host.)
"""

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from wagon_analysis.names import (
    ACTUATOR_FORCE_COMMAND,
    BODY_NAMES,
    CLOCK,
    DIAGNOSTICS,
    PID_CONTROLLER,
    TRACK_INPUT,
    TRACK_IRREGULARITY,
    WAGON_PLANT,
    WAGON_STATE,
    WHEEL_NAMES,
)
from wagon_testlib import (
    DISCOVERY_S,
    PERIOD_NS,
    NodeProcess,
    Rclpy,
    new_domain,
    node_params,
    reliable,
    short_paper_scenario,
    simulate_trace,
    stamp_ns,
)


def stamped(msg, ns):
    msg.header.stamp.sec = ns // 1_000_000_000
    msg.header.stamp.nanosec = ns % 1_000_000_000
    return msg


def forged_command(ns):
    m = stamped(WrenchStamped(), ns)
    m.header.frame_id = "coach"
    m.wrench.force.z = 5.0e5
    return m


def forged_rails(ns):
    m = stamped(JointState(), ns)
    m.header.frame_id = "track"
    m.name = list(WHEEL_NAMES)
    m.position = [0.3] * 4
    return m


class Forger:
    """An rclpy node that forges the plant's inputs on its domain."""

    def __init__(self, domain, steps):
        self.peer = Rclpy(domain, name="forger")
        node = self.peer.node
        self.commands = node.create_publisher(WrenchStamped, ACTUATOR_FORCE_COMMAND, reliable(1000))
        self.rails = node.create_publisher(JointState, TRACK_IRREGULARITY, reliable(1000))
        self.heard = 0
        self.steps = steps
        self.next_blind = 0
        node.create_subscription(Clock, CLOCK, self.answer, reliable(1000))

    def send(self, publisher, msg):
        """Publish, or drop when the reliable writer stays full (a flood outruns the plant)."""
        try:
            publisher.publish(msg)
        except Exception as e:  # rclpy's RCLError: "cannot publish data" on a full writer
            if "publish" not in str(e):
                raise

    def answer(self, clock):
        self.heard += 1
        t = clock.clock.sec * 1_000_000_000 + clock.clock.nanosec
        self.send(self.commands, forged_command(t))
        self.send(self.rails, forged_rails(t))

    def flood(self, n=10):
        """Forged inputs for the next n steps of the run, cycling, without having heard anything."""
        for _ in range(n):
            t = self.next_blind * PERIOD_NS
            self.send(self.commands, forged_command(t))
            self.send(self.rails, forged_rails(t))
            self.next_blind = (self.next_blind + 1) % (self.steps + 1)

    def spin(self):
        self.peer.executor.spin_once(timeout_sec=0.001)
        self.flood()


def run_next_to_forger(tmp_path, same_domain):
    """A lockstep run (three Rust nodes, rclpy collecting /wagon/state) with the forger on the same
    or another domain. Returns (states by stamp, the plant's refused-input counts, clocks the
    forger heard, the nodes publishing force commands, the plant's log, the expected rows)."""
    domain = new_domain()
    scenario = short_paper_scenario(duration=1.0)
    expected = simulate_trace(scenario, tmp_path)
    steps = len(expected) - 1
    collector = Rclpy(domain, name="collector")
    forger = Forger(domain if same_domain else new_domain(), steps)
    states = {}

    def on_state(m):
        states.setdefault(stamp_ns(m.header), m)  # the first message of a stamp

    collector.node.create_subscription(JointState, WAGON_STATE, on_state, reliable())
    refused = {}

    def on_diagnostics(msg):
        for s in msg.status:
            if s.name == f"/{WAGON_PLANT}: refused input":
                refused.clear()
                refused.update({kv.key: int(kv.value) for kv in s.values})

    collector.node.create_subscription(DiagnosticArray, DIAGNOSTICS, on_diagnostics, reliable(100))

    def spin_until(done, timeout):
        return collector.spin_until(done, timeout, also=forger.spin)

    track, plant, pid = node_params(scenario)
    nodes = [
        NodeProcess(TRACK_INPUT, track, tmp_path, domain),
        NodeProcess(PID_CONTROLLER, pid, tmp_path, domain),
    ]
    try:
        # The forger's publishers are matched (same domain) or not (another) before the run.
        wanted = 2 if same_domain else 1
        collector.wait_for_publishers({ACTUATOR_FORCE_COMMAND: wanted, TRACK_IRREGULARITY: wanted},
                                      DISCOVERY_S, nodes, also=forger.spin)
        spin_until(lambda: False, 2.0)
        # By node name: a node restarted by wait_for_publishers may leave its old participant's
        # endpoint in the graph until its lease ends, so a count would see three.
        others = {i.node_name for i in collector.node.get_publishers_info_by_topic(ACTUATOR_FORCE_COMMAND)}
        proc = NodeProcess(WAGON_PLANT, dict(plant, wait_for_subscribers=2), tmp_path, domain)
        nodes.append(proc)
        assert spin_until(lambda: proc.proc.poll() is not None, 180), proc.output()
        assert proc.proc.returncode == 0, proc.output()
        # The final /diagnostics (published at the end) and the last states.
        spin_until(lambda: len(states) > steps and "total" in refused, 5)
        spin_until(lambda: False, 0.5)
        log = proc.output()
    finally:
        for n in nodes:
            n.terminate()
        forger.peer.close()
        collector.close()
    return states, refused, forger.heard, others, log, expected


def differs(states, expected):
    """Steps whose state is missing or not bit for bit the in-process one."""
    bad = []
    for k, row in enumerate(expected):
        m = states.get(k * PERIOD_NS)
        if m is None or list(m.name) != list(BODY_NAMES):
            bad.append(k)
            continue
        if any(m.position[i] != float(row[f"x_{b}"]) or m.velocity[i] != float(row[f"v_{b}"])
               for i, b in enumerate(BODY_NAMES)):
            bad.append(k)
    return bad


def test_forged_commands_from_another_domain_have_no_effect(tmp_path):
    states, refused, heard, publishers, log, expected = run_next_to_forger(tmp_path, same_domain=False)
    assert heard == 0, f"the forger on another domain heard {heard} /clock messages"
    assert publishers and "forger" not in publishers, f"/actuator/force_command publishers: {publishers}"
    assert "total" in refused, f"no /diagnostics from the plant: {log}"
    assert refused["total"] == 0, (refused, log)
    bad = differs(states, expected)
    assert not bad, f"{len(bad)} steps differ from wagon simulate, the first {bad[:5]}"


def test_forged_commands_on_the_same_domain_reach_the_plant(tmp_path):
    """The control: with nothing but the domain between them, the forger gets through."""
    states, refused, heard, publishers, log, expected = run_next_to_forger(tmp_path, same_domain=True)
    assert heard > 0
    assert "forger" in publishers, publishers
    bad = differs(states, expected)
    assert bad or refused.get("total", 0) > 0, (refused, log)
    print(f"same domain: {len(bad)} of {len(expected)} steps changed by the forger; plant refused {refused}")
