#!/usr/bin/env python3
"""Plot the coach acceleration live, with rclpy, while `wagon run paper` runs in another terminal.

    terminal 1:  python wagon_analysis/examples/live_coach_acceleration.py --out coach_live.png
    terminal 2:  target/release/wagon run paper

Both terminals need the same ROS_DOMAIN_ID, and DDS must stay on this host (see the README). Start
this script first: it only hears what is published after it has subscribed. It redraws the figure
every second (each run, passive then pid, is a line of its own) into --out, or in a window with
--window, and ends when no message has come for --idle seconds after the runs (or on Ctrl-C).
"""

import argparse
import sys
import time


def main():
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--out", default="coach_acceleration_live.png", help="PNG file, rewritten every second")
    ap.add_argument("--window", action="store_true", help="draw in a window instead (needs a display)")
    ap.add_argument("--idle", type=float, default=5.0, help="stop after this many seconds without messages")
    ap.add_argument("--timeout", type=float, default=900.0, help="give up after this many seconds")
    args = ap.parse_args()

    import matplotlib

    if not args.window:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wagon_analysis.live import Collector
    from wagon_analysis.names import CLOCK, COACH_ACCELEROMETER

    topic = COACH_ACCELEROMETER
    fig, ax = plt.subplots(figsize=(10, 4))
    if args.window:
        plt.ion()
        plt.show()

    def draw(collector):
        ax.clear()
        for i in range(collector.runs()):
            df = collector.to_dataframes(i)[topic]
            ax.plot(df.index, df["linear_acceleration.z"], linewidth=0.7, label=f"run {i + 1} ({len(df)} samples)")
        ax.set_xlabel("sim time (s)")
        ax.set_ylabel("coach acceleration (m/s²)")
        ax.grid(True, alpha=0.3)
        if collector.runs():
            ax.legend(loc="upper right")
        fig.tight_layout()
        if args.window:
            plt.pause(0.01)
        else:
            fig.savefig(args.out, dpi=100)

    started = time.monotonic()
    with Collector(topics=[topic, CLOCK]) as collector:
        print(f"listening on {topic} (ROS_DOMAIN_ID from the environment); start `wagon run paper` now", flush=True)
        try:
            while time.monotonic() - started < args.timeout:
                time.sleep(1.0)
                draw(collector)
                quiet = collector.seconds_since_last_message()
                sim = collector.sim_time()
                print(f"\rsim time {sim:8.3f} s, runs {collector.runs()}, samples {collector.counts()[topic]:6d}",
                      end="", flush=True)
                if quiet is not None and quiet > args.idle:
                    break
        except KeyboardInterrupt:
            pass
    print()
    draw(collector)
    for i in range(collector.runs()):
        a = collector.to_dataframes(i)[topic]["linear_acceleration.z"]
        print(f"run {i + 1}: {len(a)} samples, t = {a.index[0]:.3f} .. {a.index[-1]:.3f} s, "
              f"peak |a| {a.abs().max():.4g} m/s²")
        if a.index[0] > 0:
            print(f"  (the first {a.index[0]:.3f} s were published before this subscriber was matched: "
                  "start this script before `wagon run`, which waits for the subscribers it has discovered)")
    if not args.window:
        print(f"figure: {args.out}")
    return 0 if collector.runs() else 1


if __name__ == "__main__":
    sys.exit(main())
