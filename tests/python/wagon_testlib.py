"""Shared pieces of the Python tests: constants, node processes, scenarios, rclpy contexts.

The tests that use the processes and contexts open DDS, so they run only inside the private
network namespace that tests/run.sh makes (WAGON_NETNS=1); conftest.py skips them otherwise (all
but those marked ``no_dds``). The wagon's names and the paper's gains are in
``wagon_analysis.names``; test_names.py checks them, and the scenario constants here, against the
Rust side.
"""

import csv
import itertools
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import yaml

from wagon_analysis.names import PAPER_GAINS

ROOT = Path(__file__).resolve().parents[2]
BIN_DIR = Path(os.environ.get("WAGON_BIN_DIR", ROOT / "target" / "debug"))

# Control period of the scenarios (the paper's, and the default of a scenario that names none), ns:
# step k of a run is stamped k * PERIOD_NS.
PERIOD_NS = 1_000_000
# `wagon run paper`: 20 s of sim time, so every per-step topic has PAPER_STEPS steps (t = 0 included).
PAPER_DURATION_S = 20.0
PAPER_STEPS = round(PAPER_DURATION_S * 1e9 / PERIOD_NS) + 1
# How long a test waits for rclpy to discover the publishers of the nodes it started, s. Discovery
# normally takes well under a second; on a loaded machine 30 s was not always enough in CI (the
# cause was not found).
DISCOVERY_S = 90

# Each test gets a domain of its own, so tests that overlap never see each other's nodes.
_domains = itertools.count(40)


def new_domain():
    return next(_domains)


def binary(name):
    path = BIN_DIR / name
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: build the workspace first (cargo build --workspace)")
    return str(path)


def inside_private_netns():
    """True when the only network interface is loopback (what tests/run.sh sets up)."""
    with open("/proc/net/dev") as f:
        names = [line.split(":")[0].strip() for line in f.readlines()[2:]]
    return os.environ.get("WAGON_NETNS") == "1" and names == ["lo"]


class NodeProcess:
    """A node executable started with --ros-args; killed when the test ends."""

    def __init__(self, name, params, tmp_path, domain, extra_args=(), env=None, prefix=()):
        self.name = name
        self.log_path = tmp_path / f"{name}.log"
        params_path = tmp_path / f"{name}.params.yaml"
        params_path.write_text(yaml.safe_dump({f"/{name}": {"ros__parameters": params}}))
        # WAGON_TEST_RUST_LOG: the nodes' log filter, e.g. "info,rustdds::rtps::writer=debug" to see
        # how each writer serves each reader.
        log_filter = os.environ.get("WAGON_TEST_RUST_LOG", "info")
        full_env = dict(os.environ, ROS_DOMAIN_ID=str(domain), RUST_LOG=log_filter)
        full_env.update(env or {})
        self._argv = [*prefix, binary(name), "--ros-args", "--params-file", str(params_path), *extra_args]
        self._env = full_env
        self.log = open(self.log_path, "w")
        self._start()

    def _start(self):
        self.proc = subprocess.Popen(self._argv, stdout=self.log, stderr=subprocess.STDOUT, env=self._env)

    def restart(self):
        """Stops the node and starts it again, a new DDS participant; the log goes on."""
        self.terminate()
        self.log = open(self.log_path, "a")
        self.log.write("--- restarted by the test\n")
        self.log.flush()
        self._start()

    def wait(self, timeout):
        try:
            return self.proc.wait(timeout=timeout)
        finally:
            self.log.flush()

    def output(self):
        if not self.log.closed:
            self.log.flush()
        return self.log_path.read_text()

    def terminate(self, timeout=5.0):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        return self.proc.returncode


def short_paper_scenario(duration=2.0, coupling="paper", gains=PAPER_GAINS):
    """The paper's steps, shortened: passive is not run, only one run named `run`."""
    run = {"name": "run", "coupling": coupling}
    if coupling != "passive":
        run["controller"] = {"gains": {"kp": gains[0], "ki": gains[1], "kd": gains[2]}}
    return {
        "name": "short",
        "duration": duration,
        "settle_after": 0.0,
        "track": {"kind": "steps", "step_times": [0.0, 0.5, 1.0, 1.5], "amplitudes": [0.01] * 4},
        "runs": [run],
    }


