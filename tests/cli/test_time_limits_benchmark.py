"""``benchmarks/time_limits.py``: the pass rule and the report (no command is timed here)."""

from __future__ import annotations

import csv
from pathlib import Path
from types import ModuleType

import pytest
from benchmark_modules import load_benchmark

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def bench() -> ModuleType:
    return load_benchmark("time_limits")


def test_allowed_seconds(bench: ModuleType) -> None:
    assert bench.allowed_seconds(1.0) == 3.0
    assert bench.allowed_seconds(10.0) == 12.0
    assert bench.allowed_seconds(20.0) == 22.0
    assert bench.allowed_seconds(60.0) == pytest.approx(68.0)


def _row(bench: ModuleType, **changes: object) -> object:
    base = dict(
        size=100, instance="x", solver="greedy", limit_s=1.0, allowed_s=3.0, wall_s=2.5, exit=0,
        outcome="answer", status="feasible", runtime_s=0.5, objective=3.0, bound=None,
        peak_rss_mb=100.0, passed=True, message="",
    )  # fmt: skip
    base.update(changes)
    return bench.Row(**base)


def test_report_marks_a_failing_row(bench: ModuleType, tmp_path: Path) -> None:
    rows = [_row(bench), _row(bench, wall_s=9.0, passed=False, message="a | b")]
    md = tmp_path / "time_limits.md"
    bench.write_report(
        rows, md, before="load 0.1", after="load 0.2", startup_s=2.0, read_s={100: 0.01},
        skipped=["7397 nodes: missing"], memory_gb=6.0,
    )  # fmt: skip
    text = md.read_text()
    assert "**1 of 2 commands pass.**" in text and "| **no** |" in text
    assert "load 0.1" in text and "load 0.2" in text and "Skipped: 7397 nodes" in text
    assert "a / b" in text  # a pipe in a message does not break the table
    with md.with_suffix(".csv").open() as fh:
        got = list(csv.DictReader(fh))
    assert [r["passed"] for r in got] == ["True", "False"]


def test_unknown_size_or_solver_is_refused(bench: ModuleType) -> None:
    assert bench.main(["--sizes", "123"]) == 2
    assert bench.main(["--solvers", "no-such-solver"]) == 2
    assert bench.main(["--solvers", "milp-top"]) == 2  # a team solver is not in this grid


def test_missing_data_is_skipped_with_a_reason(
    bench: ModuleType, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(bench, "benchmark_dir", lambda: None)
    assert bench.main(["--sizes", "100"]) == 2
    assert "benchmark folder not found" in capsys.readouterr().out
