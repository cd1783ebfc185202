"""`wagon sweep`'s runs.parquet, read by pandas (pyarrow): the same table as its runs.csv, typed.

No DDS: the sweep runs in process.
"""

import subprocess

import pandas as pd
import pytest

from wagon_testlib import ROOT, binary

pytestmark = pytest.mark.no_dds


def sweep(spec_text, tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(spec_text)
    out = tmp_path / "sweep"
    subprocess.run([binary("wagon"), "sweep", str(spec), "--out", str(out)], check=True, capture_output=True)
    return pd.read_parquet(out / "runs.parquet"), pd.read_csv(out / "runs.csv", keep_default_na=False, na_values=[""])


def test_parquet_is_the_csv_typed(tmp_path):
    # A float axis, a string axis, an integer axis (the seeds), and a gain that makes the loop
    # unstable, so that the controlled run fails and its figures are nulls.
    base = (ROOT / "launch_scripts/scenarios/paper_random.yaml").read_text().replace("duration: 20.0", "duration: 2.0")
    (tmp_path / "base.yaml").write_text(base)
    parquet, csv = sweep(
        "base: base.yaml\n"
        "axes:\n"
        "  runs.pid.controller.gains.kp: [269.4, 1.0e6]\n"
        "  runs.pid.controller.feedback: [accelerometer, displacement]\n"
        "seeds: 2\n",
        tmp_path,
    )
    assert list(parquet.columns) == list(csv.columns)
    assert len(parquet) == 8
    assert parquet["index"].dtype == "int64" and parquet["track.seed"].dtype == "int64"
    assert parquet["runs.pid.controller.gains.kp"].dtype == "float64"
    assert parquet["runs.pid.controller.feedback"].map(type).eq(str).all()
    figures = [c for c in csv.columns if c.split(".")[0] in ("passive", "pid")]
    assert figures and all(parquet[c].dtype == "float64" for c in figures)
    pid = [c for c in figures if c.startswith("pid.")]
    failed = parquet["status"] != "ok"
    assert failed.sum() == 4 and (parquet.loc[failed, "runs.pid.controller.gains.kp"] == 1.0e6).all()
    assert parquet.loc[failed, "status"].str.contains("unstable").all()
    assert parquet.loc[failed, pid].isna().all().all()
    assert parquet.loc[~failed, "pid.coach.wb_rms"].notna().all()
    # EN 12299's Cc needs 5 s windows: a 2 s run has none, a null too.
    assert parquet["passive.coach.cc_max"].isna().all()
    assert parquet["passive.coach.wb_rms"].notna().all()
    # Value for value the CSV's (round-trip exact numbers), row for row in its order.
    pd.testing.assert_frame_equal(parquet, csv, check_dtype=False)
