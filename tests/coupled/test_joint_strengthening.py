"""The joint model's team reach rows, the per-candidate bound row and candidate probing."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.generate import generate_coupled
from eace_opt.coupled.joint import encode
from eace_opt.coupled.validation import validate_coupled
from eace_opt.formulations.coupled_candidate_bounds import (
    candidate_bound_row,
    dominated_candidates,
)
from eace_opt.formulations.coupled_joint import LayerData, build_coupled_joint
from eace_opt.result import Status

# a line: start 0 at 0, rewarded nodes 1 at +2 and 2 at -2, candidate A ends at node 3
# (+2.5), candidate B at node 4 (-3); budget 6.5. Node 1 fits only on paths to A
# (0 -> 1 -> B is 7), node 2 on paths to both.
POS = np.array([0.0, 2.0, -2.0, 2.5, -3.0])
LAYER = LayerData(
    "t", np.abs(POS[:, None] - POS[None, :]), np.array([0, 3, 3, 1, 2.0]), 6.5, [3, 4]
)
# feasible team tours of two vehicles (interior nodes disjoint, ordered by lowest node)
TOURS = [
    ([[0, 2, 1, 3], [0, 3]], 0),
    ([[0, 1, 3], [0, 2, 3]], 0),
    ([[0, 3], [0, 3]], 0),
    ([[0, 2, 4], [0, 4]], 1),
    ([[0, 4], [0, 4]], 1),
]


def _team():
    layers = [dataclasses.replace(LAYER, name=f"uav{v}") for v in range(2)]
    model, maps, z = build_coupled_joint(layers, 2, groups=[0, 0])
    return model, maps, z


def _feasible(model, x: np.ndarray) -> bool:
    ax = model.A @ x
    return bool((ax >= model.row_lb - 1e-9).all() and (ax <= model.row_ub + 1e-9).all())


def test_every_feasible_team_tour_satisfies_the_model() -> None:
    model, maps, z = _team()
    for routes, choice in TOURS:
        x = encode(maps, z, model.num_vars, routes, choice)
        assert x is not None
        assert _feasible(model, x), (routes, choice)


def test_team_reach_row_cuts_two_half_visits_of_a_node_only_one_end_reaches() -> None:
    model, maps, z = _team()
    y1 = [int(jl.y_var[1]) for jl in maps]
    x = np.zeros(model.num_vars)
    x[y1] = 0.5
    x[z] = 0.5
    A = model.A.tocsr()
    both = [
        r
        for r in range(A.shape[0])
        if set(y1) <= set(A.indices[A.indptr[r] : A.indptr[r + 1]].tolist())
    ]
    assert both
    assert any((A[[r]] @ x)[0] > model.row_ub[r] + 1e-6 for r in both)
    # each vehicle's own reach row allows the point: the team row is what cuts it
    for jl in maps:
        assert x[jl.y_var[1]] <= x[z[0]] + 1e-9


def test_candidate_bound_row_keeps_tours_within_their_bound_and_refuses_a_lower_one() -> None:
    model, maps, z = _team()
    for routes, choice in TOURS:
        x = encode(maps, z, model.num_vars, routes, choice)
        assert x is not None
        obj = model.objective_value(x)
        for slack, ok in ((0.0, True), (-1.0, False)):
            bounds = np.full(z.size, 100.0)
            bounds[choice] = obj + slack
            rows = candidate_bound_row(model, z, bounds)
            assert (float((rows.matrix() @ x)[0]) <= 1e-9) is ok, (routes, slack)


def test_candidate_bound_row_needs_finite_bounds() -> None:
    model, _, z = _team()
    with pytest.raises(ValueError):
        candidate_bound_row(model, z, np.array([1.0, np.inf]))


def test_dominated_candidates_spare_the_incumbents_own() -> None:
    bounds = np.array([10.0, 12.0, 9.0, 11.0])
    assert dominated_candidates(bounds, 11.0, keep=3).tolist() == [0, 2]
    assert dominated_candidates(bounds, 11.0, keep=0).tolist() == [2, 3]


@pytest.mark.parametrize("uavs", [1, 2])
def test_probing_changes_no_optimum(uavs: int) -> None:
    for seed in (0, 1, 3):
        inst = generate_coupled(20, seed=seed).replace(uavs=uavs)
        on = solve_coupled(inst, coupling="joint", time_limit=60)
        off = solve_coupled(inst, coupling="joint", time_limit=60, candidate_bounds=False)
        assert validate_coupled(inst, on).ok and validate_coupled(inst, off).ok
        if on.fallback or off.fallback:
            assert on.fallback == off.fallback
            continue
        assert on.status is off.status is Status.OPTIMAL
        assert on.objective == pytest.approx(off.objective)


def test_vehicle_pair_covers_change_no_two_uav_optimum() -> None:
    for seed in (0, 2):
        inst = generate_coupled(20, seed=seed).replace(uavs=2)
        on = solve_coupled(inst, coupling="joint", time_limit=60, pair_covers=True)
        off = solve_coupled(inst, coupling="joint", time_limit=60)
        assert validate_coupled(inst, on).ok
        if on.fallback:
            continue
        assert on.status is Status.OPTIMAL
        assert on.objective == pytest.approx(off.objective)
