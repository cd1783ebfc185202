"""Soak, short version (issue 6, item 6): tests/soak/run.sh without --full.

30 s of sim time at 1 kHz in lockstep (`wagon run` with its recording, and a standalone
`wagon_bag record --all`), resident memory of the five processes sampled every 2 s: growth over the
last part of the run below the bound, and every step of every topic in both bags. The script makes
its own network namespace (nested in tests/run.sh's). The full hour: `bash tests/soak/run.sh --full`.
"""

import json
import os
import shutil
import subprocess
import sys

from wagon_analysis.names import RIDE_COMFORT
from wagon_testlib import BIN_DIR, ROOT


def test_soak_short(tmp_path):
    env = dict(os.environ, SOAK_BUILD="0", WAGON_VENV=os.environ.get("WAGON_VENV", str(ROOT / ".venv")))
    env.pop("ROS_DOMAIN_ID", None)
    assert BIN_DIR == ROOT / "target" / "debug", "the short soak runs the debug build"
    keep = tmp_path / "soak"
    p = subprocess.run(["bash", str(ROOT / "tests/soak/run.sh"), "--keep", str(keep)], env=env,
                       capture_output=True, text=True, timeout=900)
    print(p.stdout)
    print(p.stderr, file=sys.stderr)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "soak passed" in p.stdout
    # The figures are read from what the script wrote, not from its exit status alone.
    report = json.loads((keep / "check.json").read_text())
    assert not report["failures"]
    assert sorted(r["process"] for r in report["memory"]) == sorted(
        ["wagon", "wagon_bag", "track_input", "pid_controller", "wagon_plant"])
    per_step = [r for r in report["bags"] if r["topic"] != RIDE_COMFORT]
    assert len(per_step) == 14 and all(r["missing"] == 0 and r["last_step"] == 30000 for r in per_step)
    # 2 x 44 MB of bags: pytest keeps the last three runs' directories.
    shutil.rmtree(keep / "run" / "pid" / "bag")
    shutil.rmtree(keep / "recorder_bag")
