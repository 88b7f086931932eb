"""Executors: results in key order, failures named and kept, folders shipped back."""

from __future__ import annotations

import os
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from eace_opt.compare import compare
from eace_opt.executors import (
    DaskExecutor,
    Outcome,
    ProcessExecutor,
    SequentialExecutor,
    TaskFailure,
    dask_available,
    make_executor,
    pack_folder,
    unpack_folder,
)
from eace_opt.instance import OPInstance

NO_DASK = "dask.distributed is not installed (pip install 'eace-opt[cluster]')"


def square_or_fail(x: int) -> int:
    if x == 3:
        raise ValueError("three is not welcome")
    return x * x


def die_on_two(x: int) -> int:
    if x == 2:
        os._exit(7)
    return x


@pytest.mark.parametrize(
    "executor", [SequentialExecutor(), ProcessExecutor(2)], ids=lambda e: type(e).__name__
)
def test_results_in_key_order_and_failures_kept(executor) -> None:
    seen: list[tuple[int, int]] = []
    tasks = [(k, k) for k in (5, 3, 1, 4, 2)]
    out = executor.run(square_or_fail, tasks, lambda key, value, k, n: seen.append((k, n)))
    assert list(out.results) == [1, 2, 4, 5]
    assert out.results == {1: 1, 2: 4, 4: 16, 5: 25}
    assert [f.key for f in out.failures] == [3]
    assert out.failures[0].error == "ValueError: three is not welcome"
    assert "square_or_fail" in out.failures[0].traceback
    assert seen == [(k, 5) for k in range(1, 6)]


def test_dead_process_fails_its_tasks_and_loses_none() -> None:
    out = ProcessExecutor(2).run(die_on_two, [(k, k) for k in range(4)])
    assert set(out.results) | {f.key for f in out.failures} == {0, 1, 2, 3}
    assert 2 in {f.key for f in out.failures}


def test_duplicate_keys_refused() -> None:
    with pytest.raises(ValueError, match="distinct"):
        SequentialExecutor().run(square_or_fail, [(1, 1), (1, 2)])


def test_make_executor_choices() -> None:
    assert isinstance(make_executor(1), SequentialExecutor)
    assert isinstance(make_executor(3), ProcessExecutor)
    assert make_executor(3).describe() == {"executor": "processes", "workers": 3}
    with pytest.raises(ValueError, match="dask executor"):
        make_executor(2, kind="local", scheduler="tcp://localhost:8786")
    with pytest.raises(ValueError, match="unknown executor"):
        make_executor(2, kind="threads")


def test_pack_and_unpack_folder(tmp_path: Path) -> None:
    src = tmp_path / "src"
    (src / "instances").mkdir(parents=True)
    (src / "coverage.csv").write_text("a,b\n1,2\n")
    (src / "instances" / "tour-000.json").write_bytes(b"{}")
    dest = unpack_folder(pack_folder(src), tmp_path / "dest" / "env3")
    assert (dest / "coverage.csv").read_text() == "a,b\n1,2\n"
    assert (dest / "instances" / "tour-000.json").read_bytes() == b"{}"


def test_outcome_defaults_are_empty() -> None:
    out: Outcome[int] = Outcome()
    assert out.results == {} and out.failures == []
    assert TaskFailure("k", "E: m").traceback == ""


def _instances() -> list[OPInstance]:
    rng = np.random.default_rng(5)
    out = []
    for k in range(2):
        pts = rng.uniform(0, 10, size=(9, 2))
        rewards = rng.integers(1, 9, size=9).astype(float)
        rewards[0] = 0
        out.append(OPInstance.from_coords(pts, rewards, start=0, budget=25.0, name=f"i{k}"))
    return out


def test_compare_keeps_the_runs_that_did_not_fail() -> None:
    seen: list[object] = []
    res = compare(
        _instances(),
        ["greedy", "grasp"],
        seeds=2,
        options={"grasp": {"alpha": 2.0}},
        progress=seen.append,
        lp_bounds=False,
    )
    assert [(r.instance, r.solver, r.seed) for r in res.records] == [
        ("i0", "greedy", 0),
        ("i0", "greedy", 1),
        ("i1", "greedy", 0),
        ("i1", "greedy", 1),
    ]
    assert [(f.instance, f.solver, f.seed) for f in res.failures] == [
        ("i0", "grasp", 0),
        ("i0", "grasp", 1),
        ("i1", "grasp", 0),
        ("i1", "grasp", 1),
    ]
    assert all("alpha" in f.error for f in res.failures) and len(seen) == 8
    assert res.to_json_dict()["failures"][0]["solver"] == "grasp"
    assert "grasp" not in res.instances[0].solvers


@pytest.mark.slow
@pytest.mark.skipif(not dask_available(), reason=NO_DASK)
def test_compare_on_a_local_dask_cluster_matches_the_sequential_run() -> None:
    kw = {"seeds": 2, "options": {"grasp": {"iterations": 5}}, "lp_bounds": False}
    seq = compare(_instances(), ["greedy", "grasp"], **kw)
    dask = compare(_instances(), ["greedy", "grasp"], executor=DaskExecutor(workers=1), **kw)
    drop = {"runtime_s"}
    rows = [{k: v for k, v in asdict(r).items() if k not in drop} for r in seq.records]
    assert rows == [{k: v for k, v in asdict(r).items() if k not in drop} for r in dask.records]
    assert not dask.failures and len(rows) == 8
