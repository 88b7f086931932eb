"""Rendezvous edges between the layers (Algorithm 1, lines 17-21; Algorithm 3, line 13).

:func:`project_air_nodes` adds π(ξ^uav) for air nodes without a rendezvous edge (a new
ground node, or an existing one within ``merge_radius_m`` when the column to it is free);
:func:`air_above` finds or adds the air node a UAV takes off to from a ground node.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.roadmap.changes import ChangeIndex
from eace_opt.roadmap.connect import connect
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.roadmap.layers import UAV, UGV, NodeId, RoadmapLayers
from eace_opt.roadmap.projection import project_to_ground

__all__ = ["air_above", "air_nodes_to_project", "project_air_nodes"]


def air_nodes_to_project(
    layers: RoadmapLayers,
    geometry: RobotGeometry,
    newly_free: ChangeIndex | None,
    new_air: Sequence[NodeId],
    projection_radius_m: float,
) -> list[NodeId]:
    """Air nodes without a rendezvous edge that are worth projecting (again).

    All of them on a fresh map; otherwise the new ones, those whose ground node was pruned,
    and those near newly free space (where a projection may now succeed). Clears the
    re-projection marks.
    """
    unprojected = [a for a in layers.uav_graph.nodes if a not in layers.projection]
    marked = layers.take_reproject()
    if newly_free is None:
        return unprojected
    fresh = set(new_air) | marked
    ids = np.array(unprojected, dtype=np.int64)
    if len(ids) == 0:
        return unprojected
    pos = np.array([layers.uav_graph.nodes[int(a)]["pos"] for a in ids])
    reach = geometry.air_z_max + projection_radius_m + geometry.ugv_half[0]
    near = newly_free.near(pos, reach)
    return [int(a) for a, k in zip(ids, near, strict=True) if k or a in fresh]


def project_air_nodes(
    layers: RoadmapLayers,
    geometry: RobotGeometry,
    occ: OccupancyMap,
    air_nodes: Sequence[NodeId],
    rings: list[np.ndarray],
    merge_radius_m: float,
) -> tuple[list[tuple[NodeId, NodeId]], list[NodeId]]:
    """Lines 17-21: π of each air node, added with its rendezvous edge when valid.

    A projection within ``merge_radius_m`` of a ground node reuses that node if the
    column to it is free (stacked air nodes share one ground node). Returns the new
    rendezvous edges ``(air, ground)`` and the new ground nodes.
    """
    if not air_nodes:
        return [], []
    air = np.array([layers.uav_graph.nodes[a]["pos"] for a in air_nodes], dtype=float)
    ground, ok = project_to_ground(geometry, occ, air, rings)
    g_ids, g_pos = layers.positions(UGV)
    tree = cKDTree(g_pos) if len(g_ids) else None
    r = merge_radius_m
    rendezvous: list[tuple[NodeId, NodeId]] = []
    new_ids: list[NodeId] = []
    new_pos: list[np.ndarray] = []
    reuse: list[tuple[NodeId, NodeId, np.ndarray]] = []
    for i in np.flatnonzero(ok):
        a = int(air_nodes[int(i)])
        gid: NodeId | None = None
        if tree is not None:
            d, j = tree.query(ground[i])
            if d <= r:
                gid = int(g_ids[j])
        if gid is None and new_pos:
            d_new = np.linalg.norm(np.asarray(new_pos) - ground[i], axis=1)
            if d_new.min() <= r:
                gid = new_ids[int(np.argmin(d_new))]
        if gid is None:
            (gid,) = layers.add_nodes(UGV, ground[i][None])
            new_ids.append(gid)
            new_pos.append(ground[i])
            layers.projection[a] = gid
            rendezvous.append((a, gid))
        else:
            reuse.append((a, gid, ground[i]))
    if reuse:
        a_pos = np.array([layers.uav_graph.nodes[a]["pos"] for a, _, _ in reuse])
        g_pos2 = np.array([layers.ugv_graph.nodes[gid]["pos"] for _, gid, _ in reuse])
        col = geometry.column_free(occ, a_pos, g_pos2)
        for (a, gid, own), c in zip(reuse, col, strict=True):
            if not c:
                (gid,) = layers.add_nodes(UGV, own[None])
                new_ids.append(gid)
            layers.projection[a] = gid
            rendezvous.append((a, gid))
    return rendezvous, new_ids


def air_above(
    layers: RoadmapLayers,
    geometry: RobotGeometry,
    occ: OccupancyMap,
    ground_node: NodeId,
    *,
    merge_radius_m: float,
    k_connect: int,
    d_max_m: float,
) -> NodeId | None:
    """Aerial projection of a ground node at take-off height (Algorithm 3, line 13).

    Returns an air node whose projection is ``ground_node``: an existing one (the closest
    in height), a free unprojected air node within ``merge_radius_m`` of the take-off point,
    or a new node at take-off height straight above (added with its rendezvous edge and its
    UAV edges) when its body box and the take-off column are free; None otherwise.
    """
    g = int(ground_node)
    if g not in layers.ugv_graph:
        raise KeyError(f"ground node {g!r} is not in the UGV layer")
    existing = layers.air_over(g)
    if existing:
        gpos = layers.ugv_graph.nodes[g]["pos"]
        return min(existing, key=lambda a: abs(layers.uav_graph.nodes[a]["pos"][2] - gpos[2]))
    gpos = np.asarray(layers.ugv_graph.nodes[g]["pos"], dtype=float)
    target = np.array([gpos[0], gpos[1], geometry.takeoff_z])
    near = layers.nearest_air(target)
    if near is not None and near not in layers.projection:
        npos = np.asarray(layers.uav_graph.nodes[near]["pos"], dtype=float)
        if np.linalg.norm(npos - target) <= merge_radius_m and bool(
            geometry.column_free(occ, npos[None], gpos[None])[0]
        ):
            layers.projection[near] = g
            return near
    if not (
        geometry.air_free(occ, target[None])[0]
        and geometry.column_free(occ, target[None], gpos[None])[0]
    ):
        return None
    (a,) = layers.add_nodes(UAV, target[None])
    layers.projection[a] = g
    connect(layers, UAV, occ, [a], geometry, k_connect=k_connect, d_max_m=d_max_m)
    return a
