"""Glue of tests/bench/run.sh: the `key value` lines of dds_lockstep.sh and bags.sh as table rows
(the JSON format of table.py), and the DDS loops' agreement check.

    python rows.py check-dds RUST_TRACE.json RCLPY_TRACE.json...   # keys on stdout (dds_lockstep.sh)
    python rows.py dds KEYS OUT.json        # exits 1 if the rclpy loop disagrees with the Rust loop
    python rows.py recorder KEYS OUT.json   # exits 1 on a lost message or differing figures

A key given several times (one line per repetition) is a list; rows use the median.
"""

import json
import os
import statistics
import sys

# Coach displacement agreement of the two DDS loops at every step, m (as the in-process check).
TOLERANCE_M = 1e-6
# analyze against read_bag + pandas: peak and RMS of the coach acceleration, relative.
FIGURE_RTOL = 1e-9


def read_keys(path):
    """The `key value` lines after the report (the lines after the last empty line)."""
    with open(path) as f:
        lines = f.read().splitlines()
    blank = max((i for i, line in enumerate(lines) if not line.strip()), default=-1)
    keys = {}
    for line in lines[blank + 1:]:
        parts = line.split(None, 1)
        if len(parts) == 2:
            keys.setdefault(parts[0], []).append(parts[1].strip())
    return keys


def num(keys, name, how=statistics.median):
    return how([float(v) for v in keys[name]])


def check_dds(rust_path, rclpy_paths):
    rust = json.load(open(rust_path))["x_coach"]
    worst, missing, finals, rss = 0.0, 0, [], {"rclpy": [], "rclpy_busy": []}
    for path in rclpy_paths:
        doc = json.load(open(path))
        x = doc["x_coach"]
        # dds_lockstep.sh: the trace of loop rclpy-N or rclpy-busy-N is in its directory.
        kind = "rclpy_busy" if os.path.basename(os.path.dirname(path)).startswith("rclpy-busy-") else "rclpy"
        rss[kind].append(doc.get("peak_rss_mib", 0.0))
        finals.append(x[-1])
        for a, b in zip(rust, x, strict=False):  # the lengths may differ: `ok` below checks them
            if a is None or b is None:
                missing += 1
            else:
                worst = max(worst, abs(a - b))
    ok = missing == 0 and len(rust) == len(x) and worst <= TOLERANCE_M
    print(f"dds_steps_compared {len(rust)}")
    print(f"dds_missing_steps {missing}")
    print(f"dds_max_abs_diff_m {worst!r}")
    print(f"dds_tolerance_m {TOLERANCE_M!r}")
    print(f"dds_agrees {int(ok)}")
    print(f"rust_final_x_m {rust[-1]!r}")
    for f in finals:
        print(f"rclpy_final_x_m {f!r}")
    for ctl, values in rss.items():
        if values:
            print(f"{ctl}_rclpy_controller_rss_mb {max(values):.1f}")


def build_note(keys):
    build = keys.get("build", ["release"])[0]
    return "" if build == "release" else f" [{build} build]"


def dds(keys):
    tag = build_note(keys)
    reps = int(num(keys, "reps"))
    seconds = num(keys, "seconds")
    rows = []
    busy = f"plant busy_wait {num(keys, 'busy_wait_s'):g} s"
    for ctl, rid, name, ratio_to in (
        ("rust", "dds_rust", "Rust: wagon_plant + track_input + pid_controller, three processes", None),
        ("rclpy", "dds_rclpy", "rclpy controller (rclpy_controller.py) + Rust plant and track", "dds_rust"),
        ("rust_busy", "dds_rust_busy", f"Rust, three processes, {busy}", None),
        ("rclpy_busy", "dds_rclpy_busy", f"rclpy controller + Rust plant and track, {busy}", "dds_rust_busy"),
    ):
        p = {q: num(keys, f"{ctl}_{q}_us") for q in ("p50", "p90", "p99", "max")}
        labels = {"wagon_plant": "plant", "track_input": "track", "pid_controller": "controller",
                  "rclpy_controller": "controller"}
        rss = ", ".join(f"{label} {num(keys, f'{ctl}_{n}_rss_mb', max):.0f}" for n, label in labels.items()
                        if f"{ctl}_{n}_rss_mb" in keys)
        row = dict(section="dds", id=rid, name=name + tag, build=keys.get("build", ["release"])[0], reps=reps,
                   median_s=num(keys, f"{ctl}_wall_s"), median_cpu_s=None, ratio_to=ratio_to,
                   steps_per_s=num(keys, f"{ctl}_steps_per_s"),
                   figure=f"{num(keys, f'{ctl}_steps_per_s'):,.0f} steps/s",
                   startup_s=num(keys, f"{ctl}_startup_s"),
                   note=(f"round trip µs p50 {p['p50']:.0f}, p90 {p['p90']:.0f}, p99 {p['p99']:.0f}, "
                         f"max {p['max']:.0f}; "
                         f"start-up {num(keys, f'{ctl}_startup_s'):.2f} s, not counted; "
                         f"peak RSS MB {rss}"))
        if ctl.startswith("rclpy"):
            row.update(max_abs_diff_m=num(keys, "dds_max_abs_diff_m", max), tolerance_m=num(keys, "dds_tolerance_m"),
                       agrees=bool(num(keys, "dds_agrees", min)) and num(keys, "dds_missing_steps") == 0,
                       note=row["note"] + f"; final coach x1 {num(keys, 'rclpy_final_x_m', max):.6g} m "
                                          f"(Rust loop {num(keys, 'rust_final_x_m'):.6g} m)")
        rows.append(row)
    try:
        from importlib.metadata import version
        versions = {"rclpy": version("ros-kilted-rclpy")}
    except Exception:
        versions = {}
    versions["dds sim time"] = f"{seconds:g} s"
    return {"rows": rows, "versions": versions}, all(r["agrees"] for r in rows if "agrees" in r)


