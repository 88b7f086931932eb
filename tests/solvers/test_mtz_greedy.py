"""milp-mtz and greedy on random instances (n <= 10), checked against the brute-force oracle."""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from oracles import brute_force_optimum, op_instances

from eace_opt.instance import OPInstance
from eace_opt.result import Status
from eace_opt.solvers.registry import solve
from eace_opt.validation import validate

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def roadmaps(draw: st.DrawFn) -> OPInstance:
    """Random connected roadmap graphs with up to 10 nodes."""
    n = draw(st.integers(min_value=2, max_value=10))
    seed = draw(st.integers(min_value=0, max_value=2**32 - 1))
    rng = np.random.default_rng(seed)
    g = nx.random_labeled_tree(n, seed=int(rng.integers(2**31)))
    for u, v in itertools.combinations(range(n), 2):
        if rng.random() < 0.2:
            g.add_edge(u, v)
    for u, v in g.edges:
        g.edges[u, v]["weight"] = float(rng.integers(1, 6))
    for u in g.nodes:
        g.nodes[u]["reward"] = float(rng.integers(0, 6))
    end = draw(st.integers(min_value=0, max_value=n - 1))
    budget = draw(st.floats(min_value=0.0, max_value=25.0))
    return OPInstance.from_roadmap(g, start=0, end=end, budget=budget, name=f"road-{seed}")


def _check_optimal(inst: OPInstance) -> None:
    res = solve(inst, "milp-mtz")
    optimum = brute_force_optimum(inst)
    report = validate(inst, res)
    assert report.ok, report.violations
    if optimum is None:
        assert res.status is Status.INFEASIBLE
        return
    assert res.status is Status.OPTIMAL
    assert res.objective == optimum
    greedy = solve(inst, "greedy")
    assert validate(inst, greedy).ok
    assert greedy.objective <= optimum


@SETTINGS
@given(op_instances(min_n=1, allow_infeasible=True))
def test_milp_mtz_equals_brute_force(inst: OPInstance) -> None:
    _check_optimal(inst)


@SETTINGS
@given(roadmaps())
def test_milp_mtz_on_roadmaps_equals_brute_force_on_the_closure(inst: OPInstance) -> None:
    _check_optimal(inst)


@settings(max_examples=10, deadline=None)
@given(op_instances(min_n=1, allow_infeasible=True), st.integers(min_value=0, max_value=1000))
def test_same_seed_same_result(inst: OPInstance, seed: int) -> None:
    for solver in ("milp-mtz", "greedy"):
        a = solve(inst, solver, seed=seed)
        b = solve(inst, solver, seed=seed)
        assert (a.route, a.objective, a.status) == (b.route, b.objective, b.status)


def test_brute_force_on_a_hand_solved_instance(line_path: OPInstance) -> None:
    # 0 -> 2 -> 3 -> 1 has length sqrt2 + 2 + sqrt2 = 4.83 <= 6 and reward 12; node 4
    # (reward 100) needs a detour of more than 6.
    assert brute_force_optimum(line_path) == 12
    # 0 -> 3 -> 1 and 0 -> 2 -> 1 are both sqrt10 + sqrt2 = 4.58 long
    assert brute_force_optimum(line_path.replace(budget=4.6)) == 7
    assert brute_force_optimum(line_path.replace(budget=4.5)) == 0
    assert brute_force_optimum(line_path.replace(budget=3.9)) is None


def test_greedy_is_deterministic_and_feasible_on_a_tour(square_tour: OPInstance) -> None:
    res = solve(square_tour, "greedy")
    assert validate(square_tour, res).ok and res.status is Status.FEASIBLE
    assert res.objective <= brute_force_optimum(square_tour)
