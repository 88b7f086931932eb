"""A real Dask cluster on the loopback address: ``dask scheduler`` and two ``dask worker``
processes started here (every port, the HTTP one included, on 127.0.0.1). SIGTERM during a
grid sent to it cancels the grid's tasks; a worker killed by its process id mid-mission loses
no mission and changes no result."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main
from eace_opt.executors import DaskExecutor, dask_available
from eace_opt.exploration.experiment import run_experiment

from .grid import grid_argv, leftovers, markers, rows, signal_after_first_mission

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not dask_available(), reason="dask.distributed is not installed"),
]

DASK = shutil.which("dask", path=str(Path(sys.executable).parent)) or "dask"
HOST = "127.0.0.1"
SHORT = {"max_tours": 2}
QUIET_ENV = {
    **os.environ,
    "DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL": "1s",
    "DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__INTERVAL": "2s",
}
"""Fewer idle wake-ups of the cluster's processes (the defaults poll every few ms)."""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


class Cluster:
    """A scheduler and its workers (processes started here), and a client to watch them."""

    def __init__(self, tmp: Path, n_workers: int = 2) -> None:
        from distributed import Client

        self.address = f"tcp://{HOST}:{_free_port()}"
        log = open(tmp / "dask.log", "wb")  # noqa: SIM115 (closed with the processes)
        self._log = log
        quiet: dict[str, Any] = {"stdout": log, "stderr": subprocess.STDOUT, "env": QUIET_ENV}
        port = self.address.rsplit(":", 1)[1]
        loopback = ["--host", HOST, "--no-dashboard", "--dashboard-address", f"{HOST}:0"]
        self.procs = [subprocess.Popen([DASK, "scheduler", *loopback, "--port", port], **quiet)]
        worker = [DASK, "worker", self.address, *loopback, "--no-nanny", "--nthreads", "1"]
        self.workers = [subprocess.Popen(worker, **quiet) for _ in range(n_workers)]
        self.procs += self.workers
        try:
            self.client = Client(self.address, timeout=60)
            self.client.wait_for_workers(n_workers, timeout=120)
        except BaseException:
            self.close()
            raise

    def pids(self) -> dict[str, int]:
        """Worker address -> process id (the processes started here: no nanny between)."""
        return self.client.run(os.getpid)

    def close(self) -> None:
        if hasattr(self, "client"):
            self.client.close()
        _stop(self.procs)
        self._log.close()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    c = Cluster(tmp_path_factory.mktemp("dask"))
    try:
        yield c
    finally:
        c.close()


def _our_tasks(client: Any) -> list[str]:
    keys = client.run_on_scheduler(lambda dask_scheduler: [str(k) for k in dask_scheduler.tasks])
    return [k for k in keys if k.startswith("eace-task-")]


def test_sigterm_cancels_the_grid_on_the_cluster(
    cluster: Cluster, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    thread = signal_after_first_mission(out, signal.SIGTERM)
    code = main(grid_argv(out, 4, "--scheduler", cluster.address))
    thread.join()
    err = capsys.readouterr().err
    assert code == 143, err
    assert "stopped by SIGTERM" in err and f"--scheduler {cluster.address}" in err
    assert leftovers(out) == [] and markers(out)
    t0 = time.monotonic()
    while _our_tasks(cluster.client) and time.monotonic() - t0 < 60:
        time.sleep(0.2)
    assert _our_tasks(cluster.client) == []  # nothing of the grid is left to run


def _kill_a_busy_worker(cluster: Cluster, deadline_s: float = 120.0) -> int:
    """Wait until a worker runs a task, then SIGKILL its process; returns the process id."""
    pids = cluster.pids()
    assert sorted(pids.values()) == sorted(w.pid for w in cluster.workers)
    t0 = time.monotonic()
    while time.monotonic() - t0 < deadline_s:
        busy = [w for w, keys in cluster.client.processing().items() if keys]
        if busy:
            os.kill(pids[busy[0]], signal.SIGKILL)
            return pids[busy[0]]
        time.sleep(0.05)
    raise AssertionError("no worker started a task")


def test_a_worker_killed_mid_mission_changes_no_result(cluster: Cluster, tmp_path: Path) -> None:
    grid: tuple[Any, ...] = ([3], ["uav-only", "terra"], [0])
    result: dict[str, Any] = {}

    def on_cluster() -> None:
        executor = DaskExecutor(cluster.address)
        result["res"] = run_experiment(*grid, tmp_path / "dask", overrides=SHORT, executor=executor)

    thread = threading.Thread(target=on_cluster)
    thread.start()
    killed = _kill_a_busy_worker(cluster)
    thread.join(timeout=300)
    assert not thread.is_alive()
    assert [w.pid for w in cluster.workers if w.poll() is not None] == [killed]
    assert result["res"].failures == []
    run_experiment(*grid, tmp_path / "seq", overrides=SHORT)
    assert rows(tmp_path / "dask" / "runs.csv") == rows(tmp_path / "seq" / "runs.csv")
    assert len(rows(tmp_path / "dask" / "runs.csv")) == 2
