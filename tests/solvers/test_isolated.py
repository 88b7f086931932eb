"""Arc models (MTZ, flow) solved in a child process that is killed at the deadline: the
answer is the same as in this process when the child finishes, the start route with status
``time_limit`` when it does not, and a signal stops the solve and the child."""

from __future__ import annotations

import os
import signal
import time
from typing import Any

import numpy as np
import pytest
from test_milp_interrupt import signal_a_solving_child

import eace_opt.solvers.exact as exact
from eace_opt import OPInstance, solve, validate
from eace_opt.deadline import Deadline
from eace_opt.result import Status
from eace_opt.solvers.isolated import ChildFailedError, fork_available, start_child

pytestmark = pytest.mark.skipif(not fork_available(), reason="needs os.fork")


def _instance() -> OPInstance:
    """Nine nodes: solved at once, on any backend, in either process."""
    rng = np.random.default_rng(3)
    return OPInstance.from_coords(rng.uniform(0, 10, (9, 2)), rng.integers(1, 9, 9), budget=20)


STARTED: list[int] = []
"""Pids of the children the solver started in this test (see the ``record`` fixture)."""


@pytest.fixture(autouse=True)
def record(monkeypatch: pytest.MonkeyPatch) -> None:
    """Record every child the exact solvers start, so a test can check each was reaped
    (other tests of this worker process may have children of their own)."""
    STARTED.clear()

    def recorded(work: Any) -> Any:
        child = start_child(work)
        STARTED.append(child.pid)
        return child

    monkeypatch.setattr(exact, "start_child", recorded)


def _no_children(*pids: int) -> bool:
    """Whether every child started here (and ``pids``) has ended and been reaped."""
    for pid in (*STARTED, *pids):
        try:
            os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            continue  # reaped
        return False  # still running, or a zombie nobody reaped
    return True


@pytest.mark.parametrize("solver", ["milp-flow", "milp-mtz"])
def test_a_child_that_finishes_gives_the_same_answer(
    solver: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    inst = _instance()
    here = solve(inst, solver, time_limit=60, warm_start="greedy")
    monkeypatch.setattr(exact, "ISOLATE_SETUP_S", 0.0)
    there = solve(inst, solver, time_limit=60, warm_start="greedy")
    assert there.stats.get("isolated") is True and "isolated" not in here.stats
    assert (there.status, there.objective, there.bound) == (here.status, here.objective, here.bound)
    assert validate(inst, there).ok
    assert _no_children()


def _never_returns(model: Any, **options: Any) -> Any:
    time.sleep(3600)  # a backend that overruns its limit (killed with the child)


def test_a_child_past_the_deadline_is_killed_and_the_start_route_answers(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    inst = _instance()
    monkeypatch.setattr(exact, "ISOLATE_SETUP_S", 0.0)
    monkeypatch.setattr(exact, "get_backend", lambda name: _never_returns)
    res = solve(inst, "milp-flow", time_limit=1.5, warm_start="greedy")
    assert res.status is Status.TIME_LIMIT
    assert validate(inst, res).ok and res.objective > 0
    assert res.bound is not None and res.bound >= res.objective
    assert res.stats["stopped"] is True
    assert "were stopped there; returned the start route" in res.stats["message"]
    assert _no_children()


def test_without_a_limit_the_model_is_solved_here(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(exact, "ISOLATE_SETUP_S", 0.0)
    res = solve(_instance(), "milp-flow", warm_start="greedy")
    assert res.status is Status.OPTIMAL and "isolated" not in res.stats


def test_the_child_result_and_errors_come_back() -> None:
    pids = []
    child = start_child(lambda: {"route": [0, 3, 1]})
    pids.append(child.pid)
    try:
        assert child.wait(Deadline(None)) == {"route": [0, 3, 1]}
    finally:
        child.stop()

    def fail() -> None:
        raise ValueError("bad model")

    child = start_child(fail)
    pids.append(child.pid)
    try:
        with pytest.raises(ValueError, match="bad model"):
            child.wait(Deadline(None))
    finally:
        child.stop()

    child = start_child(lambda: os._exit(9))
    pids.append(child.pid)
    try:
        with pytest.raises(ChildFailedError, match="exit status 9"):
            child.wait(Deadline(None))
    finally:
        child.stop()
    assert _no_children(*pids)


def test_a_deadline_that_passes_leaves_the_child_to_stop() -> None:
    child = start_child(lambda: time.sleep(3600))
    try:
        assert child.wait(Deadline(0.2)) is None
    finally:
        child.stop()
    assert _no_children(child.pid)


_CHILD = """
import os, sys, time
import eace_opt.solvers.exact as exact
from eace_opt import solve
from eace_opt.instance import OPInstance
from eace_opt.interrupts import Stopped, stop_on_signals
exact.ISOLATE_SETUP_S = 0.0
exact.get_backend = lambda name: (lambda model, **kw: time.sleep(3600))
inst = OPInstance.from_coords([[0, 0], [3, 1], [5, 5], [1, 4], [6, 2]], [0, 2, 3, 4, 5], budget=20)
print("solving", flush=True)
try:
    with stop_on_signals():
        solve(inst, "milp-flow", time_limit=60, warm_start="greedy")
    print("returned")
except Stopped as exc:
    try:
        os.waitpid(-1, os.WNOHANG)
        left = "a child left"
    except ChildProcessError:
        left = "no child left"
    print(f"stopped by {exc.signum}; {left}")
"""


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_stops_an_isolated_solve_and_its_child(signum: int) -> None:
    out = signal_a_solving_child(_CHILD, "highs", signum)
    assert out.strip().splitlines()[-1] == f"stopped by {int(signum)}; no child left", out
