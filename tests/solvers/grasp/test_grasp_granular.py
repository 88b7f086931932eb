"""The granular GRASP path for large instances: neighbour lists, kernels that keep their
invariants, valid answers, the size gate that leaves small instances on the dense kernels,
memory estimates checked before allocating, and the validation of every answer."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import eace_opt.memory as memory
from eace_opt.errors import InvalidParameterError
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir
from eace_opt.memory import InsufficientMemoryError, check_fits
from eace_opt.result import Result, Status
from eace_opt.solvers.grasp import GRANULAR_MIN_NODES, checked, memory_estimate, solve_grasp
from eace_opt.solvers.grasp.arrays import Uniforms
from eace_opt.solvers.grasp.granular import (
    local_search_g,
    neighbour_lists,
    reverse_lists,
    set_pos,
    two_opt_g,
)
from eace_opt.solvers.grasp.workspace import GranularProblem, GranularWorkspace
from eace_opt.validation import validate


def _random_instance(n: int, seed: int, *, path: bool = False, frac: float = 0.3) -> OPInstance:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 100, size=(n, 2))
    rewards = rng.integers(1, 10, size=n).astype(float)
    rewards[0] = 0.0
    end = n - 1 if path else 0
    if path:
        rewards[end] = 0.0
    return OPInstance.from_coords(pts, rewards, start=0, end=end, budget=frac * 100 * n**0.5)


def _clusters(n_per: int, seed: int) -> OPInstance:
    """Two tight clusters far apart, depot in the first: the second is nobody's neighbour."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 1, size=(n_per, 2))
    b = rng.uniform(0, 1, size=(n_per, 2)) + 50.0
    pts = np.vstack([a, b])
    rewards = np.ones(2 * n_per)
    rewards[0] = 0.0
    return OPInstance.from_coords(pts, rewards, budget=200.0)


def test_neighbour_lists_are_the_k_nearest() -> None:
    inst = _random_instance(40, 0)
    nb = neighbour_lists(np.ascontiguousarray(inst.dist), 5, True)
    for u in range(40):
        row = inst.dist[u].copy()
        row[u] = np.inf
        assert list(nb[u]) == list(np.argsort(row, kind="stable")[:5])


def test_reverse_lists_invert_the_neighbour_lists() -> None:
    nb = neighbour_lists(np.ascontiguousarray(_random_instance(30, 1).dist), 4, True)
    ptr, idx = reverse_lists(nb)
    for v in range(30):
        owners = sorted(int(u) for u in idx[ptr[v] : ptr[v + 1]])
        assert owners == sorted(int(u) for u in range(30) if v in nb[u])


def test_local_search_keeps_positions_and_visited_consistent() -> None:
    inst = _random_instance(80, 2)
    prob = GranularProblem.of(inst, 6)
    ws = GranularWorkspace(prob, np.random.default_rng(0))
    sol = ws.construct(0, 0.3)
    m = ws._load(sol.route)
    rs = Uniforms(np.random.default_rng(1).random(500), np.zeros(1, np.int64))
    m, length = local_search_g(
        ws.route, m, prob.arrays, ws.visited, prob.allowed, ws.pos, rs, ws.buf, ws.bufs
    )
    route = ws.route[:m]
    for p, v in enumerate(route[:-1]):
        assert ws.pos[v] == p
    assert set(np.flatnonzero(ws.visited)) == set(int(v) for v in route)
    assert set(np.flatnonzero(ws.pos >= 0)) == set(int(v) for v in route)
    assert length == pytest.approx(inst.route_length([int(v) for v in route]))
    assert inst.fits(length)


