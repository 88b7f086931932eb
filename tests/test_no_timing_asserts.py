"""No test asserts on a wall or CPU time: such a bound belongs in a benchmark, where the machine's
load is recorded beside it. A test may check that a clock is charged, with a fake clock."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
CLOCKS = {"perf_counter", "monotonic", "time", "process_time", "thread_time", "perf_counter_ns"}
MEASURED = {"runtime_s", "wall_s", "cpu_s", "elapsed_s", "load_s", "took_s"}
ORDER = (ast.Lt, ast.LtE, ast.Gt, ast.GtE)


def _reads_a_clock(node: ast.AST) -> bool:
    for sub in ast.walk(node):
        if isinstance(sub, ast.Call) and isinstance(sub.func, ast.Attribute):
            owner = sub.func.value
            if isinstance(owner, ast.Name) and owner.id == "time" and sub.func.attr in CLOCKS:
                return True
        if isinstance(sub, ast.Attribute) and sub.attr in MEASURED:
            return True
        if isinstance(sub, ast.Name) and sub.id in MEASURED:
            return True
        if isinstance(sub, ast.Constant) and sub.value in MEASURED:
            return True
    return False


def timing_asserts(source: str) -> list[int]:
    """Line numbers of asserts that order a measured time against a bound."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Assert):
            continue
        for cmp in ast.walk(node.test):
            if (
                isinstance(cmp, ast.Compare)
                and any(isinstance(op, ORDER) for op in cmp.ops)
                and _reads_a_clock(cmp)
            ):
                lines.append(node.lineno)
                break
    return lines


@pytest.mark.parametrize(
    "source",
    [
        "assert res.runtime_s < 1.0",
        "assert res.stats['cpu_s'] <= 2 * limit",
        "assert time.perf_counter() - t0 < 5",
        "assert ok and load_s < 15.0, 'slow'",
        "assert 0.1 > rec.wall_s",
    ],
)
def test_the_check_finds_a_timing_assert(source: str) -> None:
    assert timing_asserts(source) == [1]


@pytest.mark.parametrize(
    "source",
    [
        "assert res.objective < 3",
        "assert rec.wall_s == pytest.approx(0.6)",
        "assert 'runtime_s' in row",
    ],
)
def test_the_check_lets_other_asserts_pass(source: str) -> None:
    assert timing_asserts(source) == []


def test_no_test_asserts_on_a_time() -> None:
    found = {
        str(path.relative_to(TESTS)): timing_asserts(path.read_text(encoding="utf-8"))
        for path in sorted(TESTS.rglob("*.py"))
        if path.name != Path(__file__).name
    }
    assert {k: v for k, v in found.items() if v} == {}
