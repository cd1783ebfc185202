"""The paper's figures with matplotlib (Agg backend, PNG files): coach and bogie displacement,
velocity and acceleration against time, the runs overlaid (passive and controlled), and the power
spectral density of the coach acceleration.

Every function takes runs as ``{label: frames}`` where ``frames`` is what
:func:`wagon_analysis.read_bag` or :meth:`wagon_analysis.live.Collector.to_dataframes` returns.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed

import matplotlib.mlab as mlab
import matplotlib.pyplot as plt
import numpy as np

from .bag import bag_info, read_bag
from .compare import ACCELEROMETER, BODIES, STATE, series
from .names import COACH

QUANTITIES = {
    "displacement": ("displacement", "m"),
    "velocity": ("velocity", "m/s"),
    "acceleration": ("acceleration", "m/s²"),
}


def load_runs(paths) -> dict:
    """``{run name: frames}`` of the bags at ``paths`` (only the topics the figures need)."""
    runs = {}
    for p in paths:
        info = bag_info(p)
        wanted = [t for t in (STATE, *ACCELEROMETER.values()) if t in info.topics] or None
        name = info.run_name
        while name in runs:
            name += "'"
        runs[name] = read_bag(p, topics=wanted)
    return runs


def plot_quantity(runs: dict, quantity: str, path, title_prefix: str = "") -> Path:
    """One PNG: ``quantity`` of the coach (top) and the bogie (bottom) against sim time, one line per run."""
    label, unit = QUANTITIES[quantity]
    fig, axes = plt.subplots(len(BODIES), 1, figsize=(10, 7), sharex=True)
    for ax, body in zip(axes, BODIES, strict=True):
        for name, frames in runs.items():
            s = series(frames, body, quantity)
            ax.plot(s.index.to_numpy(), s.to_numpy(), label=name, linewidth=0.8)
        ax.set_ylabel(f"{body} {label} ({unit})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("sim time (s)")
    fig.suptitle(f"{title_prefix}{label} of coach and bogie")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def coach_acceleration_psd(frames, nfft: int = 4096):
    """(frequencies in Hz, PSD in (m/s²)²/Hz) of the coach acceleration: Welch's method with a
    Hann window and half overlap (``matplotlib.mlab.psd``)."""
    s = series(frames, COACH, "acceleration")
    t = s.index.to_numpy()
    if len(t) < 2:
        raise ValueError("too few coach acceleration samples for a PSD")
    fs = 1.0 / float(np.median(np.diff(t)))
    n = int(min(nfft, len(s)))
    pxx, f = mlab.psd(s.to_numpy(), NFFT=n, Fs=fs, noverlap=n // 2, window=mlab.window_hanning, detrend="mean")
    return f, pxx


def plot_psd(runs: dict, path, title_prefix: str = "") -> Path:
    fig, ax = plt.subplots(figsize=(10, 5))
    for name, frames in runs.items():
        f, pxx = coach_acceleration_psd(frames)
        keep = f > 0
        ax.loglog(f[keep], pxx[keep], label=name, linewidth=0.8)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD of coach acceleration ((m/s²)²/Hz)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title(f"{title_prefix}coach acceleration PSD (Welch, Hann)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_runs(runs: dict, out_dir, title_prefix: str = "") -> list[Path]:
    """Every figure of ``runs`` into ``out_dir``: displacement.png, velocity.png,
    acceleration.png, coach_acceleration_psd.png. Returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [plot_quantity(runs, q, out / f"{q}.png", title_prefix) for q in QUANTITIES]
    written.append(plot_psd(runs, out / "coach_acceleration_psd.png", title_prefix))
    return written


def plot_bags(paths, out_dir) -> list[Path]:
    """:func:`plot_runs` of the bags at ``paths`` (e.g. the passive and the PID bag)."""
    return plot_runs(load_runs(paths), out_dir)
