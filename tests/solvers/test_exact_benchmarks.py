"""The Tsiligirides sets solved by milp-gsec reproduce best_known.csv (proven optima)."""

from __future__ import annotations

from pathlib import Path

import pytest

from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir, iter_benchmark_files, load_best_known
from eace_opt.result import Status
from eace_opt.solvers.registry import solve
from eace_opt.validation import validate

ROOT = benchmark_dir()


def _files() -> list[Path]:
    if ROOT is None:
        return []
    files = list(iter_benchmark_files(ROOT, ["tsiligirides_2"]))
    for name in ("tsiligirides_1", "tsiligirides_3"):
        files += list(iter_benchmark_files(ROOT, [name]))[::4]
    return files


@pytest.mark.slow
@pytest.mark.skipif(ROOT is None, reason="benchmark folder not found (set EACE_BENCHMARKS)")
@pytest.mark.parametrize("path", _files(), ids=lambda p: p.stem)
def test_tsiligirides_reproduces_best_known(path: Path) -> None:
    assert ROOT is not None
    best = load_best_known(ROOT)[path.relative_to(ROOT).as_posix()]
    inst = read_instance(path)
    res = solve(inst, "milp-gsec", time_limit=120, warm_start="greedy")
    assert validate(inst, res).ok
    assert res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(best.best_known)
