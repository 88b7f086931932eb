"""Planners and closed_uav_tour as units, on hand-made roadmaps whose answers are known.

Each test builds a few air and ground nodes on a real :class:`DualLayerPRM` (no map, no
sampling) and hands it to the planner through a small :class:`PlanningContext` stand-in.
"""

from __future__ import annotations

import itertools
from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np
import pytest

from eace_opt.exploration.baselines import closed_uav_tour, plan_terra, plan_uav_only
from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.context import PlanningContext
from eace_opt.exploration.planners import plan_ours, reposition_plan
from eace_opt.pair import Pair
from eace_opt.roadmap.layers import UAV, UGV
from eace_opt.roadmap.prm import DualLayerPRM
from eace_opt.robots import UAVParams

# Budget τ̄·v = 11 m: a closed tour reaches at most 5.5 m (path length) from its depot.
TEST_UAV = UAVParams(max_flight_time_s=11.0, speed_mps=1.0)


@dataclass
class FakeContext:
    """The narrow planning context: a roadmap, the release pair and a seed counter."""

    prm: DualLayerPRM
    cfg: MissionConfig
    ugv_node: Hashable | None = None
    uav_node: Hashable | None = None
    depot: Pair | None = None
    world_name: str = "hand"
    tour_index: int = 0
    refreshed: int = 0
    cands: tuple[Hashable, ...] = ()
    seeds: list[int] = field(default_factory=list)

    def next_seed(self) -> int:
        self.seeds.append(len(self.seeds))
        return self.seeds[-1]

    def candidates(self) -> tuple[Hashable, ...]:
        return self.cands

    def refresh_ground_gains(self) -> None:
        self.refreshed += 1


def _context(prm: DualLayerPRM, method: str, **kw: Any) -> FakeContext:
    cfg = MissionConfig(method=method, solver="exact", uav=TEST_UAV)
    ctx = FakeContext(prm, cfg, **kw)
    _: PlanningContext = ctx  # the stand-in satisfies the protocol
    return ctx


def _node(prm: DualLayerPRM, layer: str, x: float, y: float, reward: float = 0.0) -> int:
    z = 1.0 if layer == UAV else 0.0
    (u,) = prm.add_nodes(layer, np.array([[x, y, z]]))
    prm.graph(layer).nodes[u]["reward"] = reward
    return u


def _edge(prm: DualLayerPRM, layer: str, u: int, v: int) -> None:
    g = prm.graph(layer)
    length = float(np.linalg.norm(g.nodes[u]["pos"] - g.nodes[v]["pos"]))
    g.add_edge(u, v, length=length)


def _star() -> tuple[DualLayerPRM, dict[str, int]]:
    """Air depot D with A (2 m, reward 5), B (3 m, reward 7) and C (6 m, reward 100).

    C lies beyond half the budget, so the best closed tour is D-A-D-B-D (10 m, reward 12).
    """
    prm = DualLayerPRM(uav=TEST_UAV)
    n = {"D": _node(prm, UAV, 0, 0)}
    n["A"] = _node(prm, UAV, 2, 0, 5.0)
    n["B"] = _node(prm, UAV, -3, 0, 7.0)
    n["C"] = _node(prm, UAV, 0, 6, 100.0)
    for k in "ABC":
        _edge(prm, UAV, n["D"], n[k])
    return prm, n


def _walk_length(g: nx.Graph, walk: tuple[Hashable, ...]) -> float:
    return sum(g.edges[u, v]["length"] for u, v in itertools.pairwise(walk))


def test_closed_uav_tour_takes_the_best_tour_within_the_budget() -> None:
    prm, n = _star()
    m = _context(prm, "uav-only")
    walk, reward, info = closed_uav_tour(m, n["D"])
    assert walk[0] == walk[-1] == n["D"]
    assert set(walk) == {n["D"], n["A"], n["B"]}  # C (6 m away) cannot be reached and back
    assert reward == pytest.approx(12.0)
    assert _walk_length(prm.uav_graph, walk) == pytest.approx(10.0)
    assert info["op_valid"] is True
    assert info["op_nodes"] == 3  # the OP is built on the half-budget ball only


def test_closed_uav_tour_drops_what_does_not_fit() -> None:
    prm, n = _star()
    prm.uav_graph.edges[n["D"], n["B"]]["length"] = 4.0  # D-A-D-B-D now 12 m > 11 m
    walk, reward, _ = closed_uav_tour(_context(prm, "uav-only"), n["D"])
    assert set(walk) == {n["D"], n["B"]}
    assert reward == pytest.approx(7.0)


def test_closed_uav_tour_without_gain_stays_or_only_scans() -> None:
    prm, n = _star()
    for u in prm.uav_graph.nodes:
        prm.uav_graph.nodes[u]["reward"] = 0.0
    prm.uav_graph.nodes[n["C"]]["reward"] = 9.0  # out of reach
    walk, reward, info = closed_uav_tour(_context(prm, "uav-only"), n["D"])
    assert (walk, reward) == ((), 0.0)
    assert "no positive gain" in info["reason"]
    prm.uav_graph.nodes[n["D"]]["reward"] = 4.0  # gain at the depot only: take off and scan
    walk, reward, _ = closed_uav_tour(_context(prm, "uav-only"), n["D"])
    assert (walk, reward) == ((n["D"],), 4.0)


