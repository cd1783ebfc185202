"""Collect the wagon topics with rclpy while a run goes on.

    from wagon_analysis.live import Collector

    with Collector() as c:          # subscribes before the run starts
        ...                         # `wagon run paper` in another terminal
        c.wait_idle(quiet=3.0)      # until the runs are over
    frames = c.to_dataframes()      # topic -> DataFrame (the last run), as read_bag() gives them

QoS: the nodes offer every topic reliable, volatile, keep-last 100 (``names.TOPIC_DEPTH``). The
collector subscribes reliable and volatile with a much deeper keep-last history (``depth``, default
100 000 messages per topic), so that in lockstep the plant's samples wait in the reader's history
while Python is busy, and none is lost. A volatile subscription only hears what is published after it
has been matched: start the collector before the run. ``wagon run`` starts each run's plant only
once every ``/wagon/state`` subscriber it has discovered listens, so a collector started before the
run gets every step from step 0; one that joins mid-run gets the steps from then on. A plant started
by hand waits likewise with ``-p wait_for_subscribers:=N``; :meth:`Collector.missing_stamps` with
``since_ns=0`` tells what was missed.

The node runs with ``use_sim_time`` (``sim_time()`` follows ``/clock``). Each topic's messages are
split into runs where the stamp goes back (``wagon run paper`` runs passive, then pid, both from
t = 0); a message that repeats its predecessor's stamp (the plant re-publishes an unanswered step)
is counted in ``duplicates`` and dropped.

Every rclpy process must keep DDS to itself: on a shared machine set
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a ``ROS_DOMAIN_ID`` of your own.
"""

from __future__ import annotations

import sys
import threading
import time
from array import array

import numpy as np
import pandas as pd

from .bag import FrameBuilder, flatten, frame_from_blocks, message_time
from .names import TOPICS, WAGON_STATE


def _python_class(type_name: str) -> tuple[str, str]:
    """(module, class) of a ROS type name: ``sensor_msgs/msg/Imu`` -> ``("sensor_msgs.msg", "Imu")``."""
    package, _, name = type_name.rpartition("/")
    return package.replace("/", "."), name


# topic -> (module, class): the project's topics (docs/DESIGN.md section 4, wagon_analysis.names).
WAGON_TOPICS = {topic: _python_class(type_name) for topic, type_name in TOPICS.items()}

DEFAULT_DEPTH = 100_000
# A topic's first message of a run may come this much before the run's first /wagon/state, ns.
RUN_START_SLACK_NS = 500_000_000


