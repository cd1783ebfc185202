#!/usr/bin/env python3
"""Compare the passive and the PID bag of `wagon run paper` and print the comfort improvement.

    python wagon_analysis/examples/compare_bags.py runs/paper_<time>/passive/bag runs/paper_<time>/pid/bag

Peak and RMS come from the samples (pandas, via wagon_analysis.read_bag); the comfort figures
(ISO 2631-1 Wk RMS, Sperling Wz, the comfort label) from the Rust `wagon_bag analyze --json`, which
is where the project computes them.
"""

import sys

from wagon_analysis import BagError
from wagon_analysis.compare import AnalysisError, compare_bags
from wagon_analysis.names import COACH


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    passive, pid = argv
    try:
        comparison = compare_bags(passive, pid)
    except (BagError, AnalysisError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1

    table = comparison.table()
    print(table[[*comparison.names, "improvement_percent"]].to_string(float_format=lambda v: f"{v:.4g}"))
    print()
    if comparison.rust_error:
        print(f"no comfort figures: {comparison.rust_error}")
        return 1
    coach = comparison.comfort()[COACH]
    before, after = coach["wk_rms"]
    print(f"coach ISO 2631-1 Wk RMS: {before:.3f} -> {after:.3f} m/s², "
          f"comfort improvement {coach['wk_rms_improvement_percent']:+.1f} %")
    before, after = coach["sperling_wz"]
    print(f"coach Sperling Wz:       {before:.3f} -> {after:.3f}, "
          f"improvement {coach['sperling_wz_improvement_percent']:+.1f} %")
    before, after = (label.replace("_", " ") for label in coach["comfort"])
    print(f"coach comfort label:     {before} -> {after}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
