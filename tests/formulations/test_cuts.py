"""Parity (2-matching) and cover cuts: violated where they should be, never by a route."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from oracles import op_instances

from eace_opt.formulations.cuts import (
    cover_cuts,
    min_walk_through_triples,
    parity_cuts,
    parity_violation,
)
from eace_opt.formulations.gsec import build_gsec
from eace_opt.formulations.separation import mincut_gsecs, shrink_labels
from eace_opt.instance import OPInstance
from eace_opt.tolerance import budget_slack

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _complete(n: int) -> tuple[np.ndarray, np.ndarray]:
    pairs = np.array(list(itertools.combinations(range(n), 2)))
    return pairs[:, 0], pairs[:, 1]


def _point(n: int, values: list[tuple[int, int, float]]) -> tuple[np.ndarray, np.ndarray, dict]:
    tails, heads = _complete(n)
    index = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(tails, heads, strict=True))}
    x = np.zeros(tails.size)
    for a, b, v in values:
        x[index[(min(a, b), max(a, b))]] = v
    return tails, heads, x


def test_two_triangles_with_three_teeth_violate_the_blossom() -> None:
    # Degree 2 everywhere, every GSEC holds, yet x(T) = 3 > |T| - 1 on H = {1, 2, 3}.
    half = [(1, 2, 0.5), (2, 3, 0.5), (1, 3, 0.5), (4, 5, 0.5), (5, 6, 0.5), (4, 6, 0.5)]
    teeth = [(1, 4, 1.0), (2, 5, 1.0), (3, 6, 1.0)]
    tails, heads, x = _point(7, [*half, *teeth])
    cuts = parity_cuts(7, tails, heads, x, np.ones(tails.size, dtype=bool))
    assert cuts and cuts[0].violation == pytest.approx(1.0)
    assert set(cuts[0].handle) in ({1, 2, 3}, {4, 5, 6})
    assert len(cuts[0].teeth) == 3
    t, o = np.array(cuts[0].teeth), np.array(cuts[0].others)
    assert parity_violation(x, t, o) == pytest.approx(cuts[0].violation)
    # Edges that may carry 2 (a tour's depot edges) are never teeth: no cut without them.
    assert parity_cuts(7, tails, heads, x, x < 1.0) == []


def test_an_integer_point_has_no_parity_cut() -> None:
    tails, heads, x = _point(5, [(0, 1, 1.0), (1, 2, 1.0), (2, 0, 1.0)])
    assert parity_cuts(5, tails, heads, x, np.ones(tails.size, dtype=bool)) == []


def _routes(inst: OPInstance, max_inner: int = 4) -> list[list[int]]:
    s, t = inst.start, inst.end
    inner = [k for k in range(inst.num_nodes) if k not in (s, t)]
    out = []
    for r in range(min(max_inner, len(inner)) + 1):
        for perm in itertools.permutations(inner, r):
            route = [s, *perm, t]
            if inst.fits(inst.route_length(route)):
                out.append(route)
    return out


@SETTINGS
@given(inst=op_instances(max_n=7, min_n=4), seed=st.integers(0, 10_000))
def test_no_feasible_route_violates_a_separated_blossom_or_cover(
    inst: OPInstance, seed: int
) -> None:
    # Separate at a random degree-feasible fractional point (the average of routes and
    # subtours), then check the rows against every feasible route.
    _, gm = build_gsec(inst, logical=True)
    routes = _routes(inst)
    rng = np.random.default_rng(seed)
    picks = [routes[i] for i in rng.choice(len(routes), size=min(3, len(routes)), replace=False)]
    x = np.mean([gm.encode(r) for r in picks], axis=0)
    x[gm.num_edges :] = np.clip(x[gm.num_edges :] + rng.random(gm.num_nodes) * 0.5, 0, 1)
    rows = gm.parity_rows(x, tol=1e-9)
    gm.cover_rows(x, tol=1e-9, rows=rows)
    A, ub = rows.matrix(), np.asarray(rows.ub)
    for route in routes:
        assert (A @ gm.encode(route) <= ub + 1e-9).all(), route


@SETTINGS
@given(inst=op_instances(max_n=8, min_n=5))
def test_cover_triples_are_exactly_the_triples_no_route_visits(inst: OPInstance) -> None:
    _, gm = build_gsec(inst)
    x = np.zeros(gm.num_vars)
    x[gm.num_edges :] = 1.0
    rows = gm.cover_rows(x, tol=1e-9)
    cut = {tuple(sorted(int(gm.nodes[p - gm.num_edges]) for p in row.indices))
           for row in (rows.matrix()[[r], :] for r in range(len(rows)))}  # fmt: skip
    free = [int(v) for v in gm.nodes[gm.first_free :]]
    slack = budget_slack(inst.budget)
    sp = inst.shortest
    for trio in itertools.combinations(sorted(free), 3):
        walk = min(
            sp[inst.start, a] + sp[a, b] + sp[b, c] + sp[c, inst.end]
            for a, b, c in itertools.permutations(trio)
        )
        assert (trio in cut) == (walk > slack)


def test_walks_through_triples_take_the_best_order() -> None:
    sp = np.array([[0, 1, 5], [1, 0, 1], [5, 1, 0]], dtype=float)
    length = min_walk_through_triples(np.array([[0, 1, 2]]), np.zeros(3), np.zeros(3), sp)
    assert length[0] == pytest.approx(2.0)


def test_cover_cuts_need_y_above_two() -> None:
    sp = np.full((4, 4), 10.0)
    np.fill_diagonal(sp, 0.0)
    args = (np.zeros(4), np.zeros(4), sp, 5.0)
    assert cover_cuts(np.array([1.0, 0.7, 0.2, 0.05]), np.arange(4), *args) == []
    y = np.array([1.0, 0.7, 0.7, 0.5])
    cuts = cover_cuts(y, np.arange(4), *args)
    assert cuts[0].nodes == (0, 1, 2)
    assert sorted(c.nodes for c in cuts) == [(0, 1, 2), (0, 1, 3), (0, 2, 3)]  # not 1.9
    assert cuts[0].violation == pytest.approx(0.4)
    assert [c.nodes for c in cover_cuts(y, np.arange(4), *args, max_nodes=3)] == [(0, 1, 2)]
    assert cover_cuts(y, np.arange(4), np.zeros(4), np.zeros(4), sp, 100.0) == []


def _cycles_point(n: int, cycles: list[list[int]], weights: list[float]):
    tails, heads = _complete(n)
    index = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(tails, heads, strict=True))}
    x, y = np.zeros(tails.size), np.zeros(n)
    for cyc, w in zip(cycles, weights, strict=True):
        for a, b in itertools.pairwise([*cyc, cyc[0]]):
            x[index[(min(a, b), max(a, b))]] += w
        y[cyc] += w
    return tails, heads, x, y


@settings(max_examples=60, deadline=None)
@given(st.integers(5, 10), st.integers(0, 100_000))
def test_shrinking_keeps_the_separation_exact(n: int, seed: int) -> None:
    # A degree-feasible point: a weighted sum of vertex-disjoint cycle families, some
    # through the root and some not, sharing edges so that many edges reach value 1.
    rng = np.random.default_rng(seed)
    families, weights = [], rng.dirichlet(np.ones(3))
    base = list(rng.permutation(np.arange(1, n)))
    for _ in range(3):
        perm = list(base)
        i, j = sorted(rng.choice(len(perm), size=2, replace=False))
        perm[i], perm[j] = perm[j], perm[i]
        cut = int(rng.integers(2, len(perm) - 1))
        families.append(([0, *perm[:cut]], perm[cut:]))
    cycles = [c for fam in families for c in fam if len(c) >= 3]
    ws = [w for fam, w in zip(families, weights, strict=True) for c in fam if len(c) >= 3]
    if not cycles:
        return
    tails, heads, x, y = _cycles_point(n, cycles, ws)
    y = np.clip(y, 0, 1)
    y[0] = 1.0
    plain = mincut_gsecs(n, tails, heads, x, y, root=0, skip_covered=False)
    shrunk = mincut_gsecs(n, tails, heads, x, y, root=0, skip_covered=False, shrink=True)
    best = max((c.violation for c in plain), default=0.0)
    assert max((c.violation for c in shrunk), default=0.0) == pytest.approx(best, abs=1e-4)
    labels = shrink_labels(n, tails, heads, x, 0)
    assert np.sum(labels == labels[0]) == 1  # nothing is merged into the root


def test_a_tour_depot_edge_is_never_a_tooth() -> None:
    # Closed tour: x_01 = 1 on a depot edge (which may carry 2: the tour (0, 1, 0)), and the
    # handle {1, 2} crossed by it alone; as a tooth it would cut x_01 <= 0 and that tour.
    inst = OPInstance.from_coords([[0, 0], [1, 0], [1, 1]], [0, 5, 5], start=0, budget=100)
    model, gm = build_gsec(inst, logical=True)
    x = np.zeros(gm.num_vars)
    edge = {(int(gm.nodes[a]), int(gm.nodes[b])): e
            for e, (a, b) in enumerate(zip(gm.tails, gm.heads, strict=True))}  # fmt: skip
    x[edge[(0, 1)]], x[edge[(1, 2)]] = 1.0, 0.5
    x[gm.num_edges :] = [0.5, 0.75, 0.25]
    rows = gm.parity_rows(x, tol=1e-9)
    tour = gm.encode([0, 1, 0])
    assert model.max_violation(tour) <= 1e-9
    assert (rows.matrix() @ tour <= np.asarray(rows.ub) + 1e-9).all()
