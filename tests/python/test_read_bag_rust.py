"""read_bag on the binding's Rust reader (wagon_bag::columns): the same DataFrames, value for
value and dtype for dtype, as the reference reader in pure Python, on rosbag2's own bags and on
the wagon's (Imu, JointState, WrenchStamped, Clock, DiagnosticArray, Float64MultiArray), whole,
by column and split over files; a topic stored without a definition handed to the Python
reader; a damaged file a BagError naming it.
No DDS: the bags are written by `wagon simulate --bag`."""

import subprocess

import pandas as pd
import pytest

from wagon_analysis import BagError, read_bag
from wagon_analysis.names import CLOCK, COACH_ACCELEROMETER, RIDE_COMFORT, WAGON_STATE
from wagon_testlib import ROOT, binary

pytestmark = pytest.mark.no_dds

FIXTURES = ROOT.parent / "shared" / "fixtures" / "rosbag2"


def assert_same_frames(bag, topics=None):
    rust = read_bag(bag, topics)
    python = read_bag(bag, topics, reader="python")
    assert list(rust) == list(python)
    for topic in python:
        pd.testing.assert_frame_equal(rust[topic], python[topic], obj=topic)
    return rust


@pytest.fixture(scope="module")
def wagon_bags(tmp_path_factory):
    out = tmp_path_factory.mktemp("bags")
    paper = (ROOT / "launch_scripts/scenarios/paper.yaml").read_text()
    short = paper.replace("duration: 20.0", "duration: 2.0").replace("settle_after: 15.0", "settle_after: 1.0")
    (out / "paper.yaml").write_text(short)
    for scenario, name in ((out / "paper.yaml", "paper"), ("two_bogie_bump", "two_bogie")):
        subprocess.run(
            [binary("wagon"), "simulate", str(scenario), "--bag", str(out / name)], check=True, capture_output=True
        )
    return out


@pytest.mark.parametrize("name", ["talker", "cdr_test", "test_bag_for_seek"])
def test_the_rosbag2_bags_read_as_the_python_reader_reads_them(name):
    bag = FIXTURES / name
    if not bag.exists():
        print(f"\nNOTICE: {FIXTURES} is absent, the rosbag2 fixture test is skipped")
        pytest.skip(f"{FIXTURES} is absent (the rosbag2 fixtures live beside the checkout)")
    frames = assert_same_frames(bag)
    assert sum(len(f) for f in frames.values()) > 0


@pytest.mark.parametrize("run", ["paper/passive", "paper/pid", "two_bogie/passive", "two_bogie/lqg"])
def test_the_wagon_bags_read_as_the_python_reader_reads_them(wagon_bags, run):
    frames = assert_same_frames(wagon_bags / run / "bag")
    state = frames.get(WAGON_STATE)
    if state is not None:  # JointState: a column per joint name
        positions = [c.split(".", 1)[1] for c in state.columns if c.startswith("position.")]
        assert positions and not any(p.isdigit() for p in positions), positions
    comfort = frames[RIDE_COMFORT]  # DiagnosticArray: per status name and key, numbers as numbers
    levels = [c for c in comfort.columns if c.endswith(".level")]
    assert levels and all(comfort[c].dtype == "int64" for c in levels)
    assert any(comfort[c].dtype == "float64" for c in comfort.columns if c.startswith("status."))


def test_a_topic_selection_reads_the_same(wagon_bags):
    frames = assert_same_frames(wagon_bags / "paper/pid/bag", topics=[COACH_ACCELEROMETER, CLOCK])
    assert set(frames) == {CLOCK, COACH_ACCELEROMETER}


def test_a_column_selection_reads_those_columns_of_every_topic(wagon_bags):
    bag = wagon_bags / "paper/pid/bag"
    topics = [COACH_ACCELEROMETER, WAGON_STATE]
    whole = read_bag(bag, topics)
    joint = next(c for c in whole[WAGON_STATE].columns if c.startswith("position."))
    wanted = ["linear_acceleration.z", joint]
    for reader in ("rust", "python"):
        selected = read_bag(bag, topics, columns=wanted, reader=reader)
        for topic, frame in whole.items():
            kept = [c for c in frame.columns if c in wanted] + ["log_time_ns"]
            assert len(kept) == 2, (topic, kept)
            pd.testing.assert_frame_equal(selected[topic], frame[kept], obj=f"{reader} {topic}")


def test_a_column_no_topic_has_is_a_bag_error_naming_it(wagon_bags):
    bag = wagon_bags / "paper/pid/bag"
    for reader in ("rust", "python"):
        with pytest.raises(BagError, match=r"no column linear_acceleration\.w in /coach/accelerometer"):
            read_bag(bag, [COACH_ACCELEROMETER], columns=["linear_acceleration.w"], reader=reader)


def test_a_bag_split_over_files_reads_as_one_table(wagon_bags, tmp_path):
    import yaml

    source = wagon_bags / "paper/pid/bag"
    (mcap,) = sorted(source.glob("*.mcap"))
    meta = yaml.safe_load((source / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    names = ["part_0.mcap", "part_1.mcap"]
    for name in names:  # the same recording twice over: every row twice
        (tmp_path / name).write_bytes(mcap.read_bytes())
    info["relative_file_paths"] = names
    info["files"] = [dict(info["files"][0], path=name) for name in names]
    (tmp_path / "metadata.yaml").write_text(yaml.safe_dump(meta))
    whole = read_bag(source, [COACH_ACCELEROMETER])[COACH_ACCELEROMETER]
    split = assert_same_frames(tmp_path, [COACH_ACCELEROMETER])[COACH_ACCELEROMETER]
    pd.testing.assert_frame_equal(split, pd.concat([whole, whole]))
    assert list(split.columns)[-1] == "log_time_ns"


def test_a_topic_without_a_definition_is_read_by_the_python_reader(tmp_path):
    from mcap.writer import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_KILTED)
    String = store.types["std_msgs/msg/String"]
    path = tmp_path / "no_schema.mcap"
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2")
        # rosbag2 writes an empty schema for a type it has no definition of.
        schema = writer.register_schema(name="std_msgs/msg/String", encoding="ros2msg", data=b"")
        channel = writer.register_channel(topic="/words", message_encoding="cdr", schema_id=schema)
        for i in range(3):
            data = store.serialize_cdr(String(data=f"word {i}"), "std_msgs/msg/String")
            writer.add_message(channel, log_time=i * 1000, data=bytes(data), publish_time=i * 1000)
        writer.finish()
    frames = read_bag(path)
    assert frames["/words"]["data"].tolist() == ["word 0", "word 1", "word 2"]


def test_a_damaged_file_is_a_bag_error_naming_it(wagon_bags, tmp_path):
    source = wagon_bags / "paper/pid/bag"
    (mcap,) = sorted(source.glob("*.mcap"))
    damaged = tmp_path / "bag"
    damaged.mkdir()
    (damaged / "metadata.yaml").write_text((source / "metadata.yaml").read_text())
    data = bytearray(mcap.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 4096] = bytes(4096)  # a zeroed stretch inside a chunk
    (damaged / mcap.name).write_bytes(bytes(data))
    with pytest.raises(BagError, match=str(damaged / mcap.name)):
        read_bag(damaged)
