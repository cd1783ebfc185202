"""The simulation itself, from Python: the ``wagon`` command's Rust library through the binding
(:mod:`wagon_analysis._core`, PyO3), the GIL released while it runs.

Each function runs the code of its command and returns what that command prints with ``--json``,
so that the figures are the command's to the bit:

* :func:`simulate`: ``wagon simulate`` (both models): the JSON document, each run's trace as a
  DataFrame (the columns of ``--trace-csv``) and the figures as a DataFrame.
* :func:`sweep`: ``wagon sweep``: the table of runs (``runs.parquet``) as a DataFrame, run in
  process or on a Dask cluster.
* :func:`modes`: ``wagon modes``: one row per mode.
* :func:`frequency_response`: ``wagon frf``: the document, for :func:`wagon_analysis.frf_frame` and its siblings.

Bad input raises :class:`WagonError` (a :class:`ValueError`) with the command's message, which
names the key or file that is wrong.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import yaml

from . import _core

WagonError = _core.WagonError


@dataclass
class Simulation:
    """The result of :func:`simulate`."""

    #: The document of ``wagon simulate --json``, as parsed by :func:`json.loads`.
    document: dict
    #: Each run's samples (run name → DataFrame), the columns of ``wagon simulate --trace-csv``.
    traces: dict[str, pd.DataFrame]

    @property
    def figures(self) -> pd.DataFrame:
        """One row per run and body (paper model) or floor position (two-bogie coach), one column
        per figure (RMS, peak, Wb/Wk RMS, Sperling Wz, ...)."""
        rows = []
        for run in self.document["runs"]:
            # The paper model reports per body, the two-bogie coach per floor position.
            places = run.get("bodies") or run.get("floor") or {}
            for place, values in places.items():
                rows.append({"run": run["name"], "at": place, **values})
        return pd.DataFrame(rows).set_index(["run", "at"])


def _trace_frame(columns: list[str], values) -> pd.DataFrame:
    frame = pd.DataFrame(values, columns=columns)
    frame["step"] = frame["step"].astype("int64")
    return frame


def _simulation(document: str, traces) -> Simulation:
    return Simulation(
        document=json.loads(document),
        traces={name: _trace_frame(columns, values) for name, columns, values in traces},
    )


def simulate(scenario: str | os.PathLike | dict) -> Simulation:
    """Runs every run of a scenario in process, as ``wagon simulate`` does.

    ``scenario``: a built-in name (``paper``, ``two_bogie_random``, ...), a scenario YAML file, or
    a scenario as a dict of its keys (relative paths in it are taken from the working directory).
    """
    if isinstance(scenario, dict):
        text = yaml.safe_dump(scenario, sort_keys=False)
        return _simulation(*_core.simulate_text(text, "the scenario dict", os.getcwd()))
    return _simulation(*_core.simulate(os.fspath(scenario)))


def sweep(
    spec: str | os.PathLike | dict,
    out: str | os.PathLike | None = None,
    *,
    jobs: int | None = None,
    resume: bool = False,
    shard: str | None = None,
    engine: str = "local",
    address: str | None = None,
    tasks: int | None = None,
) -> pd.DataFrame:
    """Runs ``wagon sweep SPEC --out OUT`` and returns its table of runs: one row per run, in run
    order (column ``index``), the swept values, the status (an error is a row too) and every
    comfort figure. Without ``out`` the sweep's files go to a temporary directory, removed
    afterwards. The summary the command prints is in ``frame.attrs["sweep"]``.

    ``spec``: a spec YAML file, or the spec as a dict of its keys (``base``, ``axes``, ``seeds``,
    ``combine``); a relative ``base`` file in a dict is taken from the working directory. The same
    dict resumes the same sweep.

    ``engine="local"`` (the default) runs in this process on every core, or ``jobs`` at a time;
    ``resume`` and ``shard`` (``"K/N"``) are the command's ``--resume`` and ``--shard``. Ctrl-C
    stops it as SIGINT stops the command: the runs under way finish and their rows are written
    (resume them with ``resume=True``), then :class:`KeyboardInterrupt` is raised.

    ``engine="dask"`` sends the runs to the Dask cluster whose scheduler is at ``address``
    (``tcp://host:8786``) as ``tasks`` shards (default: two per worker thread) and merges the
    shards' rows into ``out`` (:mod:`wagon_analysis.cluster`).
    """
    if engine not in ("local", "dask"):
        raise WagonError(f'engine: unknown "{engine}"; expected "local" or "dask"')
    if engine == "dask" and (address is None or resume or shard is not None or jobs is not None):
        raise WagonError('engine "dask": needs address=, and takes neither jobs, resume nor shard')
    if engine == "local" and (address is not None or tasks is not None):
        raise WagonError('address and tasks: for engine="dask" only')
    if isinstance(spec, dict):
        spec = dict(spec)
        base = spec.get("base")
        if isinstance(base, str) and base not in _core.built_in_scenarios() and not os.path.isabs(base):
            spec["base"] = os.path.abspath(base)
        with tempfile.TemporaryDirectory(prefix="wagon_sweep_spec_") as tmp:
            path = Path(tmp) / "spec.yaml"
            path.write_text(yaml.safe_dump(spec, sort_keys=False))
            return sweep(
                path, out, jobs=jobs, resume=resume, shard=shard, engine=engine, address=address, tasks=tasks
            )
    if out is None:
        with tempfile.TemporaryDirectory(prefix="wagon_sweep_") as tmp:
            return sweep(
                spec,
                Path(tmp) / "sweep",
                jobs=jobs,
                resume=resume,
                shard=shard,
                engine=engine,
                address=address,
                tasks=tasks,
            )
    if engine == "dask":
        from .cluster import sweep_on_dask

        summary = sweep_on_dask(Path(spec), Path(out), address, tasks)
    else:
        summary = _core.sweep(os.fspath(spec), os.fspath(out), jobs, resume, shard)
    # The file holds the rows in the order the runs finished.
    frame = pd.read_parquet(Path(out) / _core.SWEEP_RUNS_PARQUET).sort_values("index", ignore_index=True)
    frame.attrs["sweep"] = json.loads(summary)
    return frame


def modes(source: str | os.PathLike, coupling: str = "passive") -> pd.DataFrame:
    """The modes of a two-bogie vehicle (a preset, ``manchester`` or ``paper_coach``, or a vehicle
    file) or of a scenario (the paper model's with ``coupling``: passive, physical or paper), as
    ``wagon modes --json`` gives them: one row per mode, its natural and damped frequencies (Hz)
    and damping ratio. The document's other keys are in ``frame.attrs``."""
    document = json.loads(_core.modes(os.fspath(source), coupling))
    frame = pd.DataFrame(document.pop("modes"))
    frame.attrs.update(document)
    return frame


def frequency_response(source: str | os.PathLike, **options) -> dict:
    """The document of ``wagon frf SOURCE --json``: options ``low_hz``, ``high_hz``, ``count``,
    ``speed`` (m/s) and ``track_class`` (FRA 1–6), as the command's. Pass it to
    :func:`wagon_analysis.frf_frame`, :func:`~wagon_analysis.frf_profile_frame` or
    :func:`~wagon_analysis.frf_stochastic_frame` for DataFrames."""
    return json.loads(_core.frequency_response(os.fspath(source), **options))


def built_in_scenarios() -> list[str]:
    """The names of the built-in scenarios."""
    return _core.built_in_scenarios()
