"""Execution model of a tour: robots follow roadmap walks at constant average speed.

A walk on a roadmap layer becomes a list of timed sensing poses: one at every visited node
and one every ``spacing_m`` (about 0.5 m) along each edge. The UAV looks along its direction
of travel between nodes and turns to the node's best yaw (node attribute ``best_yaw``) at a
node; the UGV's LiDAR is omnidirectional, so its yaw is irrelevant. The average speeds of the
paper's Table I already include the slow-downs at viewpoints, so time is length / speed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np

__all__ = [
    "SensingEvent",
    "TourMotion",
    "merge_events",
    "tour_motion",
    "walk_events",
    "walk_length",
]

LENGTH = "length"


@dataclass(frozen=True)
class SensingEvent:
    """One sensor reading of one robot at time ``t_s`` (seconds from the tour start)."""

    t_s: float
    robot: str
    position: tuple[float, float, float]
    yaw: float
    node: Hashable | None = None


def walk_length(graph: nx.Graph, walk: Sequence[Hashable]) -> float:
    """Length of ``walk`` along the edges of ``graph`` (edge attribute ``length``).

    Raises ``KeyError`` naming the pair when two consecutive nodes share no edge.
    """
    total = 0.0
    for u, v in itertools.pairwise(walk):
        if u == v:
            continue
        if not graph.has_edge(u, v):
            raise KeyError(f"no roadmap edge ({u!r}, {v!r})")
        total += float(graph.edges[u, v][LENGTH])
    return total


def _pos(graph: nx.Graph, node: Hashable) -> np.ndarray:
    return np.asarray(graph.nodes[node]["pos"], dtype=float)


def walk_events(
    graph: nx.Graph,
    walk: Sequence[Hashable],
    *,
    robot: str,
    speed_mps: float,
    spacing_m: float = 0.5,
    t0_s: float = 0.0,
) -> list[SensingEvent]:
    """Timed sensing poses of a robot following ``walk`` on ``graph``.

    The first node is sensed at ``t0_s``; intermediate poses are spaced evenly along each edge
    with at most ``spacing_m`` between them; every node of the walk is sensed on arrival.
    Time advances by edge ``length`` / ``speed_mps``.
    """
    if speed_mps <= 0:
        raise ValueError("speed_mps must be > 0")
    if spacing_m <= 0:
        raise ValueError("spacing_m must be > 0")
    if not walk:
        return []

    def node_event(t: float, node: Hashable) -> SensingEvent:
        p = _pos(graph, node)
        yaw = float(graph.nodes[node].get("best_yaw", 0.0) or 0.0)
        return SensingEvent(t, robot, (float(p[0]), float(p[1]), float(p[2])), yaw, node)

    events = [node_event(t0_s, walk[0])]
    t = t0_s
    for u, v in itertools.pairwise(walk):
        if u == v:
            continue
        length = float(graph.edges[u, v][LENGTH])
        a, b = _pos(graph, u), _pos(graph, v)
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        pieces = max(1, math.ceil(length / spacing_m - 1e-9))
        for j in range(1, pieces):
            f = j / pieces
            p = a + f * (b - a)
            events.append(
                SensingEvent(
                    t + f * length / speed_mps,
                    robot,
                    (float(p[0]), float(p[1]), float(p[2])),
                    heading,
                )
            )
        t += length / speed_mps
        events.append(node_event(t, v))
    return events


def merge_events(*streams: Sequence[SensingEvent]) -> list[SensingEvent]:
    """Events of several robots in time order (stable: equal times keep stream order)."""
    merged = [e for s in streams for e in s]
    order = sorted(range(len(merged)), key=lambda i: merged[i].t_s)
    return [merged[i] for i in order]


@dataclass(frozen=True)
class TourMotion:
    """Both walks of a planned tour turned into lengths, travel times and sensing events.

    ``sequential`` tours (TERRA) start the UAV when the UGV arrives; otherwise both robots
    start together. ``duration_s`` is the active time the tour adds to the mission.
    """

    uav_walk: tuple[Hashable, ...]
    ugv_walk: tuple[Hashable, ...]
    uav_length_m: float
    ugv_length_m: float
    uav_time_s: float
    ugv_time_s: float
    uav_events: list[SensingEvent]
    ugv_events: list[SensingEvent]
    duration_s: float

    @property
    def moved(self) -> bool:
        """True when either robot travelled."""
        return self.uav_length_m > 0 or self.ugv_length_m > 0

    def events(self) -> list[SensingEvent]:
        """Every sensing event of the tour, in time order (UGV first on equal times)."""
        return merge_events(self.ugv_events, self.uav_events)


def tour_motion(
    uav_graph: nx.Graph,
    ugv_graph: nx.Graph,
    uav_walk: Sequence[Hashable],
    ugv_walk: Sequence[Hashable],
    *,
    uav_speed_mps: float,
    ugv_speed_mps: float,
    spacing_m: float,
    sequential: bool,
) -> TourMotion:
    """Lengths, times and sensing events of one tour (see :class:`TourMotion`)."""
    uav_walk, ugv_walk = tuple(uav_walk), tuple(ugv_walk)
    uav_len = walk_length(uav_graph, uav_walk) if len(uav_walk) > 1 else 0.0
    ugv_len = walk_length(ugv_graph, ugv_walk) if len(ugv_walk) > 1 else 0.0
    t_ugv = ugv_len / ugv_speed_mps
    t_uav = uav_len / uav_speed_mps
    ugv_events = walk_events(
        ugv_graph, ugv_walk, robot="ugv", speed_mps=ugv_speed_mps, spacing_m=spacing_m
    )
    uav_events = walk_events(
        uav_graph,
        uav_walk,
        robot="uav",
        speed_mps=uav_speed_mps,
        spacing_m=spacing_m,
        t0_s=t_ugv if sequential else 0.0,
    )
    duration = max(t_ugv + t_uav, 0.0) if sequential else max(t_ugv, t_uav)
    return TourMotion(
        uav_walk, ugv_walk, uav_len, ugv_len, t_uav, t_ugv, uav_events, ugv_events, duration
    )
