"""Exact models estimated before they are built: a model that cannot fit is not built, the
solver answers with the greedy route (status ``time_limit``) and a message, or refuses."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.deadline import Deadline
from eace_opt.instance import OPInstance
from eace_opt.result import Status
from eace_opt.solvers import fit
from eace_opt.solvers.fit import ModelTooLargeError, estimate_model, model_verdict
from eace_opt.solvers.registry import solve
from eace_opt.validation import validate


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _instance(n: int = 30, *, vehicles: int = 1, budget: float = 250.0) -> OPInstance:
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 100, size=(n, 2))
    rewards = rng.integers(1, 10, size=n).astype(float)
    rewards[0] = rewards[-1] = 0
    return OPInstance.from_coords(
        pts, rewards, start=0, end=n - 1, budget=budget, vehicles=vehicles, name="fit"
    )


def test_estimate_counts_every_pair_of_reachable_nodes() -> None:
    inst = _instance(30, budget=1e6)
    gsec = estimate_model(inst, "gsec", "scip")
    flow = estimate_model(inst, "flow", "highs")
    assert gsec.nodes == flow.nodes == 30
    assert gsec.variables == 30 * 29 // 2 + 30
    assert flow.variables == 4 * (30 * 29 // 2) + 30 + 1  # arcs and flows both ways, visits
    assert gsec.bytes > 0 and gsec.setup_s > 0


def test_unreachable_nodes_are_not_counted() -> None:
    inst = _instance(30, budget=float(_instance(30).dist[0, 29]) + 1e-6)
    assert estimate_model(inst, "gsec", "scip").nodes < 30


def test_a_small_model_fits() -> None:
    est = estimate_model(_instance(), "gsec", "scip")
    assert model_verdict(est, Deadline(10.0, clock=FakeClock()), "milp-gsec", memory=10**12) is None
    assert model_verdict(est, Deadline(None), "milp-gsec", memory=10**12) is None


def test_too_little_memory_says_what_would_fit() -> None:
    est = estimate_model(_instance(), "gsec", "scip")
    msg = model_verdict(est, Deadline(None), "milp-gsec", memory=est.bytes // 10)
    assert msg is not None and "\n" not in msg
    assert "GB available" in msg and "--solver grasp" in msg and "reachable nodes" in msg


def test_too_little_time_says_what_would_fit() -> None:
    est = estimate_model(_instance(), "gsec", "scip")
    big = fit.ModelEstimate("gsec", "scip", 5000, 12_500_000, 900.0, 10**9)
    clock = FakeClock()
    msg = model_verdict(big, Deadline(30.0, clock=clock), "milp-gsec", memory=10**12)
    assert msg is not None and "time limit of at least ~1,800 s" in msg
    assert "--solver grasp" in msg
    assert model_verdict(est, Deadline(30.0, clock=clock), "milp-gsec", memory=10**12) is None


@pytest.mark.parametrize("solver", ["milp-gsec", "milp-flow", "milp-mtz"])
def test_a_model_too_large_for_memory_falls_back_to_greedy_with_a_limit(
    solver: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fit, "available_memory", lambda: 1000)
    inst = _instance()
    res = solve(inst, solver, time_limit=30.0)
    assert res.status is Status.TIME_LIMIT and validate(inst, res).ok
    assert res.stats["fallback"] == "greedy" and "GB available" in res.stats["message"]
    assert res.bound is not None and res.bound >= res.objective > 0


@pytest.mark.parametrize("solver", ["milp-gsec", "milp-flow"])
def test_a_model_too_large_for_memory_is_refused_without_a_limit(
    solver: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fit, "available_memory", lambda: 1000)
    with pytest.raises(ModelTooLargeError, match="GB available"):
        solve(_instance(), solver)


def test_team_model_too_large_falls_back_to_greedy_routes(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pyscipopt")
    monkeypatch.setattr(fit, "available_memory", lambda: 1000)
    inst = _instance(vehicles=2)
    res = solve(inst, "milp-top", time_limit=30.0)
    assert res.status is Status.TIME_LIMIT and validate(inst, res).ok
    assert len(res.routes) == 2 and "greedy routes" in res.stats["message"]
    assert "--solver grasp-top" in res.stats["message"]
    with pytest.raises(ModelTooLargeError):
        solve(inst, "milp-top")


def test_a_model_that_fits_is_solved_as_before(monkeypatch: pytest.MonkeyPatch) -> None:
    inst = _instance(12)
    monkeypatch.setattr(fit, "available_memory", lambda: 10**12)
    res = solve(inst, "milp-gsec", backend="highs")
    assert res.status is Status.OPTIMAL and "fallback" not in res.stats


def test_available_memory_is_positive_or_unknown() -> None:
    mem = fit.available_memory()
    assert mem is None or mem > 0


@pytest.mark.parametrize("solver", ["milp-gsec", "milp-flow", "milp-mtz"])
def test_a_limit_spent_before_the_solver_starts_gives_the_start_end_route_at_once(
    solver: str,
) -> None:
    inst = _instance()
    res = solve(inst, solver, deadline=Deadline(2.0, clock=FakeClock(), spent=5.0))
    assert res.status is Status.TIME_LIMIT and tuple(res.route) == inst.base_route()
    assert "limit was used up" in res.stats["message"] and "at least ~11 s" in res.stats["message"]
    assert "_from_start" not in inst.__dict__  # no shortest-path tree was computed
    assert res.bound == float(inst.rewards.sum())


def test_no_expired_answer_while_there_is_time() -> None:
    inst = _instance()
    assert fit.expired_result(inst, "x", Deadline(2.0, clock=FakeClock())) is None
    assert fit.expired_result(inst, "x", Deadline(None)) is None


def test_the_estimate_bounds_the_built_arc_models() -> None:
    from eace_opt.formulations.flow import build_flow
    from eace_opt.formulations.mtz import build_mtz

    inst = _instance(30, budget=1e6)
    for formulation, build in (("flow", build_flow), ("mtz", build_mtz)):
        model, _ = build(inst)
        estimate = estimate_model(inst, formulation, "highs")
        assert model.num_vars <= estimate.variables <= 1.2 * model.num_vars, formulation
