"""rosbag2 MCAP bags to pandas: one DataFrame per topic, sim time as index, flattened fields.

A bag is a rosbag2 directory (``metadata.yaml`` and its ``.mcap`` files, as ``wagon run``,
``wagon_bag record`` and ``ros2 bag record -s mcap`` write them), a directory of ``.mcap`` files, or
a bare ``.mcap`` file. Messages are decoded from the bag's own ``ros2msg`` schemas by the Rust
reader of the binding (``wagon_bag::columns``: straight into arrays, no Python object per value).
The reference reader in Python (``reader="python"``: ``mcap`` + ``mcap_ros2``) gives the same
DataFrames; it also reads the bags the Rust one does not: a topic stored without a schema
(rosbag2 writes an empty one for a type it has no definition of) is decoded with the ROS 2 Kilted
types built into ``rosbags``.
"""

from __future__ import annotations

import dataclasses
from array import array
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

__all__ = ["BagError", "BagInfo", "read_bag", "bag_info", "flatten", "message_time"]

PRIMITIVES = (bool, int, float, str)


class BagError(Exception):
    """A bag that cannot be read; the message names the file and what is wrong."""


@dataclasses.dataclass
class TopicSummary:
    name: str
    type: str
    count: int | None  # from metadata.yaml or the MCAP summary; None if neither says


@dataclasses.dataclass
class BagInfo:
    """What a bag's metadata (``metadata.yaml``, else the MCAP summary) says."""

    path: Path
    files: list[Path]
    topics: dict[str, TopicSummary]
    custom_data: dict
    storage_identifier: str
    version: int | None
    message_count: int | None
    start_ns: int | None
    duration_ns: int | None

    @property
    def run_name(self) -> str:
        """The run's name (``custom_data.run`` of a ``wagon run`` bag), else the bag's folder name."""
        if self.custom_data.get("run"):
            return str(self.custom_data["run"])
        name = self.path.name if self.path.is_dir() else self.path.stem
        if name == "bag" and self.path.is_dir():
            return self.path.parent.name
        return name


# --------------------------------------------------------------------------------------------
# Finding the files and the metadata


def _mcap_summary_topics(files: list[Path]) -> dict[str, TopicSummary]:
    from mcap.reader import make_reader

    topics: dict[str, TopicSummary] = {}
    for f in files:
        with _open(f) as stream:
            try:
                summary = make_reader(stream).get_summary()
            except Exception as e:  # mcap raises several kinds for damaged files
                raise BagError(
                    f"{f}: damaged or truncated MCAP file ({_reason(e)}); "
                    "`wagon_bag recover FILE NEW_DIR` salvages its complete chunks"
                ) from None
        if summary is None:
            continue
        counts = summary.statistics.channel_message_counts if summary.statistics else {}
        for cid, ch in summary.channels.items():
            schema = summary.schemas.get(ch.schema_id)
            t = topics.setdefault(ch.topic, TopicSummary(ch.topic, schema.name if schema else "", 0))
            if t.count is not None and cid in counts:
                t.count += counts[cid]
            else:
                t.count = None
    return topics


def _open(path: Path):
    try:
        return path.open("rb")
    except OSError as e:
        raise BagError(f"{path}: cannot open ({e.strerror})") from None