def test_plan_uav_only_flies_from_the_charger() -> None:
    prm, n = _star()
    g = _node(prm, UGV, 0, 0)
    prm.projection[n["D"]] = g
    plan = plan_uav_only(_context(prm, "uav-only", depot=Pair(g, n["D"])))
    assert plan.kind == "uav-only"
    assert plan.uav_depot == Pair(g, n["D"])
    assert plan.planned_uav_gain == pytest.approx(12.0)
    assert plan.uav_walk[0] == plan.uav_walk[-1] == n["D"]
    # A charger whose ground node left the roadmap keeps its air node only.
    plan = plan_uav_only(_context(prm, "uav-only", depot=Pair(999, n["D"])))
    assert plan.uav_depot == Pair(None, n["D"])
    assert plan_uav_only(_context(prm, "uav-only")).kind == "idle"


def _team() -> tuple[DualLayerPRM, dict[str, int]]:
    """UGV at G0 below A0; G1 (1 m along the road) below A1 (reward 5) with X (2 m from A1,
    reward 3); G2 off the road below A2 (reward 50), which the UGV cannot reach."""
    prm = DualLayerPRM(uav=TEST_UAV)
    n = {"G0": _node(prm, UGV, 0, 0), "G1": _node(prm, UGV, 1, 0), "G2": _node(prm, UGV, 0, 8)}
    n["A0"] = _node(prm, UAV, 0, 0)
    n["A1"] = _node(prm, UAV, 1, 0, 5.0)
    n["X"] = _node(prm, UAV, 1, 2, 3.0)
    n["A2"] = _node(prm, UAV, 0, 8, 50.0)
    _edge(prm, UGV, n["G0"], n["G1"])
    _edge(prm, UAV, n["A0"], n["A1"])
    _edge(prm, UAV, n["A1"], n["X"])
    for i in "012":
        prm.projection[n[f"A{i}"]] = n[f"G{i}"]
    return prm, n


def test_plan_terra_drives_to_the_best_reachable_release_point() -> None:
    prm, n = _team()
    m = _context(prm, "terra", ugv_node=n["G0"], uav_node=n["A0"], cands=(n["A2"], n["A1"]))
    plan = plan_terra(m)
    assert plan.kind == "terra" and plan.sequential
    assert plan.ugv_walk == (n["G0"], n["G1"])  # not to G2: unreachable despite gain 50
    assert plan.release == plan.collect == plan.uav_depot == Pair(n["G1"], n["A1"])
    assert plan.uav_walk == (n["A1"], n["X"], n["A1"])
    assert plan.planned_uav_gain == pytest.approx(8.0)
    assert plan.info["release_gain"] == pytest.approx(5.0)
    assert m.refreshed == 0


def test_plan_terra_falls_back_when_no_candidate_is_reachable() -> None:
    prm, n = _team()
    m = _context(prm, "terra", ugv_node=n["G0"], uav_node=n["A0"], cands=(n["A2"],))
    plan = plan_terra(m)
    assert plan.kind == "fallback"
    assert m.refreshed == 1  # the fallback reads ground gains
    assert plan.uav_walk == ()
    assert plan.ugv_walk[0] == n["G0"]


def test_reposition_goes_to_the_nearest_ground_node_with_an_air_node() -> None:
    prm, n = _team()
    del prm.projection[n["A0"]]
    plan = plan_ours(_context(prm, "ours", ugv_node=n["G0"], uav_node=None))
    assert plan.kind == "reposition"
    assert plan.ugv_walk == (n["G0"], n["G1"])
    assert plan.info["target"] == n["G1"]
    assert reposition_plan(_context(prm, "ours", ugv_node=None)).kind == "idle"


def test_plan_ours_collects_the_uav_where_the_ugv_can_meet_it() -> None:
    prm, n = _team()
    m = _context(prm, "ours", ugv_node=n["G0"], uav_node=n["A0"], cands=(n["A1"], n["A2"]))
    plan = plan_ours(m)
    assert plan.kind == "coupled"
    assert plan.release == Pair(n["G0"], n["A0"])
    # A2 is unreachable for the UGV; at A1 the UAV has flown past X and the UGV waits at G1.
    assert plan.collect == Pair(n["G1"], n["A1"])
    assert plan.uav_walk[0] == n["A0"] and plan.uav_walk[-1] == n["A1"]
    assert n["X"] in plan.uav_walk
    assert plan.ugv_walk == (n["G0"], n["G1"])
    assert plan.planned_uav_gain == pytest.approx(8.0)
    assert plan.info["candidates"] == 2
    assert m.seeds == [0]  # one solver seed drawn per plan
