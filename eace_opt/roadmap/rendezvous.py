"""Rendezvous edges between the layers (Algorithm 1, lines 17-21; Algorithm 3, line 13).

:func:`project_air_nodes` adds π(ξ^uav) for air nodes without a rendezvous edge (a new
ground node, or an existing one within ``merge_radius_m`` when the column to it is free);
:func:`air_above` finds or adds the air node a UAV takes off to from a ground node.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from eace_opt.mapping.occupancy import FREE, UNKNOWN, OccupancyMap
from eace_opt.roadmap.changes import ChangeIndex
from eace_opt.roadmap.connect import connect
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.roadmap.layers import UAV, UGV, NodeId, RoadmapLayers
from eace_opt.roadmap.projection import project_to_ground

__all__ = [
    "air_above",
    "air_nodes_to_project",
    "anchor_exits",
    "clear_rendezvous_volume",
    "place_anchor",
    "project_air_nodes",
    "rendezvous_volume",
]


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
    return newly_free.near_or_kept(ids, pos, reach, fresh)


def project_air_nodes(
    layers: RoadmapLayers,
    geometry: RobotGeometry,
    occ: OccupancyMap,
    air_nodes: Sequence[NodeId],
    rings: list[np.ndarray],
    merge_radius_m: float,
    projection_radius_m: float,
) -> tuple[list[tuple[NodeId, NodeId]], list[NodeId]]:
    """Lines 17-21: π of each air node, added with its rendezvous edge when valid.

    A projection within ``merge_radius_m`` of a ground node reuses that node if the
    column to it is free (stacked air nodes share one ground node) and the node lies within
    ``projection_radius_m`` of the air node horizontally, as π itself does (so the UAV
    takes off and lands within that radius of the UGV). Returns the new rendezvous edges
    ``(air, ground)`` and the new ground nodes.
    """
    if not air_nodes:
        return [], []
    air = np.array([layers.uav_graph.nodes[a]["pos"] for a in air_nodes], dtype=float)
    ground, ok = project_to_ground(geometry, occ, air, rings)
    g_ids, g_pos = layers.positions(UGV)
    tree = cKDTree(g_pos) if len(g_ids) else None
    r = merge_radius_m
    reach = projection_radius_m + 1e-9
    rendezvous: list[tuple[NodeId, NodeId]] = []
    new_ids: list[NodeId] = []
    new_pos: list[np.ndarray] = []
    reuse: list[tuple[NodeId, NodeId, np.ndarray]] = []
    for i in np.flatnonzero(ok):
        a = int(air_nodes[int(i)])
        gid: NodeId | None = None
        if tree is not None:
            d, j = tree.query(ground[i])
            if d <= r and np.hypot(*(g_pos[j, :2] - air[i, :2])) <= reach:
                gid = int(g_ids[j])
        if gid is None and new_pos:
            d_new = np.linalg.norm(np.asarray(new_pos) - ground[i], axis=1)
            k = int(np.argmin(d_new))
            if d_new[k] <= r and np.hypot(*(new_pos[k][:2] - air[i, :2])) <= reach:
                gid = new_ids[k]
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


def rendezvous_volume(
    geometry: RobotGeometry, air: Sequence[float] | np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The boxes ``(lo (2, 3), hi (2, 3))`` a team occupies at the pair below ``air``: the
    UGV body (or a charger of its size) at the ground pose, and the UAV body swept from its
    landing pose on top up to ``air`` (the take-off column)."""
    a = np.asarray(air, dtype=float).reshape(3)
    ground = np.array([a[0], a[1], geometry.ground_z])
    body = np.array([a[0], a[1], geometry.ugv_body_z])
    low = geometry.landing_pose(ground)[0]
    ugv_h, uav_h = np.asarray(geometry.ugv_half), np.asarray(geometry.uav_half)
    lo = np.array([body - ugv_h, np.minimum(low, a) - uav_h])
    hi = np.array([body + ugv_h, np.maximum(low, a) + uav_h])
    return lo, hi