def simulate_trace(scenario, tmp_path):
    """`wagon simulate` of a scenario in one process: the reference rows, by step."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(scenario))
    out = tmp_path / "simulated"
    subprocess.run([binary("wagon"), "simulate", str(path), "--trace-csv", str(out)], check=True,
                   capture_output=True, timeout=120)
    with open(out / f"{scenario['runs'][0]['name']}.csv") as f:
        return list(csv.DictReader(f))


def node_params(scenario):
    """The parameters `wagon run` would give each node for the scenario's first run."""
    track = scenario["track"]
    track_params = {"kind": track["kind"], "step_times": track["step_times"], "amplitudes": track["amplitudes"]}
    run = scenario["runs"][0]
    plant = {"coupling": run["coupling"], "duration": float(scenario["duration"])}
    pid = None
    if "controller" in run:
        g = run["controller"]["gains"]
        pid = {"kp": float(g["kp"]), "ki": float(g["ki"]), "kd": float(g["kd"])}
    return track_params, plant, pid


class Rclpy:
    """An rclpy context and node on one domain, spun by hand."""

    def __init__(self, domain, name="wagon_test_peer"):
        import rclpy

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.context)
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, done, timeout, also=None):
        """Spins until `done()` or `timeout` s; `also()`, if given, runs after every spin (e.g. a
        second node's work in the same thread)."""
        deadline = time.monotonic() + timeout
        while not done():
            now = time.monotonic()
            if now >= deadline:
                break
            # Take what is ready for up to 10 ms before asking `done()` again: spin_once takes one
            # message, and a check that scans what was collected (or reads a node's log) after
            # each one falls behind a 1 kHz topic on a loaded machine, until the reader's history
            # is full and the writer repairs it a few samples at a time.
            until = min(now + 0.01, deadline)
            while True:
                self.executor.spin_once(timeout_sec=0.001 if also is not None else 0.005)
                if also is not None:
                    also()
                if time.monotonic() >= until:
                    break
        return done()

    def wait_for_publishers(self, wanted, timeout, nodes=(), also=None):
        """Spins until rclpy's graph has at least `wanted[topic]` publishers of every topic.

        On time-out the error says what rclpy did see (nodes, topics, counts) and ends with the
        nodes' logs, so that a discovery failure in CI can be told apart: nothing of the nodes
        (participant discovery) or some of their endpoints (endpoint discovery)."""
        def counts():
            return {t: self.node.count_publishers(t) for t in wanted}

        def found():
            return all(n >= wanted[t] for t, n in counts().items())

        # Now and then in CI (one run in several), rclpy saw the Rust nodes (their names, from
        # ros_discovery_info) but none of their publishers for the whole 90 s; it never happened
        # in 20 runs of the same test outside CI, and its cause is not found. The nodes given
        # here were just started and hold no state yet, so after a third of the time they are
        # started once more, as new participants, with a warning that pytest's summary shows.
        stalled_after = timeout / 3 if nodes else timeout
        if self.spin_until(found, stalled_after, also):
            return
        if nodes:
            warnings.warn(
                f"rclpy had not discovered the publishers wanted ({wanted}) in {stalled_after:.0f} s "
                f"(publishers {counts()}); restarting {', '.join(n.name for n in nodes)} once",
                stacklevel=2,
            )
            for n in nodes:
                n.restart()
            if self.spin_until(found, timeout - stalled_after, also):
                return
        seen_nodes = sorted(ns.rstrip("/") + "/" + n for n, ns in self.node.get_node_names_and_namespaces())
        seen_topics = sorted(name for name, _ in self.node.get_topic_names_and_types())
        raise AssertionError(
            f"rclpy did not discover the publishers wanted ({wanted}) in {timeout} s: "
            f"publishers {counts()}; rclpy sees nodes {seen_nodes} and topics {seen_topics}\n"
            + "\n".join(f"--- {n.name}:\n{n.output()[-1500:]}" for n in nodes))

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)


def reliable(depth=10000):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        depth=depth,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


if __name__ == "__main__":
    sys.exit("a library for the tests; run pytest")
