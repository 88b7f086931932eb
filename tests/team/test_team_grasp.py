"""grasp-top: valid team routes, never above the brute-force optimum, reaching it on tiny
instances, reproducible by seed, and the kernels' moves keep routes feasible."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from oracles import brute_force_team_optimum, team_instances

from eace_opt.errors import InvalidParameterError
from eace_opt.instance import OPInstance
from eace_opt.result import Status
from eace_opt.solvers import solve
from eace_opt.solvers.grasp.workspace import Problem
from eace_opt.solvers.team_grasp.kernels import best_cross, best_relocation, best_swap
from eace_opt.validation import validate


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(team_instances())
def test_grasp_top_is_valid_and_never_beats_the_optimum(inst: OPInstance) -> None:
    best = brute_force_team_optimum(inst)
    if best is not None and inst.is_team and not inst.fits(float(inst.dist[inst.start, inst.end])):
        return  # refused by design (every vehicle would need a detour of its own)
    res = solve(inst, "grasp-top", iterations=30, seed=0)
    assert validate(inst, res).ok, validate(inst, res)
    if best is None:
        assert res.status is Status.INFEASIBLE
    else:
        assert res.objective <= best + 1e-9


@pytest.mark.parametrize("seed", range(12))
def test_grasp_top_finds_the_optimum_of_small_instances(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 10
    coords = rng.integers(0, 20, size=(n, 2)).astype(float)
    budget = float(np.linalg.norm(coords[0] - coords[-1])) + rng.uniform(5, 25)
    inst = OPInstance.from_coords(
        coords, rng.integers(1, 10, n), start=0, end=n - 1, budget=budget, vehicles=2 + seed % 2
    )
    res = solve(inst, "grasp-top", iterations=50, seed=0)
    assert validate(inst, res).ok
    assert res.objective == pytest.approx(brute_force_team_optimum(inst))


def test_same_seed_same_routes_and_other_vehicle_counts() -> None:
    rng = np.random.default_rng(4)
    coords = rng.uniform(0, 10, (30, 2))
    inst = OPInstance.from_coords(
        coords, rng.integers(1, 10, 30), start=0, end=29, budget=16.0, vehicles=3
    )
    a, b = (solve(inst, "grasp-top", iterations=20, seed=7) for _ in range(2))
    assert a.routes == b.routes and a.objective == b.objective
    assert len(a.routes) == 3 and validate(inst, a).ok
    one = solve(inst.replace(vehicles=1), "grasp-top", iterations=20, seed=7)
    assert len(one.routes) == 1 and validate(inst.replace(vehicles=1), one).ok
    assert one.objective <= a.objective


def test_a_team_without_the_direct_move_is_refused_in_one_line() -> None:
    d = np.array([[0, 1, 9], [1, 0, 1], [9, 1, 0]], dtype=float)
    inst = OPInstance.from_matrix(d, [0, 1, 0], start=0, end=2, budget=3.0, vehicles=2)
    with pytest.raises(InvalidParameterError, match="direct start -> end move") as err:
        solve(inst, "grasp-top", iterations=5, seed=0)
    assert "\n" not in str(err.value)


def _pack(routes: list[list[int]], n: int) -> tuple[np.ndarray, np.ndarray]:
    R = np.zeros((len(routes), n + 2), np.int64)
    ms = np.array([len(r) for r in routes], np.int64)
    for k, r in enumerate(routes):
        R[k, : len(r)] = r
    return R, ms


@pytest.mark.parametrize("move", ["relocation", "swap", "cross"])
def test_moves_between_routes_shorten_and_keep_every_node(move: str) -> None:
    # two crossing routes from 0 to 5: each detours to the other side
    coords = [[0, 0], [1, 1], [2, 1], [1, -1], [2, -1], [3, 0]]
    inst = OPInstance.from_coords(coords, [0, 1, 1, 1, 1, 0], start=0, end=5, budget=10.0)
    prob = Problem.of(inst)
    routes = [[0, 1, 4, 5], [0, 3, 2, 5]] if move != "relocation" else [[0, 1, 3, 2, 5], [0, 4, 5]]
    R, ms = _pack(routes, inst.num_nodes)
    ls = np.array([inst.route_length(r) for r in routes])
    kernel = {
        "relocation": lambda: best_relocation(R, ms, ls, prob.arrays),
        "swap": lambda: best_swap(R, ms, ls, prob.arrays),
        "cross": lambda: best_cross(R, ms, ls, prob.arrays, np.empty(8, np.int64)),
    }[move]
    before = ls.sum()
    assert kernel()
    after = [list(R[k, : ms[k]]) for k in range(2)]
    assert sorted(v for r in after for v in r[1:-1]) == [1, 2, 3, 4]
    assert all(r[0] == 0 and r[-1] == 5 for r in after)
    assert ls == pytest.approx([inst.route_length(r) for r in after])
    assert ls.sum() < before - 1e-9
    tight = prob.arrays._replace(limit=float(min(ls)) - 1e-6)
    R2, ms2 = _pack(after, inst.num_nodes)
    ls2 = np.array([inst.route_length(r) for r in after])
    assert not best_relocation(R2, ms2, ls2, tight)  # nothing fits a budget below both lengths


def test_options_are_checked() -> None:
    inst = OPInstance.from_coords([[0, 0], [1, 0], [2, 0]], [0, 1, 0], end=2, budget=5, vehicles=2)
    for bad in ({"iterations": 0}, {"perturb": 2.0}, {"elite_size": -1}, {"relink": "yes"}):
        with pytest.raises(InvalidParameterError):
            solve(inst, "grasp-top", **bad)
