"""The one clock of a solve: :class:`Deadline` on a fake clock, and the solvers that stop at it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eace_opt.deadline import Deadline
from eace_opt.instance import OPInstance
from eace_opt.result import Status
from eace_opt.solvers import cutloop
from eace_opt.solvers.cutloop import effective_warm_start
from eace_opt.solvers.greedy import fast_insertion_route, greedy_route
from eace_opt.solvers.registry import solve
from eace_opt.validation import validate


class FakeClock:
    """A clock that moves only when told to (``tick`` seconds per reading when set)."""

    def __init__(self, now: float = 100.0, tick: float = 0.0) -> None:
        self.now, self.tick = now, tick

    def __call__(self) -> float:
        self.now += self.tick
        return self.now


def _grid(n: int = 40, seed: int = 3) -> OPInstance:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 100, size=(n, 2))
    rewards = rng.integers(1, 10, size=n).astype(float)
    rewards[0] = rewards[-1] = 0
    return OPInstance.from_coords(pts, rewards, start=0, end=n - 1, budget=300.0, name="grid")


def test_remaining_and_expired_follow_the_clock() -> None:
    clock = FakeClock()
    d = Deadline(10.0, clock=clock)
    assert d.remaining() == 10.0 and not d.expired() and d.elapsed() == 0.0
    clock.now += 4.0
    assert d.remaining() == 6.0 and d.remaining(reserve=1.0) == 5.0 and d.elapsed() == 4.0
    assert d.expired(reserve=6.0) and not d.expired(reserve=5.9)
    clock.now += 7.0
    assert d.remaining() == 0.0 and d.expired() and d.seconds() == 0.0


def test_spent_seconds_are_charged_at_once() -> None:
    clock = FakeClock()
    d = Deadline(10.0, clock=clock, spent=3.5)
    assert d.remaining() == 6.5 and d.elapsed() == 3.5
    assert Deadline(1.0, clock=clock, spent=2.0).expired()


def test_no_limit_never_expires() -> None:
    clock = FakeClock()
    for d in (Deadline(None, clock=clock), Deadline(math.inf, clock=clock)):
        clock.now += 1e9
        assert d.unlimited and not d.expired() and d.remaining() == math.inf
        assert d.seconds() is None and d.share(0.5, 1.0) == 1.0


def test_share_and_early() -> None:
    clock = FakeClock()
    d = Deadline(10.0, clock=clock)
    assert d.share(0.05, 1.0) == 0.5 and d.share(0.5, 1.0) == 1.0
    early = d.early(2.0)
    assert early.remaining() == 8.0 and d.remaining() == 10.0
    clock.now += 8.0
    assert early.expired() and not d.expired()


def test_of_keeps_the_given_deadline() -> None:
    d = Deadline(5.0, clock=FakeClock())
    assert Deadline.of(d, 99.0) is d
    assert Deadline.of(None, 2.0).limit == 2.0 and Deadline.of(None, None).unlimited


@pytest.mark.parametrize("limit", [-1.0, math.nan])
def test_a_negative_or_nan_limit_is_refused(limit: float) -> None:
    with pytest.raises(ValueError, match="time limit"):
        Deadline(limit)


def test_negative_spent_is_refused() -> None:
    with pytest.raises(ValueError, match="spent"):
        Deadline(1.0, spent=-0.1)


def test_greedy_stops_at_the_deadline_with_a_feasible_route() -> None:
    inst = _grid()
    full = greedy_route(inst)
    clock = FakeClock(tick=1.0)  # one second per reading: the deadline passes after a few steps
    partial = greedy_route(inst, Deadline(5.0, clock=clock))
    assert validate(inst, partial).ok
    assert 2 <= len(partial) < len(full)


def test_greedy_without_a_binding_deadline_gives_the_same_route() -> None:
    inst = _grid()
    assert greedy_route(inst, Deadline(1e6, clock=FakeClock())) == greedy_route(inst)
    assert greedy_route(inst, Deadline(None)) == greedy_route(inst)


def test_greedy_solver_reports_time_limit_when_the_deadline_passed() -> None:
    inst = _grid()
    res = solve(inst, "greedy", deadline=Deadline(1.0, clock=FakeClock(), spent=1.0))
    assert res.status is Status.TIME_LIMIT and validate(inst, res).ok
    assert "time limit" in res.stats["message"]
    assert tuple(res.route) == inst.base_route()


def test_greedy_solver_unchanged_without_a_limit() -> None:
    inst = _grid()
    res = solve(inst, "greedy")
    assert res.status is Status.FEASIBLE and list(res.route) == greedy_route(inst)
    assert "message" not in res.stats


@pytest.mark.parametrize("solver", ["milp-gsec", "milp-flow", "milp-mtz"])
def test_exact_solver_with_no_time_left_returns_a_valid_route(solver: str) -> None:
    inst = _grid(12)
    res = solve(inst, solver, deadline=Deadline(1.0, clock=FakeClock(), spent=1.0))
    assert res.status is Status.TIME_LIMIT and validate(inst, res).ok
    assert res.bound is not None and res.bound >= res.objective


def test_auto_warm_start_becomes_greedy_when_the_kernels_cannot_load_in_time(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(cutloop, "_prepared", False)
    short = Deadline(cutloop.GRASP_SETUP_S / 2, clock=FakeClock())
    assert effective_warm_start("auto", short) == "greedy"
    assert effective_warm_start("grasp", short) == "grasp"
    assert effective_warm_start("auto", Deadline(None)) == "auto"
    assert effective_warm_start("auto", Deadline(10 * cutloop.GRASP_SETUP_S)) == "auto"
    monkeypatch.setattr(cutloop, "_prepared", True)
    assert effective_warm_start("auto", short) == "auto"


@pytest.mark.parametrize("tour", [False, True])
def test_fast_insertion_gives_a_feasible_route_close_to_greedy(tour: bool) -> None:
    base = _grid(60)
    inst = base.replace(end=base.start) if tour else base
    route = fast_insertion_route(inst)
    assert validate(inst, route).ok
    assert inst.route_objective(route) >= 0.8 * inst.route_objective(greedy_route(inst))


def test_fast_insertion_on_a_non_metric_instance_is_feasible() -> None:
    inst = _grid(30)
    dist = np.array(inst.dist)
    dist[0, 29] = dist[29, 0] = 10 * inst.budget  # the direct move is too long
    odd = OPInstance.from_matrix(dist, inst.rewards, start=0, end=29, budget=inst.budget)
    assert validate(odd, fast_insertion_route(odd)).ok


def test_fast_insertion_stops_at_the_deadline() -> None:
    inst = _grid(60)
    assert fast_insertion_route(inst, Deadline(1.0, clock=FakeClock(), spent=1.0)) == list(
        inst.base_route()
    )
    partial = fast_insertion_route(inst, Deadline(6.0, clock=FakeClock(tick=1.0)))
    assert validate(inst, partial).ok and len(partial) < len(fast_insertion_route(inst))


def test_separation_kernels_are_not_loaded_without_the_time(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    loads: list[int] = []

    def load() -> float:
        loads.append(1)
        return 0.0

    monkeypatch.setattr(cutloop, "_separation_ready", False)
    monkeypatch.setattr(cutloop, "prepare_separation", load)
    short = Deadline(cutloop.SEPARATION_SETUP_S / 2, clock=FakeClock())
    assert not cutloop.ensure_separation(short) and loads == []
    assert cutloop.ensure_separation(Deadline(None)) and loads == [1]
    assert cutloop.ensure_separation(short) and loads == [1]  # loaded once per process


def test_gsec_without_time_for_the_kernels_answers_with_the_start_route(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(cutloop, "_separation_ready", False)
    inst = _grid(12)
    res = solve(inst, "milp-gsec", deadline=Deadline(cutloop.SEPARATION_SETUP_S / 2))
    assert res.status in (Status.TIME_LIMIT, Status.OPTIMAL) and validate(inst, res).ok
    if res.status is Status.TIME_LIMIT:
        assert res.stats["message"] == cutloop.NO_KERNEL_TIME