@pytest.mark.parametrize("path", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_granular_answers_are_valid(path: bool, seed: int) -> None:
    inst = _random_instance(70, seed, path=path)
    res = solve_grasp(inst, iterations=15, seed=seed, granular=True, neighbours=5)
    assert validate(inst, res).ok
    assert res.stats["granular"] is True
    assert res.stats["time_to_first_s"] is not None
    assert res.objective > 0


def test_granular_handles_asymmetric_distances() -> None:
    base = _random_instance(50, 3)
    skew = base.dist + np.triu(np.full_like(base.dist, 3.0), 1)
    inst = base.replace(dist=skew)
    res = solve_grasp(inst, iterations=10, seed=0, granular=True, neighbours=4)
    assert validate(inst, res).ok
    assert res.objective > 0


def test_granular_route_reaches_a_cluster_outside_every_neighbour_list() -> None:
    inst = _clusters(15, 0)
    res = solve_grasp(inst, iterations=5, seed=0, granular=True, neighbours=4)
    assert validate(inst, res).ok
    assert any(v >= 15 for v in res.route), "the rescue scan should reach the far cluster"


def test_same_seed_same_granular_route() -> None:
    inst = _random_instance(60, 4)
    a = solve_grasp(inst, iterations=12, seed=5, granular=True, neighbours=5)
    b = solve_grasp(inst, iterations=12, seed=5, granular=True, neighbours=5)
    assert a.route == b.route


def test_size_gate() -> None:
    small = _random_instance(GRANULAR_MIN_NODES - 1, 5, frac=0.05)
    res = solve_grasp(small, iterations=1, seed=0)
    assert res.stats["granular"] is False
    large = _random_instance(GRANULAR_MIN_NODES, 5, frac=0.05)
    res = solve_grasp(large, iterations=2, seed=0)
    assert res.stats["granular"] is True
    assert validate(large, res).ok


@pytest.mark.parametrize("seed", [0, 1])
def test_small_instances_run_the_dense_kernels_unchanged(seed: int) -> None:
    inst = _random_instance(40, seed)
    auto = solve_grasp(inst, iterations=20, seed=seed)
    dense = solve_grasp(inst, iterations=20, seed=seed, granular=False)
    assert auto.route == dense.route
    assert auto.stats["best_iteration"] == dense.stats["best_iteration"]


def test_bad_options_are_refused() -> None:
    inst = _random_instance(20, 0)
    with pytest.raises(InvalidParameterError, match="granular"):
        solve_grasp(inst, iterations=1, granular="yes")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="neighbours"):
        solve_grasp(inst, iterations=1, neighbours=0)


def test_memory_estimates_grow_as_expected() -> None:
    assert memory_estimate(7397, False) > 7397 * 7397 * 8
    assert memory_estimate(7397, True) < 10 * 2**20
    assert memory_estimate(2000, True) < memory_estimate(4000, True)


def test_grasp_refuses_to_start_when_memory_is_short(monkeypatch: pytest.MonkeyPatch) -> None:
    inst = _random_instance(30, 0)
    monkeypatch.setattr(memory, "available_bytes", lambda: 1024)
    with pytest.raises(InsufficientMemoryError, match=r"grasp .*needs about"):
        solve_grasp(inst, iterations=1)


def test_check_fits_refuses_an_estimate_above_the_available_memory() -> None:
    check_fits(10, "x", available=100)
    with pytest.raises(InsufficientMemoryError, match="x needs about"):
        check_fits(101, "x", available=100)
    with pytest.raises(ValueError, match="negative"):
        check_fits(-1, "x", available=100)


def test_checked_refuses_a_corrupted_answer() -> None:
    inst = _random_instance(20, 0)
    res = solve_grasp(inst, iterations=3, seed=0)
    assert checked(inst, res) is res
    route = list(res.route)
    repeated = [*route[:-1], route[1], route[-1]] if len(route) > 2 else [0, 1, 1, 0]
    bad = dataclasses.replace(res, route=tuple(repeated))
    with pytest.raises(RuntimeError, match="invalid route"):
        checked(inst, bad)
    far = Result.from_route(
        inst, [*range(20), 0], status=Status.FEASIBLE, solver="grasp", runtime_s=0.0
    )
    with pytest.raises(RuntimeError, match="exceeds the budget"):
        checked(inst, far)


LARGE = benchmark_dir()
RAT783 = None if LARGE is None else LARGE / "oplib-large/instances/gen2/rat783-gen2-50.oplib"


@pytest.mark.skipif(
    RAT783 is None or not RAT783.is_file(), reason="oplib-large benchmark files not found"
)
def test_granular_answer_on_an_oplib_instance_is_valid() -> None:
    assert RAT783 is not None
    inst = read_instance(RAT783)
    assert isinstance(inst, OPInstance)
    res = solve_grasp(inst, iterations=3, seed=0)
    assert res.stats["granular"] is True
    assert validate(inst, res).ok


def _load(inst: OPInstance, k: int = 5) -> tuple[GranularProblem, GranularWorkspace]:
    prob = GranularProblem.of(inst, k)
    return prob, GranularWorkspace(prob, np.random.default_rng(0))


