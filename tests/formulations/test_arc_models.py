"""MTZ and flow models accept every feasible route as a feasible point with its objective."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from oracles import op_instances

from eace_opt.formulations.arcs import ArcSet
from eace_opt.formulations.flow import build_flow
from eace_opt.formulations.model import MILPModel
from eace_opt.formulations.mtz import build_mtz
from eace_opt.instance import OPInstance


def feasible_routes(inst: OPInstance) -> Iterator[list[int]]:
    """Every route visiting each interior node at most once that fits the budget."""
    s, t = inst.start, inst.end
    inner = [k for k in range(inst.num_nodes) if k not in (s, t)]
    for size in range(len(inner) + 1):
        for order in itertools.permutations(inner, size):
            route = [s, *order, t]
            if inst.fits(inst.route_length(route)):
                yield route


def _arc_path(arcs: ArcSet, route: list[int]) -> tuple[list[int], list[int]]:
    """Model nodes of ``route`` and the arc indices joining them."""
    position = {int(v): p for p, v in enumerate(arcs.nodes[1:-1], start=1)}
    path = [arcs.source, *(position[v] for v in route[1:-1]), arcs.sink]
    arc_of = {
        (int(a), int(b)): k for k, (a, b) in enumerate(zip(arcs.tails, arcs.heads, strict=True))
    }
    return path, [arc_of[(a, b)] for a, b in itertools.pairwise(path)]


def mtz_point(model: MILPModel, arcs: ArcSet, route: list[int]) -> np.ndarray:
    """The MTZ variables of ``route``: arcs, visits and positions 1, 2, ... along it."""
    path, used = _arc_path(arcs, route)
    na, ni = arcs.num_arcs, arcs.interior.size
    x = np.zeros(model.num_vars)
    x[used] = 1.0
    x[na + ni : na + 2 * ni] = 1.0
    for pos, p in enumerate(path[1:-1], start=1):
        x[na + p - 1] = 1.0
        x[na + ni + p - 1] = float(pos)
    return x


def flow_point(model: MILPModel, arcs: ArcSet, route: list[int]) -> np.ndarray:
    """The flow variables of ``route``: each used arc carries the visits still ahead of it."""
    path, used = _arc_path(arcs, route)
    na, ni = arcs.num_arcs, arcs.interior.size
    x = np.zeros(model.num_vars)
    x[used] = 1.0
    for p in path[1:-1]:
        x[na + p - 1] = 1.0
    for step, a in enumerate(used):
        x[na + ni + a] = float(len(used) - step)
    return x


@pytest.mark.parametrize(("build", "point"), [(build_mtz, mtz_point), (build_flow, flow_point)])
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(inst=op_instances(max_n=6))
def test_every_feasible_route_is_a_feasible_point(
    build: Callable[[OPInstance], tuple[MILPModel, ArcSet]],
    point: Callable[[MILPModel, ArcSet, list[int]], np.ndarray],
    inst: OPInstance,
) -> None:
    model, arcs = build(inst)
    routes = list(feasible_routes(inst))
    assert routes
    for route in routes:
        x = point(model, arcs, route)
        assert model.max_violation(x) <= 1e-9, (route, model.metadata["formulation"])
        assert model.objective_value(x) == pytest.approx(inst.route_objective(route))
