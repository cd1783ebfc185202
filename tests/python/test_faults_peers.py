"""Peers that die, stall, restart, start late or in any order (issue 6, items 1 and 2), with real
node processes and a real rclpy observer. Nothing may hang past the timeout."""

import itertools
import os
import re
import signal
import subprocess
import time

import pytest
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from test_nodes import collect, start_all, stop
from wagon_analysis import read_bag
from wagon_analysis.names import (
    ACTUATOR_FORCE,
    ACTUATOR_FORCE_COMMAND,
    PID_CONTROLLER,
    TRACK_INPUT,
    TRACK_IRREGULARITY,
    WAGON_PLANT,
    WAGON_STATE,
)
from wagon_testlib import PERIOD_NS, NodeProcess, binary, node_params, short_paper_scenario, simulate_trace, stamp_ns

PEER_TIMEOUT = 1.5


def wait_for(peer, done, timeout, what, *procs):
    assert peer.spin_until(done, timeout), f"{what}\n" + "\n".join(p.output()[-2000:] for p in procs)


def test_lockstep_continues_passive_when_the_controller_dies(peer, tmp_path):
    """on_peer_loss = continue: the plant warns, naming the controller, and finishes the run with no
    actuator force; it waits peer_timeout once, not per step."""
    scenario = short_paper_scenario(duration=6.0)
    plant, others = start_all(tmp_path, peer, scenario,
                              {"peer_timeout": PEER_TIMEOUT, "on_peer_loss": "continue"})
    forces = []
    collect(peer, ACTUATOR_FORCE, WrenchStamped, forces)
    try:
        wait_for(peer, lambda: len(forces) > 200, 60, "no forces", plant)
        pid = next(n for n in others if n.name == PID_CONTROLLER)
        pid.proc.kill()
        code = wait_exit(peer, plant.proc, 120)
    finally:
        stop(others + [plant])
    assert code == 0, plant.output()
    log = plant.output()
    assert f"/{PID_CONTROLLER}" in log and "continuing passive" in log, log
    # Every step published, the last ones with no force.
    peer.spin_until(lambda: False, 0.5)
    stamps = sorted({stamp_ns(f.header) for f in forces})
    assert stamps[-1] == 6_000_000_000
    assert all(f.wrench.force.z == 0.0 for f in forces if stamp_ns(f.header) > stamps[-1] - 1_000_000_000)
    assert any(f.wrench.force.z != 0.0 for f in forces)
    # The controller is given up once, not waited for at every step.
    assert log.count("continuing passive") == 1, log


def test_lockstep_stops_naming_the_track_node_when_it_is_stopped(peer, tmp_path):
    """SIGSTOP of the track node (default on_peer_loss = stop): a clear error within the timeout."""
    scenario = short_paper_scenario(duration=20.0, coupling="passive")
    plant, others = start_all(tmp_path, peer, scenario, {"peer_timeout": PEER_TIMEOUT})
    states = []
    collect(peer, WAGON_STATE, JointState, states)
    track = others[0]
    try:
        wait_for(peer, lambda: len(states) > 100, 60, "no states", plant)
        track.proc.send_signal(signal.SIGSTOP)
        stopped = time.monotonic()
        code = plant.wait(PEER_TIMEOUT + 10)
        took = time.monotonic() - stopped
    finally:
        track.proc.send_signal(signal.SIGCONT)
        stop(others + [plant])
    assert code != 0
    log = plant.output()
    assert TRACK_IRREGULARITY in log and f"/{TRACK_INPUT}" in log, log
    assert took < PEER_TIMEOUT + 5, took


