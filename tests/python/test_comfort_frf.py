"""wagon_analysis.comfort (the figures of `wagon comfort` for a Series, an array or a DataFrame) and
the `wagon frf --json` readers (frf_frame, frf_profile_frame, frf_stochastic_frame) on a small
hand-written JSON in the schema docs/DESIGN.md gives for `wagon frf`, and on the command's own
output. No DDS; the tests that run `wagon` need the binary (target/debug unless WAGON_BIN_DIR says
otherwise)."""

import json
import subprocess

import numpy as np
import pandas as pd
import pytest

import wagon_analysis
from wagon_analysis.compare import AnalysisError
from wagon_analysis.frf import FrfJsonError
from wagon_testlib import binary

pytestmark = pytest.mark.no_dds

RATE_HZ = 250.0


@pytest.fixture
def wagon(monkeypatch):
    exe = binary("wagon")
    monkeypatch.setenv("WAGON", exe)
    return exe


def ride(seconds=30.0, rate_hz=RATE_HZ):
    t = np.arange(int(seconds * rate_hz)) / rate_hz
    z = 0.5 * np.sin(2 * np.pi * 4.0 * t) + 0.05 * np.random.default_rng(3).standard_normal(t.size)
    y = 0.2 * np.sin(2 * np.pi * 1.0 * t + 0.3)
    return t, y, z


def test_comfort_gives_the_figures_of_wagon_comfort(wagon, tmp_path):
    t, y, z = ride()
    csv = tmp_path / "ride.csv"
    pd.DataFrame({"time": t, "a_y": y, "a_z": z}).to_csv(csv, index=False, float_format="%.17g")
    done = subprocess.run([wagon, "comfort", str(csv), "--json"], capture_output=True, text=True, check=True)
    cli = json.loads(done.stdout)["comfort"]

    both = wagon_analysis.comfort(pd.DataFrame({"a_y": y, "a_z": z}, index=t))
    assert both.samples == t.size and set(both.axes) == {"y", "z"}
    assert not both.vertical_only
    assert both.n_mv == cli["mean_comfort"]["n_mv"]
    for axis, figures in zip(("y", "z"), cli["axes"], strict=True):
        for key in wagon_analysis.record_comfort.AXIS_FIGURES:
            assert both.axes[axis][key] == figures[key], (axis, key)
    p95 = both.frame()["a_p95_m_s2"]
    assert both.n_mv == pytest.approx(6 * np.hypot(p95["y"], p95["z"]), rel=1e-12)
    cc = both.cc("z")
    assert cc.index[0] == pytest.approx(5.0) and len(cc) == 26 and cc.max() == both.axes["z"]["cc_max_m_s2"]

    # One axis: a Series with its time index, or an array with the rate: the same figures.
    series = wagon_analysis.comfort(pd.Series(z, index=t))
    array = wagon_analysis.comfort(z, axis="z", sample_rate_hz=RATE_HZ)
    assert series.vertical_only and series.mean_comfort_scale == array.mean_comfort_scale
    assert series.axes["z"]["sperling_wz"] == pytest.approx(both.axes["z"]["sperling_wz"], rel=1e-12)
    assert array.axes["z"]["en_12299_rms_m_s2"] == pytest.approx(series.axes["z"]["en_12299_rms_m_s2"], rel=1e-9)
    lateral = wagon_analysis.comfort(pd.Series(y, index=pd.to_timedelta(t, unit="s")), axis="y")
    assert lateral.axes["y"]["en_12299_weighting"] == "Wd"
    assert lateral.axes["y"]["cc_max_m_s2"] == pytest.approx(both.axes["y"]["cc_max_m_s2"], rel=1e-9)


