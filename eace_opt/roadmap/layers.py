"""The two roadmap layers and the rendezvous edges between them, with their queries.

:class:`RoadmapLayers` holds the UAV graph ``G_uav``, the UGV graph ``G_ugv`` and the
projection π (air node -> ground node, the rendezvous edges ``E_rnd``). It hands out node
ids (integers, unique across both layers), adds and removes nodes, and answers the
position and nearest-node queries the sampling, connection and rendezvous steps of
:class:`~eace_opt.roadmap.prm.DualLayerPRM` share.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Sequence

import networkx as nx
import numpy as np
from scipy.spatial import cKDTree

from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.roadmap.changes import ChangeIndex

__all__ = ["UAV", "UGV", "NodeId", "RoadmapLayers", "as_node_id", "as_point"]

UAV = "uav"
UGV = "ugv"

NodeId = int
"""A roadmap node id: an integer, unique across both layers."""


def as_node_id(node: Hashable) -> NodeId:
    """``node`` as a roadmap node id; a node id from a coupled instance or result (typed
    ``Hashable`` there) must be an integer to name a roadmap node."""
    if isinstance(node, int | np.integer) and not isinstance(node, bool):
        return int(node)
    raise TypeError(f"roadmap node ids are integers, got {node!r}")


def as_point(p: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    """``p`` as a finite ``(3,)`` float array; ValueError naming ``name`` otherwise."""
    arr = np.asarray(p, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise ValueError(f"{name} must be a finite (x, y, z) point, got {p!r}")
    return arr


class RoadmapLayers:
    """Air and ground graphs, π, node ids and per-layer nearest-node trees."""

    def __init__(self) -> None:
        self.uav_graph: nx.Graph = nx.Graph()
        self.ugv_graph: nx.Graph = nx.Graph()
        self.projection: dict[NodeId, NodeId] = {}
        self._next_id = 0
        self._reproject: set[NodeId] = set()
        self._trees: dict[str, tuple[np.ndarray, cKDTree] | None] = {}

    def graph(self, layer: str) -> nx.Graph:
        """The layer graph, ``"uav"`` or ``"ugv"``."""
        if layer == UAV:
            return self.uav_graph
        if layer == UGV:
            return self.ugv_graph
        raise ValueError(f"layer must be 'uav' or 'ugv', got {layer!r}")

    def positions(self, layer: str) -> tuple[np.ndarray, np.ndarray]:
        """``(ids (N,), positions (N, 3))`` of a layer, in insertion order."""
        g = self.graph(layer)
        ids = np.fromiter(g.nodes, dtype=np.int64, count=g.number_of_nodes())
        if len(ids) == 0:
            return ids, np.zeros((0, 3))
        return ids, np.array([g.nodes[int(u)]["pos"] for u in ids], dtype=float)

    def nearest_air(self, pos: Sequence[float] | np.ndarray) -> NodeId | None:
        """The air node nearest to ``pos`` (None when the layer is empty)."""
        return self._nearest(UAV, pos)

    def nearest_ground(self, pos: Sequence[float] | np.ndarray) -> NodeId | None:
        """The ground node nearest to ``pos`` (None when the layer is empty)."""
        return self._nearest(UGV, pos)

    def ground_of(self, air: Hashable) -> NodeId | None:
        """π(air) when the rendezvous edge exists (None too for an id that is no integer,
        such as a node of another graph)."""
        if isinstance(air, int | np.integer) and not isinstance(air, bool):
            return self.projection.get(int(air))
        return None

    def air_over(self, ground: NodeId) -> list[NodeId]:
        """Air nodes whose projection is ``ground``."""
        return [a for a, g in self.projection.items() if g == ground]

    def nodes_near(
        self, layer: str, occ: OccupancyMap, changed: np.ndarray, reach_m: float
    ) -> np.ndarray:
        """Ids of ``layer`` nodes within ``reach_m`` (box) of voxels ``changed`` (flat indices).

        The nodes whose information gain a map update can have changed when ``reach_m`` is
        the sensor range (UpdateInfoGain); conservative, it may return a few more.
        """
        ids, pos = self.positions(layer)
        flat = np.asarray(changed, dtype=np.int64).reshape(-1)
        if len(ids) == 0 or len(flat) == 0:
            return ids[:0]
        mask = np.zeros(tuple(occ.shape), dtype=bool)
        mask.reshape(-1)[flat] = True
        index = ChangeIndex(mask, np.asarray(occ.origin, dtype=float), float(occ.resolution))
        return ids[index.near(pos, reach_m)]

    def add_nodes(self, layer: str, positions: np.ndarray) -> list[NodeId]:
        """Add nodes at ``positions`` (``(N, 3)``) with zero reward and yaw; their new ids."""
        g = self.graph(layer)
        ids = []
        for pos in np.asarray(positions, dtype=float).reshape(-1, 3):
            u = self._next_id
            self._next_id += 1
            g.add_node(u, pos=pos.copy(), reward=0.0, best_yaw=0.0)
            ids.append(u)
        if ids:
            self._trees.pop(layer, None)
        return ids

    def remove_nodes(self, layer: str, nodes: Iterable[NodeId]) -> None:
        """Remove nodes with their rendezvous edges; air nodes that lose their ground node
        are marked to be projected again."""
        g = self.graph(layer)
        nodes = list(nodes)
        g.remove_nodes_from(nodes)
        gone = set(nodes)
        if layer == UAV:
            for a in gone & self.projection.keys():
                del self.projection[a]
        else:
            for a in [a for a, gg in self.projection.items() if gg in gone]:
                del self.projection[a]
                self._reproject.add(a)
        if nodes:
            self._trees.pop(layer, None)

    def drop_rendezvous(self, air: NodeId) -> None:
        """Remove the rendezvous edge of ``air`` and mark it to be projected again."""
        del self.projection[air]
        self._reproject.add(air)

    def take_reproject(self) -> set[NodeId]:
        """Air nodes marked to be projected again (the mark is cleared)."""
        marked = set(self._reproject)
        self._reproject.clear()
        return marked

    def _nearest(self, layer: str, pos: Sequence[float] | np.ndarray) -> NodeId | None:
        if layer not in self._trees:
            ids, pts = self.positions(layer)
            self._trees[layer] = (ids, cKDTree(pts)) if len(ids) else None
        entry = self._trees[layer]
        if entry is None:
            return None
        ids, tree = entry
        _, i = tree.query(as_point(pos, "pos"))
        return int(ids[int(i)])