@pytest.mark.parametrize("policy", ["stop", "continue"])
def test_realtime_controller_loss(peer, tmp_path, policy):
    """Realtime: a stalled (SIGSTOP) controller stops the plant with an error naming it; with
    `continue` the plant goes passive, and a restarted controller rejoins the run."""
    scenario = short_paper_scenario(duration=30.0)
    plant, others = start_all(tmp_path, peer, scenario, {
        "peer_timeout": PEER_TIMEOUT, "on_peer_loss": policy, "stepping": "realtime", "rate": 1.0})
    forces = []
    collect(peer, ACTUATOR_FORCE, WrenchStamped, forces)
    pid = next(n for n in others if n.name == PID_CONTROLLER)
    try:
        wait_for(peer, lambda: any(f.wrench.force.z != 0.0 for f in forces), 60, "no force", plant)
        if policy == "stop":
            pid.proc.send_signal(signal.SIGSTOP)
            stopped = time.monotonic()
            code = plant.wait(PEER_TIMEOUT + 10)
            took = time.monotonic() - stopped
            pid.proc.send_signal(signal.SIGCONT)
            assert code != 0
            log = plant.output()
            assert ACTUATOR_FORCE_COMMAND in log and f"/{PID_CONTROLLER}" in log, log
            assert took < PEER_TIMEOUT + 5, took
            return
        pid.proc.kill()
        pid.wait(5)
        wait_for(peer, lambda: "continuing passive" in plant.output(), PEER_TIMEOUT + 10, "no warning", plant)
        # From the step the warning names on, no force (judged by stamp: under load rclpy may still
        # be delivering older messages).
        lost_at = float(re.search(r"\(t = ([0-9.]+) s\) after [0-9.]+ s: continuing passive", plant.output()).group(1))
        lost_ns = round(lost_at * 1e9)
        wait_for(peer, lambda: sum(stamp_ns(f.header) > lost_ns for f in forces) > 50, 30,
                 "no forces while passive", plant)
        assert all(f.wrench.force.z == 0.0 for f in forces if stamp_ns(f.header) > lost_ns)
        _, _, gains = node_params(scenario)
        (tmp_path / "restarted").mkdir()
        again = NodeProcess(PID_CONTROLLER, gains, tmp_path / "restarted", peer.domain)
        others.append(again)
        wait_for(peer, lambda: "answers again" in plant.output(), 30, "no rejoin", plant, again)
        rejoined_at = float(re.search(r"answers again at t = ([0-9.]+) s", plant.output()).group(1))
        rejoined_ns = round(rejoined_at * 1e9)
        wait_for(peer, lambda: any(f.wrench.force.z != 0.0 for f in forces if stamp_ns(f.header) >= rejoined_ns), 30,
                 "no force after rejoin", plant)
        assert plant.proc.poll() is None, plant.output()
    finally:
        stop(others + [plant])


def final_state(states):
    last = max(states, key=lambda m: stamp_ns(m.header))
    return stamp_ns(last.header), list(last.position), list(last.velocity)


@pytest.mark.parametrize("order", list(itertools.permutations([TRACK_INPUT, PID_CONTROLLER, WAGON_PLANT])))
def test_any_start_order_seconds_apart_gives_the_same_result(peer, tmp_path, order):
    """Lockstep: the nodes started in every order, 1 s apart, finish the run with the result of
    `wagon simulate` (the plant re-publishes an unanswered step; the others wait for it)."""
    scenario = short_paper_scenario(duration=1.0)
    reference = simulate_trace(scenario, tmp_path / "reference")[-1]
    track, plant, pid = node_params(scenario)
    params = {TRACK_INPUT: track, WAGON_PLANT: plant, PID_CONTROLLER: pid}
    states = []
    collect(peer, WAGON_STATE, JointState, states)
    nodes = []
    try:
        for name in order:
            nodes.append(NodeProcess(name, params[name], tmp_path, peer.domain))
            peer.spin_until(lambda: False, 1.0)
        plant_node = next(n for n in nodes if n.name == WAGON_PLANT)
        assert wait_exit(peer, plant_node.proc, 60) == 0, plant_node.output()
        peer.spin_until(lambda: any(stamp_ns(m.header) == 1_000_000_000 for m in states), 5)
    finally:
        stop(nodes)
    stamp, x, v = final_state(states)
    assert stamp == 1_000_000_000
    assert x[0] == float(reference["x_coach"]) and v[0] == float(reference["v_coach"]), (x, reference)
    assert x[1] == float(reference["x_bogie"]), (x, reference)


