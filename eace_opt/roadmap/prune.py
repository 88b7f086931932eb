"""Drop what the map now shows blocked: nodes, edges and rendezvous edges.

Only a voxel that went from free to occupied can invalidate anything, so only nodes and
edges near such voxels are checked again (everything on the first update, or after a
load). The voxels that became free are returned too: connection and projection retry
only near them.
"""

from __future__ import annotations

import numpy as np

from eace_opt.mapping.occupancy import FREE, OCCUPIED, OccupancyMap
from eace_opt.roadmap.changes import ChangeIndex
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.roadmap.layers import UAV, UGV, NodeId, RoadmapLayers

__all__ = ["free_snapshot", "prune_blocked"]


def free_snapshot(occ: OccupancyMap) -> np.ndarray:
    """Boolean grid of the map's FREE voxels (read without invalidating its query caches)."""
    return _grid(occ) == FREE


def prune_blocked(
    layers: RoadmapLayers,
    geometry: RobotGeometry,
    occ: OccupancyMap,
    free_prev: np.ndarray | None,
    d_max_m: float,
) -> tuple[ChangeIndex | None, list[NodeId], int]:
    """Remove blocked nodes, edges and rendezvous edges of ``layers``.

    ``free_prev`` is the :func:`free_snapshot` of the previous update (None: check all).
    Returns the index of newly free voxels (None when there is no earlier snapshot), the
    removed node ids and the number of removed edges.
    """
    grid = _grid(occ)
    newly_free: ChangeIndex | None = None
    newly_occ: ChangeIndex | None = None
    if free_prev is not None and free_prev.shape == grid.shape:
        corner = np.asarray(occ.origin, dtype=float)
        newly_free = ChangeIndex((grid == FREE) & ~free_prev, corner, occ.resolution)
        newly_occ = ChangeIndex((grid == OCCUPIED) & free_prev, corner, occ.resolution)
        if not newly_occ.any:
            return newly_free, [], 0
    removed: list[NodeId] = []
    removed_edges = 0
    for layer in (UAV, UGV):
        removed_edges += _prune_layer(layers, layer, geometry, occ, newly_occ, d_max_m, removed)
    pairs = list(layers.projection.items())
    if pairs:
        a_pos = np.array([layers.uav_graph.nodes[a]["pos"] for a, _ in pairs])
        g_pos = np.array([layers.ugv_graph.nodes[gid]["pos"] for _, gid in pairs])
        for (a, _), c in zip(pairs, geometry.column_free(occ, a_pos, g_pos), strict=True):
            if not c:
                layers.drop_rendezvous(a)
    return newly_free, removed, removed_edges


def _prune_layer(
    layers: RoadmapLayers,
    layer: str,
    geom: RobotGeometry,
    occ: OccupancyMap,
    newly_occ: ChangeIndex | None,
    d_max_m: float,
    removed: list[NodeId],
) -> int:
    """Prune one layer; appends its removed nodes to ``removed``, returns removed edges."""
    g = layers.graph(layer)
    ids, pos = layers.positions(layer)
    if len(ids) == 0:
        return 0
    half = max(geom.uav_half) if layer == UAV else max(geom.ugv_half) + geom.resolution
    node_check = geom.air_free if layer == UAV else geom.ground_free
    edge_check = geom.air_segments_free if layer == UAV else geom.ground_segments_free
    if newly_occ is None:
        touched = np.ones(len(ids), dtype=bool)
        edge_touched = touched
    else:
        touched = newly_occ.near(pos, half)
        edge_touched = newly_occ.near(pos, d_max_m + half)
    if touched.any():
        bad = [int(u) for u in ids[touched][~node_check(occ, pos[touched])]]
        layers.remove_nodes(layer, bad)
        removed += bad
    near = {int(u) for u in ids[edge_touched]} - set(removed)
    edges = [(u, v) for u, v in g.edges if u in near or v in near]
    if not edges:
        return 0
    a = np.array([g.nodes[u]["pos"] for u, _ in edges])
    b = np.array([g.nodes[v]["pos"] for _, v in edges])
    drop = [e for e, f in zip(edges, edge_check(occ, a, b), strict=True) if not f]
    g.remove_edges_from(drop)
    return len(drop)


def _grid(occ: OccupancyMap) -> np.ndarray:
    """The map's state array without invalidating its query caches."""
    view = getattr(occ, "grid_view", None)
    return np.asarray(view if view is not None else occ.grid)
