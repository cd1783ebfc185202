"""The Python binding (wagon_analysis.simulate, sweep, modes, frequency_response): the same
figures, traces and tables as the `wagon` commands, bad input as WagonError naming what is wrong,
the GIL released while Rust runs, Ctrl-C stopping a sweep cleanly. No DDS."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pandas as pd
import pytest
import yaml

import wagon_analysis as wa
from wagon_testlib import ROOT, binary

pytestmark = pytest.mark.no_dds

SCENARIOS = ROOT / "launch_scripts" / "scenarios"


def wagon_json(*args):
    done = subprocess.run([binary("wagon"), *args, "--json"], capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def read_trace_csv(path):
    return pd.read_csv(path)


@pytest.mark.parametrize("name", ["paper", "two_bogie_bump"])
def test_simulate_gives_the_figures_and_traces_of_wagon_simulate(name, tmp_path):
    sim = wa.simulate(name)
    assert sim.document == wagon_json("simulate", name, "--trace-csv", str(tmp_path))
    runs = [run["name"] for run in sim.document["runs"]]
    assert list(sim.traces) == runs and len(runs) >= 2
    for run in runs:
        pd.testing.assert_frame_equal(sim.traces[run], read_trace_csv(tmp_path / f"{run}.csv"))
    # The figures frame holds the document's numbers: one row per run and body or position.
    figures = sim.figures
    assert list(figures.index.get_level_values("run").unique()) == runs
    first = sim.document["runs"][0]
    places = first.get("bodies") or first["floor"]
    for place, values in places.items():
        assert figures.loc[(first["name"], place), "wb_rms"] == values["wb_rms"]


def test_a_scenario_dict_is_the_scenario_file_it_was_read_from(tmp_path):
    scenario = yaml.safe_load((SCENARIOS / "two_bogie_random.yaml").read_text())
    scenario["duration"] = 5.0
    scenario["track"]["seed"] = 7
    file = tmp_path / "short.yaml"
    file.write_text(yaml.safe_dump(scenario))
    from_dict, from_file = wa.simulate(scenario), wa.simulate(file)
    assert from_dict.document == from_file.document == wagon_json("simulate", str(file))
    passive = from_dict.traces["passive"]
    assert passive["time"].iloc[-1] == pytest.approx(5.0, abs=0.002)
    # A different seed is a different ride: the dict's keys are really used.
    assert from_dict.document != wa.simulate("two_bogie_random").document


def test_sweep_gives_the_table_of_wagon_sweep(tmp_path):
    base = (SCENARIOS / "paper_random.yaml").read_text().replace("duration: 20.0", "duration: 2.0")
    (tmp_path / "base.yaml").write_text(base)
    spec = tmp_path / "spec.yaml"
    spec.write_text("base: base.yaml\naxes:\n  track.speed: [20.0, 40.0]\nseeds: 3\n")
    cli_out = tmp_path / "cli"
    subprocess.run([binary("wagon"), "sweep", str(spec), "--out", str(cli_out)], check=True, capture_output=True)
    # Rows are written as runs finish; the binding gives them in run order.
    cli = pd.read_parquet(cli_out / "runs.parquet").sort_values("index").reset_index(drop=True)

    frame = wa.sweep(spec, jobs=2)
    assert len(frame) == 6 and (frame["status"] == "ok").all()
    pd.testing.assert_frame_equal(frame, cli)
    assert frame.attrs["sweep"]["runs"] == 6
    # Shards of the same sweep, through the binding, hold every run once between them.
    shards = [wa.sweep(spec, tmp_path / f"shard{k}", shard=f"{k}/2") for k in (1, 2)]
    joined = pd.concat(shards).sort_values("index").reset_index(drop=True)
    assert all(len(shard) == 3 for shard in shards)
    pd.testing.assert_frame_equal(joined, cli)


def test_a_sweep_spec_as_a_dict_is_the_spec_file(tmp_path, monkeypatch):
    base = (SCENARIOS / "paper_random.yaml").read_text().replace("duration: 20.0", "duration: 2.0")
    (tmp_path / "base.yaml").write_text(base)
    spec = {"base": "base.yaml", "axes": {"track.speed": [20.0, 40.0]}, "seeds": 2}
    (tmp_path / "spec.yaml").write_text(yaml.safe_dump(spec))
    from_file = wa.sweep(tmp_path / "spec.yaml")
    monkeypatch.chdir(tmp_path)  # a relative base in a dict: from the working directory
    out = tmp_path / "from_dict"
    from_dict = wa.sweep(spec, out)
    assert len(from_dict) == 4 and (from_dict["status"] == "ok").all()
    pd.testing.assert_frame_equal(from_dict, from_file)
    again = wa.sweep(spec, out, resume=True)  # the same dict is the same sweep
    assert again.attrs["sweep"]["runs"] == 4
    pd.testing.assert_frame_equal(again, from_file)


def test_modes_and_frequency_response_are_the_commands():
    vehicle = wa.modes("manchester")
    document = wagon_json("modes", "--vehicle", "manchester")
    assert vehicle.to_dict("records") == document["modes"]
    assert vehicle.attrs["real_poles"] == document["real_poles"]
    paper = wa.modes("paper", coupling="physical")
    assert paper.to_dict("records") == wagon_json("modes", "paper", "--coupling", "physical")["modes"]
    assert set(paper["body"]) >= {"coach", "bogie"}

    frf = wa.frequency_response("two_bogie_random", count=40, track_class=4)
    assert frf == wagon_json("frf", "two_bogie_random", "--count", "40", "--track-class", "4")
    frame = wa.frf_frame(frf)
    assert frame["frequency_hz"].nunique() == 40


@pytest.mark.parametrize(
    ("call", "named"),
    [
        (lambda tmp: wa.simulate("no_such_scenario"), "no_such_scenario"),
        (lambda tmp: wa.simulate({**paper_dict(), "duration": -1.0}), "duration"),
        (lambda tmp: wa.modes("paper", coupling="sideways"), "sideways"),
        (lambda tmp: wa.frequency_response("paper", speed=-3.0), "speed"),
        (lambda tmp: wa.frequency_response("paper", count=1), "--count"),
        (lambda tmp: wa.sweep(tmp / "missing.yaml", tmp / "out"), "missing.yaml"),
        (lambda tmp: wa.sweep(spec_with(tmp, "axes:\n  track.no_key: [1, 2]\n"), tmp / "out"), "track.no_key"),
        (lambda tmp: wa.sweep(spec_with(tmp, "axes:\n  track.speed: [10.0]\n"), tmp / "out", shard="3/2"), "3/2"),
    ],
    ids=["scenario", "dict-key", "coupling", "speed", "count", "spec-file", "axis", "shard"],
)
def test_bad_input_is_a_wagon_error_naming_what_is_wrong(call, named, tmp_path):
    with pytest.raises(wa.WagonError, match=named.replace(".", r"\.")) as raised:
        call(tmp_path)
    assert isinstance(raised.value, ValueError)
    assert not (tmp_path / "out" / "runs.csv").exists()


def paper_dict():
    return yaml.safe_load((SCENARIOS / "paper.yaml").read_text())


def spec_with(tmp, text):
    spec = tmp / "spec.yaml"
    spec.write_text("base: paper\n" + text)
    return spec


def test_the_gil_is_released_while_rust_runs():
    # While one thread is inside the binding, the main thread keeps running Python: with the GIL
    # held it would stop for the whole call. The run is made long enough to tell for any build.
    scenario = yaml.safe_load((SCENARIOS / "two_bogie_random.yaml").read_text())

    def simulate(scenario, span):
        span["start"] = time.monotonic()
        wa.simulate(scenario)
        span["end"] = time.monotonic()

    while True:
        span = {}
        worker = threading.Thread(target=simulate, args=(scenario, span))
        ticks = []
        worker.start()
        while worker.is_alive():
            ticks.append(time.monotonic())
            time.sleep(0.001)
        worker.join()
        duration = span["end"] - span["start"]
        if duration > 0.2:
            break
        scenario["duration"] *= 4
    inside = [t for t in ticks if span["start"] < t < span["end"]]
    gaps = [b - a for a, b in zip([span["start"], *inside], [*inside, span["end"]], strict=True)]
    assert max(gaps) < 0.5 * duration, f"the main thread stood still for {max(gaps):.3f} of {duration:.3f} s"


def test_ctrl_c_stops_a_sweep_that_resumes_with_every_run_once(tmp_path):
    base = (SCENARIOS / "two_bogie_random.yaml").read_text()
    (tmp_path / "base.yaml").write_text(base)
    spec = tmp_path / "spec.yaml"
    spec.write_text("base: base.yaml\naxes:\n  speed: {from: 20.0, to: 60.0, step: 5.0}\nseeds: 2\n")
    out = tmp_path / "sweep"
    script = textwrap.dedent(
        f"""
        import wagon_analysis as wa
        try:
            wa.sweep({str(spec)!r}, {str(out)!r}, jobs=1)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            raise SystemExit(7)
        print("finished", flush=True)
        """
    )
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    runs_csv = out / "runs.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (runs_csv.exists() and len(runs_csv.read_text().splitlines()) >= 2):
        time.sleep(0.05)
    assert child.poll() is None, "the sweep ended before it could be interrupted"
    os.kill(child.pid, signal.SIGINT)
    stdout, _ = child.communicate(timeout=120)
    assert child.returncode == 7 and stdout.strip() == "interrupted"
    kept = pd.read_csv(runs_csv)
    assert 1 <= len(kept) < 18

    frame = wa.sweep(spec, out, resume=True)
    assert sorted(frame["index"]) == list(range(18))
    resumed = frame.set_index("index").loc[kept["index"]]
    assert (resumed["status"] == "ok").all()
    assert list(resumed["speed"]) == list(kept["speed"])