def test_a_subscriber_joining_mid_run_gets_every_step_from_then_on(peer, tmp_path):
    scenario = short_paper_scenario(duration=5.0)
    plant, others = start_all(tmp_path, peer, scenario)
    early = []
    collect(peer, WAGON_STATE, JointState, early)
    late = []
    try:
        wait_for(peer, lambda: len(early) > 1000, 60, "no states", plant)
        collect(peer, WAGON_STATE, JointState, late)
        assert plant.wait(60) == 0, plant.output()
        peer.spin_until(lambda: any(stamp_ns(m.header) == 5_000_000_000 for m in late), 10)
    finally:
        stop(others + [plant])
    # From the step it joined at, every step it got is there, without a gap (it may still be behind
    # when the plant exits: what the plant had not yet delivered goes with it).
    stamps = sorted({stamp_ns(m.header) // PERIOD_NS for m in late})
    assert stamps and stamps[0] > 0 and len(stamps) > 500, stamps[:3]
    assert stamps == list(range(stamps[0], stamps[-1] + 1)), "gaps after joining"


class Recorder:
    """`wagon_bag record --all` as a process on the peer's domain."""

    def __init__(self, tmp_path, domain):
        self.bag = tmp_path / "recorded"
        self.log_path = tmp_path / "wagon_bag.log"
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen([binary("wagon_bag"), "record", "-o", str(self.bag), "--all"],
                                     stdout=self.log, stderr=subprocess.STDOUT,
                                     env=dict(os.environ, ROS_DOMAIN_ID=str(domain), RUST_LOG="info"))

    def finish(self):
        """SIGINT, as a user stops it; returns (exit code, output)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGCONT)
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        return self.proc.returncode, self.log_path.read_text()

    def lost(self, output, topic):
        m = re.search(rf"^lost (\d+) messages on {re.escape(topic)}:", output, re.M)
        return int(m.group(1)) if m else 0


def recorded_steps(bag, topic):
    """The steps (ms) of `topic`'s messages in the bag, in the order they were recorded."""
    frames = read_bag(bag, [topic])
    return [round(t * 1000) for t in frames[topic].index]


def wait_exit(peer, proc, timeout):
    deadline = time.monotonic() + timeout
    while proc.poll() is None and time.monotonic() < deadline:
        peer.spin_until(lambda: False, 0.2)
    return proc.poll()


def test_a_long_stalled_recorder_holds_up_nothing_and_counts_what_it_lost(peer, tmp_path):
    """Lockstep: a recorder stopped (SIGSTOP) while the plant runs 12 000 steps ahead of it (more than
    the 8192 samples a publisher keeps for a subscriber that does not acknowledge) neither slows
    nor stops the run: the result is `wagon simulate`'s, bit for bit. Resumed (SIGCONT), it exits
    cleanly with a valid bag, and what it recorded plus what it reports lost (from each
    publisher's sequence numbers) is what was published over the steps it covers. How far past
    the gap it gets before the plant exits depends on RustDDS's repair of a reader that far
    behind (slow: tests/RELIABILITY-nodes.md), so it is not asserted here."""
    ahead = 12_000
    scenario = short_paper_scenario(duration=20.0)
    reference = simulate_trace(scenario, tmp_path / "reference")[-1]
    recorder = Recorder(tmp_path, peer.domain)
    states, plant, others = [], None, []
    try:
        plant, others = start_all(tmp_path, peer, scenario)
        collect(peer, WAGON_STATE, JointState, states)
        wait_for(peer, lambda: len(states) > 1000, 60, "no states", plant)
        recorder.proc.send_signal(signal.SIGSTOP)
        stalled_at = max(stamp_ns(m.header) for m in states) // PERIOD_NS
        wait_for(peer, lambda: len(states) > stalled_at + ahead or plant.proc.poll() is not None, 120,
                 "the run did not go on while the recorder was stopped", plant)
        assert len(states) > stalled_at + ahead, ("the plant exited early", plant.output())
        recorder.proc.send_signal(signal.SIGCONT)
        assert wait_exit(peer, plant.proc, 120) == 0, plant.output()
        peer.spin_until(lambda: any(stamp_ns(m.header) == 20_000_000_000 for m in states), 10)
        time.sleep(1.0)
    finally:
        stop(others + [plant] if plant else others)
        code, output = recorder.finish()
    stamp, x, v = final_state(states)
    assert stamp == 20_000_000_000
    assert x[0] == float(reference["x_coach"]) and v[0] == float(reference["v_coach"]), (x, reference)
    assert code == 0, output
    steps = recorded_steps(recorder.bag, WAGON_STATE)
    first, last = min(steps), max(steps)
    lost = recorder.lost(output, WAGON_STATE)
    # Every step missing from the bag between its first and last step is reported lost; more only
    # by a step the plant re-published under load (two messages, one step: the rclpy peer, never
    # stopped, counts those).
    # The recorder got up to about where the rclpy peer was when it was stopped (on a loaded
    # machine it may have been a few steps behind: 998 of 1000 once at a load of 12 on 2 cores).
    assert last >= stalled_at - 100, (stalled_at, last)
    missing = (last - first + 1) - len(set(steps))
    in_range = [stamp_ns(m.header) // PERIOD_NS for m in states]
    in_range = [k for k in in_range if first <= k <= last]
    republished = len(in_range) - len(set(in_range))
    assert missing <= lost <= missing + republished, (missing, lost, republished, output[-2000:])
    assert (lost > 0) == ("never reached the recorder" in output), output[-2000:]


def test_a_recorder_stalled_in_a_realtime_run_resumes_without_a_gap_and_the_plant_keeps_time(peer, tmp_path):
    """Realtime (1 kHz): the recorder stopped for 1.5 s (1500 samples a topic, within what each
    publisher keeps for it) and continued: the plant keeps real time, and the recorder records on
    from where it stopped, with no step missing and none reported lost. (With vendored RustDDS
    patch 5 it also catches up before the plant exits; that is not asserted, since on a loaded
    machine it may still be behind when the plant's writers go.)"""
    duration = 10.0
    scenario = short_paper_scenario(duration=duration)
    recorder = Recorder(tmp_path, peer.domain)
    states, plant, others = [], None, []
    try:
        # The subject is the recorder, not the loop: the paper's Ziegler-Nichols PID has little
        # phase margin, and a realtime loop on a loaded machine (the recorder catching up) may add
        # enough delay to lose stability (CI saw the guard stop one at 10 m). Going passive keeps
        # the plant publishing either way.
        plant, others = start_all(
            tmp_path, peer, scenario, {"stepping": "realtime", "rate": 1.0, "on_divergence": "passive"}
        )
        collect(peer, WAGON_STATE, JointState, states)
        wait_for(peer, lambda: len(states) > 500, 60, "no states", plant)
        started = time.monotonic() - len(states) / 1000.0
        recorder.proc.send_signal(signal.SIGSTOP)
        peer.spin_until(lambda: False, 1.5)
        resumed_at = max(stamp_ns(m.header) for m in states) // PERIOD_NS
        recorder.proc.send_signal(signal.SIGCONT)
        assert wait_exit(peer, plant.proc, 60) == 0, plant.output()
        took = time.monotonic() - started
        time.sleep(1.0)
    finally:
        stop(others + [plant] if plant else others)
        code, output = recorder.finish()
    assert took < duration + 2.0, took
    assert code == 0, output
    steps = sorted(set(recorded_steps(recorder.bag, WAGON_STATE)))
    assert steps[0] < 500, steps[0]
    assert steps[-1] > resumed_at, (steps[-1], resumed_at)
    assert steps == list(range(steps[0], steps[-1] + 1)), "a gap in the steps recorded"
    assert recorder.lost(output, WAGON_STATE) == 0, output[-2000:]
    assert "never reached the recorder" not in output, output[-2000:]
