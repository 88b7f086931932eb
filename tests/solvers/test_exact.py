"""Exact solvers: every formulation × backend equals a dynamic-programming optimum."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from oracles import brute_force_optimum, op_instances

from eace_opt.instance import OPInstance
from eace_opt.result import Status
from eace_opt.solvers.registry import solve
from eace_opt.validation import validate

HAS_SCIP = importlib.util.find_spec("pyscipopt") is not None
BACKENDS = ["scipy", "highs", "cvxpy", pytest.param("scip", marks=pytest.mark.skipif(
    not HAS_SCIP, reason="pyscipopt is not installed"))]  # fmt: skip
SETTINGS = settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _check(inst: OPInstance, solver: str, backend: str) -> None:
    res = solve(inst, solver, backend=backend, warm_start="greedy")
    report = validate(inst, res)
    assert report.ok, report
    assert res.status is Status.OPTIMAL, res.summary()
    assert res.objective == pytest.approx(brute_force_optimum(inst), abs=1e-6)
    assert res.bound is not None and res.bound >= res.objective - 1e-6


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("solver", ["milp-mtz", "milp-flow", "milp-gsec"])
@SETTINGS
@given(inst=op_instances(max_n=9))
def test_every_formulation_and_backend_is_exact(
    solver: str, backend: str, inst: OPInstance
) -> None:
    _check(inst, solver, backend)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(inst=op_instances(max_n=12, min_n=10))
def test_gsec_default_backend_is_exact_up_to_twelve_nodes(inst: OPInstance) -> None:
    _check(inst, "milp-gsec", "scip" if HAS_SCIP else "highs")


@pytest.mark.parametrize("solver", ["milp-mtz", "milp-flow", "milp-gsec"])
def test_trivial_routes_are_found(solver: str) -> None:
    coords = [[0, 0], [10, 0], [0, 10]]
    tour = OPInstance.from_coords(coords, [1, 5, 5], start=0, budget=5.0)
    res = solve(tour, solver, backend="highs", warm_start="greedy")
    assert res.status is Status.OPTIMAL and res.objective == 1.0 and validate(tour, res).ok
    path = OPInstance.from_coords(coords, [1, 2, 5], start=0, end=1, budget=10.0)
    res = solve(path, solver, backend="highs", warm_start="greedy")
    assert res.route == (0, 1) and res.objective == 3.0 and validate(path, res).ok
    out_and_back = OPInstance.from_coords(coords, [0, 0, 5], start=0, budget=20.0)
    res = solve(out_and_back, solver, backend="highs", warm_start="greedy")
    assert res.route == (0, 2, 0) and res.objective == 5.0


@pytest.mark.parametrize("solver", ["milp-mtz", "milp-flow", "milp-gsec"])
def test_infeasible_instance_is_reported(solver: str) -> None:
    inst = OPInstance.from_coords([[0, 0], [10, 0], [5, 1]], [0, 0, 3], start=0, end=1, budget=5)
    res = solve(inst, solver, backend="highs")
    assert res.status is Status.INFEASIBLE and validate(inst, res).ok


@pytest.mark.parametrize(
    "backend",
    [
        "highs",
        "scipy",
        pytest.param(
            "scip", marks=pytest.mark.skipif(not HAS_SCIP, reason="pyscipopt is not installed")
        ),
    ],
)
@pytest.mark.parametrize("closed", [False, True])
def test_time_limited_gsec_returns_a_valid_route_and_bound(backend: str, closed: bool) -> None:
    rng = np.random.default_rng(7)
    n = 60
    coords = rng.uniform(0, 100, size=(n, 2))
    inst = OPInstance.from_coords(
        coords, rng.integers(1, 10, n), start=0, end=0 if closed else n - 1, budget=250.0
    )
    limit = 1.0
    res = solve(inst, "milp-gsec", time_limit=limit, backend=backend, warm_start="greedy")
    assert validate(inst, res).ok
    assert res.status in (Status.OPTIMAL, Status.TIME_LIMIT)
    assert res.bound is not None and res.bound >= res.objective - 1e-6
    assert res.objective > 0


def test_milp_flow_time_limit_keeps_a_valid_route() -> None:
    rng = np.random.default_rng(3)
    n = 50
    inst = OPInstance.from_coords(rng.uniform(0, 100, (n, 2)), rng.integers(1, 10, n), budget=200)
    res = solve(inst, "milp-flow", time_limit=1.0, backend="highs", warm_start="greedy")
    assert validate(inst, res).ok and res.status in (Status.OPTIMAL, Status.TIME_LIMIT)


def test_unknown_backend_is_rejected() -> None:
    inst = OPInstance.from_coords([[0, 0], [1, 0]], [0, 1], start=0, budget=5)
    with pytest.raises(KeyError, match="unknown MILP backend"):
        solve(inst, "milp-flow", backend="nope")


@pytest.mark.parametrize(
    "cvxpy_solver",
    [
        "HIGHS",
        "SCIPY",
        pytest.param(
            "SCIP", marks=pytest.mark.skipif(not HAS_SCIP, reason="pyscipopt is not installed")
        ),
    ],
)
def test_cvxpy_backend_by_solver_name(cvxpy_solver: str) -> None:
    rng = np.random.default_rng(11)
    inst = OPInstance.from_coords(rng.uniform(0, 10, (8, 2)), rng.integers(1, 9, 8), budget=20)
    res = solve(inst, "milp-gsec", backend="cvxpy", cvxpy_solver=cvxpy_solver, warm_start="greedy")
    assert res.status is Status.OPTIMAL and validate(inst, res).ok
    assert res.objective == pytest.approx(brute_force_optimum(inst))
    with pytest.raises(ValueError, match="not installed"):
        solve(inst, "milp-mtz", backend="cvxpy", cvxpy_solver="NO_SUCH_SOLVER")


def _spread(n: int = 40) -> OPInstance:
    rng = np.random.default_rng(3)
    coords = rng.uniform(0, 100, size=(n, 2))
    return OPInstance.from_coords(coords, rng.integers(1, 10, size=n), budget=150.0)


def test_gsec_starts_no_milp_solve_without_time_left() -> None:
    inst = _spread()
    res = solve(inst, "milp-gsec", time_limit=0.0, backend="scip" if HAS_SCIP else "highs")
    assert res.status is Status.TIME_LIMIT and validate(inst, res).ok
    assert res.stats["rounds"] == 0 and "no time left" in res.stats["message"]


@pytest.mark.parametrize("solver", ["milp-gsec", "milp-mtz"])
def test_exact_solvers_report_the_start_heuristic_set_up_outside_the_clock(solver: str) -> None:
    inst = OPInstance.from_coords([[0, 0], [1, 0], [1, 1], [0, 1]], [0, 3, 4, 5], budget=4)
    res = solve(inst, solver, time_limit=10)
    assert res.stats["compile_s"] >= 0.0 and res.status is Status.OPTIMAL
