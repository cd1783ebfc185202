"""A sweep on a Dask cluster: :func:`wagon_analysis.sweep` with ``engine="dask"``.

The sweep is cut into shards (``wagon sweep --shard K/N``: the runs i with i mod N = K − 1);
each shard is one Dask task that runs its runs through the binding on a worker and sends back the
shard's directory (its rows, its spec hash). The client writes the shards it gets and joins them
with ``wagon sweep --merge``, which refuses a run missing or present twice and a shard of another
spec, so the table has every run exactly once. A task lost with its worker is run again by the
scheduler on another worker; shards are deterministic (seeded), so a retried one gives the same
rows.

Why Dask rather than Ray: Dask's scheduler and workers are pure-Python processes that ``pip install
"dask[distributed]"`` provides and a batch system or ``ssh`` starts (``dask scheduler``, ``dask
worker ADDRESS``), with nothing resident on the machines; retrying the tasks of a lost worker is
its default. Ray brings its own object store and daemons, for workloads that share large objects
between tasks, which a sweep (small specs out, small tables back) has no use for.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path, PurePosixPath

import yaml

from . import _core

#: Seconds to wait for the scheduler before the sweep is refused.
CONNECT_TIMEOUT_S = 10.0


def _spec_files(spec: Path) -> tuple[dict[str, str], str]:
    """The texts a worker needs to run the spec: the spec, and its base scenario when that is a
    file beside it (relative path). An absolute base path is used as it is, as on a shared file
    system."""
    text = spec.read_text()
    files = {spec.name: text}
    try:
        base = yaml.safe_load(text).get("base")
    except (yaml.YAMLError, AttributeError):
        base = None  # the sweep itself names what is wrong with the spec
    if isinstance(base, str) and not os.path.isabs(base) and base not in _core.built_in_scenarios():
        path = spec.parent / base
        if path.is_file():
            files[base] = path.read_text()
    return files, spec.name


def run_shard(files: dict[str, str], spec_name: str, shard: str) -> dict[str, bytes]:
    """The task: runs one shard of the spec in a scratch directory, returns that shard's files."""
    with tempfile.TemporaryDirectory(prefix="wagon_shard_") as tmp:
        root = Path(tmp) / "spec"
        for name, text in files.items():
            path = root / PurePosixPath(name)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
        out = Path(tmp) / "out"
        _core.sweep(str(root / spec_name), str(out), None, False, shard)
        return {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}


def sweep_on_dask(spec: Path, out: Path, address: str, tasks: int | None) -> str:
    """Runs the sweep as tasks on the Dask cluster at ``address`` and merges them into ``out``:
    the summary JSON of the merge."""
    try:
        from distributed import Client
    except ImportError:
        raise _core.WagonError('engine "dask": needs dask.distributed (pip install "dask[distributed]")') from None
    files, spec_name = _spec_files(spec)
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise _core.WagonError(f"cluster {address}: unreachable ({e})") from None
    with client:
        if tasks is None:
            threads = sum(client.nthreads().values())
            tasks = max(1, 2 * threads)
        if tasks < 1:
            raise _core.WagonError(f"tasks: {tasks} is not a number of tasks >= 1")
        shards = [f"{k}/{tasks}" for k in range(1, tasks + 1)]
        # pure=False: a shard is its own task even when another sweep sends the same spec.
        futures = client.map(run_shard, [files] * tasks, [spec_name] * tasks, shards, pure=False)
        results = client.gather(futures)
    with tempfile.TemporaryDirectory(prefix="wagon_shards_") as tmp:
        shard_dirs = []
        for k, result in enumerate(results, start=1):
            shard_dir = Path(tmp) / f"shard_{k}"
            shard_dir.mkdir()
            for name, data in result.items():
                (shard_dir / name).write_bytes(data)
            shard_dirs.append(str(shard_dir))
        return _core.sweep(str(spec), str(out), None, False, None, shard_dirs)
