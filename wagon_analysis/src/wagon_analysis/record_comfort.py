"""The comfort figures of any acceleration record, from the Rust core: :func:`comfort`.

The figures (peak, RMS, ISO 2631-1 Wk/Wd and EN 12299 Wb/Wd weighted RMS, Sperling's Wz, the
continuous comfort Cc and the mean comfort N_MV) are computed once, in Rust (crate
``ride_comfort``): :func:`comfort` writes the record to a temporary CSV file and reads what
``wagon comfort FILE --json`` prints, so they are the same numbers to the bit.
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .compare import AnalysisError, find_wagon

# The CSV columns `wagon comfort` reads as the axes, and its time column.
AXES = ("x", "y", "z")
TIME_COLUMN = "time"
# The per-axis figures of `wagon comfort --json` (RecordComfort's AxisComfort), in its order.
AXIS_FIGURES = (
    "peak_m_s2",
    "rms_m_s2",
    "iso_2631_rms_m_s2",
    "en_12299_rms_m_s2",
    "sperling_wz",
    "cc_max_m_s2",
    "a_p95_m_s2",
)


@dataclass
class ComfortFigures:
    """What ``wagon comfort --json`` prints, read.

    ``axes`` maps an axis letter (``x``, ``y``, ``z``) to its figures (the keys of
    :data:`AXIS_FIGURES` and ``iso_2631_weighting``, ``en_12299_weighting``, ``source``);
    ``json`` is the whole output (``comfort.axes[i].cc`` holds the Cc series).
    """

    sample_rate_hz: float
    samples: int
    axes: dict[str, dict]
    n_mv: float
    mean_comfort_scale: str
    vertical_only: bool
    json: dict

    def frame(self) -> pd.DataFrame:
        """The per-axis figures, one row per axis (index: the axis letter)."""
        rows = {
            a: {k: f[k] for k in (*AXIS_FIGURES, "iso_2631_weighting", "en_12299_weighting")}
            for a, f in self.axes.items()
        }
        return pd.DataFrame.from_dict(rows, orient="index")

    def cc(self, axis: str = "z") -> pd.Series:
        """The continuous comfort Cc of ``axis`` each second (m/s², index: the end of each 5 s
        window, s)."""
        if axis not in self.axes:
            raise KeyError(f"no axis {axis!r} in the record (it has {', '.join(self.axes)})")
        cc = self.axes[axis]["cc"]
        return pd.Series(cc["value_m_s2"], index=pd.Index(cc["time_s"], name="time"), name=f"cc_{axis}")


def _seconds(index: pd.Index) -> np.ndarray:
    if isinstance(index, pd.TimedeltaIndex):
        return index.total_seconds().to_numpy()
    if isinstance(index, pd.DatetimeIndex):
        return (index - index[0]).total_seconds().to_numpy()
    if not pd.api.types.is_numeric_dtype(index):
        raise ValueError(
            f"the time index must be seconds (numbers), a TimedeltaIndex or a DatetimeIndex, not {index.dtype}"
        )
    return index.to_numpy(dtype=float)


def _record_frame(series, axis: str, sample_rate_hz: float | None) -> pd.DataFrame:
    """The CSV `wagon comfort` reads: `time` (unless the rate is given) and `a_x`/`a_y`/`a_z`."""
    if axis not in AXES:
        raise ValueError(f"axis {axis!r} is not one of {', '.join(AXES)}")
    if sample_rate_hz is not None and not (np.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ValueError(f"sample_rate_hz = {sample_rate_hz} is not a finite number > 0")
    if isinstance(series, pd.DataFrame):
        columns = [f"a_{a}" for a in AXES if f"a_{a}" in series.columns]
        if not columns:
            raise ValueError(
                f"the DataFrame has no a_x, a_y or a_z column (its columns: {', '.join(map(str, series.columns))})"
            )
        frame = series[columns].astype(float)
        index = series.index
    elif isinstance(series, pd.Series):
        frame = pd.DataFrame({f"a_{axis}": series.to_numpy(dtype=float)})
        index = series.index
    else:
        values = np.asarray(series, dtype=float)
        if values.ndim != 1:
            raise ValueError(f"a numpy record must be one axis (1-D), not of shape {values.shape}")
        if sample_rate_hz is None:
            raise ValueError("a numpy array has no time: give sample_rate_hz")
        return pd.DataFrame({f"a_{axis}": values})
    frame = frame.reset_index(drop=True)
    if sample_rate_hz is None:
        frame.insert(0, TIME_COLUMN, _seconds(index))
    return frame


def comfort(series, axis: str = "z", sample_rate_hz: float | None = None) -> ComfortFigures:
    """The comfort figures of an acceleration record (m/s²), as ``wagon comfort --json`` gives them.

    ``series`` is a pandas Series indexed by time (s, or a Timedelta/Datetime index) read as
    ``axis``; a 1-D numpy array with ``sample_rate_hz``; or a DataFrame whose ``a_x``, ``a_y``,
    ``a_z`` columns are the axes (indexed by time, or with ``sample_rate_hz``). A Series or DataFrame
    with ``sample_rate_hz`` ignores its index. Uneven times, NaN, fewer than 5 s of samples or a
    rate under 200 Hz are refused by ``wagon comfort`` (``AnalysisError``, its message naming the row).
    The ``wagon`` executable is found as ``wagon_bag`` is (``$WAGON``, ``$WAGON_BIN_DIR``, PATH,
    ``target/``).
    """
    frame = _record_frame(series, axis, sample_rate_hz)
    exe = find_wagon()
    fd, path = tempfile.mkstemp(prefix="wagon_comfort_", suffix=".csv")
    try:
        with os.fdopen(fd, "w") as f:
            # 17 significant digits: the CSV gives `wagon comfort` the very doubles of the series.
            frame.to_csv(f, index=False, float_format="%.17g", na_rep="NaN")
        cmd = [exe, "comfort", path, "--json"]
        if sample_rate_hz is not None:
            cmd += ["--rate", repr(float(sample_rate_hz))]
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        except OSError as e:
            raise AnalysisError(f"cannot run {exe}: {e.strerror}") from None
    finally:
        os.unlink(path)
    if done.returncode != 0:
        reason = done.stderr.strip() or f"exit status {done.returncode}"
        raise AnalysisError(f"wagon comfort refused the record: {reason}")
    out = json.loads(done.stdout)
    c = out["comfort"]
    letters = {"longitudinal": "x", "lateral": "y", "vertical": "z"}
    mean = c["mean_comfort"]
    return ComfortFigures(
        sample_rate_hz=c["sample_rate_hz"],
        samples=c["samples"],
        axes={letters[a["axis"]]: a for a in c["axes"]},
        n_mv=mean["n_mv"],
        mean_comfort_scale=out["mean_comfort_scale"],
        vertical_only=[a for a, _ in mean["axes"]] == ["vertical"],
        json=out,
    )
