"""The Python analysis package (wagon_analysis) against a real `wagon run paper`.

One `wagon run paper` for the whole module (module-scoped fixture), with a
wagon_analysis.live.Collector (real rclpy) subscribed before it starts; every test shares its
two bags (passive, pid) and the collection. Opens DDS, so it runs only inside the private network
namespace of tests/run.sh (conftest.py skips it elsewhere).
"""

import os
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import wagon_analysis
from wagon_analysis import BagError, bag_info, read_bag
from wagon_analysis.compare import compare_bags, rust_analyze
from wagon_analysis.names import (
    ACCELEROMETERS,
    ACTUATOR_FORCE,
    ACTUATOR_FORCE_COMMAND,
    BODY_NAMES,
    BOGIE_ACCELEROMETER,
    CLOCK,
    COACH,
    COACH_ACCELEROMETER,
    TRACK_IRREGULARITY,
    WAGON_STATE,
    WHEEL_NAMES,
)
from wagon_testlib import BIN_DIR, PAPER_STEPS, ROOT, binary, new_domain

FIXTURES = ROOT.parent / "shared" / "fixtures" / "rosbag2"
CLI = Path(sys.executable).with_name("wagon-analysis")
EXAMPLES = ROOT / "wagon_analysis" / "examples"


def tool_env():
    """The tests' own wagon_bag (target/debug unless WAGON_BIN_DIR says otherwise)."""
    return dict(os.environ, WAGON_BAG=binary("wagon_bag"))