def wagon_qos(depth: int = DEFAULT_DEPTH):
    """The QoS the collector subscribes with: reliable, volatile, keep-last ``depth``; it matches
    the nodes' reliable, volatile, keep-last-100 publishers."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


class _Segment(FrameBuilder):
    """One run of one topic, with when the middleware received each message (ns since the epoch)."""

    def __init__(self, first_received_ns):
        super().__init__()
        self.first_received_ns = first_received_ns
        self.received = array("q")

    def add_received(self, stamp, received, row):
        self.add(stamp, row)
        self.received.append(received)

    def snapshot(self):
        times, blocks = super().snapshot()
        return times, np.array(self.received)[: len(times)], blocks


class _Topic:
    def __init__(self):
        self.segments = []
        self.duplicates = 0
        self.last_stamp = None


class Collector:
    """Subscribes to the wagon topics on its own rclpy context and spins them in a background
    thread; thread-safe (the callbacks and the accessors share one lock).

    ``topics``: names (default every wagon topic) or a dict name -> message class for other topics.
    ``domain_id``: default ``ROS_DOMAIN_ID``. ``depth``: history depth per topic.
    """

    def __init__(self, topics=None, *, domain_id: int | None = None, depth: int = DEFAULT_DEPTH,
                 node_name: str = "wagon_analysis_collector", namespace: str = "", use_sim_time: bool = True):
        if topics is None:
            topics = list(WAGON_TOPICS)
        if isinstance(topics, dict):
            self._types = dict(topics)
        else:
            unknown = [t for t in topics if t not in WAGON_TOPICS]
            if unknown:
                raise ValueError(
                    f"not a wagon topic: {', '.join(unknown)} (known: {', '.join(WAGON_TOPICS)}); "
                    "pass a dict topic -> message class for others"
                )
            self._types = {t: None for t in topics}
        self.domain_id = domain_id
        self.depth = depth
        self.node_name = node_name
        self.namespace = namespace
        self.use_sim_time = use_sim_time
        self._lock = threading.Lock()
        self._data = {t: _Topic() for t in self._types}
        self._last_message = None
        self._thread = None
        self._context = None
        self._node = None
        self._executor = None
        self._stopping = threading.Event()
        self.error = None  # an exception that ended the spinning thread, if any

    # ---- lifecycle

    def start(self) -> Collector:
        import importlib

        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter

        if self._thread is not None:
            raise RuntimeError("the collector is already running")
        self._context = rclpy.Context()
        kwargs = {} if self.domain_id is None else {"domain_id": int(self.domain_id)}
        rclpy.init(context=self._context, **kwargs)
        try:
            self._node = rclpy.create_node(
                self.node_name,
                namespace=self.namespace,
                context=self._context,
                parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, self.use_sim_time)],
            )
            qos = wagon_qos(self.depth)
            for topic, cls in self._types.items():
                if cls is None:
                    module, name = WAGON_TOPICS[topic]
                    cls = getattr(importlib.import_module(module), name)
                    self._types[topic] = cls
                self._node.create_subscription(cls, topic, self._callback(topic), qos)
            self._executor = SingleThreadedExecutor(context=self._context)
            self._executor.add_node(self._node)
        except BaseException:
            self._teardown()
            raise
        self._stopping.clear()
        self._thread = threading.Thread(target=self._spin, name="wagon_analysis.Collector", daemon=True)
        self._thread.start()
        return self

    def _spin(self):
        try:
            while not self._stopping.is_set() and self._context.ok():
                self._executor.spin_once(timeout_sec=0.05)
        except Exception as e:  # e.g. the context was shut down from outside
            self.error = e
            if not self._stopping.is_set():
                print(f"wagon_analysis.Collector: stopped collecting: {type(e).__name__}: {e}", file=sys.stderr)

    def stop(self):
        """Stops spinning and closes the node; what was collected stays available."""
        if self._thread is None:
            return
        self._stopping.set()
        self._thread.join(timeout=10.0)
        self._thread = None
        self._teardown()

    def _teardown(self):
        if self._executor is not None:
            try:
                self._executor.shutdown(timeout_sec=1.0)
            except Exception:
                pass
        if self._node is not None:
            try:
                self._node.destroy_node()
            except Exception:
                pass
        if self._context is not None:
            try:
                if self._context.ok():
                    self._context.shutdown()
            except Exception:
                pass
        self._executor = self._node = self._context = None

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    # ---- collecting

    def _callback(self, topic):
        data = self._data[topic]

        # The middleware's reception time, not the callback's: behind a backlog on one topic,
        # Python takes another topic's messages long after they came, and the runs are told
        # apart by when each topic's first message came.
        def on_message(msg, info):
            handled = time.monotonic()
            now_ns = time.time_ns()
            received = info.get("received_timestamp") or now_ns
            stamp = message_time(msg, now_ns)
            row = flatten(msg)
            with self._lock:
                self._last_message = handled
                if data.last_stamp is not None and stamp == data.last_stamp:
                    data.duplicates += 1
                    return
                if data.last_stamp is None or stamp < data.last_stamp:
                    data.segments.append(_Segment(received))
                data.segments[-1].add_received(stamp, received, row)
                data.last_stamp = stamp

        return on_message

    # ---- accessors

    @property
    def node(self):
        """The rclpy node (for your own subscriptions, parameters and clock)."""
        return self._node

    def sim_time(self) -> float | None:
        """The node's clock (sim time from /clock with use_sim_time) in s."""
        if self._node is None:
            return None
        return self._node.get_clock().now().nanoseconds / 1e9

    def publisher_count(self, topic: str) -> int:
        return self._node.count_publishers(topic) if self._node is not None else 0

    def _reference(self):
        """The topic whose stamp sequences define the runs: /wagon/state, else the topic with the
        most of them."""
        if WAGON_STATE in self._data and self._data[WAGON_STATE].segments:
            return WAGON_STATE
        return max(self._data, key=lambda t: len(self._data[t].segments))

    def _segments_of_run(self, run: int) -> dict:
        """topic -> its segment in run ``run`` (runs are the reference topic's stamp sequences; a
        segment of another topic belongs to the last run that started before it, by reception
        time give or take 0.5 s, as the peers answer each step right after the plant publishes
        it)."""
        starts = [seg.first_received_ns for seg in self._data[self._reference()].segments]
        if not starts:
            return {}
        index = range(len(starts))[run]  # IndexError for a run that was not seen
        out = {}
        for t, d in self._data.items():
            for seg in d.segments:
                k = max([i for i, s0 in enumerate(starts) if s0 <= seg.first_received_ns + RUN_START_SLACK_NS],
                        default=0)
                if k == index:
                    out[t] = seg
        return out

    def runs(self) -> int:
        """How many runs were seen (stamp sequences starting over on /wagon/state, ``wagon run
        paper`` makes two)."""
        with self._lock:
            return len(self._data[self._reference()].segments)

    def counts(self, run: int = -1) -> dict[str, int]:
        """Messages kept per topic in run ``run`` (default the latest; 0 for a topic without it)."""
        with self._lock:
            try:
                segs = self._segments_of_run(run)
            except IndexError:
                segs = {}
            return {t: len(segs[t]) if t in segs else 0 for t in self._data}

    def duplicates(self) -> dict[str, int]:
        with self._lock:
            return {t: d.duplicates for t, d in self._data.items()}

    def seconds_since_last_message(self) -> float | None:
        with self._lock:
            last = self._last_message
        return None if last is None else time.monotonic() - last

    def wait_until(self, predicate, timeout: float, poll: float = 0.05) -> bool:
        """Waits (the collector spins in its thread) until ``predicate(self)`` is true."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate(self):
                return True
            time.sleep(poll)
        return bool(predicate(self))

    def wait_idle(self, quiet: float = 2.0, timeout: float = 600.0) -> bool:
        """Waits until messages have come and then none for ``quiet`` seconds."""

        def idle(c):
            s = c.seconds_since_last_message()
            return s is not None and s >= quiet

        return self.wait_until(idle, timeout)

    def to_dataframes(self, run: int = -1) -> dict[str, pd.DataFrame]:
        """One DataFrame per topic for run ``run`` (default the latest), in the layout of
        :func:`wagon_analysis.read_bag` (index ``time`` = sim time in s, flattened fields, and
        ``log_time_ns``: when the middleware received the message, as a recorder logs it). A
        topic without messages in that run gives an empty DataFrame; a run that was not seen
        raises IndexError."""
        with self._lock:
            if not self._data[self._reference()].segments:
                if run in (0, -1):
                    segs = {}
                else:
                    raise IndexError(f"no run {run}: none seen yet")
            else:
                segs = self._segments_of_run(run)
            snapshot = {t: seg.snapshot() for t, seg in segs.items()}
        out = {}
        for t in self._data:
            if t in snapshot:
                times, received, blocks = snapshot[t]
            else:
                times, received, blocks = np.zeros(0, np.int64), np.zeros(0, np.int64), []
            df = frame_from_blocks(times, blocks)
            df["log_time_ns"] = received
            out[t] = df
        return out

    def all_runs(self) -> list[dict[str, pd.DataFrame]]:
        """:meth:`to_dataframes` of every run seen."""
        return [self.to_dataframes(i) for i in range(self.runs())]

    def missing_stamps(self, topic: str = WAGON_STATE, run: int = -1, period_ns: int | None = None,
                       since_ns: int | None = None) -> list[int]:
        """Stamps (ns) absent from ``topic`` in ``run`` from its first message (or ``since_ns``,
        e.g. 0 for a run that starts at t = 0) to its last, on the grid of ``period_ns`` (default
        the smallest stamp step seen): the messages lost."""
        with self._lock:
            seg = self._segments_of_run(run).get(topic)
            times = np.array(seg.times, dtype=np.int64) if seg is not None else np.zeros(0, np.int64)
        if len(times) < 2:
            return []
        step = int(period_ns or np.diff(times).min())
        first = times[0] if since_ns is None else min(int(since_ns), int(times[0]))
        grid = np.arange(first, times[-1] + 1, step)
        return np.setdiff1d(grid, times).tolist()
