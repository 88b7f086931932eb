"""Invariants checked on every executed tour; a failed check is recorded as a violation.

The checks re-derive everything from the roadmap and the ground-truth world, never from
what the planner claims: flight time from edge lengths, collisions by sweeping the robot's
box along every traversed edge through the world's ground truth, the rendezvous through the
coupled validator (our method) or the closed-tour structure (baselines).
"""

from __future__ import annotations

import itertools
from collections.abc import Hashable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import networkx as nx
import numpy as np

from eace_opt.coupled.validation import validate_coupled
from eace_opt.exploration.execution import walk_length
from eace_opt.exploration.plan import TourPlan
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.roadmap.prm import DualLayerPRM
from eace_opt.robots import UAVParams, UGVParams

__all__ = [
    "Check",
    "check_closed_tour",
    "check_edges_collision_free",
    "check_time_budget",
    "tour_checks",
]

TIME_TOL = 1e-7


@dataclass(frozen=True)
class Check:
    """One invariant on one tour: ``ok`` and a human-readable ``detail``."""

    name: str
    ok: bool
    detail: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return asdict(self)


def check_time_budget(
    name: str, graph: nx.Graph, walk: Sequence[Hashable], speed_mps: float, limit_s: float
) -> Check:
    """Travel time of ``walk`` (edge lengths / speed) is at most ``limit_s``."""
    try:
        t = walk_length(graph, walk) / speed_mps
    except KeyError as exc:
        return Check(name, False, str(exc))
    ok = t <= limit_s * (1 + 1e-9) + TIME_TOL
    return Check(name, ok, f"{t:.3f} s {'<=' if ok else '>'} {limit_s:g} s")


def check_edges_collision_free(
    name: str,
    world: Any,
    graph: nx.Graph,
    walk: Sequence[Hashable],
    half_extents: Sequence[float],
    *,
    z_offset_m: float = 0.0,
) -> Check:
    """Every move of ``walk`` is a roadmap edge whose swept box is free in the ground truth.

    ``world.segments_collide(A, B, half_extents)`` is evaluated on the segment between the
    node positions (``z_offset_m`` added to both ends, e.g. to lift a ground footprint to the
    body centre).
    """
    pairs = [(u, v) for u, v in itertools.pairwise(walk) if u != v]
    if not pairs:
        return Check(name, True, "no move")
    missing = [(u, v) for u, v in pairs if not graph.has_edge(u, v)]
    if missing:
        return Check(name, False, f"not roadmap edges: {missing[:5]}")
    a = np.array([graph.nodes[u]["pos"] for u, _ in pairs], dtype=float)
    b = np.array([graph.nodes[v]["pos"] for _, v in pairs], dtype=float)
    a[:, 2] += z_offset_m
    b[:, 2] += z_offset_m
    hit = np.asarray(world.segments_collide(a, b, np.asarray(half_extents, dtype=float)))
    bad = [pairs[i] for i in np.flatnonzero(hit)]
    if bad:
        return Check(name, False, f"{len(bad)} edge(s) collide in the ground truth: {bad[:5]}")
    return Check(name, True, f"{len(pairs)} edges free")


def check_closed_tour(
    name: str,
    walk: Sequence[Hashable],
    depot_air: Hashable,
    depot_ground: Hashable,
    projection: dict,
) -> Check:
    """A baseline UAV tour leaves from and returns to the air node above the UGV/charger."""
    if not walk:
        return Check(name, True, "UAV stayed on the UGV")
    if walk[0] != depot_air or walk[-1] != depot_air:
        return Check(name, False, f"tour {walk[0]!r}..{walk[-1]!r} is not closed at {depot_air!r}")
    if projection.get(depot_air) != depot_ground:
        return Check(
            name, False, f"air node {depot_air!r} does not project to ground {depot_ground!r}"
        )
    return Check(name, True, f"closed at air {depot_air!r} above ground {depot_ground!r}")


def tour_checks(
    plan: TourPlan,
    uav_walk: Sequence[Hashable],
    ugv_walk: Sequence[Hashable],
    *,
    world: Any,
    prm: DualLayerPRM,
    geometry: RobotGeometry,
    uav: UAVParams,
    ugv: UGVParams,
    has_ugv: bool,
) -> list[Check]:
    """Every invariant of one executed tour.

    Flight time and edge collisions for both robots; for our method the UGV reaching the
    collect point in time, the coupled validator and "executed as planned"; for the
    baselines the closed-tour structure; and the UAV taking off above the UGV.
    """
    ug, vg = prm.uav_graph, prm.ugv_graph
    checks = [
        check_time_budget("uav_flight_time", ug, uav_walk, uav.speed_mps, uav.max_flight_time_s),
        check_edges_collision_free("uav_edges_free", world, ug, uav_walk, geometry.uav_half),
    ]
    if ugv_walk:
        checks.append(
            check_edges_collision_free(
                "ugv_edges_free",
                world,
                vg,
                ugv_walk,
                geometry.ugv_half,
                z_offset_m=geometry.ugv_body_z - geometry.ground_z,
            )
        )
    if plan.kind == "coupled":
        checks.append(
            check_time_budget(
                "ugv_rendezvous_time", vg, ugv_walk, ugv.speed_mps, uav.max_flight_time_s
            )
        )
    if plan.instance is not None and plan.result is not None:
        rep = validate_coupled(plan.instance, plan.result)
        checks.append(Check("rendezvous", rep.ok, "valid" if rep.ok else "; ".join(rep.violations)))
        same = tuple(plan.result.uav_walk) == tuple(uav_walk) and tuple(
            plan.result.ugv_walk
        ) == tuple(ugv_walk)
        checks.append(Check("executed_as_planned", same, "" if same else "walks differ"))
    if plan.uav_depot is not None and uav_walk:
        ground, air = plan.uav_depot
        proj = prm.projection if ground is not None else {air: None}
        checks.append(check_closed_tour("rendezvous", uav_walk, air, ground, proj))
    if uav_walk and has_ugv and ugv_walk:
        below = ugv_walk[-1] if plan.sequential else ugv_walk[0]
        ok = prm.ground_of(uav_walk[0]) == below
        checks.append(Check("takeoff_from_ugv", ok, "" if ok else "UAV not above the UGV"))
    return checks
