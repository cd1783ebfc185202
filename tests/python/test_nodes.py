"""The three nodes over DDS, watched, driven and replaced by real rclpy (Kilted, Fast DDS)."""

import math
import time

import pytest
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from wagon_analysis.names import (
    ACTUATOR_FORCE,
    ACTUATOR_FORCE_COMMAND,
    BODY_NAMES,
    BOGIE_ACCELEROMETER,
    CLOCK,
    COACH_ACCELEROMETER,
    PAPER_GAINS,
    PID_CONTROLLER,
    RIDE_COMFORT,
    TOPICS,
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


def collect(peer, topic, msg_type, into):
    return peer.node.create_subscription(msg_type, topic, lambda m: into.append(m), reliable())


def start_all(tmp_path, peer, scenario, plant_extra=None):
    """Track and controller first; the plant once rclpy has discovered their publishers, so that
    rclpy hears every answer from step 0 on (as `wagon run` does with its monitor)."""
    track, plant, pid = node_params(scenario)
    plant.update(plant_extra or {})
    nodes = [NodeProcess(TRACK_INPUT, track, tmp_path, peer.domain)]
    topics = [TRACK_IRREGULARITY]
    if pid is not None:
        nodes.append(NodeProcess(PID_CONTROLLER, pid, tmp_path, peer.domain))
        topics.append(ACTUATOR_FORCE_COMMAND)
    try:
        peer.wait_for_publishers({t: 1 for t in topics}, DISCOVERY_S, nodes)
    except AssertionError:
        stop(nodes)
        raise
    peer.spin_until(lambda: False, 0.3)
    plant_node = NodeProcess(WAGON_PLANT, plant, tmp_path, peer.domain)
    return plant_node, nodes


def stop(nodes):
    return [n.terminate() for n in nodes]


def test_rclpy_sees_the_graph_and_receives_every_topic(peer, tmp_path):
    scenario = short_paper_scenario(duration=1.0)
    expected = simulate_trace(scenario, tmp_path)
    got = {name: [] for name in ["clock", "state", "coach", "bogie", "force", "rails", "command"]}
    # /clock as a ROS 2 tool follows it, and every other topic reliably with a deep history.
    peer.node.create_subscription(Clock, CLOCK, lambda m: got["clock"].append(m), reliable())
    collect(peer, WAGON_STATE, JointState, got["state"])
    collect(peer, COACH_ACCELEROMETER, Imu, got["coach"])
    collect(peer, BOGIE_ACCELEROMETER, Imu, got["bogie"])
    collect(peer, ACTUATOR_FORCE, WrenchStamped, got["force"])
    collect(peer, TRACK_IRREGULARITY, JointState, got["rails"])
    collect(peer, ACTUATOR_FORCE_COMMAND, WrenchStamped, got["command"])
    # The plant starts once rclpy and the controller both follow /wagon/state.
    plant, others = start_all(tmp_path, peer, scenario, {"wait_for_subscribers": 2})
    try:
        names = set()

        def graph_complete():
            names.update(n for n, _ in peer.node.get_node_names_and_namespaces())
            return {TRACK_INPUT, WAGON_PLANT, PID_CONTROLLER} <= names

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

    for topic in TOPICS:
        if topic != RIDE_COMFORT:  # the comfort monitor is not one of these nodes
            assert types[topic] == [TOPICS[topic]], topic

    # Every step once (a re-sent step carries the same content), stamped with sim time k·1 ms.
    state = {stamp_ns(m.header): m for m in got["state"]}
    assert sorted(state) == [k * PERIOD_NS for k in range(len(expected))]
    for k, row in enumerate(expected):
        m = state[k * PERIOD_NS]
        assert list(m.name) == list(BODY_NAMES)
        for i, body in enumerate(BODY_NAMES):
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
        assert list(rails[t].name) == list(WHEEL_NAMES)
        assert list(rails[t].position) == [float(row[f"rail_{w[-2:]}"]) for w in WHEEL_NAMES]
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
        (WAGON_PLANT, "coach_mass", double("coach_mass", 30000.0), double("coach_mass", -1.0)),
        (PID_CONTROLLER, "kp", double("kp", 100.0), double("kp", math.nan)),
        (TRACK_INPUT, "kind", string("kind", "sine"), string("kind", "zigzag")),
    ],
)
def test_parameters_through_the_standard_services(peer, tmp_path, node, name, good, bad):
    scenario = short_paper_scenario(duration=0.0 if node != WAGON_PLANT else 1.0)
    track, plant, pid = node_params(scenario)
    # The plant waits for a subscriber that never comes, so it stays up for the parameter calls.
    params = {TRACK_INPUT: track, PID_CONTROLLER: pid, WAGON_PLANT: dict(plant, wait_for_subscribers=5)}[node]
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
    rails_pub = peer.node.create_publisher(JointState, TRACK_IRREGULARITY, reliable(100))
    steps = scenario["track"]["step_times"]
    amps = scenario["track"]["amplitudes"]
    states = []
    collect(peer, WAGON_STATE, JointState, states)

    def answer(clock):
        t = clock.clock.sec + clock.clock.nanosec / 1e9
        msg = JointState()
        msg.header.stamp = clock.clock
        msg.header.frame_id = "track"
        msg.name = list(WHEEL_NAMES)
        msg.position = [a if t >= s else 0.0 for s, a in zip(steps, amps, strict=True)]
        rails_pub.publish(msg)

    peer.node.create_subscription(Clock, CLOCK, answer, reliable())
    _, plant, _ = node_params(scenario)
    proc = NodeProcess(WAGON_PLANT, dict(plant, wait_for_subscribers=1), tmp_path, peer.domain)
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
    cmd_pub = peer.node.create_publisher(WrenchStamped, ACTUATOR_FORCE_COMMAND, reliable(100))
    kp, ki, kd = PAPER_GAINS
    gain = 2 * 60e3
    dt = 1e-3
    s = {"v": 0.0, "x": 0.0, "a": None, "i": 0.0, "e": None, "last": -1, "u": 0.0}
    states = []
    collect(peer, WAGON_STATE, JointState, states)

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

    peer.node.create_subscription(Imu, COACH_ACCELEROMETER, control, reliable())
    track, plant, _ = node_params(scenario)
    others = [NodeProcess(TRACK_INPUT, track, tmp_path, peer.domain)]
    proc = NodeProcess(WAGON_PLANT, dict(plant, wait_for_subscribers=1), tmp_path, peer.domain)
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
        collect(peer, WAGON_STATE, JointState, states)
        assert peer.spin_until(lambda: len(states) > 50, 60), plant.output()
        pid = next(n for n in others if n.name == PID_CONTROLLER)
        pid.proc.kill()
        killed = time.monotonic()
        code = plant.wait(15)
        took = time.monotonic() - killed
    finally:
        stop(others + [plant])
    assert code != 0
    text = plant.output()
    assert ACTUATOR_FORCE_COMMAND in text and f"/{PID_CONTROLLER}" in text, text
    assert took < 2.0 + 3.0, took


def test_nodes_on_another_domain_are_invisible(peer, tmp_path):
    other = new_domain()
    _, plant, _ = node_params(short_paper_scenario(duration=1.0))
    proc = NodeProcess(WAGON_PLANT, dict(plant, wait_for_subscribers=5), tmp_path, other)
    try:
        seen = set()

        def look():
            seen.update(n for n, _ in peer.node.get_node_names_and_namespaces())
            return WAGON_PLANT in seen

        assert not peer.spin_until(look, 4), "a node on another ROS_DOMAIN_ID is visible"
        same = Rclpy(other, name="same_domain_peer")
        try:
            names = set()
            assert same.spin_until(
                lambda: names.update(n for n, _ in same.node.get_node_names_and_namespaces()) or WAGON_PLANT in names,
                20,
            ), names
        finally:
            same.close()
    finally:
        proc.terminate()
