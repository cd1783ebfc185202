"""The three nodes over DDS, watched, driven and replaced by real rclpy (Kilted, Fast DDS)."""

import math
import time

import pytest
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from wagon_testlib import (
    NodeProcess,
    Rclpy,
    new_domain,
    node_params,
    reliable,
    short_paper_scenario,
    simulate_trace,
    stamp_ns,
)

BODIES = ["coach", "bogie", "wheel_11", "wheel_12", "wheel_21", "wheel_22"]
WHEELS = ["wheel_11", "wheel_12", "wheel_21", "wheel_22"]
PERIOD_NS = 1_000_000


@pytest.fixture
def peer():
    domain = new_domain()
    p = Rclpy(domain)
    p.domain = domain
    yield p
    p.close()


def collect(peer, topic, msg_type, into):
    return peer.node.create_subscription(msg_type, topic, lambda m: into.append(m), reliable())


DISCOVERY_S = 90


def start_all(tmp_path, peer, scenario, plant_extra=None):
    """Track and controller first; the plant once rclpy has discovered their publishers, so that
    rclpy hears every answer from step 0 on (as `wagon run` does with its monitor)."""
    track, plant, pid = node_params(scenario)
    plant.update(plant_extra or {})
    nodes = [NodeProcess("track_input", track, tmp_path, peer.domain)]
    topics = ["/track/irregularity"]
    if pid is not None:
        nodes.append(NodeProcess("pid_controller", pid, tmp_path, peer.domain))
        topics.append("/actuator/force_command")
    # Discovery normally takes well under a second; on a loaded machine 30 s was not always
    # enough in CI (the cause was not found).
    try:
        peer.wait_for_publishers({t: 1 for t in topics}, DISCOVERY_S, nodes)
    except AssertionError:
        stop(nodes)
        raise
    peer.spin_until(lambda: False, 0.3)
    plant_node = NodeProcess("wagon_plant", plant, tmp_path, peer.domain)
    return plant_node, nodes


def stop(nodes):
    return [n.terminate() for n in nodes]


def test_rclpy_sees_the_graph_and_receives_every_topic(peer, tmp_path):
    scenario = short_paper_scenario(duration=1.0)
    expected = simulate_trace(scenario, tmp_path)
    got = {name: [] for name in ["clock", "state", "coach", "bogie", "force", "rails", "command"]}
    # /clock as a ROS 2 tool follows it, and every other topic reliably with a deep history.
    peer.node.create_subscription(Clock, "/clock", lambda m: got["clock"].append(m), reliable())
    collect(peer, "/wagon/state", JointState, got["state"])
    collect(peer, "/coach/accelerometer", Imu, got["coach"])
    collect(peer, "/bogie/accelerometer", Imu, got["bogie"])
    collect(peer, "/actuator/force", WrenchStamped, got["force"])
    collect(peer, "/track/irregularity", JointState, got["rails"])
    collect(peer, "/actuator/force_command", WrenchStamped, got["command"])
    # The plant starts once rclpy and the controller both follow /wagon/state.
    plant, others = start_all(tmp_path, peer, scenario, {"wait_for_subscribers": 2})
    try:
        names = set()

        def graph_complete():
            names.update(n for n, _ in peer.node.get_node_names_and_namespaces())
            return {"track_input", "wagon_plant", "pid_controller"} <= names

        assert peer.spin_until(graph_complete, 30), f"nodes seen: {names}"
        steps = len(expected)
        assert peer.spin_until(lambda: len(got["state"]) >= steps and len(got["command"]) >= steps - 1, 60), (
            {k: len(v) for k, v in got.items()},
            plant.output(),
        )
        types = dict(peer.node.get_topic_names_and_types())
        assert plant.wait(10) == 0, plant.output()
    finally:
        stop(others + [plant])

    assert types["/clock"] == ["rosgraph_msgs/msg/Clock"]
    assert types["/wagon/state"] == ["sensor_msgs/msg/JointState"]
    assert types["/track/irregularity"] == ["sensor_msgs/msg/JointState"]
    assert types["/coach/accelerometer"] == ["sensor_msgs/msg/Imu"]
    assert types["/bogie/accelerometer"] == ["sensor_msgs/msg/Imu"]
    assert types["/actuator/force_command"] == ["geometry_msgs/msg/WrenchStamped"]
    assert types["/actuator/force"] == ["geometry_msgs/msg/WrenchStamped"]

    # Every step once (a re-sent step carries the same content), stamped with sim time k·1 ms.
    state = {stamp_ns(m.header): m for m in got["state"]}
    assert sorted(state) == [k * PERIOD_NS for k in range(len(expected))]
    for k, row in enumerate(expected):
        m = state[k * PERIOD_NS]
        assert list(m.name) == BODIES
        for i, body in enumerate(BODIES):
            assert m.position[i] == float(row[f"x_{body}"]), (k, body)
            assert m.velocity[i] == float(row[f"v_{body}"]), (k, body)
    coach = {stamp_ns(m.header): m for m in got["coach"]}
    bogie = {stamp_ns(m.header): m for m in got["bogie"]}
    rails = {stamp_ns(m.header): m for m in got["rails"]}
    command = {stamp_ns(m.header): m for m in got["command"]}
    force = {stamp_ns(m.header): m for m in got["force"]}
    for k, row in enumerate(expected[:-1]):
        t = k * PERIOD_NS
        assert coach[t].linear_acceleration.z == float(row["a_coach"])
        assert bogie[t].linear_acceleration.z == float(row["a_bogie"])
        assert coach[t].orientation_covariance[0] == -1.0
        assert list(rails[t].name) == WHEELS
        assert list(rails[t].position) == [float(row[f"rail_{w[-2:]}"]) for w in WHEELS]
        assert command[t].wrench.force.z == float(row["force_command"])
        assert force[t].wrench.force.z == float(row["applied_force"])
    clocks = sorted({m.clock.sec * 1_000_000_000 + m.clock.nanosec for m in got["clock"]})
    assert clocks == sorted(state)


