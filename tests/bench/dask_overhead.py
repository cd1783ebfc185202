"""The per-task overhead of wagon_analysis.sweep(engine="dask") against the sweep in process.

    .venv/bin/python tests/bench/dask_overhead.py [RUNS] [TASKS]

Starts a Dask scheduler and two one-thread workers on 127.0.0.1 (no DDS), sweeps the paper
scenario (2 s of ride) over RUNS seeds in process on two cores and then as TASKS shards on the
cluster, each timed as the median of three. The overhead per task is (dask − local) / TASKS: the
shipping of the spec, the scratch directory, the shard's files back, the merge. Uses whatever
build of the binding the venv has (release for figures: MATURIN_PEP517_ARGS unset).
"""

import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import distributed

import wagon_analysis as wa

ROOT = Path(__file__).resolve().parents[2]


def timed(call, repeat=3):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    tasks = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base = (ROOT / "launch_scripts/scenarios/paper_random.yaml").read_text()
        (tmp / "base.yaml").write_text(base.replace("duration: 20.0", "duration: 2.0"))
        spec = tmp / "spec.yaml"
        spec.write_text(f"base: base.yaml\nseeds: {runs}\n")
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        address = f"tcp://127.0.0.1:{port}"
        dask = str(Path(sys.executable).with_name("dask"))
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        cluster = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port)], **quiet)]
        cluster += [
            subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--no-nanny"], **quiet) for _ in range(2)
        ]
        try:
            with distributed.Client(address, timeout=60) as client:
                client.wait_for_workers(2, timeout=60)
            local = timed(lambda: wa.sweep(spec, jobs=2))
            on_dask = timed(lambda: wa.sweep(spec, engine="dask", address=address, tasks=tasks))
        finally:
            for process in cluster:
                process.kill()
                process.wait()
    print(f"{runs} runs: in process on 2 cores {local:.3f} s, on Dask (2 workers, {tasks} tasks) {on_dask:.3f} s")
    print(f"overhead per task: {1e3 * (on_dask - local) / tasks:.1f} ms")


if __name__ == "__main__":
    main()
