"""Union-objective GRASP: objective against brute-force counts and the exact optimum,
never worse than greedy, feasible, deterministic per seed."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from eace_opt.errors import InvalidParameterError
from eace_opt.instance import OPInstance
from eace_opt.solvers.coverage import (
    greedy_coverage,
    route_voxels,
    solve_coverage,
    union_value,
)
from eace_opt.tolerance import budget_slack


def instance(seed: int, n: int, closed: bool = False, share: float = 0.35):
    """Random points with overlapping voxel sets (neighbours see shared voxels)."""
    rng = np.random.default_rng(seed)
    coords = rng.uniform(0, 10, (n, 2))
    centres = coords * 10
    sets = []
    for c in centres:
        k = int(rng.integers(0, 40))
        sets.append(np.unique((c[0] + rng.normal(0, 12, k)).astype(int).clip(0, 200)))
    start, end = 0, 0 if closed else n - 1
    d = np.linalg.norm(coords[:, None] - coords[None], axis=2)
    tour = float(d[np.arange(n), np.roll(np.arange(n), 1)].sum())
    inst = OPInstance.from_coords(
        coords, np.ones(n), start=start, end=end, budget=float(d[start, end]) + share * tour
    )
    return inst, sets


def brute_force_union(inst: OPInstance, sets, covered=()) -> int:
    """Best union over every subset whose shortest start -> end path through it fits."""
    s, t = inst.start, inst.end
    inner = [k for k in range(inst.num_nodes) if k not in (s, t)]
    d = inst.dist
    best = -1
    for r in range(len(inner) + 1):
        for sub in itertools.combinations(inner, r):
            shortest = min(
                sum(d[a, b] for a, b in itertools.pairwise([s, *p, t]))
                for p in itertools.permutations(sub)
            )
            if shortest <= budget_slack(inst.budget):
                vox = set().union(*(set(sets[i].tolist()) for i in {s, t, *sub}))
                best = max(best, len(vox - set(covered)))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_union_value_is_a_plain_set_count(seed: int) -> None:
    _, sets = instance(seed, 12)
    rng = np.random.default_rng(seed)
    for _ in range(10):
        route = rng.choice(12, size=int(rng.integers(1, 8)), replace=True).tolist()
        covered = rng.integers(0, 200, 30)
        plain = set().union(*(set(sets[i].tolist()) for i in route)) - set(covered.tolist())
        assert union_value(sets, route, covered) == len(plain)
        assert len(route_voxels(sets, route)) == len(set().union(*(set(sets[i]) for i in route)))


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("closed", [False, True])
def test_grasp_objective_is_the_route_union_and_fits(seed: int, closed: bool) -> None:
    inst, sets = instance(seed, 25, closed)
    covered = np.arange(0, 200, 7)
    res = solve_coverage(inst, sets, covered, seed=seed)
    assert res.route[0] == inst.start and res.route[-1] == inst.end
    assert res.value == union_value(sets, res.route, covered)
    assert res.length == pytest.approx(inst.route_length(res.route))
    assert inst.fits(res.length)
    g = greedy_coverage(inst, sets, covered)
    assert g.value == union_value(sets, g.route, covered) and inst.fits(g.length)
    assert res.value >= g.value


def test_grasp_beats_greedy_somewhere() -> None:
    wins = 0
    for seed in range(20):
        inst, sets = instance(100 + seed, 30, share=0.25)
        wins += solve_coverage(inst, sets, seed=0).value > greedy_coverage(inst, sets).value
    assert wins > 0


@pytest.mark.parametrize("seed", range(10))
def test_grasp_matches_the_exact_optimum_on_tiny_instances(seed: int) -> None:
    inst, sets = instance(200 + seed, 7, closed=seed % 2 == 0)
    covered = np.arange(0, 200, 11)
    opt = brute_force_union(inst, sets, covered)
    res = solve_coverage(inst, sets, covered, seed=0, iterations=20)
    assert opt > union_value(sets, (inst.start, inst.end), covered)
    assert res.value == opt


def test_seeded_runs_are_reproducible() -> None:
    inst, sets = instance(7, 40)
    a = solve_coverage(inst, sets, seed=3)
    b = solve_coverage(inst, sets, seed=3)
    assert a == b


def test_argument_errors() -> None:
    inst, sets = instance(0, 5)
    with pytest.raises(InvalidParameterError):
        solve_coverage(inst, sets[:3])
    with pytest.raises(InvalidParameterError):
        solve_coverage(inst, sets, iterations=0)
    with pytest.raises(InvalidParameterError):
        solve_coverage(inst, [np.array([-1])] * 5)
