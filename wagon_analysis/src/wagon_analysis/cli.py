"""``wagon-analysis``: info, plot and compare rosbag2 bags of wagon runs from the command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .bag import BagError, bag_info


def expand_bags(paths) -> list[Path]:
    """Bag paths; a ``wagon run`` output folder (``<out>/<run>/bag/``) stands for all its bags."""
    out = []
    for p in map(Path, paths):
        if p.is_dir() and not (p / "metadata.yaml").exists() and not any(p.glob("*.mcap")):
            inner = sorted(d.parent for d in p.glob("*/bag/metadata.yaml")) or sorted(
                d.parent for d in p.glob("*/metadata.yaml")
            )
            if inner:
                out.extend(d / "bag" if (d / "bag").is_dir() else d for d in inner)
                continue
        out.append(p)
    return out


def cmd_info(args) -> int:
    for p in expand_bags(args.bags):
        info = bag_info(p)
        print(f"bag {info.path}")
        print(f"  files: {', '.join(str(f.name) for f in info.files)}")
        if info.version is not None:
            print(f"  rosbag2 metadata version {info.version}, storage {info.storage_identifier}")
        if info.duration_ns is not None:
            print(f"  duration {info.duration_ns / 1e9:.3f} s (recording time)")
        if info.message_count is not None:
            print(f"  messages {info.message_count}")
        if info.custom_data:
            print("  custom_data: " + ", ".join(f"{k}={v}" for k, v in sorted(info.custom_data.items())))
        width = max([len(t) for t in info.topics] + [5])
        for t in info.topics.values():
            count = "?" if t.count is None else str(t.count)
            print(f"  {t.name:{width}}  {count:>8}  {t.type}")
    return 0


def cmd_plot(args) -> int:
    from .plots import load_runs, plot_runs

    bags = expand_bags(args.bags)
    runs = load_runs(bags)
    for path in plot_runs(runs, args.out):
        print(path)
    return 0


def cmd_compare(args) -> int:
    from .compare import compare_bags

    c = compare_bags(args.first, args.second, rust=not args.no_rust)
    if args.json:
        table = c.table().reset_index()
        print(json.dumps({"names": list(c.names), "table": json.loads(table.to_json(orient="records")),
                          "comfort": c.comfort(), "rust_error": c.rust_error}, indent=1))
    else:
        print(c.format())
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="wagon-analysis",
        description="Read, plot and compare rosbag2 MCAP bags of the railway-wagon simulation "
        "(a bag is a rosbag2 directory, a .mcap file, or a `wagon run` output folder for all its bags).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    i = sub.add_parser("info", help="topics, types and message counts of bags")
    i.add_argument("bags", nargs="+", metavar="BAG")
    i.set_defaults(func=cmd_info)
    pl = sub.add_parser("plot", help="the paper's figures (displacement, velocity, acceleration, PSD) as PNG")
    pl.add_argument("bags", nargs="+", metavar="BAG", help="bags to overlay, e.g. the passive and the PID bag")
    pl.add_argument("--out", default="figures", metavar="DIR", help="where the PNG files go (default: figures)")
    pl.set_defaults(func=cmd_plot)
    c = sub.add_parser("compare", help="peak/RMS per body and the comfort improvement of the second bag over the first")
    c.add_argument("first", metavar="PASSIVE_BAG")
    c.add_argument("second", metavar="PID_BAG")
    c.add_argument("--json", action="store_true", help="print the table as JSON")
    c.add_argument("--no-rust", action="store_true", help="only the figures computed from the samples (no wagon_bag)")
    c.set_defaults(func=cmd_compare)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    from .compare import AnalysisError

    try:
        return args.func(args)
    except (BagError, AnalysisError) as e:
        print(f"wagon-analysis: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
