"""Bad messages on the wire (issue 6, item 3), published from real rclpy during lockstep runs.

Each test checks that the run's result is the clean one (every state equals `wagon simulate`'s, bit
for bit), that each refusal was warned about in the node's log (once per topic and reason within a
second: throttled), and that the counts on /diagnostics are exactly the faults injected.
"""

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from wagon_analysis.names import (
    ACTUATOR_FORCE_COMMAND,
    BODY_NAMES,
    CLOCK,
    COACH_ACCELEROMETER,
    DIAGNOSTICS,
    PID_CONTROLLER,
    TRACK_INPUT,
    TRACK_IRREGULARITY,
    WAGON_PLANT,
    WAGON_STATE,
    WHEEL_NAMES,
)
from wagon_testlib import (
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

INJECT_AT_NS = 200 * PERIOD_NS


def set_stamp(msg, ns):
    msg.header.stamp.sec = ns // 1_000_000_000
    msg.header.stamp.nanosec = ns % 1_000_000_000
    return msg


def rails(ns, names=WHEEL_NAMES, position=None, heights=None):
    m = JointState()
    set_stamp(m, ns)
    m.header.frame_id = "track"
    m.name = list(names)
    m.position = list(position if position is not None else heights)
    return m


def command(ns, force, sec=None, nanosec=None):
    m = WrenchStamped()
    set_stamp(m, ns)
    if sec is not None:
        m.header.stamp.sec = sec
    if nanosec is not None:
        m.header.stamp.nanosec = nanosec
    m.header.frame_id = "coach"
    m.wrench.force.z = force
    return m


def diagnostics_of(peer, node):
    """The latest `/diagnostics` status of `node` as {key: value}, kept up to date."""
    latest = {}

    def on(msg):
        for s in msg.status:
            if s.name == f"/{node}: refused input":
                latest.clear()
                latest.update({kv.key: kv.value for kv in s.values})
                latest["__level"] = s.level

    peer.node.create_subscription(DiagnosticArray, DIAGNOSTICS, on, reliable(100))
    return latest


def counts(d):
    return {k: int(v) for k, v in d.items() if not k.startswith("__")}


def clean_states(states):
    """The plant's own states by stamp (the test's forged /wagon/state messages left out)."""
    out = {}
    for m in states:
        ok = list(m.name) == list(BODY_NAMES) and len(m.position) == 6 and len(m.velocity) == 6
        if ok and all(math.isfinite(v) for v in list(m.position) + list(m.velocity)):
            out[stamp_ns(m.header)] = m
    return out


def assert_clean_run(states, expected):
    by_stamp = clean_states(states)
    assert sorted(by_stamp) == [k * PERIOD_NS for k in range(len(expected))]
    for k, row in enumerate(expected):
        m = by_stamp[k * PERIOD_NS]
        for i, body in enumerate(BODY_NAMES):
            assert m.position[i] == float(row[f"x_{body}"]), (k, body)
            assert m.velocity[i] == float(row[f"v_{body}"]), (k, body)


def warnings(log, topic, reason):
    return [line for line in log.splitlines() if f"refused a message on {topic} ({reason})" in line]


def test_plant_refuses_bad_rails_and_commands(tmp_path):
    """rclpy is the track (so its bad messages for step k reach the plant, in order, before the good
    one while the plant waits for step k) and forges force commands next to the Rust controller."""
    domain = new_domain()
    peer = Rclpy(domain)
    scenario = short_paper_scenario(duration=1.0)
    expected = simulate_trace(scenario, tmp_path)
    steps, amps = scenario["track"]["step_times"], scenario["track"]["amplitudes"]
    rails_pub = peer.node.create_publisher(JointState, TRACK_IRREGULARITY, reliable(100))
    cmd_pub = peer.node.create_publisher(WrenchStamped, ACTUATOR_FORCE_COMMAND, reliable(100))
    states = []
    peer.node.create_subscription(JointState, WAGON_STATE, states.append, reliable())
    diag = diagnostics_of(peer, WAGON_PLANT)
    injected = []

    def answer(clock):
        t = clock.clock.sec * 1_000_000_000 + clock.clock.nanosec
        good = [a if t / 1e9 >= s else 0.0 for s, a in zip(steps, amps, strict=True)]
        if t == INJECT_AT_NS and not injected:
            injected.append(t)
            bad = [
                rails(t, heights=[math.nan] + good[1:]),                   # right stamp, NaN
                rails(t, heights=good[:3] + [math.inf]),                   # right stamp, infinite
                rails(t, names=WHEEL_NAMES[:3], heights=good[:3]),         # a wheel missing
                rails(t, names=[*WHEEL_NAMES, "wheel_31"], heights=good + [0.0]),  # an extra wheel
                rails(t, names=WHEEL_NAMES, heights=good[:3]),             # 3 heights for 4 names
                rails(t + PERIOD_NS // 2, heights=good),                   # between two steps
                rails(t + 100_000 * PERIOD_NS, heights=good),              # a step far ahead
            ]
            bad_stamp = rails(t, heights=good)
            bad_stamp.header.stamp.nanosec = 1_500_000_000                 # not a time
            for m in bad + [bad_stamp]:
                rails_pub.publish(m)
            # Forged commands race with the controller's; each is refused whenever it arrives.
            for m in [
                command(t, math.nan),
                command(t, math.inf),
                command(t, -math.inf),
                command(t + PERIOD_NS // 2, 1.0),
                command(t, 1.0, sec=2**31 - 1),                            # the end of time
                command(t, 1.0, nanosec=2_000_000_000),
                command(t - 50 * PERIOD_NS, 1.0),                          # long answered
            ]:
                cmd_pub.publish(m)
        rails_pub.publish(rails(t, heights=good))
        if t == INJECT_AT_NS and len(injected) == 1:
            injected.append("after")
            rails_pub.publish(rails(t, heights=good))                      # a duplicate
            rails_pub.publish(rails(t - 50 * PERIOD_NS, heights=good))     # out of order

    peer.node.create_subscription(Clock, CLOCK, answer, reliable())
    _, plant, pid = node_params(scenario)
    controller = NodeProcess(PID_CONTROLLER, pid, tmp_path, domain)
    try:
        peer.wait_for_publishers({ACTUATOR_FORCE_COMMAND: 2}, 60, [controller])
        proc = NodeProcess(WAGON_PLANT, dict(plant, wait_for_subscribers=2), tmp_path, domain)
        try:
            assert peer.spin_until(lambda: proc.proc.poll() is not None, 120), proc.output()
            assert proc.proc.returncode == 0, proc.output()
            peer.spin_until(lambda: len(clean_states(states)) >= len(expected) and diag.get("total", "0") != "0", 5)
        finally:
            proc.terminate()
        log = proc.output()
    finally:
        controller.terminate()
        peer.close()

    assert injected, "step 200 never came"
    assert_clean_run(states, expected)
    want = {
        f"{TRACK_IRREGULARITY}: not_finite": 2,
        f"{TRACK_IRREGULARITY}: missing_joint": 1,
        f"{TRACK_IRREGULARITY}: extra_joint": 1,
        f"{TRACK_IRREGULARITY}: length_mismatch": 1,
        f"{TRACK_IRREGULARITY}: off_grid": 1,
        f"{TRACK_IRREGULARITY}: future": 1,
        f"{TRACK_IRREGULARITY}: bad_stamp": 1,
        f"{TRACK_IRREGULARITY}: duplicate": 1,
        f"{TRACK_IRREGULARITY}: out_of_order": 1,
        f"{ACTUATOR_FORCE_COMMAND}: not_finite": 3,
        f"{ACTUATOR_FORCE_COMMAND}: off_grid": 1,
        f"{ACTUATOR_FORCE_COMMAND}: future": 1,
        f"{ACTUATOR_FORCE_COMMAND}: bad_stamp": 1,
        f"{ACTUATOR_FORCE_COMMAND}: out_of_order": 1,
    }
    want["total"] = sum(want.values())
    assert counts(diag) == want, (diag, log)
    assert diag["__level"] == DiagnosticStatus.WARN
    for k in want:
        if k == "total":
            continue
        topic, reason = k.split(": ")
        lines = warnings(log, topic, reason)
        # Throttled: one line per topic and reason (the faults came within well under a second).
        assert len(lines) == 1, (k, lines, log)
    assert "wheel_31" in log and WHEEL_NAMES[3] in log  # the warnings say what was wrong
    assert "not reached yet" in log and "between steps" in log
    assert f"refused {want['total']} messages" in log


def test_track_and_controller_refuse_bad_clock_samples_and_states(tmp_path):
    """All three Rust nodes; rclpy forges /clock for the track, /coach/accelerometer and
    /wagon/state for the controller. A forged /clock that is a valid time is answered by the
    (stateless) track, and the plant refuses that answer: off the step grid."""
    domain = new_domain()
    peer = Rclpy(domain)
    # Nothing here holds the plant back: it steps with the Rust nodes while rclpy reads /clock
    # behind it, and the track's answer to the forged clock is refused only if the plant is still
    # stepping when it comes. The 1 s run of the other tests left too little room on a loaded
    # 2-core CI machine (the plant had finished, its count was 0); 4 s leaves 3.8 s of sim time.
    scenario = short_paper_scenario(duration=4.0)
    expected = simulate_trace(scenario, tmp_path)
    clock_pub = peer.node.create_publisher(Clock, CLOCK, reliable(100))
    imu_pub = peer.node.create_publisher(Imu, COACH_ACCELEROMETER, reliable(100))
    state_pub = peer.node.create_publisher(JointState, WAGON_STATE, reliable(100))
    states = []
    peer.node.create_subscription(JointState, WAGON_STATE, states.append, reliable())
    diags = {n: diagnostics_of(peer, n) for n in [WAGON_PLANT, TRACK_INPUT, PID_CONTROLLER]}
    injected = []

    def imu(ns, a, nanosec=None):
        m = Imu()
        set_stamp(m, ns)
        if nanosec is not None:
            m.header.stamp.nanosec = nanosec
        m.header.frame_id = "coach"
        m.orientation_covariance[0] = -1.0
        m.linear_acceleration.z = a
        return m

    def state(ns, names=BODY_NAMES, position=None, velocity=None):
        m = JointState()
        set_stamp(m, ns)
        m.name = list(names)
        m.position = position if position is not None else [0.0] * len(names)
        m.velocity = velocity if velocity is not None else [0.0] * len(names)
        return m

    def on_clock(clock):
        t = clock.clock.sec * 1_000_000_000 + clock.clock.nanosec
        if t < INJECT_AT_NS or injected:
            return
        injected.append((t, proc is not None and proc.proc.poll() is None))
        for sec, nanosec in [(-1, 0), (0, 1_500_000_000)]:
            c = Clock()
            c.clock.sec, c.clock.nanosec = sec, nanosec
            clock_pub.publish(c)
        off_grid = Clock()
        off_grid.clock.sec, off_grid.clock.nanosec = divmod(t + PERIOD_NS // 2, 1_000_000_000)
        clock_pub.publish(off_grid)
        for m in [imu(t, math.nan), imu(t, math.inf), imu(t, 1.0, nanosec=2_000_000_000), imu(PERIOD_NS, 1.0)]:
            imu_pub.publish(m)
        for m in [
            state(t, names=BODY_NAMES[:5]),
            state(t, names=[*BODY_NAMES, "wheel_31"]),
            state(t, velocity=[0.0] * 5),
            state(t, velocity=[0.0, math.nan, 0.0, 0.0, 0.0, 0.0]),
        ]:
            state_pub.publish(m)

    peer.node.create_subscription(Clock, CLOCK, on_clock, reliable())
    track, plant, pid = node_params(scenario)
    others = [NodeProcess(TRACK_INPUT, track, tmp_path, domain), NodeProcess(PID_CONTROLLER, pid, tmp_path, domain)]
    want = {
        WAGON_PLANT: {f"{TRACK_IRREGULARITY}: off_grid": 1},
        TRACK_INPUT: {f"{CLOCK}: bad_stamp": 2},
        PID_CONTROLLER: {
            f"{COACH_ACCELEROMETER}: not_finite": 1 + 1,
            f"{COACH_ACCELEROMETER}: bad_stamp": 1,
            f"{COACH_ACCELEROMETER}: out_of_order": 1,
            f"{WAGON_STATE}: missing_joint": 1,
            f"{WAGON_STATE}: extra_joint": 1,
            f"{WAGON_STATE}: length_mismatch": 1,
            f"{WAGON_STATE}: not_finite": 1,
        },
    }
    for w in want.values():
        w["total"] = sum(w.values())
    logs = {}
    proc = None
    try:
        peer.wait_for_publishers({TRACK_IRREGULARITY: 1, ACTUATOR_FORCE_COMMAND: 1}, 60, others)
        proc = NodeProcess(WAGON_PLANT, dict(plant, wait_for_subscribers=2), tmp_path, domain)
        try:
            assert peer.spin_until(lambda: proc.proc.poll() is not None, 120), proc.output()
            assert proc.proc.returncode == 0, proc.output()
            # The track and the controller publish their counts once per second.
            peer.spin_until(lambda: all(counts(diags[n]) == want[n] for n in want), 5)
        finally:
            proc.terminate()
        logs[WAGON_PLANT] = proc.output()
    finally:
        for n in others:
            n.terminate()
            logs[n.name] = n.output()
        peer.close()

    assert injected
    at, plant_running = injected[0]
    assert plant_running, f"rclpy forged the clocks at t = {at / 1e9} s, after the plant had finished"
    assert_clean_run(states, expected)
    for node, w in want.items():
        assert counts(diags[node]) == w, (node, diags[node], logs[node])
        for k in w:
            if k != "total":
                topic, reason = k.split(": ")
                assert len(warnings(logs[node], topic, reason)) == 1, (node, k, logs[node])
    assert "between steps" in logs[WAGON_PLANT]
    assert "wheel_31" in logs[PID_CONTROLLER] and "older than" in logs[PID_CONTROLLER]
    assert "not a valid sim time" in logs[TRACK_INPUT]