def _reason(e: Exception) -> str:
    text = str(e).strip()
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def bag_info(path) -> BagInfo:
    """The files, topics, message counts and ``custom_data`` of a bag, without reading messages."""
    p = Path(path)
    if not p.exists():
        raise BagError(f"{p}: no such file or directory")
    if p.is_file():
        if p.name == "metadata.yaml":
            return bag_info(p.parent)
        _check_magic(p)
        topics = _mcap_summary_topics([p])
        return BagInfo(p, [p], topics, {}, "mcap", None, _sum_counts(topics), None, None)
    meta_path = p / "metadata.yaml"
    if not meta_path.exists():
        files = sorted(p.glob("*.mcap"))
        if not files:
            raise BagError(f"{p}: not a bag (no metadata.yaml and no .mcap file in it)")
        for f in files:
            _check_magic(f)
        topics = _mcap_summary_topics(files)
        return BagInfo(p, files, topics, {}, "mcap", None, _sum_counts(topics), None, None)
    try:
        meta = yaml.safe_load(meta_path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise BagError(f"{meta_path}: not valid YAML ({_reason(e)})") from None
    info = (meta or {}).get("rosbag2_bagfile_information") if isinstance(meta, dict) else None
    if not isinstance(info, dict):
        raise BagError(f"{meta_path}: not rosbag2 metadata (no rosbag2_bagfile_information)")
    storage = str(info.get("storage_identifier", ""))
    if storage != "mcap":
        raise BagError(
            f"{meta_path}: storage {storage!r} is not supported, only MCAP "
            "(convert with `ros2 bag convert` to storage_id mcap)"
        )
    rel = info.get("relative_file_paths") or [f["path"] for f in info.get("files") or []]
    files = [p / r for r in rel] if rel else sorted(p.glob("*.mcap"))
    if not files:
        raise BagError(f"{meta_path}: lists no .mcap file")
    for f in files:
        if not f.exists():
            raise BagError(f"{f}: listed in {meta_path} but missing")
        _check_magic(f)
    topics = {}
    for entry in info.get("topics_with_message_count") or []:
        tm = entry.get("topic_metadata") or {}
        name = tm.get("name")
        if name:
            topics[name] = TopicSummary(name, str(tm.get("type", "")), entry.get("message_count"))
    custom = info.get("custom_data") or {}
    return BagInfo(
        path=p,
        files=files,
        topics=topics,
        custom_data=dict(custom) if isinstance(custom, dict) else {},
        storage_identifier=storage,
        version=info.get("version"),
        message_count=info.get("message_count"),
        start_ns=(info.get("starting_time") or {}).get("nanoseconds_since_epoch"),
        duration_ns=(info.get("duration") or {}).get("nanoseconds"),
    )


def _sum_counts(topics):
    counts = [t.count for t in topics.values()]
    return None if any(c is None for c in counts) else sum(counts)


MCAP_MAGIC = b"\x89MCAP0\r\n"


def _check_magic(path: Path):
    with _open(path) as f:
        head = f.read(8)
    if head != MCAP_MAGIC:
        if head.startswith(b"SQLite format"):
            raise BagError(f"{path}: an SQLite3 bag; only MCAP bags are read (ros2 bag convert to mcap)")
        raise BagError(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")


# --------------------------------------------------------------------------------------------
# Flattening decoded messages


_FIELDS_BY_CLASS: dict = {}
EMPTY_MEMBER = "structure_needs_at_least_one_member"  # the IDL placeholder of an empty message


def _fields(msg):
    """Field names of a decoded message: mcap_ros2 (SimpleNamespace with __slots__), rosbags
    (dataclass), rclpy (get_fields_and_field_types); cached per class."""
    cls = type(msg)
    fields = _FIELDS_BY_CLASS.get(cls)
    if fields is None:
        fields = _FIELDS_BY_CLASS[cls] = _find_fields(msg)
    return fields


def _find_fields(msg):
    getter = getattr(type(msg), "get_fields_and_field_types", None)
    if getter is not None:
        return list(getter().keys())
    if dataclasses.is_dataclass(msg):
        # rosbags: __msgtype__ and the constants (upper case, as ROS 2 spells them) are fields too
        return [
            f.name
            for f in dataclasses.fields(msg)
            if not f.name.startswith("__") and not f.name.isupper() and f.name != EMPTY_MEMBER
        ]
    slots = getattr(msg, "__slots__", None)
    if slots:
        return [s for s in slots if not s.startswith("_") and s != EMPTY_MEMBER]
    return [k for k in vars(msg) if not k.startswith("_")]


def _is_message(value) -> bool:
    return not isinstance(value, PRIMITIVES + (bytes, bytearray, list, tuple, np.ndarray)) and value is not None


def _as_sequence(value):
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return value
    # array.array (rclpy) and other buffers
    try:
        return list(value)
    except TypeError:
        return None


def _number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return text


def flatten(msg, prefix: str = "", out: dict | None = None) -> dict:
    """A decoded ROS 2 message as one flat dict with dotted names.

    Nested messages give ``linear_acceleration.z``, ``wrench.force.z``; arrays give one entry per
    element (``orientation_covariance.0`` ... ``.8``); a ``sensor_msgs/JointState`` gives one entry
    per joint name (``position.coach``, ``velocity.bogie``); a ``diagnostic_msgs/DiagnosticArray``
    gives ``status.<name>.level``, ``.message``, ``.hardware_id`` and ``status.<name>.<key>`` (the
    value as a number when it is one).
    """
    if out is None:
        out = {}
    fields = _fields(msg)
    fset = set(fields)
    if {"name", "position", "velocity", "effort"} <= fset:  # sensor_msgs/JointState
        names = [str(n) for n in _as_sequence(msg.name) or []]
        for f in fields:
            if f in ("position", "velocity", "effort"):
                values = _as_sequence(getattr(msg, f)) or []
                if len(values) == len(names):
                    for n, v in zip(names, values, strict=True):
                        out[f"{prefix}{f}.{n}"] = v
                else:
                    for i, v in enumerate(values):
                        out[f"{prefix}{f}.{i}"] = v
            elif f != "name":
                _flatten_value(getattr(msg, f), f"{prefix}{f}", out)
        return out
    if "status" in fset and len(fields) == 2 and "header" in fset:  # diagnostic_msgs/DiagnosticArray
        statuses = _as_sequence(msg.status) or []
        if all(_is_message(s) and {"level", "name", "message", "values"} <= set(_fields(s)) for s in statuses):
            _flatten_value(msg.header, f"{prefix}header", out)
            for i, s in enumerate(statuses):
                key = str(s.name) if s.name else str(i)
                base = f"{prefix}status.{key}"
                level = s.level
                out[f"{base}.level"] = level[0] if isinstance(level, (bytes, bytearray)) else level
                out[f"{base}.message"] = s.message
                out[f"{base}.hardware_id"] = s.hardware_id
                for kv in _as_sequence(s.values) or []:
                    out[f"{base}.{kv.key}"] = _number(kv.value)
            return out
    for f in fields:
        _flatten_value(getattr(msg, f), f"{prefix}{f}", out)
    return out


def _flatten_value(value, name: str, out: dict):
    if value is None:
        return
    if isinstance(value, PRIMITIVES):
        out[name] = value
    elif isinstance(value, (np.generic,)):
        out[name] = value.item()
    elif _is_message(value) and not hasattr(value, "__len__"):
        flatten(value, name + ".", out)
    else:
        seq = _as_sequence(value)
        if seq is None:
            out[name] = value
            return
        for i, v in enumerate(seq):
            _flatten_value(v, f"{name}.{i}", out)


def message_time(msg, log_time_ns: int) -> int:
    """Sim time of a message in ns: ``header.stamp`` for stamped messages, ``clock`` for
    rosgraph_msgs/Clock, else the log time."""
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None) if header is not None else None
    if stamp is None:
        clock = getattr(msg, "clock", None)
        if clock is not None and hasattr(clock, "sec") and hasattr(clock, "nanosec"):
            stamp = clock
    if stamp is not None and hasattr(stamp, "sec") and hasattr(stamp, "nanosec"):
        return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    return int(log_time_ns)


# --------------------------------------------------------------------------------------------
# Reading


class _Decoders:
    """A decoder per channel: the bag's ros2msg schema, else rosbags' Kilted types."""

    def __init__(self, path: Path):
        from mcap_ros2.decoder import DecoderFactory

        self.path = path
        self.factory = DecoderFactory()
        self.by_channel = {}
        self._builtin = None

    def get(self, schema, channel):
        d = self.by_channel.get(channel.id)
        if d is not None:
            return d
        type_name = schema.name if schema is not None else ""
        if channel.message_encoding != "cdr":
            raise BagError(
                f"{self.path}: topic {channel.topic} has message encoding {channel.message_encoding!r}; "
                "only cdr is read"
            )
        decoder = None
        if schema is not None and schema.encoding == "ros2msg" and schema.data:
            try:
                decoder = self.factory.decoder_for(channel.message_encoding, schema)
            except Exception as e:
                raise BagError(
                    f"{self.path}: topic {channel.topic}: cannot parse the message definition of {type_name} "
                    f"({_reason(e)})"
                ) from None
        if decoder is None:
            decoder = self._builtin_decoder(type_name, channel.topic)
        self.by_channel[channel.id] = decoder
        return decoder

    def _builtin_decoder(self, type_name, topic):
        if self._builtin is None:
            from rosbags.typesys import Stores, get_typestore

            self._builtin = get_typestore(Stores.ROS2_KILTED)
        store = self._builtin
        full = type_name
        parts = type_name.split("/")
        if len(parts) == 2:
            full = f"{parts[0]}/msg/{parts[1]}"
        if full not in store.types:
            raise BagError(
                f"{self.path}: topic {topic} of type {type_name or '(none)'} has no message definition in the bag "
                "and is not a standard ROS 2 type, so it cannot be decoded (read the other topics with topics=[...])"
            )
        return lambda data: store.deserialize_cdr(data, full)


def _iter_messages(files: list[Path], topics: set[str] | None):
    from mcap.reader import make_reader

    for f in files:
        decoders = _Decoders(f)
        with _open(f) as stream:
            reader = make_reader(stream)
            try:
                it = reader.iter_messages(topics=sorted(topics) if topics else None, log_time_order=True)
                for schema, channel, message in it:
                    decode = decoders.get(schema, channel)
                    try:
                        msg = decode(message.data)
                    except Exception as e:
                        raise BagError(
                            f"{f}: message at log time {message.log_time} ns on {channel.topic} does not decode as "
                            f"{schema.name if schema else '?'} ({_reason(e)})"
                        ) from None
                    yield channel.topic, message.log_time, msg
            except BagError:
                raise
            except Exception as e:
                raise BagError(
                    f"{f}: damaged MCAP file ({_reason(e)}); "
                    "`wagon_bag recover FILE NEW_DIR` salvages its complete chunks"
                ) from None


def _block(rows: list, keys: tuple) -> pd.DataFrame:
    """Rows (tuples of the values of ``keys``) as a DataFrame that holds no reference to them.

    pandas puts the rows into one 2-D object array and keeps its string columns as views of it,
    and so every decoded Python float of the block stays alive (about 1.6 kB a row of
    ``sensor_msgs/Imu``: reading a one-hour bag's /coach/accelerometer peaked at 8.0 GiB). The
    deep copy lets that array go (2.6 GiB, the blocks and their concatenation).
    """
    return pd.DataFrame(rows, columns=list(keys)).copy(deep=True)


class FrameBuilder:
    """Collects flattened rows (dicts) and their sim times; keeps them as DataFrame blocks of
    ``BLOCK`` rows (a dict of Python floats per message takes ~1 kB)."""

    BLOCK = 2000

    def __init__(self):
        self.times = array("q")
        self.blocks = []
        self.keys = None
        self.pending = []

    def add(self, stamp_ns: int, row: dict):
        keys = tuple(row)
        if keys != self.keys:
            self._flush()
            self.keys = keys
        self.pending.append(tuple(row.values()))
        self.times.append(stamp_ns)
        if len(self.pending) >= self.BLOCK:
            self._flush()

    def _flush(self):
        if self.pending:
            self.blocks.append(_block(self.pending, self.keys))
            self.pending = []

    def __len__(self):
        return len(self.times)

    def snapshot(self):
        """(stamps in ns, blocks): a copy that later add() calls do not change."""
        blocks = list(self.blocks)
        if self.pending:
            blocks.append(_block(list(self.pending), self.keys))
        # np.array copies; np.asarray would be a view that stops the array.array from growing
        return np.array(self.times, dtype=np.int64), blocks


def frame_from_blocks(times_ns, blocks) -> pd.DataFrame:
    """DataFrame blocks and their rows' sim times (ns) as one DataFrame indexed by sim time in s
    (``time``)."""
    df = pd.concat(blocks, ignore_index=True) if blocks else pd.DataFrame()
    df.index = pd.Index(np.array(times_ns, dtype=np.int64) / 1e9, name="time")
    return df


def one_per_step(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows of a topic's DataFrame with the first message of each sim time only.

    The plant re-publishes a step until its peers have answered it (its ``resend_interval``), so a
    bag may hold a step twice, identical but for ``log_time_ns``: per-step figures use this.
    """
    return frame[~frame.index.duplicated(keep="first")]


def read_bag(
    path, topics: Iterable[str] | None = None, *, columns: Iterable[str] | None = None, reader: str = "rust"
) -> dict[str, pd.DataFrame]:
    """Every topic of a bag as a pandas DataFrame.

    The index (``time``) is sim time in seconds: ``header.stamp`` of stamped messages, the ``clock``
    field of ``rosgraph_msgs/Clock``, the log time otherwise. Columns are the flattened fields (see
    :func:`flatten`) and ``log_time_ns``, the time the message was recorded. Rows are in log-time
    order, every message recorded (a step the plant re-published is there twice: see
    :func:`one_per_step`). Topics listed in the metadata but without messages give an empty DataFrame.
    ``topics`` restricts the reading to these topics, ``columns`` the DataFrames to these columns
    (and ``log_time_ns``): the Rust reader then stores no other field, so that one column of an
    hour at 1 kHz, with its index and log times, takes some 90 MB instead of the 1.2 GB of a whole
    ``Imu`` topic.

    ``reader``: ``"rust"`` (the binding's reader) or ``"python"`` (the reference reader in pure
    Python, some 80 times slower); both give the same DataFrames. The Rust reader hands a bag with a
    topic stored without a message definition to the Python one, which has the standard types.

    Raises :class:`BagError` (naming the file and the problem) for a missing path, a directory that
    is not a bag, a file that is not MCAP, a damaged file, a message that does not decode, or a
    column that no topic read has.
    """
    if reader not in ("rust", "python"):
        raise ValueError(f'reader: unknown "{reader}"; expected "rust" or "python"')
    info = bag_info(path)
    wanted = set(topics) if topics is not None else None
    if wanted is not None:
        unknown = wanted - set(info.topics)
        if unknown and info.topics:
            raise BagError(
                f"{info.path}: no topic {', '.join(sorted(unknown))} (it has {', '.join(sorted(info.topics))})"
            )
    fields = set(columns) - {"log_time_ns"} if columns is not None else None
    frames = None
    if reader == "rust":
        from . import _core

        try:
            frames = _read_columns(info, wanted, fields)
        except _core.NoDefinitionError:
            pass
    if frames is None:
        frames = _read_messages(info, wanted, fields)
    if fields and any(len(df) for df in frames.values()):
        missing = fields.difference(*(df.columns for df in frames.values()))
        if missing:
            raise BagError(
                f"{info.path}: no column {', '.join(sorted(missing))} in "
                f"{', '.join(name for name, df in frames.items() if len(df)) or 'any topic'}"
            )
    return frames


def _output_order(info, read, wanted):
    names = list(info.topics) + [t for t in read if t not in info.topics]
    return [n for n in names if wanted is None or n in wanted]


def _read_messages(info: BagInfo, wanted: set | None, fields: set | None) -> dict[str, pd.DataFrame]:
    """The reference reader: each message decoded to Python objects and flattened."""
    acc: dict[str, tuple[FrameBuilder, array]] = {}
    for topic, log_time, msg in _iter_messages(info.files, wanted):
        entry = acc.get(topic)
        if entry is None:
            entry = acc[topic] = (FrameBuilder(), array("q"))
        row = flatten(msg)
        if fields is not None:
            row = {name: value for name, value in row.items() if name in fields}
        entry[0].add(message_time(msg, log_time), row)
        entry[1].append(log_time)
    out = {}
    for name in _output_order(info, acc, wanted):
        builder, logs = acc.get(name, (FrameBuilder(), array("q")))
        df = frame_from_blocks(*builder.snapshot())
        df["log_time_ns"] = np.array(logs, dtype=np.int64)
        out[name] = df
    return out


def _column(values, present):
    """A column from the Rust reader, NaN where a row has no value (as pandas fills a column that
    some rows lack)."""
    if present is None:
        return values
    if isinstance(values, np.ndarray) and values.dtype.kind in "fi":
        column = values.astype(np.float64)
        column[~present] = np.nan
        return column
    return [
        v if p else np.nan
        for v, p in zip(values.tolist() if isinstance(values, np.ndarray) else values, present.tolist(), strict=True)
    ]


def _read_columns(info: BagInfo, wanted: set | None, fields: set | None) -> dict[str, pd.DataFrame]:
    """The binding's reader: each file's topics as columns, joined across files."""
    from . import _core

    parts: dict[str, list[pd.DataFrame]] = {}
    for f in info.files:
        try:
            tables = _core.read_bag_columns(
                str(f),
                sorted(wanted) if wanted is not None else None,
                sorted(fields) if fields is not None else None,
            )
        except _core.WagonError as e:
            raise BagError(f"{f}: {e}") from None
        for topic, stamps, logs, columns in tables:
            data = {name: _column(values, present) for name, values, present in columns}
            data["log_time_ns"] = logs
            # The arrays are the reader's own: a block per column instead of one copy of them all.
            frame = pd.DataFrame(data, index=pd.Index(stamps / 1e9, name="time"), copy=False)
            parts.setdefault(topic, []).append(frame)
    out = {}
    for name in _output_order(info, parts, wanted):
        frames = parts.get(name)
        if not frames:
            df = frame_from_blocks(np.array([], dtype=np.int64), [])
            df["log_time_ns"] = np.array([], dtype=np.int64)
        elif len(frames) == 1:
            df = frames[0]
        else:
            df = pd.concat(frames)
            df = df[[c for c in df.columns if c != "log_time_ns"] + ["log_time_ns"]]
        out[name] = df
    return out
