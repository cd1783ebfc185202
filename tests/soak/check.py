#!/usr/bin/env python3
"""Checks a soak directory written by tests/soak/run.sh: memory growth and lost messages.

Usage: check.py OUT_DIR --seconds SIM_SECONDS [--bound-mb MB] [--json FILE]

OUT_DIR holds ``rss.tsv`` (``unix_time name pid vmrss_kib`` per sample), ``run/pid/bag`` (the bag
``wagon run`` recorded) and ``recorder_bag`` (the standalone ``wagon_bag record --all``).

Memory: for every process, the growth of its VmRSS from the 25 % point of the plant's life (first
to last sample of wagon_plant, wall time) to the plant's end, in MB (10^6 bytes) and MB per hour of
wall time; it must be below ``--bound-mb``. The end is the plant's last sample for every process:
after it, ``wagon run`` reads its bags back for the table, which is not a leak.

Messages: the per-step topics' header stamps are read from the raw CDR (every one of these types
starts with a header or a builtin_interfaces/Time: int32 sec, uint32 nanosec after the 4-byte
encapsulation), without decoding. In the ``wagon run`` bag every step 0..N must be there (counted
as distinct stamps; a second message for a stamp is a duplicate and reported, since the plant
re-publishes an unanswered step), /ride/comfort once per second of sim time, and metadata.yaml's
counts must equal the messages in the file. The standalone recorder subscribes to a topic when it
discovers a publisher, so on the plant's topics it may start some steps late: there it must have
every step from its first message of the topic to step N, and the start is reported.

Prints a report; exits 1 if a check fails.
"""

import argparse
import glob
import json
import struct
import sys
from array import array
from collections import defaultdict
from pathlib import Path

import yaml
from mcap.reader import make_reader

from wagon_analysis.names import (
    ACTUATOR_FORCE,
    ACTUATOR_FORCE_COMMAND,
    BOGIE_ACCELEROMETER,
    CLOCK,
    COACH_ACCELEROMETER,
    RIDE_COMFORT,
    TRACK_IRREGULARITY,
    WAGON_STATE,
)

PERIOD_NS = 1_000_000  # control period of tests/bench/one_hour.yaml
PER_STEP = [
    CLOCK,
    TRACK_IRREGULARITY,
    WAGON_STATE,
    COACH_ACCELEROMETER,
    BOGIE_ACCELEROMETER,
    ACTUATOR_FORCE,
    ACTUATOR_FORCE_COMMAND,
]


def read_rss(path):
    series = defaultdict(list)  # (name, pid) -> [(t, kib)]
    for line in Path(path).read_text().splitlines():
        t, name, pid, kib = line.split()
        series[(name, int(pid))].append((float(t), int(kib)))
    return series


def memory(series, bound_mb, t_full):
    """RSS growth per process over the window from the 25 % point (or from ``t_full``, the wall
    time at which the deepest reader's history is full, if that is later) to the plant's end."""
    plants = [s for (name, _), s in series.items() if name == "wagon_plant"]
    if len(plants) != 1 or len(plants[0]) < 4:
        return [], [f"expected one wagon_plant with at least 4 RSS samples, got {[len(p) for p in plants]}"], None
    plant = plants[0]
    t0, t_end = plant[0][0], plant[-1][0]
    t25 = t0 + 0.25 * (t_end - t0)
    start = max(t25, t_full)
    if t_end - start < 0.25 * (t_end - t0):
        return [], [f"the readers' history is full only {(t_full - t0) / (t_end - t0):.0%} into the run: "
                    "too short a run to see whether memory is flat"], None
    rows, failures = [], []
    for (name, pid), s in sorted(series.items()):
        window = [(t, k) for t, k in s if start <= t <= t_end + 0.5]
        if len(window) < 2:
            failures.append(f"{name} (pid {pid}): fewer than 2 RSS samples between the 25 % point and the end")
            continue
        (ta, a), (tb, b) = window[0], window[-1]
        growth = (b - a) * 1024 / 1e6
        hours = (tb - ta) / 3600
        row = {
            "process": name,
            "pid": pid,
            "samples": len(s),
            "rss_at_start_mb": a * 1024 / 1e6,
            "rss_at_end_mb": b * 1024 / 1e6,
            "max_in_window_mb": max(k for _, k in window) * 1024 / 1e6,
            "peak_mb": max(k for _, k in s) * 1024 / 1e6,
            "growth_mb": growth,
            "window_wall_s": tb - ta,
            "growth_mb_per_hour": growth / hours if hours > 0 else float("nan"),
        }
        rows.append(row)
        if growth >= bound_mb:
            failures.append(f"{name}: RSS grew {growth:.1f} MB over the window to the end (bound {bound_mb} MB)")
    names = sorted(r["process"] for r in rows)
    want = sorted(["wagon", "wagon_bag", "track_input", "pid_controller", "wagon_plant"])
    if names != want:
        failures.append(f"processes sampled {names}, expected {want}")
    where = {
        "from_25pct": start == t25,
        "start_fraction": (start - t0) / (t_end - t0),
        "plant_wall_s": t_end - t0,
    }
    return rows, failures, where


