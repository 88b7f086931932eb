"""Edges of one roadmap layer (Algorithm 1, lines 16 and 35).

New nodes (and old nodes near newly free space, so edges blocked by unknown space appear
once it is mapped) are joined to their k nearest neighbours within ``d_max`` when the
robot's swept body along the segment is free.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.roadmap.changes import ChangeIndex
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.roadmap.layers import UAV, NodeId, RoadmapLayers

__all__ = ["connect", "to_connect"]


def to_connect(
    layers: RoadmapLayers,
    layer: str,
    new: Sequence[NodeId],
    newly_free: ChangeIndex | None,
    d_max_m: float,
) -> list[NodeId]:
    """New nodes plus old nodes within ``d_max`` of newly free space (all on a fresh map)."""
    ids, pos = layers.positions(layer)
    if newly_free is None:
        return [int(u) for u in ids]
    return newly_free.near_or_kept(ids, pos, d_max_m, set(new))


def connect(
    layers: RoadmapLayers,
    layer: str,
    occ: OccupancyMap,
    nodes: Sequence[NodeId],
    geometry: RobotGeometry,
    *,
    k_connect: int,
    d_max_m: float,
) -> int:
    """Edges from ``nodes`` to their ``k_connect`` nearest within ``d_max_m``, if free.

    Returns the number of edges added; existing edges are not checked again.
    """
    g = layers.graph(layer)
    if not nodes or g.number_of_nodes() < 2:
        return 0
    ids, pos = layers.positions(layer)
    index = {int(u): i for i, u in enumerate(ids)}
    tree = cKDTree(pos)
    q = np.array([index[int(u)] for u in nodes])
    k = min(k_connect + 1, len(ids))
    dist, nb = tree.query(pos[q], k=k, distance_upper_bound=d_max_m)
    dist, nb = dist.reshape(len(q), k), nb.reshape(len(q), k)
    src = np.repeat(q, k)
    dst = nb.ravel()
    ok = (dst < len(ids)) & (dst != src) & np.isfinite(dist.ravel())
    a, b = np.minimum(src[ok], dst[ok]), np.maximum(src[ok], dst[ok])
    pairs = np.unique(np.column_stack([a, b]), axis=0) if len(a) else np.zeros((0, 2), int)
    pairs = np.array(
        [(i, j) for i, j in pairs if not g.has_edge(int(ids[i]), int(ids[j]))], dtype=int
    ).reshape(-1, 2)
    if len(pairs) == 0:
        return 0
    check = geometry.air_segments_free if layer == UAV else geometry.ground_segments_free
    free = check(occ, pos[pairs[:, 0]], pos[pairs[:, 1]])
    added = 0
    for (i, j), f in zip(pairs, free, strict=True):
        if f:
            length = float(np.linalg.norm(pos[i] - pos[j]))
            g.add_edge(int(ids[i]), int(ids[j]), length=length)
            added += 1
    return added
