"""wagon_analysis.sweep(engine="dask") on a real local Dask cluster: a scheduler and two worker
processes on loopback, one worker killed while it runs a task, and the table still every run
exactly once, the same rows as the sweep in process. No DDS (Dask speaks TCP to 127.0.0.1)."""

import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

import wagon_analysis as wa
from wagon_testlib import ROOT

pytestmark = pytest.mark.no_dds

distributed = pytest.importorskip("distributed")

DASK = str(Path(sys.executable).with_name("dask"))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def cluster(tmp_path):
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = []

    def start(*args, name):
        log = open(tmp_path / f"{name}.log", "w")
        logs.append(log)
        return subprocess.Popen([DASK, *args], stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path)

    scheduler = start("scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard", name="scheduler")
    workers = {
        name: start(
            "worker", address, "--name", name, "--nthreads", "1", "--no-nanny", "--no-dashboard", name=name
        )
        for name in ("w1", "w2")
    }
    try:
        with distributed.Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        for process in [*workers.values(), scheduler]:
            process.kill()
            process.wait()
        for log in logs:
            log.close()


def spec_file(tmp_path):
    (tmp_path / "base.yaml").write_text((ROOT / "launch_scripts/scenarios/two_bogie_random.yaml").read_text())
    spec = tmp_path / "spec.yaml"
    spec.write_text("base: base.yaml\naxes:\n  speed: [20.0, 30.0, 40.0, 50.0, 60.0]\nseeds: 2\n")
    return spec


def test_a_killed_worker_loses_no_run_and_doubles_none(cluster, tmp_path):
    address, workers = cluster
    spec = spec_file(tmp_path)
    local = wa.sweep(spec)

    outcome = {}

    def run():
        try:
            outcome["frame"] = wa.sweep(spec, tmp_path / "out", engine="dask", address=address, tasks=5)
        except Exception as e:
            outcome["error"] = e

    sweeping = threading.Thread(target=run)
    sweeping.start()
    killed = False
    with distributed.Client(address, timeout=30) as watcher:
        deadline = time.monotonic() + 120
        while sweeping.is_alive() and time.monotonic() < deadline and not killed:
            names = {a: w["name"] for a, w in watcher.scheduler_info()["workers"].items()}
            busy = [names.get(a) for a, tasks in watcher.processing().items() if tasks]
            if "w1" in busy:
                workers["w1"].send_signal(signal.SIGKILL)
                killed = True
            time.sleep(0.02)
    sweeping.join(timeout=300)
    assert killed, "worker w1 never ran a task"
    assert not sweeping.is_alive()
    assert "error" not in outcome, outcome.get("error")
    frame = outcome["frame"]
    assert sorted(frame["index"]) == list(range(10)), "every run exactly once"
    assert frame.attrs["sweep"]["merged_shards"] == 5
    pd.testing.assert_frame_equal(frame, local)


def test_an_unreachable_cluster_is_refused_naming_its_address(tmp_path):
    address = f"tcp://127.0.0.1:{free_port()}"
    with pytest.raises(wa.WagonError, match=address):
        wa.sweep(spec_file(tmp_path), tmp_path / "out", engine="dask", address=address)
    assert not (tmp_path / "out").exists()
