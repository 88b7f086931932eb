"""GRASP runs are reproducible: the same seed and iteration count give the same route and
statistics, whatever the construction; the routes recorded before the kernels were split by
role are still found."""

from __future__ import annotations

from pathlib import Path

import pytest

from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.solvers.grasp import CONSTRUCTIONS
from eace_opt.solvers.registry import solve
from eace_opt.tolerance import fits_budget

ROOT = Path(__file__).resolve().parents[3] / "instances" / "op"

PINNED = [
    (
        "clustered-gen2-n25-path.txt",
        {"seed": 1, "iterations": 60, "construction": "segment"},
        (0, 9, 23, 13, 24, 22, 8, 4, 5, 12, 3, 11, 21, 1),
        543.0,
        17,
    ),
    (
        "roadmap-n40-path.json",
        {"seed": 0, "iterations": 200},
        (0, 3, 12, 11, 13, 10, 9, 17, 18, 7, 6, 5, 1),
        66.0,
        33,
    ),
]
"""(instance, options, route, objective, iteration of the best) recorded before the split."""


def load(name: str) -> OPInstance:
    inst = read_instance(ROOT / name)
    assert isinstance(inst, OPInstance)
    return inst


@pytest.mark.parametrize("construction", [*CONSTRUCTIONS, "mixed"])
def test_same_seed_same_run(construction: str) -> None:
    inst = load("clustered-random-n35-tour.json")
    runs = [solve(inst, "grasp", seed=4, iterations=15, construction=construction) for _ in "ab"]
    a, b = runs
    assert a.route == b.route and a.objective == b.objective
    for key in ("iterations", "best_iteration", "relinks", "perturbations", "constructions"):
        assert a.stats[key] == b.stats[key], key
    assert fits_budget(inst.route_length(list(a.route)), inst.budget)


@pytest.mark.parametrize(("name", "options", "route", "objective", "best_iteration"), PINNED)
def test_recorded_runs_are_reproduced(
    name: str, options: dict, route: tuple[int, ...], objective: float, best_iteration: int
) -> None:
    res = solve(load(name), "grasp", **options)
    assert tuple(res.route) == route
    assert res.objective == objective
    assert res.stats["best_iteration"] == best_iteration
