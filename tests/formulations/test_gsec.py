"""The GSEC model: routes encode to feasible points and decode back; reductions are valid."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from eace_opt.errors import InvalidInstanceError
from eace_opt.formulations.flow import build_flow
from eace_opt.formulations.gsec import build_gsec
from eace_opt.instance import OPInstance


def _instance(closed: bool, budget: float = 60.0) -> OPInstance:
    rng = np.random.default_rng(5)
    coords = rng.integers(0, 20, size=(8, 2)).astype(float)
    return OPInstance.from_coords(
        coords, rng.integers(1, 9, 8), start=0, end=0 if closed else 7, budget=budget
    )


def _feasible_routes(inst: OPInstance) -> list[list[int]]:
    s, t = inst.start, inst.end
    inner = [k for k in range(inst.num_nodes) if k not in (s, t)]
    out = []
    for r in range(0, 4):
        for perm in itertools.permutations(inner, r):
            route = [s, *perm, t]
            if inst.fits(inst.route_length(route)):
                out.append(route)
    return out


@pytest.mark.parametrize("closed", [False, True])
def test_every_feasible_route_is_a_feasible_point_and_decodes_back(closed: bool) -> None:
    inst = _instance(closed, budget=35.0)
    model, gm = build_gsec(inst, logical=True)
    routes = _feasible_routes(inst)
    assert len(routes) > 10
    for route in routes:
        x = gm.encode(route)
        assert model.max_violation(x) <= 1e-9, route  # reductions and conflicts keep it
        assert not gm.separate(x)  # a single cycle: no GSEC is violated
        back = gm.decode(x)
        expected = [route[0]] if route == [0, 0] else route  # the trivial tour is written (s,)
        assert back in (expected, expected[::-1] if closed else expected)
        assert model.objective_value(x) == pytest.approx(inst.route_objective(route))


def test_subtour_point_is_cut_and_decodes_the_root_cycle() -> None:
    inst = _instance(True, budget=200.0)
    _, gm = build_gsec(inst)
    # The depot cycle 0-1-2-0 plus a separate cycle 3-4-5.
    x = gm.encode([0, 1, 2, 0])
    for a, b in ((3, 4), (4, 5), (3, 5)):
        e = next(
            e for e in range(gm.num_edges)
            if {int(gm.nodes[gm.tails[e]]), int(gm.nodes[gm.heads[e]])} == {a, b}
        )  # fmt: skip
        x[e] = 1.0
    for v in (3, 4, 5):
        x[gm.num_edges + int(np.flatnonzero(gm.nodes == v)[0])] = 1.0
    cuts = gm.separate(x)
    assert len(cuts) == 1 and {int(gm.nodes[p]) for p in cuts[0].nodes} == {3, 4, 5}
    assert gm.decode(x) in ([0, 1, 2, 0], [0, 2, 1, 0])
    rows = gm.cut_rows(cuts)
    A = rows.matrix()
    assert (A @ x < np.asarray(rows.lb) - 1e-9).any() or (A @ x > np.asarray(rows.ub) + 1e-9).any()


def test_unreachable_nodes_are_dropped() -> None:
    inst = OPInstance.from_coords([[0, 0], [1, 0], [50, 0]], [0, 1, 9], start=0, budget=5)
    _, gm = build_gsec(inst)
    assert 2 not in gm.nodes.tolist()


def test_asymmetric_distances_are_rejected() -> None:
    d = np.array([[0, 1, 2], [1, 0, 1], [5, 1, 0]], dtype=float)
    inst = OPInstance.from_matrix(d, [0, 1, 1], start=0, budget=10)
    with pytest.raises(InvalidInstanceError, match="symmetric"):
        build_gsec(inst)
    build_flow(inst)  # the arc models accept it


def test_bad_logical_option_is_rejected() -> None:
    with pytest.raises(ValueError, match="logical"):
        build_gsec(_instance(True), logical="sometimes")


def test_a_node_at_distance_zero_from_the_end_is_kept() -> None:
    # Zero distances are real (coincident points); a dense-graph shortest path would drop them.
    coords = [[0, 0], [9, 2], [1, 2], [14, 5], [9, 2]]
    inst = OPInstance.from_coords(coords, [7, 2, 6, 5, 6], start=0, end=4, budget=17.65)
    model, gm = build_gsec(inst)
    assert 1 in gm.nodes.tolist()
    assert model.max_violation(gm.encode([0, 2, 1, 4])) <= 1e-9