def stamps_of(bag_dir, full_step=None):
    """Per topic: the header stamps (ns) of its messages in file order, the metadata counts, and
    the log (receive) time, s, of the first /wagon/state of step ``full_step``."""
    files = sorted(glob.glob(str(Path(bag_dir) / "*.mcap")))
    if len(files) != 1:
        raise SystemExit(f"{bag_dir}: expected one .mcap file, found {files}")
    stamps = defaultdict(lambda: array("q"))
    full_at = None
    full_stamp = None if full_step is None else full_step * PERIOD_NS
    with open(files[0], "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            sec, nsec = struct.unpack_from("<iI", message.data, 4)
            stamp = sec * 1_000_000_000 + nsec
            stamps[channel.topic].append(stamp)
            if stamp == full_stamp and full_at is None and channel.topic == WAGON_STATE:
                full_at = message.log_time / 1e9
    meta = yaml.safe_load((Path(bag_dir) / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    return stamps, counts, meta["message_count"], full_at


def check_bag(label, bag_dir, steps, seconds, from_start, full_step=None):
    stamps, counts, total, full_at = stamps_of(bag_dir, full_step)
    rows, failures = [], []
    read_total = sum(len(s) for s in stamps.values())
    if read_total != total:
        failures.append(f"{label}: metadata.yaml says {total} messages, the file holds {read_total}")
    for topic, s in stamps.items():
        if counts.get(topic) != len(s):
            failures.append(f"{label}: {topic}: metadata.yaml count {counts.get(topic)}, file {len(s)}")
    for topic in PER_STEP + [RIDE_COMFORT]:
        s = stamps.get(topic)
        if not s:
            failures.append(f"{label}: no {topic} in the bag")
            continue
        unit = PERIOD_NS if topic != RIDE_COMFORT else 1_000_000_000
        last = steps if topic != RIDE_COMFORT else int(seconds)
        off_grid = sum(1 for x in s if x % unit)
        distinct = sorted({x // unit for x in s if x % unit == 0})
        first = 0 if from_start else distinct[0]
        if topic == RIDE_COMFORT and from_start:
            first = 1  # the first window ends at t = 1 s
        expected = last - first + 1
        got = sum(1 for k in distinct if first <= k <= last)
        missing = expected - got
        outside = len(distinct) - got
        rows.append({
            "bag": label,
            "topic": topic,
            "messages": len(s),
            "distinct_stamps": len(distinct),
            "duplicates": len(s) - len(distinct) - off_grid,
            "first_step": distinct[0],
            "last_step": distinct[-1],
            "expected": expected,
            "missing": missing,
        })
        if missing or off_grid or outside or distinct[-1] != last:
            failures.append(
                f"{label}: {topic}: {missing} of {expected} {'seconds' if topic == RIDE_COMFORT else 'steps'} "
                f"({first}..{last}) missing, {off_grid} off the grid, {outside} outside, last {distinct[-1]}"
            )
    return rows, failures, full_at


def main():
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("--seconds", type=float, required=True)
    p.add_argument("--bound-mb", type=float, default=8.0)
    p.add_argument("--full-steps", type=int, default=20000,
                   help="steps after which the deepest reader history (wagon run's monitor: 20000) is full")
    p.add_argument("--json")
    a = p.parse_args()
    out = Path(a.out)
    steps = round(a.seconds * 1e9 / PERIOD_NS)

    bags, failures, t_full = [], [], 0.0
    for label, path, from_start in [
        ("wagon run", out / "run" / "pid" / "bag", True),
        ("wagon_bag record", out / "recorder_bag", False),
    ]:
        rows, f, full_at = check_bag(label, path, steps, a.seconds, from_start, a.full_steps)
        bags += rows
        failures += f
        if full_at is None and a.full_steps <= steps:
            failures.append(f"{label}: no /wagon/state of step {a.full_steps}")
        t_full = max(t_full, full_at or 0.0)
    if a.full_steps > steps:
        failures.append(f"{steps} steps: the readers' history ({a.full_steps} steps) never fills; run longer")

    mem, f, where = memory(read_rss(out / "rss.tsv"), a.bound_mb, t_full)
    failures = f + failures
    if where:
        start = ("the 25 % point" if where["from_25pct"] else
                 f"step {a.full_steps}, where the deepest reader history is full, "
                 f"{where['start_fraction']:.0%} into the plant's {where['plant_wall_s']:.0f} s "
                 "(the 25 % point is earlier)")
        print(f"memory (VmRSS, MB = 10^6 B), growth from {start} to the plant's end, bound {a.bound_mb} MB:")
    print(f"  {'process':<15} {'at start':>8} {'at end':>8} {'max':>8} {'peak':>8} {'growth':>8} {'MB/hour':>9} "
          f"{'window':>8}")
    for r in mem:
        print(f"  {r['process']:<15} {r['rss_at_start_mb']:8.1f} {r['rss_at_end_mb']:8.1f} "
              f"{r['max_in_window_mb']:8.1f} {r['peak_mb']:8.1f} {r['growth_mb']:+8.2f} "
              f"{r['growth_mb_per_hour']:+9.2f} {r['window_wall_s']:7.0f}s")

    print(f"messages ({steps} steps, step 0..{steps}; {RIDE_COMFORT} once per sim second):")
    print(f"  {'bag':<17} {'topic':<24} {'messages':>9} {'distinct':>9} {'dupl.':>6} {'first':>7} {'last':>8} "
          f"{'missing':>8}")
    for r in bags:
        print(f"  {r['bag']:<17} {r['topic']:<24} {r['messages']:9} {r['distinct_stamps']:9} {r['duplicates']:6} "
              f"{r['first_step']:7} {r['last_step']:8} {r['missing']:8}")
    if a.json:
        report = {"memory": mem, "window": where, "bags": bags, "failures": failures}
        Path(a.json).write_text(json.dumps(report, indent=1))
    if failures:
        print("FAILED:")
        for f in failures:
            print(f"  {f}")
        sys.exit(1)
    print("soak passed: memory within the bound, no message lost")


if __name__ == "__main__":
    main()