def recorder(keys):
    tag = build_note(keys)
    count = int(num(keys, "unpaced_count"))
    ok = all(num(keys, f"{r}_no_loss", min) == 1 for r in ("paced", "unpaced"))
    rows = []
    for run, what in (("paced", "paced at 100,000 msg/s"), ("unpaced", "unpaced")):
        n, rate = int(num(keys, f"{run}_count")), num(keys, f"{run}_rate")
        recorded = int(num(keys, f"{run}_recorded"))
        rows.append(dict(section="recorder", id=f"rec_{run}", name=f"Rust: wagon_bag record over DDS, {what}{tag}",
                         build=keys.get("build", ["release"])[0],
                         reps=1, median_s=n / rate, median_cpu_s=None, rate=rate,
                         no_loss=num(keys, f"{run}_no_loss") == 1,
                         ratio_to=None, figure=f"{rate:,.0f} msg/s",
                         note=f"{recorded}/{n} recorded, {'no loss, in order' if recorded == n and ok else 'LOSS'}; "
                              f"recorder peak RSS {num(keys, f'{run}_rss_mib'):.0f} MiB"))
    for key, name in (("py_mcap_raw", "Python mcap Writer.add_message, ready CDR bytes, in process, no DDS"),
                      ("py_mcap_ros2", "Python mcap_ros2 Writer.write_message (serialises), in process, no DDS")):
        wall = num(keys, f"{key}_seconds")
        rows.append(dict(section="recorder", id=key, name=name, reps=int(num(keys, f"{key}_reps")), median_s=wall,
                         median_cpu_s=num(keys, f"{key}_cpu_s"), ratio_to="rec_unpaced",
                         figure=f"{count / wall:,.0f} msg/s", note=f"{count} messages, same bytes, checked"))
    peak_r, rms_r = num(keys, "analyze_coach_peak"), num(keys, "analyze_coach_rms")
    messages = int(num(keys, "analyze_messages"))
    rows.append(dict(section="recorder", id="analyze", name=f"Rust: wagon_bag analyze, whole bag, every figure{tag}",
                     reps=int(num(keys, "analyze_runs")), median_s=num(keys, "analyze_seconds"),
                     median_cpu_s=num(keys, "analyze_cpu_s"), ratio_to=None,
                     figure=f"{messages / 1e6:.2f} M messages",
                     note=f"peak RSS {num(keys, 'analyze_rss_mib'):.0f} MiB"))
    figures_ok = True
    for key, name in (("rust_read_bag", "wagon_analysis.read_bag + pandas, Rust reader, the Imu topic"),
                      ("rust_read_column", "wagon_analysis.read_bag + pandas, Rust reader, one column"),
                      ("py_read_bag", "wagon_analysis.read_bag + pandas, Python reader, the Imu topic")):
        peak_p, rms_p = num(keys, f"{key}_peak"), num(keys, f"{key}_rms")
        same = abs(peak_r - peak_p) <= FIGURE_RTOL * abs(peak_r) and abs(rms_r - rms_p) <= FIGURE_RTOL * abs(rms_r)
        figures_ok = figures_ok and same
        rows.append(dict(section="recorder", id=key, name=f"{name}, coach peak/RMS a",
                         reps=1, median_s=num(keys, f"{key}_seconds"), median_cpu_s=num(keys, f"{key}_cpu_s"),
                         ratio_to="analyze",
                         figure=f"{int(num(keys, f'{key}_messages')) / 1e6:.2f} M messages read",
                         note=f"peak {peak_p:.6g}, RMS {rms_p:.6g} m/s² "
                              f"({'equal to analyze to 1e-9' if same else 'DIFFERENT FROM ANALYZE'}); "
                              f"peak RSS {num(keys, f'{key}_rss_mib'):.0f} MiB"))
    versions = {"mcap": keys.get("version_mcap", ["?"])[0]}
    try:
        from importlib.metadata import version
        versions["mcap-ros2-support"] = version("mcap-ros2-support")
        versions["pandas"] = version("pandas")
    except Exception:
        pass
    versions["analyze bag"] = f"{keys.get('analyze_bag', ['?'])[0]}, {messages} messages"
    return {"rows": rows, "versions": versions}, ok and figures_ok


def main(argv):
    if argv[:1] == ["check-dds"]:
        check_dds(argv[1], argv[2:])
        return 0
    if len(argv) != 3 or argv[0] not in ("dds", "recorder"):
        sys.exit(__doc__)
    doc, ok = {"dds": dds, "recorder": recorder}[argv[0]](read_keys(argv[1]))
    with open(argv[2], "w") as f:
        json.dump(doc, f, indent=1)
    if not ok:
        print(f"rows.py: the {argv[0]} part failed its check (see {argv[2]})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