@pytest.mark.parametrize("path", [False, True])
def test_two_opt_never_lengthens_and_keeps_the_endpoints(path: bool) -> None:
    inst = _random_instance(60, 7, path=path, frac=10.0)
    prob, ws = _load(inst)
    rng = np.random.default_rng(3)
    inner = rng.permutation(np.arange(1, 59 if path else 60))
    route = np.array([0, *inner, 59 if path else 0], dtype=np.int64)
    m = ws._load(route)
    set_pos(ws.route, m, ws.pos, 0)
    before = inst.route_length([int(v) for v in route])
    assert two_opt_g(ws.route, m, prob.arrays.d, prob.arrays.nb, ws.pos, ws.bufs)
    after = ws.route[:m]
    assert after[0] == route[0] and after[-1] == route[-1]
    assert sorted(after.tolist()) == sorted(route.tolist())
    assert inst.route_length([int(v) for v in after]) < before
    for p, v in enumerate(after[:-1]):
        assert ws.pos[v] == p


def test_the_first_construction_drops_from_a_full_tour_to_the_budget() -> None:
    inst = _random_instance(90, 8, frac=0.2)
    _prob, ws = _load(inst)
    first = ws.construct(0, 0.0)
    assert ws.constructed
    assert inst.fits(inst.route_length([int(v) for v in first.route]))
    assert validate(inst, [int(v) for v in first.route]).ok
    second = ws.construct(0, 0.0)
    assert validate(inst, [int(v) for v in second.route]).ok


BUNDLED = Path(__file__).resolve().parents[3] / "instances" / "op"


@pytest.mark.parametrize(
    "name",
    ["clustered-gen2-n25-path.txt", "uniform-gen1-n30-tour.oplib", "uniform-gen3-n40-path.json"],
)
def test_bundled_instances_give_the_dense_route_by_default(name: str) -> None:
    inst = read_instance(BUNDLED / name)
    assert isinstance(inst, OPInstance)
    auto = solve_grasp(inst, iterations=30, seed=2)
    dense = solve_grasp(inst, iterations=30, seed=2, granular=False)
    assert auto.route == dense.route and auto.objective == dense.objective
    assert auto.stats["granular"] is False


_JIT_SCRIPT = """
import json
import numpy as np
from eace_opt.instance import OPInstance
from eace_opt.solvers.grasp import solve_grasp
out = []
for seed, end in ((0, 0), (1, 59)):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 100, size=(60, 2))
    rewards = rng.integers(1, 10, size=60).astype(float)
    rewards[[0, end]] = 0.0
    inst = OPInstance.from_coords(pts, rewards, start=0, end=end, budget=300.0)
    res = solve_grasp(inst, iterations=8, seed=seed, granular=True, neighbours=5)
    out.append([list(res.route), res.objective])
print(json.dumps(out))
"""


@pytest.mark.slow
def test_compiled_and_plain_python_granular_kernels_agree() -> None:
    import os
    import subprocess
    import sys

    runs = []
    for flag in ("0", "1"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=flag)
        proc = subprocess.run(
            [sys.executable, "-c", _JIT_SCRIPT], capture_output=True, text=True, env=env,
            check=True,
        )  # fmt: skip
        runs.append(proc.stdout.strip().splitlines()[-1])
    assert runs[0] == runs[1]


def test_a_limit_spent_before_grasp_starts_answers_the_start_end_route_at_once() -> None:
    # start-up and reading are charged to the limit: with none left, no iteration is run
    from eace_opt import solve, validate
    from eace_opt.deadline import Deadline
    from eace_opt.result import Status

    rng = np.random.default_rng(5)
    inst = OPInstance.from_coords(rng.uniform(0, 10, (30, 2)), rng.integers(1, 9, 30), budget=25)
    spent = solve(inst, "grasp", seed=0, deadline=Deadline(1.0, spent=2.0))
    assert spent.status is Status.TIME_LIMIT and spent.stats["iterations"] == 0
    assert list(spent.route) == list(inst.base_route()) and validate(inst, spent).ok
    assert "no time left" in spent.stats["message"]
    some = solve(inst, "grasp", seed=0, deadline=Deadline(1.0, spent=0.5))
    assert some.status is Status.FEASIBLE and some.objective > spent.objective


