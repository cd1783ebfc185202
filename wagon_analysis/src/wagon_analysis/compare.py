"""Passive versus controlled: peak and RMS of the raw series per body (pandas), and the comfort
figures of the Rust tool.

The comfort figures (ISO 2631-1 Wk RMS and its label, Sperling Wz, settling time) are computed once,
in Rust (crate ``ride_comfort``); this module reads them from ``wagon_bag analyze --json`` rather
than computing them again. Only peak |x|, peak |v|, peak |a| and RMS a are computed here, from the
samples, and they agree with the Rust figures (a test checks it).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .bag import BagError, bag_info, one_per_step, read_bag
from .names import ACCELEROMETERS, BOGIE, COACH, WAGON_STATE

# The bodies compared (those with an accelerometer), their /wagon/state and accelerometer topics.
BODIES = (COACH, BOGIE)
STATE = WAGON_STATE
ACCELEROMETER = ACCELEROMETERS

# (key as wagon_bag --json names it, label, unit)
RAW_FIGURES = [
    ("peak_displacement", "peak |x|", "m"),
    ("peak_velocity", "peak |v|", "m/s"),
    ("peak_acceleration", "peak |a|", "m/s²"),
    ("rms_acceleration", "RMS a", "m/s²"),
]
RUST_FIGURES = [
    ("settling_time", "settling time", "s"),
    ("wk_rms", "ISO 2631 Wk RMS", "m/s²"),
    ("sperling_wz", "Sperling Wz", ""),
    ("wb_rms", "EN 12299 Wb RMS", "m/s²"),
]


class AnalysisError(Exception):
    """The Rust analysis could not be run or refused the bags; the message says why."""


def series(frames: dict[str, pd.DataFrame], body: str, quantity: str) -> pd.Series:
    """The sampled ``quantity`` (displacement, velocity, acceleration) of ``body`` from a bag's or
    a collector's frames: /wagon/state position/velocity, the body's accelerometer."""
    if quantity in ("displacement", "velocity"):
        topic, column = STATE, f"{'position' if quantity == 'displacement' else 'velocity'}.{body}"
    elif quantity == "acceleration":
        topic, column = ACCELEROMETER[body], "linear_acceleration.z"
    else:
        raise ValueError(f"unknown quantity {quantity!r}")
    df = frames.get(topic)
    if df is None or column not in df.columns:
        have = ", ".join(sorted(frames)) or "no topic"
        raise BagError(f"no {column} on {topic} (a wagon run has it; this has {have})")
    return one_per_step(df)[column].astype(float)


def raw_figures(frames: dict[str, pd.DataFrame]) -> dict[str, dict[str, float]]:
    """Peak |x|, |v|, |a| and RMS a per body from the raw samples."""
    out = {}
    for body in BODIES:
        x = series(frames, body, "displacement")
        v = series(frames, body, "velocity")
        a = series(frames, body, "acceleration")
        out[body] = {
            "peak_displacement": float(x.abs().max()),
            "peak_velocity": float(v.abs().max()),
            "peak_acceleration": float(a.abs().max()),
            "rms_acceleration": float(np.sqrt((a.to_numpy() ** 2).mean())),
        }
    return out


def improvement(before: float, after: float) -> float:
    """Percent improvement of ``after`` over ``before`` (smaller is better): (before − after) / before."""
    if before == 0:
        return float("nan")
    return (before - after) / abs(before) * 100.0


# ---------------------------------------------------------------------------------------------
# The Rust tool


def _repo_roots():
    seen = []
    for start in (Path(__file__).resolve(), Path.cwd().resolve()):
        for d in [start, *start.parents]:
            if (d / "Cargo.toml").exists() and (d / "wagon_bag").is_dir() and d not in seen:
                seen.append(d)
                break
    return seen


def find_executable(name: str, env: str, build: str) -> str:
    """The project executable ``name``: ``$<env>``, ``$WAGON_BIN_DIR/<name>``, ``name`` on PATH, else
    the newest of ``target/release`` and ``target/debug`` of this checkout; ``build`` is the cargo
    command the error suggests."""
    if os.environ.get(env):
        return os.environ[env]
    if os.environ.get("WAGON_BIN_DIR"):
        p = Path(os.environ["WAGON_BIN_DIR"]) / name
        if p.exists():
            return str(p)
    on_path = shutil.which(name)
    if on_path:
        return on_path
    candidates = [r / "target" / kind / name for r in _repo_roots() for kind in ("release", "debug")]
    existing = [c for c in candidates if c.exists()]
    if existing:
        return str(max(existing, key=lambda c: c.stat().st_mtime))
    raise AnalysisError(f"{name} not found (set {env}, put it on PATH, or build it: {build})")


def find_wagon_bag() -> str:
    """The ``wagon_bag`` executable (:func:`find_executable`, ``$WAGON_BAG``)."""
    return find_executable("wagon_bag", "WAGON_BAG", "cargo build --release -p wagon_bag_cli")


def find_wagon() -> str:
    """The ``wagon`` executable (:func:`find_executable`, ``$WAGON``)."""
    return find_executable("wagon", "WAGON", "cargo build --release -p launch_scripts")


def rust_analyze(bag, compare_with=None, extra_args=()) -> dict:
    """``wagon_bag analyze BAG [--compare OTHER] --json``, parsed."""
    exe = find_wagon_bag()
    cmd = [exe, "analyze", str(bag)]
    if compare_with is not None:
        cmd += ["--compare", str(compare_with)]
    cmd += [*extra_args, "--json"]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except OSError as e:
        raise AnalysisError(f"cannot run {exe}: {e.strerror}") from None
    if done.returncode != 0:
        reason = done.stderr.strip() or f"exit status {done.returncode}"
        raise AnalysisError(f"wagon_bag analyze refused the bag(s): {reason}")
    try:
        return json.loads(done.stdout)
    except json.JSONDecodeError as e:
        raise AnalysisError(f"wagon_bag analyze printed no JSON ({e})") from None


# ---------------------------------------------------------------------------------------------
# The comparison


@dataclass
class Comparison:
    names: tuple[str, str]
    raw: tuple[dict, dict]  # raw_figures() of each bag
    rust: dict | None  # wagon_bag analyze --json of both, or None
    rust_error: str | None = None

    def table(self) -> pd.DataFrame:
        """One row per (body, figure): both values and the improvement of the second over the first
        in percent. Peak and RMS come from the samples (pandas), the rest from the Rust tool."""
        a_name, b_name = self.names
        rows = []
        for body in BODIES:
            for key, label, unit in RAW_FIGURES:
                a, b = self.raw[0][body][key], self.raw[1][body][key]
                rows.append((body, key, label, unit, a, b, improvement(a, b)))
            if self.rust is not None:
                runs = self.rust["runs"]
                pct = self.rust.get("improvement_percent", {}).get(body, {})
                for key, label, unit in RUST_FIGURES:
                    a = runs[0]["bodies"][body].get(key)
                    b = runs[1]["bodies"][body].get(key)
                    p = pct.get(key)
                    if p is None and a is not None and b is not None:
                        p = improvement(a, b)
                    rows.append((body, key, label, unit, a, b, p))
        df = pd.DataFrame(rows, columns=["body", "figure", "label", "unit", a_name, b_name, "improvement_percent"])
        return df.set_index(["body", "figure"])

    def comfort(self) -> dict:
        """Per body: the ISO 2631 Wk RMS, Sperling Wz and comfort label of each bag and the
        improvement in percent, from the Rust tool (empty without it)."""
        if self.rust is None:
            return {}
        out = {}
        runs = self.rust["runs"]
        for body in BODIES:
            pct = self.rust.get("improvement_percent", {}).get(body, {})
            out[body] = {
                "wk_rms": (runs[0]["bodies"][body]["wk_rms"], runs[1]["bodies"][body]["wk_rms"]),
                "sperling_wz": (runs[0]["bodies"][body]["sperling_wz"], runs[1]["bodies"][body]["sperling_wz"]),
                "comfort": (runs[0]["bodies"][body]["comfort"], runs[1]["bodies"][body]["comfort"]),
                "wk_rms_improvement_percent": pct.get("wk_rms"),
                "sperling_wz_improvement_percent": pct.get("sperling_wz"),
            }
        return out

    def format(self) -> str:
        a_name, b_name = self.names
        t = self.table()
        lines = [f"{'':34}{a_name:>14}{b_name:>14}{'improvement':>14}"]
        for body in BODIES:
            lines.append(body)
            for _, r in t.loc[body].iterrows():
                label = f"{r['label']} ({r['unit']})" if r["unit"] else r["label"]
                lines.append(
                    f"  {label:32}{_num(r[a_name]):>14}{_num(r[b_name]):>14}{_pct(r['improvement_percent']):>14}"
                )
        comfort = self.comfort()
        if comfort:
            lines.append("")
            for body in BODIES:
                c = comfort[body]
                lines.append(
                    f"comfort improvement, {body}: ISO 2631 Wk RMS {_pct(c['wk_rms_improvement_percent']).strip()}"
                    f" ({c['wk_rms'][0]:.4g} -> {c['wk_rms'][1]:.4g} m/s²), Sperling Wz "
                    f"{_pct(c['sperling_wz_improvement_percent']).strip()}"
                    f" ({c['sperling_wz'][0]:.4g} -> {c['sperling_wz'][1]:.4g});"
                    f" {a_name}: {c['comfort'][0].replace('_', ' ')}, {b_name}: {c['comfort'][1].replace('_', ' ')}"
                )
        elif self.rust_error:
            lines.append("")
            lines.append(f"comfort figures unavailable: {self.rust_error}")
        return "\n".join(lines)


def _num(v) -> str:
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return "-"
    return f"{v:.5g}"


def _pct(v) -> str:
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return "-"
    return f"{v:+.1f} %"


def compare_bags(first, second, *, rust: bool = True) -> Comparison:
    """Compares two bags of wagon runs (e.g. passive, then PID): peak/RMS from the samples and,
    with ``rust`` (default), the comfort figures of ``wagon_bag analyze FIRST --compare SECOND``.
    If the Rust tool is missing, the comparison holds the raw figures and ``rust_error`` says why."""
    infos = [bag_info(first), bag_info(second)]
    names = [i.run_name for i in infos]
    if names[0] == names[1]:
        names = [str(first), str(second)]
    needed = [STATE, *ACCELEROMETER.values()]
    raw = []
    for info in infos:
        missing = [t for t in needed if t not in info.topics]
        if missing and info.topics:
            raise BagError(f"{info.path}: not a wagon run bag, it has no {', '.join(missing)}")
        raw.append(raw_figures(read_bag(info.path, topics=needed)))
    rust_json, error = None, None
    if rust:
        try:
            rust_json = rust_analyze(first, second)
        except AnalysisError as e:
            error = str(e)
    return Comparison(tuple(names), tuple(raw), rust_json, error)
