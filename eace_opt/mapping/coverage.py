"""Coverage sets: the unknown voxels each roadmap node would observe, not only their number.

The gain of a node (:class:`~eace_opt.mapping.gain.GainModel`) counts the unknown voxels its
sensor sees; here the same visibility trees give the voxels themselves, as flat indices of
the occupancy map: for an air node the voxels of its best yaw bin (the bin
:meth:`GainModel.uav_gain` picks), for a ground node the LiDAR's voxels (on the 2 × 2 × 2
cells of the default coarse LiDAR tree, the unknown sub-voxels in view). The size of a set
is the node's gain, so a route's union of sets is the coverage-aware reward of the route
while the sum of the sizes is the paper's. :class:`CoverageCache` keeps the sets beside the
gains with the same recompute-near-changes rule.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from typing import Literal, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eace_opt.mapping.gain import Batch, GainModel
from eace_opt.mapping.gain_cache import GainCache
from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.mapping.visibility import visible_unknown

__all__ = ["CoverageCache", "visible_sets"]

Node = TypeVar("Node", bound=Hashable)

_EMPTY = np.zeros(0, dtype=np.int32)
_SUB = np.array([[(b >> 2) & 1, (b >> 1) & 1, b & 1] for b in range(8)], dtype=np.int64)


def visible_sets(
    model: GainModel, occ: OccupancyMap, positions: ArrayLike, layer: Literal["uav", "ugv"]
) -> tuple[NDArray[np.float64], NDArray[np.float64], list[NDArray[np.int32]]]:
    """``(gains, best_yaws, sets)`` of sensor positions ``(N, 3)`` of one layer.

    ``gains`` and ``best_yaws`` equal :meth:`GainModel.uav_gain` (the UGV's yaws are 0);
    ``sets[i]`` holds the sorted flat map indices of the unknown voxels node ``i`` sees at
    its best yaw, ``len(sets[i]) == gains[i]``.
    """
    p = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    n = len(p)
    gains = np.zeros(n)
    yaws = np.zeros(n)
    sets: list[NDArray[np.int32]] = [_EMPTY] * n
    if layer == "uav":
        tree, factor = model.tree("camera", occ.resolution), 1
    elif model.ugv_coarsen == 1:
        tree, factor = model.tree("lidar", occ.resolution), 1
    else:
        tree, factor = model._coarse_lidar_tree(occ.resolution), 2
    for b in model.batches(occ, p, tree, factor):
        V = visible_unknown(b.grid, b.tree, b.off, b.base)
        best = _best_bins(V, b.tree.members) if layer == "uav" else np.zeros(len(b.rows), int)
        for j, row in enumerate(b.rows):
            if factor == 1:
                mask = V[:, j] & b.tree.members[:, best[j]]
                s = _unpad(b, np.flatnonzero(mask), j, occ)
            else:
                s = _sub_voxels(b, V[:, j], j, occ)
            sets[row] = s
            gains[row] = float(len(s))
            yaws[row] = float(model.yaws[best[j]]) if len(s) else 0.0
    return gains, yaws, sets


def _best_bins(V: NDArray[np.bool_], members: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Per node the yaw bin :meth:`GainModel.uav_gain` picks (its own count, first on ties)."""
    if members.shape[1] == 1:
        return np.zeros(V.shape[1], dtype=np.int64)
    counts = (V.T.astype(np.float32) @ members.astype(np.float32)).astype(np.float64)
    return np.asarray(np.argmax(counts, axis=1), dtype=np.int64)


def _padded_cells(b: Batch, rows: NDArray[np.int64], j: int) -> NDArray[np.int64]:
    """Unpadded ``(k, 3)`` cell indices of tree rows seen from node ``j`` of the batch."""
    flat = b.off[rows] + b.base[j]
    ijk = np.stack(np.unravel_index(flat, b.grid.shape), axis=1)
    return ijk - b.grid.pad


def _unpad(b: Batch, rows: NDArray[np.int64], j: int, occ: OccupancyMap) -> NDArray[np.int32]:
    """Flat map indices of the (voxel-sized) tree rows seen from node ``j``."""
    ijk = _padded_cells(b, rows, j)
    flat = np.ravel_multi_index(tuple(ijk.T), occ.shape)
    return np.sort(flat).astype(np.int32)


def _sub_voxels(
    b: Batch, visible: NDArray[np.bool_], j: int, occ: OccupancyMap
) -> NDArray[np.int32]:
    """Flat map indices of the unknown sub-voxels in view in the visible cells of node ``j``
    (the voxels :func:`~eace_opt.mapping.visibility.count_visible_unknown` counts)."""
    assert b.grid.weights is not None and b.tree.submasks is not None
    rows = np.flatnonzero(visible)
    bits = b.grid.weights[b.off[rows] + b.base[j]].view(np.uint8)
    bits = bits & b.tree.submasks[rows, b.sub_id[j]]
    cells = _padded_cells(b, rows, j)
    has = (bits[:, None] >> np.arange(8, dtype=np.uint8)[None, :]) & 1
    ci, bi = np.nonzero(has)
    ijk = 2 * cells[ci] + _SUB[bi]
    flat = np.ravel_multi_index(tuple(ijk.T), occ.shape)
    return np.sort(flat).astype(np.int32)


class CoverageCache(GainCache[Node]):
    """A :class:`GainCache` that also keeps each node's coverage set (:func:`visible_sets`).

    The cached gains and yaws are those of the plain cache (the size of each set); a node's
    set is recomputed exactly when its gain is, since both change only when a voxel within
    sensor range of the node changes.
    """

    def __init__(self, model: GainModel, layer: Literal["uav", "ugv"]) -> None:
        super().__init__(model, layer)
        self._sets: dict[Node, NDArray[np.int32]] = {}

    def voxels(self, node: Node) -> NDArray[np.int32]:
        """Cached coverage set of ``node`` (KeyError when never computed)."""
        if node not in self._gain:
            raise KeyError(node)
        return self._sets.get(node, _EMPTY)

    def invalidate(self, nodes: Iterable[Node] | None = None) -> None:
        """Forget cached gains and sets (of ``nodes``, or all)."""
        todo = list(self._gain) if nodes is None else list(nodes)
        for n in todo:
            self._sets.pop(n, None)
        super().invalidate(todo)

    def _evaluate(
        self, occ: OccupancyMap, ids: list[Node], P: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        gains, yaws, sets = visible_sets(self.model, occ, P, self.layer)
        for n, s in zip(ids, sets, strict=True):
            if len(s):
                self._sets[n] = s
            else:
                self._sets.pop(n, None)
        return gains, yaws
