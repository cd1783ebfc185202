"""`wagon comfort` on one hour of 1 kHz data, end to end, against SciPy `welch` + a NumPy weighting.

The script writes a CSV record (`time` and `a_z`, or `a_x,a_y,a_z` with `--axes xyz`): white noise
through a 1.2 Hz car-body resonance plus an 8 Hz bogie tone, the kind of floor acceleration a
logger records. It then times `wagon comfort FILE --json` as a child process (parse included) and
takes its peak RSS and CPU time from `/usr/bin/time`; and times the Python route on the same
file: `pandas.read_csv`, `scipy.signal.welch` with Sperling's segments (5 s, periodic Hann, half
overlapping, constant detrend: what `ride_comfort` uses), the EN 12299 Wb RMS as
`sqrt(Σ |Wb(f)|² G(f) Δf)` with the analytic Wb magnitude, and Sperling's Wz as
`(10⁴ Σ B(f)² G(f) Δf)^(1/6.67)` over 0.5–30 Hz with the closed-form B(f).

Agreement: Wz comes from the same PSD both ways and must agree to 1e-9; the Wb RMS is a
time-domain filter in Rust (bilinear, pre-warped) and a PSD integral here, and must agree to 1 %.
The script exits non-zero if either does not.

    python comfort_welch.py --wagon target/release/wagon --seconds 3600 --reps 3 --out rows.json
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

import numpy as np
import pandas as pd
import scipy
import scipy.signal
from timing import timed

WZ_TOLERANCE = 1e-9
WB_TOLERANCE = 0.01
# The EN 12299 Wb weighting (ride_comfort::Weighting::Wb's parameters).
WB = {"f1": 0.4, "f2": 100.0, "f3": 16.0, "f4": 16.0, "q4": 0.63, "f5": 2.5, "q5": 0.8, "f6": 4.0, "q6": 0.8}
WB_K = 0.4 * (4.0 / 2.5) ** 2
SPERLING_VERTICAL = 0.588
SPERLING_BAND_HZ = (0.5, 30.0)
SEGMENT_S = 5.0


def wb_magnitude(f):
    """|Wb(j·2πf)| of EN 12299 (ISO 2631-1 Annex A form), NumPy."""
    s = 2j * np.pi * f
    w = {k: 2 * np.pi * v for k, v in WB.items() if k.startswith("f")}
    q = 1 / np.sqrt(2)
    high = s**2 / (s**2 + s * w["f1"] / q + w["f1"] ** 2)
    low = w["f2"] ** 2 / (s**2 + s * w["f2"] / q + w["f2"] ** 2)
    transition = (1 + s / w["f3"]) / (1 + s / (WB["q4"] * w["f4"]) + s**2 / w["f4"] ** 2)
    step = (s**2 + s * w["f5"] / WB["q5"] + w["f5"] ** 2) / (s**2 + s * w["f6"] / WB["q6"] + w["f6"] ** 2)
    return np.abs(high * low * transition * step) * WB_K


def sperling_b(f, c=SPERLING_VERTICAL):
    """Sperling's closed-form B(f)."""
    f2 = f * f
    return c * np.sqrt((1.911 * f2 + (0.25 * f2) ** 2) / ((1 - 0.277 * f2) ** 2 + (1.563 * f - 0.0368 * f2 * f) ** 2))


def write_record(path, seconds, rate_hz, axes, seed=15):
    rng = np.random.default_rng(seed)
    n = int(round(seconds * rate_hz))
    t = np.arange(n) / rate_hz
    # A 1.2 Hz, 20 % damped car-body mode driven by white noise, and an 8 Hz tone.
    wn, zeta = 2 * np.pi * 1.2, 0.2
    b, a = scipy.signal.bilinear([wn**2], [1, 2 * zeta * wn, wn**2], rate_hz)
    columns = {}
    for k, axis in enumerate(axes):
        body = scipy.signal.lfilter(b, a, rng.standard_normal(n)) * 0.08
        columns[f"a_{axis}"] = body + (0.05 + 0.02 * k) * np.sin(2 * np.pi * 8.0 * t)
    frame = pd.DataFrame({"time": t, **columns})
    frame.to_csv(path, index=False, float_format="%.9g")
    return n


def run_wagon_measured(wagon, path):
    """One `wagon comfort PATH --json` under /usr/bin/time: wall s, CPU s and peak RSS (KiB) of the
    child, and the figures. (Not os.wait4 of a child of this process: the peak RSS of a child
    forked from a Python holding the record starts at the parent's.)"""
    with tempfile.NamedTemporaryFile("r", suffix=".time") as usage:
        cmd = ["/usr/bin/time", "-f", "%e %U %S %M", "-o", usage.name, wagon, "comfort", path, "--json"]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"comfort_welch.py: wagon comfort failed: {done.stderr}")
        wall, user, system, rss_kib = usage.read().split()[-4:]
    return float(wall), float(user) + float(system), int(rss_kib), json.loads(done.stdout)