def param_client(peer, node, srv_type, name):
    client = peer.node.create_client(srv_type, f"/{node}/{name}")
    assert peer.spin_until(lambda: client.service_is_ready(), 20), f"/{node}/{name} not available"
    return client


def call(peer, client, request):
    future = client.call_async(request)
    assert peer.spin_until(future.done, 10), "no answer"
    return future.result()


def double(name, value):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))


def string(name, value):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value))


@pytest.mark.parametrize(
    "node, name, good, bad",
    [
        ("wagon_plant", "coach_mass", double("coach_mass", 30000.0), double("coach_mass", -1.0)),
        ("pid_controller", "kp", double("kp", 100.0), double("kp", math.nan)),
        ("track_input", "kind", string("kind", "sine"), string("kind", "zigzag")),
    ],
)
def test_parameters_through_the_standard_services(peer, tmp_path, node, name, good, bad):
    scenario = short_paper_scenario(duration=0.0 if node != "wagon_plant" else 1.0)
    track, plant, pid = node_params(scenario)
    # The plant waits for a subscriber that never comes, so it stays up for the parameter calls.
    params = {"track_input": track, "pid_controller": pid, "wagon_plant": dict(plant, wait_for_subscribers=5)}[node]
    proc = NodeProcess(node, params, tmp_path, peer.domain)
    try:
        listed = call(peer, param_client(peer, node, ListParameters, "list_parameters"), ListParameters.Request())
        assert name in listed.result.names and "use_sim_time" in listed.result.names
        getter = param_client(peer, node, GetParameters, "get_parameters")
        before = call(peer, getter, GetParameters.Request(names=[name])).values[0]
        setter = param_client(peer, node, SetParameters, "set_parameters")
        ok = call(peer, setter, SetParameters.Request(parameters=[good])).results[0]
        assert ok.successful, ok.reason
        refused = call(peer, setter, SetParameters.Request(parameters=[bad])).results[0]
        assert not refused.successful
        assert refused.reason, "a refusal says why"
        after = call(peer, getter, GetParameters.Request(names=[name])).values[0]
        # The good value stuck, the bad one did not.
        assert after.type == good.value.type
        assert (after.double_value, after.string_value) == (good.value.double_value, good.value.string_value)
        assert before != after
        assert proc.proc.poll() is None, proc.output()
    finally:
        proc.terminate()


def test_rclpy_track_drives_the_plant_without_the_track_node(peer, tmp_path):
    """rclpy answers each /clock tick with rail heights, as track_input would."""
    scenario = short_paper_scenario(duration=0.5, coupling="passive")
    expected = simulate_trace(scenario, tmp_path)
    rails_pub = peer.node.create_publisher(JointState, "/track/irregularity", reliable(100))
    steps = scenario["track"]["step_times"]
    amps = scenario["track"]["amplitudes"]
    states = []
    collect(peer, "/wagon/state", JointState, states)

    def answer(clock):
        t = clock.clock.sec + clock.clock.nanosec / 1e9
        msg = JointState()
        msg.header.stamp = clock.clock
        msg.header.frame_id = "track"
        msg.name = WHEELS
        msg.position = [a if t >= s else 0.0 for s, a in zip(steps, amps)]
        rails_pub.publish(msg)

    peer.node.create_subscription(Clock, "/clock", answer, reliable())
    _, plant, _ = node_params(scenario)
    proc = NodeProcess("wagon_plant", dict(plant, wait_for_subscribers=1), tmp_path, peer.domain)
    try:
        assert peer.spin_until(lambda: proc.proc.poll() is not None, 90), proc.output()
        assert proc.proc.returncode == 0, proc.output()
        peer.spin_until(lambda: len(states) >= len(expected), 5)
    finally:
        proc.terminate()
    by_stamp = {stamp_ns(m.header): m for m in states}
    for k, row in enumerate(expected):
        assert by_stamp[k * PERIOD_NS].position[0] == float(row["x_coach"]), k