@pytest.fixture(scope="module", autouse=True)
def use_tests_wagon_bag():
    old = os.environ.get("WAGON_BAG")
    os.environ["WAGON_BAG"] = binary("wagon_bag")
    yield
    if old is None:
        os.environ.pop("WAGON_BAG", None)
    else:
        os.environ["WAGON_BAG"] = old


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """`wagon run paper --out TMP` with a Collector listening from before the start (wagon run
    starts the plant once every `/wagon/state` subscriber there is listens, this one included)."""
    from wagon_analysis.live import Collector

    domain = new_domain()
    tmp = tmp_path_factory.mktemp("analysis")
    out = tmp / "paper"
    collector = Collector(domain_id=domain).start()
    try:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), RUST_LOG="warn", WAGON_BIN_DIR=str(BIN_DIR))
        proc = subprocess.Popen([binary("wagon"), "run", "paper", "--out", str(out)], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # While the run goes on, read the collection as a live plot would (thread safety).
        polls = []
        while proc.poll() is None:
            time.sleep(2.0)
            now = collector.to_dataframes()
            polls.append((collector.runs(), len(now[WAGON_STATE]), collector.missing_stamps()))
        stdout, stderr = proc.communicate(timeout=60)
        done = SimpleNamespace(returncode=proc.returncode, stdout=stdout, stderr=stderr)
        assert done.returncode == 0, f"wagon run paper failed:\n{stderr[-3000:]}"
        # Python may still be working through the reader's history when the run ends.
        assert collector.wait_idle(quiet=2.0, timeout=300)
        live = SimpleNamespace(
            runs=collector.runs(),
            frames=collector.all_runs(),
            missing=[collector.missing_stamps(WAGON_STATE, run=i, since_ns=0) for i in range(collector.runs())],
            duplicates=collector.duplicates(),
            polls=polls,
            error=collector.error,
        )
    finally:
        collector.stop()
    return SimpleNamespace(out=out, passive=out / "passive" / "bag", pid=out / "pid" / "bag",
                           table=done.stdout, live=live)


@pytest.fixture(scope="module")
def frames(paper):
    """read_bag of both bags, read once."""
    return {"passive": read_bag(paper.passive), "pid": read_bag(paper.pid)}


@pytest.fixture(scope="module")
def rust(paper):
    """`wagon_bag analyze PASSIVE --compare PID --json`."""
    return rust_analyze(paper.passive, paper.pid)


@pytest.fixture(scope="module")
def csv_export(paper, tmp_path_factory):
    """`wagon_bag analyze PASSIVE --compare PID --csv DIR`: the Rust tool's samples of both bags."""
    d = tmp_path_factory.mktemp("csv")
    subprocess.run([binary("wagon_bag"), "analyze", str(paper.passive), "--compare", str(paper.pid), "--csv", str(d)],
                   check=True, capture_output=True, timeout=600)
    return {run: pd.read_csv(d / f"{run}.csv") for run in ("passive", "pid")}


# ---- (1) read_bag on this project's bags


def one_per_step(frame):
    """wagon_analysis.one_per_step, checking that a re-published step is the same message again."""
    values = frame.drop(columns=[c for c in ("log_time_ns",) if c in frame.columns])
    assert (values.groupby(level=0).nunique(dropna=False) <= 1).all().all(), "a step twice, with other values"
    return wagon_analysis.one_per_step(frame)


@pytest.mark.parametrize("run", ["passive", "pid"])
def test_read_bag_has_every_topic_with_the_metadata_counts(paper, frames, run):
    info = bag_info(getattr(paper, run))
    got = frames[run]
    assert set(got) == set(info.topics)
    expected_topics = {CLOCK, WAGON_STATE, COACH_ACCELEROMETER, BOGIE_ACCELEROMETER, ACTUATOR_FORCE,
                       TRACK_IRREGULARITY} | ({ACTUATOR_FORCE_COMMAND} if run == "pid" else set())
    assert expected_topics <= set(got)
    for topic, meta in info.topics.items():
        assert len(got[topic]) == meta.count, topic
    for topic in expected_topics:
        steps = one_per_step(got[topic])
        assert len(steps) == PAPER_STEPS, topic
        # index = sim time: the stamps of step k are k ms
        np.testing.assert_array_equal(np.round(steps.index.to_numpy() * 1000).astype(int), np.arange(PAPER_STEPS))
    clock = got[CLOCK]
    np.testing.assert_array_equal(clock.index.to_numpy(), (clock["clock.sec"] * 10**9 + clock["clock.nanosec"]) / 1e9)
    imu = got[COACH_ACCELEROMETER]
    assert (imu["orientation_covariance.0"] == -1.0).all()
    assert [f"orientation_covariance.{i}" in imu.columns for i in range(9)] == [True] * 9
    assert "wrench.force.z" in got[ACTUATOR_FORCE].columns


@pytest.mark.parametrize("run", ["passive", "pid"])
def test_read_bag_values_equal_the_rust_csv_export(frames, csv_export, run):
    got, csv = {t: one_per_step(f) for t, f in frames[run].items()}, csv_export[run]
    assert len(csv) == PAPER_STEPS
    state = got[WAGON_STATE]
    np.testing.assert_array_equal(state.index.to_numpy(), csv["time"].to_numpy())
    for body in BODY_NAMES:
        np.testing.assert_array_equal(state[f"position.{body}"].to_numpy(), csv[f"x_{body}"].to_numpy(), err_msg=body)
        np.testing.assert_array_equal(state[f"velocity.{body}"].to_numpy(), csv[f"v_{body}"].to_numpy(), err_msg=body)
    for body, topic in ACCELEROMETERS.items():
        a = got[topic]
        np.testing.assert_array_equal(a.index.to_numpy(), csv["time"].to_numpy())
        np.testing.assert_array_equal(a["linear_acceleration.z"].to_numpy(), csv[f"a_{body}"].to_numpy())
    rails = got[TRACK_IRREGULARITY]
    for w in WHEEL_NAMES:
        rail = csv[f"rail_{w.removeprefix('wheel_')}"]
        np.testing.assert_array_equal(rails[f"position.{w}"].to_numpy(), rail.to_numpy())
    np.testing.assert_array_equal(got[ACTUATOR_FORCE]["wrench.force.z"].to_numpy(), csv["applied_force"].to_numpy())
    if run == "pid":
        command = got[ACTUATOR_FORCE_COMMAND]["wrench.force.z"].to_numpy()
        np.testing.assert_array_equal(command, csv["force_command"].to_numpy())
        assert np.abs(command).max() > 0


def test_frames_keep_no_decoded_value_alive():
    """The DataFrames read_bag builds hold numbers, not the decoded messages' Python objects: a
    one-hour bag's /coach/accelerometer took 8.0 GiB while they were kept, 2.6 GiB since."""
    from wagon_analysis.bag import FrameBuilder

    n = FrameBuilder.BLOCK
    b = FrameBuilder()
    values = [float(f"{k}.5") for k in range(n + 10)]  # new objects, one per row
    untouched = [float(f"{k}.25") for k in range(n)]
    for k in range(n + 10):
        b.add(k, {"header.frame_id": f"coach {k}", "linear_acceleration.z": values[k]})
    times, blocks = b.snapshot()
    assert len(b.blocks) == 1 and sum(len(x) for x in blocks) == len(values)
    # The first block is built: its rows' floats are referenced no more than floats it never saw
    # (the last 10 rows wait in the builder, which holds them).
    refs = [sys.getrefcount(v) for v in values[:n]]
    baseline = [sys.getrefcount(v) for v in untouched[:n]]  # a slice too: the same references
    held = [k for k in range(n) if refs[k] > baseline[k]]
    assert held == [], f"{len(held)} of {n} decoded values are still referenced"
    df = wagon_analysis.bag.frame_from_blocks(times, blocks)
    assert df["linear_acceleration.z"].tolist() == values
    assert df["header.frame_id"].iloc[-1] == f"coach {len(values) - 1}"


def test_read_bag_reads_a_bare_mcap_file(paper, frames):
    (mcap,) = sorted(paper.pid.glob("*.mcap"))
    bare = read_bag(mcap, topics=[WAGON_STATE])
    assert list(bare) == [WAGON_STATE]
    pd.testing.assert_frame_equal(bare[WAGON_STATE], frames["pid"][WAGON_STATE])


def test_raw_figures_agree_with_wagon_bag_analyze(paper, rust):
    """Peak and RMS from pandas equal the Rust figures; the comfort figures are the Rust tool's."""
    c = compare_bags(paper.passive, paper.pid)
    assert c.rust_error is None
    assert c.names == ("passive", "pid")
    for i, run in enumerate(rust["runs"]):
        for body in ACCELEROMETERS:
            for key in ("peak_displacement", "peak_velocity", "peak_acceleration", "rms_acceleration"):
                assert c.raw[i][body][key] == pytest.approx(run["bodies"][body][key], rel=1e-12), (
                    run["name"], body, key)
    table = c.table()
    assert table.loc[(COACH, "wk_rms"), "improvement_percent"] == rust["improvement_percent"][COACH]["wk_rms"]
    assert table.loc[(COACH, "peak_displacement"), "improvement_percent"] == pytest.approx(
        rust["improvement_percent"][COACH]["peak_displacement"], rel=1e-9)
    # and the table `wagon run` printed says the same
    line = next(ln for ln in paper.table.splitlines() if ln.strip().startswith("ISO 2631 Wk RMS"))
    assert line.split()[-2] == f"{rust['improvement_percent'][COACH]['wk_rms']:+.1f}"


# ---- (2) rosbag2's own bags


def fixture_bag(name):
    path = FIXTURES / name
    if not path.exists():
        print(f"\nNOTICE: {FIXTURES} is absent, the rosbag2 fixture test is skipped")
        pytest.skip(f"{FIXTURES} is absent (the rosbag2 fixtures live beside the checkout)")
    return path


def test_read_bag_reads_the_rosbag2_talker():
    bag = fixture_bag("talker")
    got = read_bag(bag)
    assert set(got) == {"/topic", "/rosout", "/parameter_events"}
    assert got["/topic"]["data"].tolist() == [f"Hello, world! {i}" for i in range(10)]
    assert len(got["/rosout"]) == 10 and len(got["/parameter_events"]) == 0
    assert got["/rosout"]["msg"].tolist() == [f"Publishing: 'Hello, world! {i}'" for i in range(10)]
    # no header: the index is the log time
    np.testing.assert_array_equal(got["/topic"].index.to_numpy(), got["/topic"]["log_time_ns"].to_numpy() / 1e9)
    bare = read_bag(bag / "talker.mcap")
    pd.testing.assert_frame_equal(bare["/topic"], got["/topic"])


def test_read_bag_reads_the_rosbag2_test_bags_with_test_msgs_types():
    cdr = read_bag(fixture_bag("cdr_test"))
    info = bag_info(FIXTURES / "cdr_test")
    assert {t: len(df) for t, df in cdr.items()} == {"/test_topic": 3, "/array_topic": 4}
    assert {t: m.count for t, m in info.topics.items()} == {"/test_topic": 3, "/array_topic": 4}
    assert cdr["/test_topic"]["int32_value"].iloc[0] == 123
    assert {"bool_values.0", "float64_values.2", "string_values.2"} <= set(cdr["/array_topic"].columns)
    # the same values as rosbags decodes (it reads this bag from its own message definitions)
    from rosbags.highlevel import AnyReader

    with AnyReader([FIXTURES / "cdr_test"]) as reader:
        theirs = {}
        for c, _, raw in reader.messages():
            theirs.setdefault(c.topic, []).append(wagon_analysis.flatten(reader.deserialize(raw, c.msgtype)))
    for topic, rows in theirs.items():
        mine = cdr[topic].drop(columns="log_time_ns").to_dict("records")
        assert len(mine) == len(rows)
        for a, b in zip(mine, rows, strict=True):
            assert set(a) == set(b), topic
            for k in a:
                if k.startswith("byte_value"):  # ROS 2 byte is an octet: 0..255, rosbags gives int8
                    assert a[k] == b[k] % 256, (topic, k)
                elif isinstance(b[k], float):
                    assert a[k] == pytest.approx(b[k], nan_ok=True), (topic, k)
                else:
                    assert a[k] == b[k], (topic, k)
    seek = read_bag(fixture_bag("test_bag_for_seek"))  # old type name form test_msgs/BasicTypes
    assert list(seek) == ["topic1"]
    np.testing.assert_allclose(seek["topic1"].index.to_numpy(), [1.0, 1.1, 1.2, 1.3, 1.4])


# ---- (3) the live collector


def test_collector_got_every_step_of_wagon_state_and_the_bags_values(paper, frames):
    live = paper.live
    assert live.error is None
    assert live.runs == 2, f"the collector saw {live.runs} runs"
    # read while the run went on: growing, never a gap
    assert len(live.polls) >= 3
    assert any(0 < n < PAPER_STEPS for _, n, _ in live.polls), live.polls
    assert all(missing == [] for _, _, missing in live.polls)
    for i, run in enumerate(["passive", "pid"]):
        state = live.frames[i][WAGON_STATE]
        assert live.missing[i] == [], f"{run}: {len(live.missing[i])} steps lost, first {live.missing[i][:5]} ns"
        assert len(state) == PAPER_STEPS, f"{run}: {len(state)} of {PAPER_STEPS} steps"
        bag_state = one_per_step(frames[run][WAGON_STATE])
        np.testing.assert_array_equal(state.index.to_numpy(), bag_state.index.to_numpy())
        np.testing.assert_array_equal(state["position.coach"].to_numpy(), bag_state["position.coach"].to_numpy())
        np.testing.assert_array_equal(state["velocity.bogie"].to_numpy(), bag_state["velocity.bogie"].to_numpy())
    # the controller's topic is only in the pid run, and it was assigned to that run
    assert len(live.frames[0][ACTUATOR_FORCE_COMMAND]) == 0
    assert len(live.frames[1][ACTUATOR_FORCE_COMMAND]) > 0


def test_plots_from_a_live_collection(paper, tmp_path):
    from wagon_analysis.plots import plot_runs

    written = plot_runs({"passive": paper.live.frames[0], "pid": paper.live.frames[1]}, tmp_path)
    for p in written:
        check_png(p, min_size=(800, 400))


# ---- (4) the CLI's plot command


def check_png(path, min_size):
    from PIL import Image

    assert path.exists() and path.stat().st_size > 10_000, path
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert im.size[0] >= min_size[0] and im.size[1] >= min_size[1], im.size
        rgb = np.asarray(im.convert("RGB")).astype(int)
    not_white = (rgb.sum(axis=2) < 3 * 250).mean()
    assert not_white > 0.01, f"{path.name}: {not_white:.4f} of the pixels drawn"
    # both runs are drawn: matplotlib's first two line colours (C0 blue, C1 orange)
    for colour in ((0x1F, 0x77, 0xB4), (0xFF, 0x7F, 0x0E)):
        close = (np.abs(rgb - np.array(colour)).sum(axis=2) < 40).sum()
        assert close > 200, f"{path.name}: {close} pixels of line colour {colour}"


def test_cli_plot_writes_the_papers_figures(paper, tmp_path):
    out = tmp_path / "figures"
    # the `wagon run` output folder stands for its two bags, passive then pid
    done = subprocess.run([str(CLI), "plot", str(paper.out), "--out", str(out)], capture_output=True, text=True,
                          timeout=600, env=tool_env())
    assert done.returncode == 0, done.stderr
    names = sorted(p.name for p in out.glob("*.png"))
    assert names == ["acceleration.png", "coach_acceleration_psd.png", "displacement.png", "velocity.png"]
    assert sorted(Path(line).name for line in done.stdout.split()) == names
    for name in names:
        check_png(out / name, min_size=(800, 400))


def test_cli_compare_prints_the_table_and_the_comfort_improvement(paper, rust):
    done = subprocess.run([str(CLI), "compare", str(paper.passive), str(paper.pid)], capture_output=True, text=True,
                          timeout=600, env=tool_env())
    assert done.returncode == 0, done.stderr
    wk = rust["improvement_percent"][COACH]["wk_rms"]
    assert f"comfort improvement, coach: ISO 2631 Wk RMS {wk:+.1f} %" in done.stdout
    assert "Sperling Wz" in done.stdout and "peak |x| (m)" in done.stdout


# ---- (5) bad input


def run_cli(*args):
    done = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, timeout=120, env=tool_env())
    assert "Traceback" not in done.stderr, done.stderr
    return done


