"""UpdateInfoGain: roadmap-node gains cached per layer, recomputed only near map changes.

Only new nodes, moved nodes and nodes within sensor range of voxels that changed since the
last update are recomputed; gains never grow while the map only gains information, so a
node at zero stays at zero.
"""

from __future__ import annotations

import math
import time
from collections.abc import Hashable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Generic, Literal, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from eace_opt.errors import InvalidParameterError
from eace_opt.mapping.gain import GainModel
from eace_opt.mapping.occupancy import OccupancyMap

__all__ = ["GainCache", "GainUpdate"]

Node = TypeVar("Node", bound=Hashable)
"""A node id of the cached layer (the roadmap uses integers)."""


@dataclass
class GainUpdate(Generic[Node]):
    """What one :meth:`GainCache.update` did: ids recomputed, ids dropped, seconds."""

    recomputed: list[Node] = field(default_factory=list)
    dropped: list[Node] = field(default_factory=list)
    seconds: float = 0.0


class GainCache(Generic[Node]):
    """Gains of roadmap nodes of one layer, recomputed only near newly mapped space.

    Parameters
    ----------
    model
        The gain model.
    layer
        ``"uav"`` (camera, best yaw) or ``"ugv"`` (LiDAR).

    Usage: after each sensing step pass the changed flat indices to :meth:`mark_changed`
    (or to :meth:`update` directly), then call :meth:`update` with the current nodes.
    """

    def __init__(self, model: GainModel, layer: Literal["uav", "ugv"]) -> None:
        if layer not in ("uav", "ugv"):
            raise InvalidParameterError(f"must be 'uav' or 'ugv', got {layer!r}", field="layer")
        self.model = model
        self.layer = layer
        self._gain: dict[Node, float] = {}
        self._yaw: dict[Node, float] = {}
        self._pos: dict[Node, NDArray[np.float64]] = {}
        self._pending: list[NDArray[np.int64]] = []

    @property
    def range_m(self) -> float:
        """Sensor range of the layer."""
        return self.model.camera.range_m if self.layer == "uav" else self.model.lidar.range_m

    def __len__(self) -> int:
        return len(self._gain)

    def __contains__(self, node: object) -> bool:
        return node in self._gain

    def gain(self, node: Node) -> float:
        """Cached gain of ``node`` (KeyError when never computed)."""
        return self._gain[node]

    def best_yaw(self, node: Node) -> float:
        """Cached best yaw of ``node`` (0 for the UGV layer)."""
        return self._yaw[node]

    def gains(self) -> dict[Node, float]:
        """All cached gains."""
        return dict(self._gain)

    def yaws(self) -> dict[Node, float]:
        """All cached best yaws."""
        return dict(self._yaw)

    def mark_changed(self, changed: ArrayLike) -> None:
        """Record flat indices of voxels whose state changed (e.g. ``Sensors.sense_uav``)."""
        c = np.asarray(changed, dtype=np.int64).reshape(-1)
        if c.size:
            self._pending.append(c)

    def invalidate(self, nodes: Iterable[Node] | None = None) -> None:
        """Forget cached gains (of ``nodes``, or all)."""
        for n in list(self._gain) if nodes is None else list(nodes):
            self._gain.pop(n, None)
            self._yaw.pop(n, None)
            self._pos.pop(n, None)

    def _dirty(self, occ: OccupancyMap, changed: NDArray[np.int64]) -> set[Node]:
        """Cached nodes within sensor range (+ one cell) of any changed voxel."""
        if changed.size == 0 or not self._pos:
            return set()
        cell = 5
        ijk = np.unravel_index(changed, occ.shape)
        mark = np.zeros(tuple(-(-n // cell) for n in occ.shape), dtype=bool)
        mark[ijk[0] // cell, ijk[1] // cell, ijk[2] // cell] = True
        cells = np.argwhere(mark)
        centers = occ.origin + (cells + 0.5) * cell * occ.resolution
        reach = self.range_m + (math.sqrt(3) / 2 * cell + math.sqrt(3)) * occ.resolution
        ids = list(self._pos)
        P = np.array([self._pos[n] for n in ids])
        d, _ = cKDTree(centers).query(P, distance_upper_bound=reach)
        return {n for n, dist in zip(ids, d, strict=True) if np.isfinite(dist)}

    def update(
        self,
        occ: OccupancyMap,
        nodes: Mapping[Node, ArrayLike],
        changed: ArrayLike | None = None,
    ) -> GainUpdate[Node]:
        """UpdateInfoGain: recompute new, moved and nearby-changed nodes; drop vanished ones.

        Valid while the map only gains information (voxels never return to UNKNOWN, occupied
        ones are never freed), as :meth:`OccupancyMap.integrate` guarantees; after any other
        edit call :meth:`invalidate`.

        Parameters
        ----------
        occ
            Current map.
        nodes
            Node id -> sensor position (3,) for every current node of the layer.
        changed
            Changed voxels since the last update, in addition to those given to
            :meth:`mark_changed`.
        """
        t0 = time.perf_counter()
        if changed is not None:
            self.mark_changed(changed)
        pending = np.concatenate(self._pending) if self._pending else np.zeros(0, np.int64)
        self._pending = []
        res: GainUpdate[Node] = GainUpdate()
        for n in [n for n in self._gain if n not in nodes]:
            res.dropped.append(n)
            self.invalidate([n])
        # Gains never grow (voxels only leave UNKNOWN, and only become more blocking), so a
        # node at zero stays at zero: only positive-gain nodes near changes are recomputed.
        todo = {n for n in self._dirty(occ, pending) if self._gain.get(n, 1.0) > 0}
        for n, p in nodes.items():
            pa = np.asarray(p, dtype=np.float64).reshape(3)
            old = self._pos.get(n)
            if old is None or not np.array_equal(old, pa):
                todo.add(n)
            self._pos[n] = pa
        ids = [n for n in nodes if n in todo]
        if ids:
            P = np.array([self._pos[n] for n in ids])
            g, y = self._evaluate(occ, ids, P)
            for n, gi, yi in zip(ids, g, y, strict=True):
                self._gain[n] = float(gi)
                self._yaw[n] = float(yi)
        res.recomputed = ids
        res.seconds = time.perf_counter() - t0
        return res

    def _evaluate(
        self, occ: OccupancyMap, ids: list[Node], P: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Gains and best yaws of the nodes ``ids`` at sensor positions ``P``."""
        if self.layer == "uav":
            return self.model.uav_gain(occ, P)
        return self.model.ugv_gain(occ, P), np.zeros(len(ids))