def test_a_limit_spent_by_loading_the_kernels_answers_the_start_end_route(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # the kernels' loading counts in the limit: a load that outlasts it leaves no iteration
    import time

    import eace_opt.solvers.grasp as grasp
    from eace_opt import validate
    from eace_opt.result import Status

    def slow_load() -> float:
        time.sleep(0.05)
        return 0.05

    monkeypatch.setattr(grasp, "warm_up", slow_load)
    monkeypatch.setattr(grasp, "ONE_LATE_ITERATION_MAX_NODES", 10)
    rng = np.random.default_rng(6)
    inst = OPInstance.from_coords(rng.uniform(0, 10, (30, 2)), rng.integers(1, 9, 30), budget=25)
    spent = grasp.solve_grasp(inst, seed=0, time_limit=0.01)
    assert spent.status is Status.TIME_LIMIT and spent.stats["iterations"] == 0
    assert list(spent.route) == list(inst.base_route()) and validate(inst, spent).ok
    assert "loading grasp's kernels" in spent.stats["message"]
    monkeypatch.setattr(grasp, "ONE_LATE_ITERATION_MAX_NODES", 30)
    late = grasp.solve_grasp(inst, seed=0, time_limit=0.01)
    assert late.stats["iterations"] == 1 and late.objective > spent.objective
    assert validate(inst, late).ok
    monkeypatch.setattr(grasp, "warm_up", lambda: 0.0)
    some = grasp.solve_grasp(inst, seed=0, time_limit=0.2)
    assert some.status is Status.FEASIBLE and some.objective > spent.objective


def _fresh_prices(ws: GranularWorkspace, prob: GranularProblem, m: int) -> dict[int, float]:
    """Every allowed unvisited node's granular insertion cost on the current route, priced
    from scratch."""
    from eace_opt.solvers.grasp.granular import insertion_g

    out = {}
    for u in range(prob.n):
        if prob.allowed[u] and not ws.visited[u]:
            c, p = insertion_g(u, ws.route, m, ws.pos, prob.arrays.d, prob.arrays.nb)
            if p >= 0:
                out[u] = float(c)
    return out


def _kept_prices(ws: GranularWorkspace, m: int) -> dict[int, float]:
    """The candidates and costs the kernels keep between steps, checked against the route:
    each stored edge must still be on it."""
    from eace_opt.solvers.grasp.granular import edge_pos

    cand, bc, bnode, _incand, _f, _s, bnext, _tl, tc = ws.bufs[:9]
    assert tc[0] == 0, "prices are current right after a fill"
    out = {}
    for u in cand[: tc[1]]:
        assert edge_pos(bnode[u], bnext[u], ws.route, m, ws.pos) >= 0, "stale edge"
        out[int(u)] = float(bc[u])
    return out


@pytest.mark.parametrize("path", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_kept_prices_equal_fresh_prices_after_every_step(path: bool, seed: int) -> None:
    # the incremental pricing re-prices only nodes next to recorded changes; after 2-opt,
    # or-opt, swaps and insertions it must agree with pricing every node again
    from eace_opt.solvers.grasp.granular import fill_g, reset_track, shorten_g, swap_g

    inst = _random_instance(120, seed, path=path, frac=0.25)
    prob, ws = _load(inst, 6)
    g = prob.arrays
    rs = Uniforms(np.random.default_rng(seed).random(2000), np.zeros(1, np.int64))
    rng = np.random.default_rng(seed)
    built = ws.construct(0, 0.3).route
    inner = [int(v) for v in built[1:-1] if rng.random() < 0.5]
    route = np.array([built[0], *inner, built[-1]], dtype=np.int64)
    m = ws._load(route)
    m_start = m
    reset_track(ws.bufs)
    set_pos(ws.route, m, ws.pos, 0)
    length = shorten_g(ws.route, m, g.d, g.sym, g.nb, ws.pos, ws.buf, ws.bufs)
    for _ in range(40):
        m, length = fill_g(
            ws.route, m, length, g, ws.visited, prob.allowed, ws.pos, 0, 0.0, rs, ws.bufs, False
        )  # fmt: skip
        kept, fresh = _kept_prices(ws, m), _fresh_prices(ws, prob, m)
        assert kept.keys() == fresh.keys()
        for u, c in fresh.items():
            assert kept[u] == pytest.approx(c, abs=1e-9)
        ok, m, length = swap_g(ws.route, m, length, g, ws.visited, prob.allowed, ws.pos, ws.bufs)
        length = shorten_g(ws.route, m, g.d, g.sym, g.nb, ws.pos, ws.buf, ws.bufs)
        if not ok:
            break
    assert m > m_start, "the fills should have inserted nodes"
    assert inst.fits(length) and validate(inst, [int(v) for v in ws.route[:m]]).ok


def test_a_stale_kept_price_is_caught() -> None:
    # the check above can fail: a route change that is not recorded leaves a stale edge
    from eace_opt.solvers.grasp.granular import fill_g, reset_track

    inst = _random_instance(60, 9, frac=0.2)
    prob, ws = _load(inst, 5)
    rs = Uniforms(np.random.default_rng(0).random(500), np.zeros(1, np.int64))
    m = ws._load(prob.base)
    reset_track(ws.bufs)
    set_pos(ws.route, m, ws.pos, 0)
    length = inst.route_length([int(v) for v in prob.base])
    m, length = fill_g(
        ws.route, m, length, prob.arrays, ws.visited, prob.allowed, ws.pos, 0, 0.0, rs,
        ws.bufs, False,
    )  # fmt: skip
    _kept_prices(ws, m)
    ws.route[1 : m - 1] = ws.route[1 : m - 1][::-1].copy()
    ws.route[1], ws.route[2] = ws.route[2], ws.route[1]
    set_pos(ws.route, m, ws.pos, 0)
    with pytest.raises(AssertionError):
        kept, fresh = _kept_prices(ws, m), _fresh_prices(ws, prob, m)
        assert all(kept.get(u) == pytest.approx(c) for u, c in fresh.items())


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_the_rescue_filter_finds_what_the_full_scan_finds(seed: int) -> None:
    # the length filter of the rescue scan only skips edges that cannot take a node
    from eace_opt.solvers.grasp.granular import _dense_insertion, _rescue, reset_track

    rng = np.random.default_rng(seed)
    groups = [rng.uniform(0, 2, size=(20, 2)) + off for off in ((0, 0), (30, 0), (0, 30))]
    pts = np.vstack(groups)
    rewards = rng.integers(1, 5, size=60).astype(float)
    rewards[0] = 0.0
    route = np.array([0, *range(1, 20), 0], dtype=np.int64)
    near = OPInstance.from_coords(pts, rewards, budget=1.0).route_length(route.tolist())
    inst = OPInstance.from_coords(pts, rewards, budget=near + float(rng.uniform(50, 64)))
    prob, ws = _load(inst, 4)
    g = prob.arrays
    m = ws._load(route)
    reset_track(ws.bufs)
    set_pos(ws.route, m, ws.pos, 0)
    length = inst.route_length([int(v) for v in route])
    k = _rescue(ws.route, m, length, g, ws.visited, prob.allowed, ws.bufs, 0)
    got = {int(u): (float(ws.bufs[1][u]), int(ws.bufs[2][u])) for u in ws.bufs[0][:k]}
    want = {}
    for u in range(20, 60):
        c, p = _dense_insertion(u, ws.route, m, g.d)
        if p >= 0 and length + c <= g.limit:
            want[u] = (float(c), int(ws.route[p]))
    assert got.keys() == want.keys()
    for u, (c, a) in want.items():
        assert got[u][0] == pytest.approx(c) and got[u][1] == a


def test_granular_constructions_get_rarer_as_n_grows() -> None:
    from eace_opt.solvers.grasp import granular_perturb

    assert granular_perturb(0.9, GRANULAR_MIN_NODES) == pytest.approx(0.9)
    assert granular_perturb(0.9, 2 * GRANULAR_MIN_NODES) == pytest.approx(0.95)
    assert granular_perturb(0.0, 5000) == 0.0
    assert granular_perturb(1.0, 5000) == 1.0
    assert granular_perturb(0.5, 100) == pytest.approx(0.5)


def test_restart_empties_the_pool_after_stagnation_and_keeps_the_best() -> None:
    inst = _random_instance(60, 3)
    kept = solve_grasp(inst, seed=1, iterations=40, granular=True, restart=0)
    again = solve_grasp(inst, seed=1, iterations=40, granular=True, restart=3)
    assert kept.stats["restarts"] == 0
    assert again.stats["restarts"] > 0
    assert validate(inst, again).ok
    # the same seed and restart interval give the same route
    twice = solve_grasp(inst, seed=1, iterations=40, granular=True, restart=3)
    assert list(twice.route) == list(again.route)
    # the first iterations (before any restart) are the same search, so the best never drops
    # below what those iterations reached
    early = solve_grasp(inst, seed=1, iterations=4, granular=True, restart=3)
    assert again.objective >= early.objective


def test_restart_defaults_to_the_granular_interval_and_stays_off_on_the_dense_path() -> None:
    from eace_opt.solvers.grasp import GRANULAR_RESTART

    inst = _random_instance(30, 4)
    dense = solve_grasp(inst, seed=0, iterations=GRANULAR_RESTART + 100, granular=False)
    assert dense.stats["restarts"] == 0
    gran = solve_grasp(inst, seed=0, iterations=GRANULAR_RESTART + 100, granular=True)
    assert gran.stats["restarts"] >= 1  # 30 nodes stagnate within the interval


@pytest.mark.parametrize("bad", [-1, 1.5, True, "3"])
def test_restart_out_of_range_is_refused(bad: object) -> None:
    with pytest.raises(InvalidParameterError, match="restart"):
        solve_grasp(_random_instance(20, 0), iterations=1, restart=bad)  # type: ignore[arg-type]
