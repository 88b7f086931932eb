"""Executors: results in key order, failures named and kept, folders shipped back."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from eace_opt.executors import (
    Outcome,
    ProcessExecutor,
    SequentialExecutor,
    TaskFailure,
    make_executor,
    pack_folder,
    unpack_folder,
)


def square_or_fail(x: int) -> int:
    if x == 3:
        raise ValueError("three is not welcome")
    return x * x


def die_on_two(x: int) -> int:
    if x == 2:
        os._exit(7)
    return x


@pytest.mark.parametrize("executor", [SequentialExecutor(), ProcessExecutor(2)], ids=str)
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
