"""grasp on random instances (n <= 12) against the brute-force oracle, plus its edge cases."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from oracles import brute_force_optimum as optimum

from eace_opt.instance import OPInstance
from eace_opt.result import Status
from eace_opt.solvers.grasp import (
    CONSTRUCTIONS,
    MaxIterations,
    MaxRuntime,
    MultipleCriteria,
    NoImprovement,
    SearchState,
    TargetObjective,
)
from eace_opt.solvers.registry import get_solver, solve
from eace_opt.validation import validate


def random_instance(rng: np.random.Generator, tour: bool) -> OPInstance:
    """A random coordinate instance with 4..12 nodes, some zero rewards, a middling budget."""
    n = int(rng.integers(4, 13))
    pts = rng.uniform(0, 10, size=(n, 2))
    rewards = rng.integers(0, 10, size=n).astype(float)
    end = 0 if tour else 1
    direct = float(np.hypot(*(pts[0] - pts[end])))
    budget = direct + float(rng.uniform(5, 25))
    return OPInstance.from_coords(pts, rewards, start=0, end=end, budget=budget, name="rand")


@pytest.fixture(scope="module")
def random_cases() -> list[OPInstance]:
    rng = np.random.default_rng(2024)
    return [random_instance(rng, tour=bool(k % 2)) for k in range(24)]


def test_grasp_is_registered() -> None:
    info = get_solver("grasp")
    assert not info.exact
    for opt in ("iterations", "alpha", "construction", "elite_size", "stop", "target"):
        assert opt in info.options


def test_below_optimum_valid_and_mostly_optimal(random_cases: list[OPInstance]) -> None:
    hits = 0
    for inst in random_cases:
        opt = optimum(inst)
        res = solve(inst, "grasp", iterations=50, seed=1)
        report = validate(inst, res)
        assert report.ok, report
        assert res.objective <= opt + 1e-9
        assert all(inst.rewards[v] > 0 for v in res.route[1:-1])
        hits += res.objective >= opt - 1e-9
    assert hits >= 0.9 * len(random_cases)


@pytest.mark.parametrize("construction", [*CONSTRUCTIONS, "mixed"])
@pytest.mark.parametrize("alpha", [0.0, 0.5, None])
def test_every_construction_gives_valid_routes(
    random_cases: list[OPInstance], construction: str, alpha: float | None
) -> None:
    for inst in random_cases[:6]:
        res = solve(inst, "grasp", iterations=5, seed=3, construction=construction, alpha=alpha)
        assert validate(inst, res).ok
        assert res.objective <= optimum(inst) + 1e-9


def test_without_relinking_or_perturbation(random_cases: list[OPInstance]) -> None:
    inst = random_cases[3]
    res = solve(inst, "grasp", iterations=20, seed=0, relink=False, perturb=0.0, elite_size=0)
    assert validate(inst, res).ok
    assert res.stats["relinks"] == 0 and res.stats["perturbations"] == 0


def test_same_seed_same_route(random_cases: list[OPInstance]) -> None:
    for inst in random_cases[:8]:
        a = solve(inst, "grasp", iterations=30, seed=7)
        b = solve(inst, "grasp", iterations=30, seed=7)
        assert a.route == b.route
        assert a.stats["iterations"] == b.stats["iterations"] == 30 or a.objective == sum(
            inst.rewards
        )


def test_larger_instance_deterministic_and_valid() -> None:
    rng = np.random.default_rng(5)
    pts = rng.uniform(0, 100, size=(80, 2))
    inst = OPInstance.from_coords(pts, rng.integers(1, 100, 80), start=0, budget=250.0)
    a = solve(inst, "grasp", iterations=15, seed=11)
    b = solve(inst, "grasp", iterations=15, seed=11)
    assert a.route == b.route
    assert validate(inst, a).ok
    greedy = solve(inst, "greedy")
    assert a.objective >= greedy.objective


def test_roadmap_instance_walk_is_valid() -> None:
    g = nx.grid_2d_graph(4, 4)
    for u, v in g.edges:
        g.edges[u, v]["weight"] = 1.0
    rewards = {(1, 1): 5.0, (3, 3): 9.0, (0, 3): 4.0, (2, 0): 2.0}
    inst = OPInstance.from_roadmap(g, rewards, start=(0, 0), budget=8.0)
    res = solve(inst, "grasp", iterations=20, seed=0)
    assert validate(inst, res).ok
    assert res.walk is not None and res.walk[0] == (0, 0) and res.walk[-1] == (0, 0)
    assert res.objective == pytest.approx(optimum(inst))


def test_zero_budget() -> None:
    pts = [[0, 0], [1, 0], [0, 1]]
    tour = OPInstance.from_coords(pts, [2, 3, 4], start=0, budget=0.0)
    res = solve(tour, "grasp", iterations=5, seed=0)
    assert validate(tour, res).ok
    assert res.objective == 2 and res.route in ((0,), (0, 0))
    path = OPInstance.from_coords(pts, [0, 3, 4], start=0, end=1, budget=0.0)
    res = solve(path, "grasp", iterations=5, seed=0)
    assert res.status is Status.INFEASIBLE
    assert validate(path, res).ok
    direct = get_solver("grasp").function(path, iterations=5, seed=0)
    assert direct.status is Status.INFEASIBLE


def test_all_rewards_zero_visits_nothing() -> None:
    pts = [[0, 0], [3, 0], [1, 1], [2, 1]]
    inst = OPInstance.from_coords(pts, [0, 0, 0, 0], start=0, end=1, budget=100.0)
    res = solve(inst, "grasp", iterations=5, seed=0)
    assert res.route == (0, 1) and res.objective == 0
    assert validate(inst, res).ok


def test_one_node_and_start_equals_end() -> None:
    one = OPInstance.from_matrix([[0.0]], [3.0], start=0, budget=1.0)
    res = solve(one, "grasp", iterations=5, seed=0)
    assert validate(one, res).ok and res.objective == 3
    pts = [[0, 0], [1, 0], [0, 1], [5, 5]]
    tour = OPInstance.from_coords(pts, [1, 2, 3, 50], start=0, budget=4.0)
    res = solve(tour, "grasp", iterations=20, seed=0)
    assert validate(tour, res).ok
    assert res.route[0] == res.route[-1] == 0
    assert res.objective == pytest.approx(optimum(tour)) == 6


def test_stops_at_total_reward_and_target(random_cases: list[OPInstance]) -> None:
    pts = [[0, 0], [1, 0], [0, 1]]
    easy = OPInstance.from_coords(pts, [0, 1, 1], start=0, budget=10.0)
    res = solve(easy, "grasp", iterations=1000, seed=0)
    assert res.objective == 2 and res.stats["iterations"] == 1
    inst = random_cases[0]
    opt = optimum(inst)
    res = solve(inst, "grasp", iterations=10_000, target=opt, seed=0)
    assert res.objective == pytest.approx(opt) and res.stats["iterations"] < 10_000


def test_time_limit_and_stop_objects(random_cases: list[OPInstance]) -> None:
    inst = random_cases[5]
    res = solve(inst, "grasp", time_limit=0.05, seed=0)
    assert validate(inst, res).ok
    res = solve(inst, "grasp", stop=MaxIterations(7), seed=0)
    assert res.stats["iterations"] <= 7
    res = solve(inst, "grasp", stop=NoImprovement(3), seed=0)
    assert res.stats["iterations"] - res.stats["best_iteration"] <= 3
    res = solve(inst, "grasp", stop=MaxRuntime(0.05, clock="cpu"), seed=0)
    assert validate(inst, res).ok


def test_stopping_criteria_objects() -> None:
    state = SearchState(iteration=10, elapsed_s=2.0, best_objective=5.0, last_improvement=4)
    assert MaxIterations(10).should_stop(state) and not MaxIterations(11).should_stop(state)
    assert MaxRuntime(1.5).should_stop(state) and not MaxRuntime(3).should_stop(state)
    assert not MaxRuntime(1.5, clock="cpu").should_stop(state)
    assert TargetObjective(5.0).should_stop(state) and not TargetObjective(6).should_stop(state)
    assert NoImprovement(6).should_stop(state) and not NoImprovement(7).should_stop(state)
    both = MaxIterations(100) | TargetObjective(5.0)
    assert isinstance(both, MultipleCriteria) and both.should_stop(state)
    nested = MultipleCriteria((both, MaxRuntime(100)))
    assert len(nested.criteria) == 3
    # stateless: reusing one object for two runs gives the same answer
    assert MaxIterations(10).should_stop(state) == MaxIterations(10).should_stop(state)


@pytest.mark.parametrize(
    "bad",
    [
        lambda: MaxIterations(-1),
        lambda: MaxIterations(2.5),
        lambda: MaxRuntime(float("nan")),
        lambda: MaxRuntime(1, clock="gpu"),
        lambda: NoImprovement(True),
        lambda: MultipleCriteria((3,)),
    ],
)
def test_bad_criteria(bad) -> None:
    with pytest.raises(ValueError):
        bad()


@pytest.mark.parametrize(
    "options",
    [
        {"alpha": 1.5},
        {"construction": "nope"},
        {"elite_size": -1},
        {"perturb": 2.0},
        {"stop": 5},
    ],
)
def test_bad_options(random_cases: list[OPInstance], options: dict) -> None:
    with pytest.raises(ValueError):
        solve(random_cases[0], "grasp", iterations=2, **options)


def test_kernel_arrays_have_one_type_for_symmetric_and_asymmetric_matrices() -> None:
    from eace_opt.solvers.grasp.workspace import Problem

    sym = OPInstance.from_coords([[0, 0], [1, 0], [1, 1]], [0, 1, 1], budget=4)
    asym = OPInstance.from_matrix([[0, 1, 2], [2, 0, 1], [1, 2, 0]], [0, 1, 1], budget=4)
    for inst in (sym, asym):
        a = Problem.of(inst).arrays
        for arr in (a.d, a.dt, a.rewards):
            assert arr.dtype == np.float64 and arr.flags.c_contiguous and arr.flags.writeable
    assert not Problem.of(asym).arrays.sym


def test_compile_time_is_reported_once_per_process() -> None:
    inst = OPInstance.from_coords([[0, 0], [1, 0], [1, 1]], [0, 1, 1], budget=4)
    res = solve(inst, "grasp", iterations=2, seed=0)
    assert res.stats["compile_s"] >= 0.0
    again = solve(inst, "grasp", iterations=2, seed=0)
    assert again.stats["compile_s"] == 0.0  # the kernels stay loaded