def test_comfort_refuses_bad_records_saying_why(wagon):
    t, _, z = ride(seconds=6.0)
    bad = z.copy()
    bad[100] = np.nan
    with pytest.raises(AnalysisError, match="line 102: column `a_z`: `NaN` is not a finite number"):
        wagon_analysis.comfort(pd.Series(bad, index=t))
    with pytest.raises(AnalysisError, match="one 5 s window"):
        wagon_analysis.comfort(z[:1000], sample_rate_hz=RATE_HZ)
    gap = np.delete(t, 700)
    with pytest.raises(AnalysisError, match="line 702: time step"):
        wagon_analysis.comfort(pd.Series(z[: gap.size], index=gap))
    with pytest.raises(ValueError, match="axis 'w' is not one of x, y, z"):
        wagon_analysis.comfort(z, axis="w", sample_rate_hz=RATE_HZ)
    with pytest.raises(ValueError, match="give sample_rate_hz"):
        wagon_analysis.comfort(z)
    with pytest.raises(ValueError, match="no a_x, a_y or a_z column"):
        wagon_analysis.comfort(pd.DataFrame({"speed": z}, index=t))


FREQUENCIES = [1.0, 2.0, 4.0]
FRF = {
    "model": "paper",
    "source": "paper",
    "frequency_hz": FREQUENCIES,
    "transfer_functions": [
        {
            "output": "car_body.centre.acceleration",
            "input": "rail_height.wheel_1",
            "unit": "m/s^2 per m",
            "re": [1.0, 0.0, -3.0],
            "im": [0.0, 2.0, 0.0],
        },
        {
            "output": "car_body.centre.acceleration",
            "input": "actuator.force",
            "unit": "m/s^2 per N",
            "re": [1e-5, 1e-5, 0.0],
            "im": [-1e-5, 0.0, -2e-5],
        },
    ],
    "runs": [
        {
            "name": "passive",
            "loop": "open",
            "speed_m_s": 40.0,
            "profile_response": [
                {"output": "car_body.centre.acceleration", "unit": "m/s^2 per m", "re": [0.5, 0, 0], "im": [0, 0, -1]}
            ],
            "stochastic": {
                "track": "fra_class_4",
                "band_hz": [0.5, 30.0],
                "outputs": [
                    {
                        "output": "car_body.centre.acceleration",
                        "psd_m2_s4_per_hz": [1e-3, 2e-3, 5e-4],
                        "rms_m_s2": 0.25,
                        "wb_rms_m_s2": 0.2,
                        "wk_rms_m_s2": 0.21,
                        "sperling_wz": 2.4,
                    }
                ],
            },
        },
        {
            "name": "pid",
            "loop": "closed",
            "speed_m_s": 40.0,
            "profile_response": [
                {"output": "car_body.centre.acceleration", "unit": "m/s^2 per m", "re": [0.1, 0, 0], "im": [0, 0.1, 0]}
            ],
            "stochastic": None,
        },
    ],
}


def test_frf_frame_reads_every_transfer_function_as_long_rows(tmp_path):
    path = tmp_path / "frf.json"
    path.write_text(json.dumps(FRF))
    for source in (FRF, json.dumps(FRF), path, str(path)):
        df = wagon_analysis.frf_frame(source)
        assert list(df.columns) == ["frequency_hz", "output", "input", "re", "im", "magnitude", "phase_deg"]
        assert len(df) == 2 * len(FREQUENCIES)
        assert df.attrs["model"] == "paper"
        assert df.attrs["units"][("car_body.centre.acceleration", "actuator.force")] == "m/s^2 per N"
    rail = df[df["input"] == "rail_height.wheel_1"].set_index("frequency_hz")
    np.testing.assert_allclose(rail["magnitude"], [1.0, 2.0, 3.0])
    np.testing.assert_allclose(rail["phase_deg"], [0.0, 90.0, 180.0])
    force = df[df["input"] == "actuator.force"].set_index("frequency_hz")
    assert force.loc[1.0, "phase_deg"] == pytest.approx(-45.0)
    assert force.loc[4.0, "magnitude"] == pytest.approx(2e-5)

    profile = wagon_analysis.frf_profile_frame(FRF)
    assert sorted(set(profile["run"])) == ["passive", "pid"] and len(profile) == 2 * len(FREQUENCIES)
    passive = profile[profile["run"] == "passive"].set_index("frequency_hz")
    assert passive.loc[4.0, "phase_deg"] == pytest.approx(-90.0) and passive.loc[1.0, "magnitude"] == 0.5
    assert (profile[profile["run"] == "pid"]["loop"] == "closed").all()