def clear_rendezvous_volume(
    occ: OccupancyMap, geometry: RobotGeometry, air: Sequence[float] | np.ndarray
) -> np.ndarray:
    """Mark UNKNOWN voxels of :func:`rendezvous_volume` FREE: the robots stand and take off
    there, so that space is free though no sensor saw it (the UAV's camera looks away from
    its own take-off column). OCCUPIED voxels stay. Returns the flat indices changed, every
    voxel the roadmap's box checks would touch for the two bodies and the column."""
    lo, hi = rendezvous_volume(geometry, air)
    origin = np.asarray(occ.origin, dtype=float)
    res = float(occ.resolution)
    shape = np.asarray(occ.shape)
    grid = occ.grid_view
    flat: list[np.ndarray] = []
    for b_lo, b_hi in zip(lo, hi, strict=True):
        i0 = np.clip(np.floor((b_lo - origin) / res + 1e-7).astype(np.int64), 0, shape)
        i1 = np.clip(np.ceil((b_hi - origin) / res - 1e-7).astype(np.int64), 0, shape)
        axes = [np.arange(i0[k], max(i1[k], i0[k])) for k in range(3)]
        idx = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        unknown = grid[idx[:, 0], idx[:, 1], idx[:, 2]] == UNKNOWN
        flat.append(np.ravel_multi_index(tuple(idx[unknown].T), tuple(shape)))
    changed = np.unique(np.concatenate(flat)).astype(np.int64)
    if changed.size:
        occ.set_states(changed, int(FREE))
    return changed


def place_anchor(
    layers: RoadmapLayers,
    geometry: RobotGeometry,
    occ: OccupancyMap,
    air: np.ndarray,
) -> tuple[NodeId | None, NodeId | None]:
    """The rendezvous pair at an anchor: a ground node at ``air``'s ``(x, y)`` and the air
    node ``air`` straight above it, with their rendezvous edge; ``(ground, air)`` ids.

    Nodes already there (within 1e-6 m) are kept; missing ones are added when the map shows
    them free (the air node also needs a free take-off column), so either id may be None.
    Edges are left to the layers' connection step.
    """
    gpos = np.array([air[0], air[1], geometry.ground_z])
    g = _node_at(layers, UGV, gpos)
    if g is None and bool(geometry.ground_free(occ, gpos[None])[0]):
        (g,) = layers.add_nodes(UGV, gpos[None])
    if g is None:
        return None, None
    over = [a for a in layers.air_over(g) if _close(layers, a, air)]
    if over:
        return g, over[0]
    a_id = _node_at(layers, UAV, air)
    if a_id is None and not geometry.air_free(occ, air[None])[0]:
        return g, None
    if not geometry.column_free(occ, air[None], gpos[None])[0]:
        return g, None
    if a_id is None:
        (a_id,) = layers.add_nodes(UAV, air[None])
    layers.projection[a_id] = g
    return g, a_id


def _node_at(layers: RoadmapLayers, layer: str, pos: np.ndarray) -> NodeId | None:
    near = layers.nearest_air(pos) if layer == UAV else layers.nearest_ground(pos)
    if near is None:
        return None
    return near if _close(layers, near, pos, layer) else None


def _close(layers: RoadmapLayers, node: NodeId, pos: np.ndarray, layer: str = UAV) -> bool:
    p = layers.graph(layer).nodes[node]["pos"]
    return bool(np.linalg.norm(np.asarray(p, dtype=float) - pos) <= 1e-6)


def anchor_exits(
    layers: RoadmapLayers,
    geometry: RobotGeometry,
    occ: OccupancyMap,
    anchor: NodeId,
    radius_m: float,
    directions: int = 8,
) -> list[NodeId]:
    """Air nodes on a level ring of ``radius_m`` around ``anchor`` when it has no UAV edge.

    A camera that scanned from the anchor leaves cones above and below itself unknown, so
    only level edges leave its take-off column through known-free space; sampled nodes at
    other heights cannot join it until the cones are mapped. Each ring position whose body
    box and level segment from the anchor are free, and that lies at least ``radius_m / 2``
    from every other air node, is added with its edge to the anchor. Returns the new ids.
    """
    g = layers.uav_graph
    if g.degree(anchor) > 0:
        return []
    centre = np.asarray(g.nodes[anchor]["pos"], dtype=float)
    ang = 2 * np.pi * np.arange(directions) / directions
    ring = centre + radius_m * np.column_stack([np.cos(ang), np.sin(ang), np.zeros(directions)])
    ok = geometry.air_free(occ, ring)
    ok[ok] = geometry.air_segments_free(occ, np.repeat(centre[None], int(ok.sum()), 0), ring[ok])
    ids, pos = layers.positions(UAV)
    others = pos[ids != anchor]
    if len(others) and ok.any():
        d, _ = cKDTree(others).query(ring[ok])
        ok[ok] = d >= radius_m / 2
    new = layers.add_nodes(UAV, ring[ok])
    for u in new:
        g.add_edge(anchor, u, length=float(radius_m))
    return new
