"""Distances that break the triangle inequality: every solver, bound and check uses ``d*``.

Routes use the edges of ``dist`` as given (distinct nodes); only lower bounds on a distance
(infeasibility, reachability pruning, an ``infeasible`` claim) use shortest paths.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from oracles import brute_force_optimum

from eace_opt.formulations.arcs import build_arcs
from eace_opt.instance import OPInstance
from eace_opt.io import instance_from_dict
from eace_opt.result import Status
from eace_opt.solvers.greedy import closure_route
from eace_opt.solvers.registry import solve
from eace_opt.validation import validate

EXACT = ("milp-mtz", "milp-flow", "milp-gsec")
HEURISTIC = ("grasp", "greedy")

SQUARE = OPInstance.from_matrix(
    [[0, 1, 10, 1], [1, 0, 1, 10], [10, 1, 0, 1], [1, 10, 1, 0]], [0, 1, 50, 1], budget=4
)
"""Tour 0-1-2-3-0 of length 4 and reward 52; every detour to node 2 alone costs 10."""


def _rounded() -> OPInstance:
    """Rounded EUC_2D: d(0, 1) = 3 > budget 2, yet 0-2-1 has length 1 + 1."""
    return instance_from_dict(
        {
            "format": "eace-op",
            "version": 1,
            "kind": "coordinates",
            "name": "euc",
            "distance": "EUC_2D",
            "coords": [[0, 0], [2.9, 0], [1.45, 0]],
            "rewards": [0, 0, 4],
            "start": 0,
            "end": 1,
            "budget": 2,
        }
    )


@pytest.mark.parametrize("solver", (*EXACT, "grasp"))
def test_square_tour_reaches_reward_52(solver: str) -> None:
    budget = {"iterations": 500} if solver == "grasp" else {"time_limit": 20}
    res = solve(SQUARE, solver, seed=0, **budget)
    assert res.objective == 52.0
    assert validate(SQUARE, res).ok


@pytest.mark.parametrize("solver", EXACT + HEURISTIC)
def test_rounded_euc_2d_path_through_the_middle(solver: str) -> None:
    inst = _rounded()
    assert inst.dist[0, 1] == 3.0 and not inst.is_metric
    res = solve(inst, solver, time_limit=20, seed=0)
    assert res.status is not Status.INFEASIBLE
    assert res.route == (0, 2, 1) and res.objective == 4.0
    assert validate(inst, res).ok


def test_arc_pruning_keeps_nodes_reached_by_a_detour() -> None:
    arcs = build_arcs(SQUARE)
    assert 2 in set(arcs.nodes.tolist())


def test_closure_route_is_none_on_metric_instances() -> None:
    inst = OPInstance.from_coords([[0, 0], [1, 0], [1, 1]], [0, 1, 1], budget=4)
    assert inst.is_metric and closure_route(inst) is None
    assert closure_route(SQUARE) == [0, 1, 2, 3, 0]


@st.composite
def nonmetric_instances(draw: st.DrawFn) -> OPInstance:
    """Small random integer matrices (symmetric or not) with a few long edges, so most break
    the triangle inequality; open or closed, budgets from infeasible to loose."""
    n = draw(st.integers(3, 7))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    d = rng.integers(1, 6, size=(n, n)).astype(float)
    d[rng.random((n, n)) < 0.3] = 40.0
    if draw(st.booleans()):
        d = np.minimum(d, d.T)
    np.fill_diagonal(d, 0.0)
    closed = draw(st.booleans())
    rewards = rng.integers(0, 10, size=n).astype(float)
    budget = float(draw(st.sampled_from([2, 4, 6, 9, 14, 20])))
    return OPInstance.from_matrix(d, rewards, start=0, end=0 if closed else n - 1, budget=budget)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(nonmetric_instances())
def test_exact_solvers_equal_brute_force_on_nonmetric_matrices(inst: OPInstance) -> None:
    best = brute_force_optimum(inst)
    assert (best is None) == inst.is_trivially_infeasible
    for solver in EXACT:
        if solver == "milp-gsec" and not np.array_equal(inst.dist, inst.dist.T):
            continue
        res = solve(inst, solver, time_limit=30, seed=0)
        assert validate(inst, res).ok, (solver, validate(inst, res))
        if best is None:
            assert res.status is Status.INFEASIBLE
        else:
            assert res.status is Status.OPTIMAL and res.objective == pytest.approx(best), solver


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(nonmetric_instances())
def test_heuristics_validate_on_nonmetric_matrices(inst: OPInstance) -> None:
    best = brute_force_optimum(inst)
    for solver in HEURISTIC:
        res = (
            solve(inst, solver, seed=0, iterations=20) if solver == "grasp" else solve(inst, solver)
        )
        assert validate(inst, res).ok, (solver, validate(inst, res))
        assert (res.status is Status.INFEASIBLE) == (best is None)
        if best is not None:
            assert res.objective <= best + 1e-9