def test_rclpy_pid_closes_the_loop_without_the_rust_controller(peer, tmp_path):
    """A PID written in rclpy, fed by the coach accelerometer, replaces pid_controller."""
    scenario = short_paper_scenario(duration=1.0)
    passive = simulate_trace(short_paper_scenario(duration=1.0, coupling="passive"), tmp_path / "p")
    cmd_pub = peer.node.create_publisher(WrenchStamped, "/actuator/force_command", reliable(100))
    kp, ki, kd = 269.4, 4397.47, 4.1263
    gain = 2 * 60e3
    dt = 1e-3
    s = {"v": 0.0, "x": 0.0, "a": None, "i": 0.0, "e": None, "last": -1, "u": 0.0}
    states = []
    collect(peer, "/wagon/state", JointState, states)

    def control(imu):
        t = stamp_ns(imu.header)
        if t <= s["last"]:
            if t == s["last"]:
                cmd_pub.publish(command(imu, s["u"]))
            return
        a = imu.linear_acceleration.z
        if s["a"] is not None:
            v = s["v"] + 0.5 * dt * (s["a"] + a)
            s["x"] += 0.5 * dt * (s["v"] + v)
            s["v"] = v
        s["a"] = a
        e = 0.0 - s["x"]
        s["i"] += ki * e * dt
        d = 0.0 if s["e"] is None else (e - s["e"]) / dt
        s["e"] = e
        s["u"] = gain * (kp * e + s["i"] + kd * d)
        s["last"] = t
        cmd_pub.publish(command(imu, s["u"]))

    def command(imu, force):
        msg = WrenchStamped()
        msg.header.stamp = imu.header.stamp
        msg.header.frame_id = "coach"
        msg.wrench.force.z = force
        return msg

    peer.node.create_subscription(Imu, "/coach/accelerometer", control, reliable())
    track, plant, _ = node_params(scenario)
    others = [NodeProcess("track_input", track, tmp_path, peer.domain)]
    proc = NodeProcess("wagon_plant", dict(plant, wait_for_subscribers=1), tmp_path, peer.domain)
    try:
        assert peer.spin_until(lambda: proc.proc.poll() is not None, 120), proc.output()
        assert proc.proc.returncode == 0, proc.output()
        peer.spin_until(lambda: len(states) > 1000, 5)
    finally:
        stop(others + [proc])
    peak = max(abs(m.position[0]) for m in states)
    passive_peak = max(abs(float(r["x_coach"])) for r in passive)
    assert len(states) == 1001
    assert peak < 0.5 * passive_peak, (peak, passive_peak)


def test_plant_stops_with_a_clear_error_when_the_controller_dies(peer, tmp_path):
    scenario = short_paper_scenario(duration=20.0)
    plant, others = start_all(tmp_path, peer, scenario, {"peer_timeout": 2.0})
    try:
        states = []
        collect(peer, "/wagon/state", JointState, states)
        assert peer.spin_until(lambda: len(states) > 50, 60), plant.output()
        pid = next(n for n in others if n.name == "pid_controller")
        pid.proc.kill()
        killed = time.monotonic()
        code = plant.wait(15)
        took = time.monotonic() - killed
    finally:
        stop(others + [plant])
    assert code != 0
    text = plant.output()
    assert "/actuator/force_command" in text and "/pid_controller" in text, text
    assert took < 2.0 + 3.0, took


def test_nodes_on_another_domain_are_invisible(peer, tmp_path):
    other = new_domain()
    _, plant, _ = node_params(short_paper_scenario(duration=1.0))
    proc = NodeProcess("wagon_plant", dict(plant, wait_for_subscribers=5), tmp_path, other)
    try:
        seen = set()

        def look():
            seen.update(n for n, _ in peer.node.get_node_names_and_namespaces())
            return "wagon_plant" in seen

        assert not peer.spin_until(look, 4), "a node on another ROS_DOMAIN_ID is visible"
        same = Rclpy(other, name="same_domain_peer")
        try:
            names = set()
            assert same.spin_until(
                lambda: names.update(n for n, _ in same.node.get_node_names_and_namespaces()) or "wagon_plant" in names,
                20,
            ), names
        finally:
            same.close()
    finally:
        proc.terminate()