def test_frf_stochastic_frame_gives_the_figures_and_the_psd_per_run():
    figures = wagon_analysis.frf_stochastic_frame(FRF)
    assert len(figures) == 1  # pid has no stochastic part
    row = figures.iloc[0]
    assert (row["run"], row["track"], row["band_lo_hz"], row["band_hi_hz"]) == ("passive", "fra_class_4", 0.5, 30.0)
    assert (row["wb_rms_m_s2"], row["sperling_wz"]) == (0.2, 2.4)
    psd = wagon_analysis.frf_stochastic_frame(FRF, psd=True)
    assert list(psd.columns) == ["run", "output", "frequency_hz", "psd_m2_s4_per_hz"]
    assert psd["psd_m2_s4_per_hz"].tolist() == [1e-3, 2e-3, 5e-4]
    vehicle = {k: v for k, v in FRF.items() if k != "runs"}
    assert wagon_analysis.frf_stochastic_frame(vehicle).empty
    assert wagon_analysis.frf_profile_frame(vehicle).empty


def test_frf_readers_name_what_is_wrong(tmp_path):
    short = json.loads(json.dumps(FRF))
    short["transfer_functions"][1]["im"] = [0.0]
    with pytest.raises(FrfJsonError, match=r"transfer_functions\[1\]: `re` and `im` need one value per frequency"):
        wagon_analysis.frf_frame(short)
    no_grid = {k: v for k, v in FRF.items() if k != "frequency_hz"}
    with pytest.raises(FrfJsonError, match="no `frequency_hz`"):
        wagon_analysis.frf_frame(no_grid)
    broken = json.loads(json.dumps(FRF))
    del broken["runs"][0]["stochastic"]["outputs"][0]["wk_rms_m_s2"]
    with pytest.raises(FrfJsonError, match=r"runs\[0\]\.stochastic\.outputs\[0\]: no `wk_rms_m_s2`"):
        wagon_analysis.frf_stochastic_frame(broken)
    with pytest.raises(FrfJsonError, match="not JSON"):
        wagon_analysis.frf_frame("{not json")
    with pytest.raises(FrfJsonError, match="missing.json"):
        wagon_analysis.frf_frame(tmp_path / "missing.json")


def test_the_readers_take_what_wagon_frf_prints(wagon):
    done = subprocess.run(
        [wagon, "frf", "two_bogie_random", "--count", "200", "--json"], capture_output=True, text=True, check=True
    )
    printed = json.loads(done.stdout)
    df = wagon_analysis.frf_frame(done.stdout)
    # five outputs (three floor points, two bogies) x six inputs (four wheelsets, two actuators)
    assert len(df) == 5 * 6 * 200 and df.attrs["model"] == "two_bogie"
    first = printed["transfer_functions"][0]
    rows = df[(df["output"] == first["output"]) & (df["input"] == first["input"])]
    np.testing.assert_array_equal(rows["re"], first["re"])
    np.testing.assert_allclose(rows["magnitude"], np.hypot(first["re"], first["im"]), rtol=1e-15)
    figures = wagon_analysis.frf_stochastic_frame(printed).set_index(["run", "output"])
    centre = figures.xs("car_body.centre.acceleration", level="output")["wb_rms_m_s2"]
    assert list(centre.index) == ["passive", "skyhook", "modal_skyhook", "lqg"]
    # every controller lowers the centre-floor Wb RMS, as in the Rust table
    assert (centre.iloc[1:] < centre["passive"]).all()
    profile = wagon_analysis.frf_profile_frame(printed)
    assert set(profile.loc[profile["run"] == "lqg", "loop"]) == {"closed"}
