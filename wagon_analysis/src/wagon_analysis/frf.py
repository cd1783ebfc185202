"""The frequency response ``wagon frf ... --json`` prints, as long pandas DataFrames.

The JSON (one object, SI units) holds ``model``, ``source``, the ``frequency_hz`` grid, every
open-loop ``transfer_functions`` entry (``output``, ``input``, ``unit``, ``re``, ``im`` over the
grid) and, for a scenario, ``runs``: each with its ``name``, ``loop`` (open or closed),
``speed_m_s``, the ``profile_response`` to one rail profile (the wheel delays included) and a
``stochastic`` part (a track PSD's response PSD and RMS per output), or null.

* :func:`frf_frame`: the transfer functions, one row per frequency, output and input.
* :func:`frf_profile_frame`: each run's response to one rail profile, one row per frequency and output.
* :func:`frf_stochastic_frame`: each run's stochastic RMS figures per output, or (``psd=True``) the
  response PSDs, one row per frequency.

``source`` is a path to the JSON, the JSON text, or the parsed dict.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

# The figures of a stochastic output, as the JSON names them.
STOCHASTIC_FIGURES = ("rms_m_s2", "wb_rms_m_s2", "wk_rms_m_s2", "sperling_wz")


class FrfJsonError(ValueError):
    """The JSON is not what ``wagon frf --json`` prints; the message names the key."""


def _load(source) -> dict:
    if isinstance(source, dict):
        return source
    if isinstance(source, Path) or (isinstance(source, str) and not source.lstrip().startswith("{")):
        path = Path(source)
        try:
            text = path.read_text()
        except OSError as e:
            raise FrfJsonError(f"{path}: {e.strerror}") from None
        where = str(path)
    elif isinstance(source, str):
        text, where = source, "the JSON text"
    else:
        raise TypeError(f"source must be a path, a JSON string or a dict, not {type(source).__name__}")
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise FrfJsonError(f"{where}: not JSON ({e})") from None
    if not isinstance(value, dict):
        raise FrfJsonError(f"{where}: not one JSON object")
    return value


def _key(obj: dict, key: str, where: str):
    if not isinstance(obj, dict) or key not in obj:
        raise FrfJsonError(f"{where}: no `{key}`")
    return obj[key]


def _grid(frf: dict) -> np.ndarray:
    f = np.asarray(_key(frf, "frequency_hz", "the frf JSON"), dtype=float)
    if f.ndim != 1 or f.size == 0:
        raise FrfJsonError("`frequency_hz` is not a list of frequencies")
    return f


def _complex_rows(entries, f: np.ndarray, where: str, labels) -> pd.DataFrame:
    """One row per frequency of each entry's ``re``/``im``, with the entry's ``labels`` columns."""
    parts = []
    for i, e in enumerate(entries):
        at = f"{where}[{i}]"
        re = np.asarray(_key(e, "re", at), dtype=float)
        im = np.asarray(_key(e, "im", at), dtype=float)
        if re.shape != f.shape or im.shape != f.shape:
            raise FrfJsonError(
                f"{at}: `re` and `im` need one value per frequency ({f.size}), have {re.size} and {im.size}"
            )
        h = re + 1j * im
        part = pd.DataFrame({"frequency_hz": f, **{k: _key(e, k, at) for k in labels}, "re": re, "im": im})
        part["magnitude"] = np.abs(h)
        part["phase_deg"] = np.degrees(np.angle(h))
        parts.append(part)
    columns = ["frequency_hz", *labels, "re", "im", "magnitude", "phase_deg"]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=columns)


def frf_frame(source) -> pd.DataFrame:
    """The open-loop transfer functions: columns ``frequency_hz``, ``output``, ``input``, ``re``,
    ``im``, ``magnitude`` (the unit is ``unit``, e.g. m/s² per m) and ``phase_deg`` (−180…180°).
    ``attrs`` keeps ``model``, ``source`` and each output/input pair's ``units``."""
    frf = _load(source)
    f = _grid(frf)
    entries = _key(frf, "transfer_functions", "the frf JSON")
    out = _complex_rows(entries, f, "transfer_functions", ("output", "input"))
    out.attrs.update(
        model=frf.get("model"),
        source=frf.get("source"),
        units={(e["output"], e["input"]): e.get("unit") for e in entries},
    )
    return out


def _runs(frf: dict) -> list:
    runs = frf.get("runs") or []
    for i, r in enumerate(runs):
        _key(r, "name", f"runs[{i}]")
    return runs


def frf_profile_frame(source) -> pd.DataFrame:
    """Each run's response to one rail profile: columns ``run``, ``loop``, ``speed_m_s``,
    ``frequency_hz``, ``output``, ``re``, ``im``, ``magnitude``, ``phase_deg``. Empty for a JSON
    without runs (a vehicle, not a scenario)."""
    frf = _load(source)
    f = _grid(frf)
    parts = []
    for i, r in enumerate(_runs(frf)):
        part = _complex_rows(_key(r, "profile_response", f"runs[{i}]"), f, f"runs[{i}].profile_response", ("output",))
        part.insert(0, "speed_m_s", r.get("speed_m_s"))
        part.insert(0, "loop", r.get("loop"))
        part.insert(0, "run", r["name"])
        parts.append(part)
    columns = ["run", "loop", "speed_m_s", "frequency_hz", "output", "re", "im", "magnitude", "phase_deg"]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=columns)


def frf_stochastic_frame(source, psd: bool = False) -> pd.DataFrame:
    """Each run's response to its track PSD. By default one row per run and output: ``run``,
    ``loop``, ``speed_m_s``, ``track``, ``band_lo_hz``, ``band_hi_hz``, ``output`` and the figures
    :data:`STOCHASTIC_FIGURES` (RMS unweighted, Wb, Wk, in m/s², and Sperling's Wz). With
    ``psd=True``, one row per run, output and frequency: ``run``, ``output``, ``frequency_hz``,
    ``psd_m2_s4_per_hz``. Runs without a stochastic part (``null``) are left out."""
    frf = _load(source)
    f = _grid(frf) if psd else None
    rows, parts = [], []
    for i, r in enumerate(_runs(frf)):
        st = r.get("stochastic")
        if st is None:
            continue
        at = f"runs[{i}].stochastic"
        band = _key(st, "band_hz", at)
        for j, o in enumerate(_key(st, "outputs", at)):
            where = f"{at}.outputs[{j}]"
            output = _key(o, "output", where)
            if psd:
                g = np.asarray(_key(o, "psd_m2_s4_per_hz", where), dtype=float)
                if g.shape != f.shape:
                    raise FrfJsonError(
                        f"{where}: `psd_m2_s4_per_hz` needs one value per frequency ({f.size}), has {g.size}"
                    )
                parts.append(
                    pd.DataFrame({"run": r["name"], "output": output, "frequency_hz": f, "psd_m2_s4_per_hz": g})
                )
            else:
                rows.append(
                    {
                        "run": r["name"],
                        "loop": r.get("loop"),
                        "speed_m_s": r.get("speed_m_s"),
                        "track": st.get("track"),
                        "band_lo_hz": band[0],
                        "band_hi_hz": band[1],
                        "output": output,
                        **{k: _key(o, k, where) for k in STOCHASTIC_FIGURES},
                    }
                )
    if psd:
        columns = ["run", "output", "frequency_hz", "psd_m2_s4_per_hz"]
        return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=columns)
    columns = ["run", "loop", "speed_m_s", "track", "band_lo_hz", "band_hi_hz", "output", *STOCHASTIC_FIGURES]
    return pd.DataFrame(rows, columns=columns)
