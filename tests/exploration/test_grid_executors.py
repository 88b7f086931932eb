"""An experiment grid on a Dask ``LocalCluster`` against the sequential run, a worker killed
mid-run, and failed missions named with their parameters."""

from __future__ import annotations

import csv
import json
import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("open3d")

from eace_opt.cli import main
from eace_opt.executors import DaskExecutor, dask_available
from eace_opt.exploration.experiment import run_experiment
from eace_opt.exploration.outputs import write_mission_outputs

NO_DASK = "dask.distributed is not installed (pip install 'eace-opt[cluster]')"
needs_dask = pytest.mark.skipif(not dask_available(), reason=NO_DASK)

SHORT = {"max_tours": 2}
CLOCKS = {"wall_s", "cpu_s", "mission_min", "t_exp50_min", "t_exp80_min", "t_exp95_min"}
CLOCKS |= {"t_comp95_s"}
"""Columns that carry measured time: mission time charges the CPU time of each planning step,
so these differ in the last digits between any two runs, even two sequential ones."""


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return [{k: v for k, v in r.items() if k not in CLOCKS} for r in csv.DictReader(fh)]


def _motion(path: Path) -> list[tuple[str, ...]]:
    """The coverage trace without the computation clock: tour, active and charge time, share."""
    with open(path, newline="") as fh:
        return [
            (r["tour"], r["active_s"], r["charge_s"], r["explored"]) for r in csv.DictReader(fh)
        ]


@pytest.fixture(scope="module")
def client():
    if not dask_available():
        pytest.skip(NO_DASK)
    import logging

    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        dashboard_address=None,
        silence_logs=logging.CRITICAL,
    )
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.mark.slow
@needs_dask
def test_dask_grid_gives_the_sequential_runs(client, tmp_path: Path) -> None:
    grid: tuple[Any, ...] = ([3], ["uav-only", "terra"], [0])
    seq = run_experiment(*grid, tmp_path / "seq", overrides=SHORT)
    done: list[int] = []
    dask = run_experiment(
        *grid,
        tmp_path / "dask",
        overrides=SHORT,
        executor=DaskExecutor(client=client),
        on_done=lambda row, k, n: done.append(k),
    )
    assert not seq.failures and not dask.failures and done == [1, 2]
    assert _rows(tmp_path / "seq" / "runs.csv") == _rows(tmp_path / "dask" / "runs.csv")
    assert len(_rows(tmp_path / "dask" / "runs.csv")) == 2
    for method in grid[1]:
        folder = Path("env3") / method / "seed0"
        for name in ("coverage.csv", "tours.json", "map.npz"):
            assert (tmp_path / "dask" / folder / name).exists(), name
        trace = _motion(tmp_path / "dask" / folder / "coverage.csv")
        assert trace == _motion(tmp_path / "seq" / folder / "coverage.csv") and trace
    info = json.loads((tmp_path / "dask" / "experiment.json").read_text())
    assert info["executor"] == "dask" and info["failures"] == []


def _kill_a_busy_worker(client, deadline_s: float = 60.0) -> str:
    """Wait until a worker runs a task, then kill its process (SIGKILL); returns its address."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < deadline_s:
        busy = [w for w, keys in client.processing().items() if keys]
        if busy:
            pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)  # while the scheduler still counts the task as running
            return busy[0]
        time.sleep(0.05)
    raise AssertionError("no worker started a task")


@pytest.mark.slow
@needs_dask
def test_a_killed_worker_loses_no_mission(client, tmp_path: Path) -> None:
    seeds = [2, 3]
    result: dict[str, Any] = {}

    def grid() -> None:
        result["res"] = run_experiment(
            [3],
            ["uav-only"],
            seeds,
            tmp_path,
            overrides={"max_tours": 1},
            executor=DaskExecutor(client=client),
        )

    thread = threading.Thread(target=grid)
    thread.start()
    killed = _kill_a_busy_worker(client)
    thread.join(timeout=120)
    assert not thread.is_alive()
    assert killed not in client.scheduler_info()["workers"]
    res = result["res"]
    finished = {r["seed"] for r in res.runs} | {f["seed"] for f in res.failures}
    assert finished == set(seeds)
    assert [r["seed"] for r in res.runs] == seeds  # the killed worker's mission ran again


def _writer_failing_seed_1(result, folder, *, occ=None, world=None):
    if Path(folder).name == "seed1":
        raise RuntimeError("disk full")
    return write_mission_outputs(result, folder, occ=occ, world=world)


def test_a_failed_mission_is_named_and_the_rest_kept(tmp_path: Path) -> None:
    res = run_experiment(
        [3],
        ["uav-only"],
        [0, 1],
        tmp_path,
        overrides={"max_tours": 1},
        mission_writer=_writer_failing_seed_1,
    )
    assert [r["seed"] for r in res.runs] == [0]
    [fail] = res.failures
    assert (fail["env"], fail["method"], fail["seed"]) == (3, "uav-only", 1)
    assert fail["error"] == "RuntimeError: disk full"
    info = json.loads((tmp_path / "experiment.json").read_text())
    assert info["failures"][0]["seed"] == 1 and info["executor"] == "sequential"
    assert len(_rows(tmp_path / "runs.csv")) == 1


def test_scheduler_with_local_executor_is_refused(tmp_path: Path, capsys) -> None:
    argv = ["experiment", "--envs", "3", "--seeds", "1", "--out", str(tmp_path / "x")]
    code = main([*argv, "--executor", "local", "--scheduler", "tcp://127.0.0.1:8786"])
    assert code == 2
    assert "--scheduler" in capsys.readouterr().err


def test_max_tours_reaches_every_mission(tmp_path: Path) -> None:
    argv = ["experiment", "--envs", "3", "--methods", "uav-only", "--seeds", "1"]
    main([*argv, "--max-tours", "1", "--out", str(tmp_path)])
    [row] = _rows(tmp_path / "runs.csv")
    assert (row["n_tours"], row["stop_reason"]) == ("1", "max tours")