def test_bad_input_gives_a_clear_error(paper, tmp_path):
    missing = tmp_path / "no_such_bag"
    done = run_cli("info", missing)
    assert done.returncode == 1 and f"{missing}: no such file or directory" in done.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    done = run_cli("plot", empty, "--out", tmp_path / "figs")
    assert done.returncode == 1 and f"{empty}: not a bag" in done.stderr
    garbage = tmp_path / "garbage.mcap"
    garbage.write_text("this is not a bag\n")
    done = run_cli("info", garbage)
    assert done.returncode == 1 and f"{garbage}: not an MCAP file" in done.stderr
    (mcap,) = sorted(paper.pid.glob("*.mcap"))
    truncated = tmp_path / "truncated.mcap"
    truncated.write_bytes(mcap.read_bytes()[:1_000_000])
    done = run_cli("plot", truncated, "--out", tmp_path / "figs")
    assert done.returncode == 1 and f"{truncated}: damaged or truncated MCAP file" in done.stderr
    if FIXTURES.exists():
        done = run_cli("compare", FIXTURES / "talker", paper.pid)
        assert done.returncode == 1 and "not a wagon run bag, it has no /wagon/state" in done.stderr
    done = run_cli("plot")
    assert done.returncode == 2 and "usage: wagon-analysis plot" in done.stderr
    assert not (tmp_path / "figs").exists()
    with pytest.raises(BagError, match="no such file or directory"):
        read_bag(missing)
    with pytest.raises(BagError, match="no topic /nope"):
        read_bag(paper.pid, topics=["/nope"])


# ---- the README's example (b), for real


def test_example_compare_bags_prints_the_comfort_improvement(paper, rust):
    done = subprocess.run([sys.executable, str(EXAMPLES / "compare_bags.py"), str(paper.passive), str(paper.pid)],
                          capture_output=True, text=True, timeout=600, env=tool_env())
    assert done.returncode == 0, done.stderr
    coach = {r["name"]: r["bodies"][COACH] for r in rust["runs"]}
    wk = rust["improvement_percent"][COACH]["wk_rms"]
    expected = (f"coach ISO 2631-1 Wk RMS: {coach['passive']['wk_rms']:.3f} -> {coach['pid']['wk_rms']:.3f} m/s², "
                f"comfort improvement {wk:+.1f} %")
    assert expected in done.stdout, done.stdout