def python_figures(path, rate_hz):
    """The Python route: parse, Welch, Wb RMS and Wz from the PSD, per axis."""
    frame = pd.read_csv(path)
    figures = {}
    segment = int(round(SEGMENT_S * rate_hz))
    for name in frame.columns:
        if not name.startswith("a_"):
            continue
        f, g = scipy.signal.welch(
            frame[name].to_numpy(), fs=rate_hz, window="hann", nperseg=segment, noverlap=segment // 2
        )
        df = f[1] - f[0]
        band = (f >= SPERLING_BAND_HZ[0]) & (f <= SPERLING_BAND_HZ[1])
        wz = (1e4 * np.sum(sperling_b(f[band]) ** 2 * g[band]) * df) ** (1 / 6.67)
        wb_rms = np.sqrt(np.sum(wb_magnitude(f) ** 2 * g) * df)
        figures[name] = {"sperling_wz": float(wz), "wb_rms_m_s2": float(wb_rms)}
    return figures


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--wagon", required=True, help="the release `wagon` binary")
    ap.add_argument("--seconds", type=float, default=3600.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--axes", default="z", help="the axes of the record: z or xyz")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--csv", help="where to write the record (default: a temporary file)")
    ap.add_argument("--out", required=True, help="rows (JSON) for tests/bench/table.py")
    args = ap.parse_args()

    tmp = None
    path = args.csv
    if path is None:
        tmp = tempfile.NamedTemporaryFile(suffix=".csv", delete=False)
        path = tmp.name
        tmp.close()
    try:
        samples = write_record(path, args.seconds, args.rate, args.axes)
        size_mib = os.path.getsize(path) / 2**20
        runs = [run_wagon_measured(args.wagon, path) for _ in range(args.reps)]
        wall = [r[0] for r in runs]
        cpu = [r[1] for r in runs]
        rss_kib = max(r[2] for r in runs)
        rust = runs[-1][3]["comfort"]
        py_wall, py_cpu, py = timed(args.reps, lambda: python_figures(path, args.rate), warm_up=False)
    finally:
        if tmp is not None:
            os.unlink(path)

    agreement = {}
    ok = True
    for axis in rust["axes"]:
        name = axis["source"]
        wb_rel = axis["en_12299_rms_m_s2"] / py[name]["wb_rms_m_s2"] - 1
        entry = {"wb_rms_rel_diff": wb_rel}
        ok &= abs(wb_rel) <= WB_TOLERANCE
        if axis["axis"] == "vertical":
            wz_rel = axis["sperling_wz"] / py[name]["sperling_wz"] - 1
            entry["sperling_wz_rel_diff"] = wz_rel
            ok &= abs(wz_rel) <= WZ_TOLERANCE
        agreement[name] = entry
        print(
            f"  {name}: Wb RMS Δ {wb_rel:+.2e}, Wz Δ {entry.get('sperling_wz_rel_diff', float('nan')):+.2e}",
            file=sys.stderr,
        )
    base = {
        "section": "comfort",
        "reps": args.reps,
        "samples": samples,
        "axes": args.axes,
        "csv_mib": size_mib,
    }
    rows = [
        {
            **base,
            "id": "rust_wagon_comfort",
            "name": f"wagon comfort FILE --json, {args.seconds:g} s at {args.rate:g} Hz, {args.axes} (parse included)",
            "seconds": wall,
            "cpu_seconds": cpu,
            "median_s": statistics.median(wall),
            "median_cpu_s": statistics.median(cpu),
            "peak_rss_mib": rss_kib / 1024,
            "figure": f"{samples / statistics.median(wall) / 1e6:.2f} M rows/s, peak RSS {rss_kib / 1024:.1f} MiB",
        },
        {
            **base,
            "id": "py_comfort_welch",
            "name": "pandas.read_csv + scipy.signal.welch + NumPy Wb and B(f) weighting",
            "seconds": py_wall,
            "cpu_seconds": py_cpu,
            "median_s": statistics.median(py_wall),
            "median_cpu_s": statistics.median(py_cpu),
            "ratio_to": "rust_wagon_comfort",
            "agreement": agreement,
            "agrees": ok,
            "wz_tolerance": WZ_TOLERANCE,
            "wb_tolerance": WB_TOLERANCE,
        },
    ]
    with open(args.out, "w") as f:
        versions = {"scipy": scipy.__version__, "numpy": np.__version__, "pandas": pd.__version__}
        json.dump({"rows": rows, "versions": versions}, f, indent=1)
    print(
        f"  wagon comfort: median {statistics.median(wall):.2f} s wall, {statistics.median(cpu):.2f} s CPU, "
        f"peak RSS {rss_kib / 1024:.1f} MiB; Python: median {statistics.median(py_wall):.2f} s wall",
        file=sys.stderr,
    )
    if not ok:
        print(f"comfort_welch.py: DISAGREES: {agreement}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
