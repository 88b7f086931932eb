"""The sparse LP bound: at least the proven optimum on small instances (tours and paths, even
from a candidate graph too sparse to hold the optimal route, so pricing must do the work),
valid for any duals, refused on inputs it does not handle, and the gap check."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir
from eace_opt.result import Status
from eace_opt.solvers.grasp import solve_grasp
from eace_opt.solvers.registry import solve
from eace_opt.solvers.sparse_bound import (
    _LP,
    _initial_edges,
    candidate_edges,
    proven_gap,
    sparse_lp_bound,
)


def _instance(seed: int, *, path: bool, n: int = 18, budget: float = 180.0) -> OPInstance:
    rng = np.random.default_rng(seed)
    pts = np.round(rng.uniform(0, 100, size=(n, 2)))
    rewards = rng.integers(1, 10, size=n).astype(float)
    rewards[0] = 0.0
    inst = OPInstance.from_coords(pts, rewards, start=0, end=n - 1 if path else 0, budget=budget)
    return inst.replace(dist=np.round(inst.dist))


def _optimum(inst: OPInstance) -> float:
    res = solve(inst, "milp-gsec", time_limit=60)
    assert res.status is Status.OPTIMAL
    return res.objective


def test_candidate_edges_are_the_k_nearest() -> None:
    inst = _instance(0, path=False)
    e = candidate_edges(inst.dist, 3)
    assert np.all(e[:, 0] < e[:, 1])
    for u in range(inst.num_nodes):
        row = inst.dist[u].copy()
        row[u] = np.inf
        for v in np.argsort(row, kind="stable")[:2]:  # the two nearest, clear of ties
            assert (min(u, v), max(u, v)) in set(map(tuple, e.tolist()))


@pytest.mark.parametrize("path", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("k", [1, 5])
def test_bound_is_at_least_the_optimum(path: bool, seed: int, k: int) -> None:
    inst = _instance(seed, path=path)
    b = sparse_lp_bound(inst, k=k)
    assert b.bound >= _optimum(inst) - 1e-9
    assert b.bound <= float(inst.rewards.sum())


def test_pricing_adds_edges_when_the_candidate_graph_is_too_sparse() -> None:
    inst = _instance(1, path=False)
    b = sparse_lp_bound(inst, k=1)
    assert b.priced > 0


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_the_lagrangian_is_valid_for_arbitrary_duals(seed: int) -> None:
    inst = _instance(seed, path=seed % 2 == 1)
    opt = _optimum(inst)
    lp = _LP(inst, _initial_edges(inst, 3))
    z, duals, _ = lp.solve()
    lp.separate(z)
    z, duals, _ = lp.solve()
    rng = np.random.default_rng(seed)
    for _ in range(5):
        noisy = duals + rng.normal(0.0, 2.0, size=duals.size)
        value, _ = lp.certified(noisy)
        assert value >= opt - 1e-9


def test_tiny_budget_falls_back_to_a_valid_bound() -> None:
    inst = _instance(0, path=False, budget=1.0)
    b = sparse_lp_bound(inst, k=3)
    assert b.bound >= _optimum(inst)


def test_asymmetric_and_team_instances_are_refused() -> None:
    inst = _instance(0, path=False)
    skew = inst.dist + np.triu(np.ones_like(inst.dist), 1)
    with pytest.raises(ValueError, match="symmetric"):
        sparse_lp_bound(inst.replace(dist=skew))
    with pytest.raises(ValueError, match="single-vehicle"):
        sparse_lp_bound(inst.replace(vehicles=2))


def test_proven_gap_refuses_a_value_above_the_bound() -> None:
    assert proven_gap(90.0, 100.0) == pytest.approx(100.0 * 10.0 / 100.0)
    assert proven_gap(100.0, 100.0) == 0.0
    with pytest.raises(ValueError, match="above the bound"):
        proven_gap(101.0, 100.0)
    with pytest.raises(ValueError, match="positive"):
        proven_gap(0.0, 0.0)


LARGE = benchmark_dir()
RAT783 = None if LARGE is None else LARGE / "oplib-large/instances/gen2/rat783-gen2-50.oplib"


@pytest.mark.skipif(
    RAT783 is None or not RAT783.is_file(), reason="oplib-large benchmark files not found"
)
def test_bound_covers_grasp_and_the_best_known_on_an_oplib_instance() -> None:
    assert RAT783 is not None
    inst = read_instance(RAT783)
    assert isinstance(inst, OPInstance)
    b = sparse_lp_bound(inst, max_rounds=6)
    res = solve_grasp(inst, iterations=2, seed=0)
    assert b.bound >= max(res.objective, 24861.0)


def test_minimum_cuts_tighten_the_component_cuts() -> None:
    rng = np.random.default_rng(1)
    pts = np.round(rng.uniform(0, 100, size=(25, 2)))
    rewards = rng.integers(1, 10, size=25).astype(float)
    rewards[0] = 0.0
    inst = OPInstance.from_coords(pts, rewards, budget=200.0)
    inst = inst.replace(dist=np.round(inst.dist))
    plain = sparse_lp_bound(inst, k=8, max_flows=0)
    flows = sparse_lp_bound(inst, k=8)
    assert _optimum(inst) <= flows.bound < plain.bound


def test_every_minimum_cut_is_violated_and_leaves_the_ends_out() -> None:
    inst = _instance(2, path=True, n=22, budget=220.0)
    lp = _LP(inst, _initial_edges(inst, 4))
    for _ in range(30):
        z, _, _ = lp.solve()
        if lp._components(z) == 0:
            break
    before = len(lp.cuts)
    added = lp._min_cuts(z, 50)
    n, e = inst.num_nodes, lp.edges
    for s, v in zip(lp.cuts.sets[before:], lp.cuts.node[before:], strict=True):
        assert not s[inst.start] and not s[inst.end] and s[v]
        cross = z[n:][s[e[:, 0]] != s[e[:, 1]]].sum()
        assert cross < 2 * z[v]
    assert added == len(lp.cuts) - before


def test_the_bound_runs_after_another_highs_solve_in_the_same_process() -> None:
    """HiGHS sizes one thread scheduler per process at its first run; a bound asking for
    another thread count stopped at once ("Not Set") after a MILP solve."""
    from eace_opt.solvers.registry import solve

    xy = np.random.default_rng(0).uniform(0, 10, (12, 2))
    inst = OPInstance(
        rewards=np.ones(12),
        dist=np.linalg.norm(xy[:, None] - xy[None], axis=2),
        start=0,
        end=0,
        budget=20.0,
        coords=xy,
    )
    exact = solve(inst, "milp-gsec", backend="highs")
    assert sparse_lp_bound(inst).bound >= exact.objective - 1e-9
