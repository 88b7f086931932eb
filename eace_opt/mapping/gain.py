"""Information gain of roadmap nodes: unknown voxels a sensor would see through the map.

The gain of a pose is the number of UNKNOWN voxels its sensor rays reach before a known
OCCUPIED voxel (unknown space does not block: the optimistic count of Xu et al.). Casting
rays per node is too slow in Python, so each sensor is compiled once into a *visibility
tree* over voxel offsets:

- the sensor's own rays (the camera at each of the 16 yaw bins, the LiDAR) are sampled at
  half-voxel steps from the centre of the sensor's voxel; every distinct voxel offset they
  reach is a tree node, and its parent is the previous voxel on the first (nearest) ray that
  reaches it;
- a voxel is visible iff its ancestors are not OCCUPIED (a second parent, from the last ray
  reaching the voxel, must pass light too, which keeps chains of parents from slipping
  around obstacle edges), so visibility propagates level by level, vectorised over all
  voxels of a level and all nodes of a batch at once;
- for the camera, a voxel counts for a yaw bin when a ray of that bin reaches it, and the
  per-bin counts are one matrix product; the UAV gain is the best bin (paper §III-B remark:
  ``S_i = max_ψ G(ξ_i, ψ)``), the UGV gain is yaw-invariant.

Positions are sensor positions (the UAV centre; the LiDAR, ``sensor_z_m`` above the floor,
which is where ground nodes sit) and are snapped to their voxel centre. Because the tree is
built from the same rays as :class:`~eace_opt.mapping.sensors.Sensors`, the gain of a pose
drops to about zero once that pose has been sensed: exactly zero in open space; near
occluders a chain of parents can rarely pass beside an obstacle that stopped the actual
rays (measured around two boxes: camera 0 voxels left of 6279, LiDAR 57 of 72 221 at
0.1 m and 1 at the default 0.2 m cells).

The trees themselves live in :mod:`eace_opt.mapping.visibility`; the per-node cache that
recomputes only gains near newly mapped space is :class:`~eace_opt.mapping.gain_cache.GainCache`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eace_opt.errors import InvalidParameterError
from eace_opt.mapping.occupancy import OCCUPIED, UNKNOWN, OccupancyMap
from eace_opt.mapping.sensors import (
    LidarModel,
    Sensors,
    UAVSensorModel,
    slab_lifts,
    uav_sensor_model,
)
from eace_opt.mapping.visibility import (
    PaddedGrid,
    VisibilityTree,
    build_tree,
    count_visible_unknown,
    prune_tree,
    with_submasks,
)
from eace_opt.robots import UAVParams, UGVParams

__all__ = ["Batch", "GainModel"]


_TREES: dict[tuple, VisibilityTree] = {}


def _ray_starts(
    camera: UAVSensorModel, lidar: LidarModel, resolution: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The thinning distances :class:`Sensors` uses for these models."""
    return Sensors(None, camera=camera, lidar=lidar).ray_starts(resolution)


class GainModel:
    """Information gain of UAV (camera, best of the yaw bins) and UGV (LiDAR) poses.

    Parameters
    ----------
    uav, ugv
        Robot parameters (Table I); ``uav.num_yaw_bins`` bins of yaw.
    camera, lidar
        Sensor models; default the ones :class:`~eace_opt.mapping.sensors.Sensors` uses.
    ugv_coarsen
        The LiDAR sees about 150 000 voxels at 0.1 m, too many to evaluate hundreds of ground
        nodes per tour, so its gain is computed on cells of ``ugv_coarsen`` voxels per axis
        (2: 0.2 m cells, eight times fewer; the default): a cell blocks when it holds an
        occupied voxel, and a visible cell without occupied voxels counts its unknown voxels
        that the LiDAR's own rays reach from the node (a per-cell sub-voxel mask, so voxels
        outside the vertical field of view never count). Cells holding a known surface do
        not count, so the inside of mapped obstacles leaves no residual gain. 1 gives the
        exact voxel count (about 8 times slower).
    """

    def __init__(
        self,
        uav: UAVParams | None = None,
        ugv: UGVParams | None = None,
        *,
        camera: UAVSensorModel | None = None,
        lidar: LidarModel | None = None,
        ugv_coarsen: int = 2,
    ) -> None:
        if int(ugv_coarsen) not in (1, 2):
            raise InvalidParameterError("must be 1 or 2", field="ugv_coarsen")
        self.ugv_coarsen = int(ugv_coarsen)
        self.uav = uav or UAVParams()
        self.ugv = ugv or UGVParams()
        self.camera = camera or uav_sensor_model(self.uav)
        self.lidar = lidar or LidarModel.from_params(self.ugv)
        self.num_yaw_bins = int(self.uav.num_yaw_bins)
        if self.num_yaw_bins < 1:
            raise InvalidParameterError("must be >= 1", field="num_yaw_bins")
        self._padded: dict[int, tuple[int, int, PaddedGrid]] = {}

    @property
    def yaws(self) -> NDArray[np.float64]:
        """Yaw of every bin (radians), ``2π b / B``."""
        yaws = np.arange(self.num_yaw_bins) * (2 * math.pi / self.num_yaw_bins)
        return np.asarray(yaws, dtype=np.float64)

    def tree(self, sensor: Literal["camera", "lidar"], resolution: float) -> VisibilityTree:
        """The (cached) visibility tree of a sensor at a map resolution."""
        if sensor == "camera":
            key: tuple = ("camera", self.camera, self.num_yaw_bins, float(resolution))
        elif sensor == "lidar":
            key = ("lidar", self.lidar, float(resolution))
        else:
            raise InvalidParameterError(f"unknown sensor {sensor!r}", field="sensor")
        tree = _TREES.get(key)
        if tree is None:
            cam_start, lid_start = _ray_starts(self.camera, self.lidar, resolution)
            if sensor == "camera":
                dirs = [self.camera.directions(float(y)) for y in self.yaws]
                tree = _column_tree(self.camera, dirs, cam_start, resolution)
            else:
                tree = _column_tree(self.lidar, [self.lidar.directions()], lid_start, resolution)
            if len(_TREES) >= 8:
                _TREES.clear()
            _TREES[key] = tree
        return tree

    def warm_up(self, resolution: float) -> None:
        """Build every visibility tree the gains at ``resolution`` use (a one-off 1-3 s)."""
        self.tree("camera", resolution)
        if self.ugv_coarsen == 1:
            self.tree("lidar", resolution)
        else:
            self._coarse_lidar_tree(resolution)

    # ------------------------------------------------------------------ evaluation
    def uav_gain(
        self, occ: OccupancyMap, positions: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Camera gain of UAV positions ``(N, 3)``: ``(gains (N,), best_yaws (N,))``.

        The gain is the maximum over yaw bins of the unknown voxels visible; the best yaw is
        the bin's yaw (the first bin on ties; 0 when nothing is visible).
        """
        counts = self.uav_gain_bins(occ, positions)
        best = np.argmax(counts, axis=1) if counts.size else np.zeros(0, dtype=np.int64)
        gains = counts[np.arange(len(counts)), best] if counts.size else np.zeros(0)
        return gains.astype(np.float64), self.yaws[best] if len(best) else np.zeros(0)

    def uav_gain_bins(self, occ: OccupancyMap, positions: ArrayLike) -> NDArray[np.float64]:
        """Per-bin camera gains ``(N, num_yaw_bins)``."""
        return self._visible_unknown(occ, positions, self.tree("camera", occ.resolution))

    def ugv_gain(self, occ: OccupancyMap, positions: ArrayLike) -> NDArray[np.float64]:
        """LiDAR gain of UGV sensor positions ``(N, 3)`` (yaw-invariant): ``(N,)``."""
        if self.ugv_coarsen == 1:
            tree = self.tree("lidar", occ.resolution)
        else:
            tree = self._coarse_lidar_tree(occ.resolution)
        return self._visible_unknown(occ, positions, tree, self.ugv_coarsen)[:, 0]

    def _coarse_lidar_tree(self, resolution: float) -> VisibilityTree:
        """LiDAR tree over 2 × 2 × 2 cells with the fine rays' sub-voxel masks."""
        key = ("lidar-coarse", self.lidar, float(resolution))
        tree = _TREES.get(key)
        if tree is not None:
            return tree
        tree = with_submasks(self.tree("lidar", 2 * resolution), self.tree("lidar", resolution))
        _TREES[key] = tree
        return tree

    def _grid(self, occ: OccupancyMap, factor: int) -> PaddedGrid:
        """Padded (coarsened) states and weights of ``occ``, cached per map version."""
        c = self._padded.get(factor)
        if c is not None and c[0] == occ.uid and c[1] == occ.version:
            return c[2]
        r = occ.resolution * factor
        lift = max(int(np.abs(slab_lifts(m, r)).max()) for m in (self.camera, self.lidar))
        pad = math.ceil(max(self.camera.range_m, self.lidar.range_m) / r) + 1 + lift
        w = None
        if factor == 1:
            g = np.pad(occ.grid_view, pad, mode="constant", constant_values=OCCUPIED)
        else:
            states, weights = _coarsen(occ.grid_view, factor)
            g = np.pad(states, pad, mode="constant", constant_values=OCCUPIED)
            w = np.pad(weights, pad, mode="constant", constant_values=0)
        grid = PaddedGrid(g.reshape(-1), None if w is None else w.reshape(-1), g.shape, pad, r)
        self._padded[factor] = (occ.uid, occ.version, grid)
        return grid

    def _visible_unknown(
        self, occ: OccupancyMap, positions: ArrayLike, tree: VisibilityTree, factor: int = 1
    ) -> NDArray[np.float64]:
        """Visible unknown voxel counts per group: ``(N, groups)``."""
        p = _positions(positions)
        out = np.zeros((len(p), tree.members.shape[1]), dtype=np.float64)
        for b in self.batches(occ, p, tree, factor):
            out[b.rows] = count_visible_unknown(b.grid, b.tree, b.off, b.base, b.sub_id)
        return out

    def batches(
        self, occ: OccupancyMap, positions: ArrayLike, tree: VisibilityTree, factor: int = 1
    ) -> Iterator[Batch]:
        """The evaluation batches of ``positions`` inside the map (see :class:`Batch`)."""
        p = _positions(positions)
        if len(p) == 0:
            return
        grid = self._grid(occ, factor)
        if tree.radius > grid.pad:
            raise InvalidParameterError("sensor range exceeds the padding", field="range_m")
        idx = np.floor((p - occ.origin) / grid.resolution + 1e-9).astype(np.int64)
        shape = np.asarray(grid.shape) - 2 * grid.pad
        inside = np.all((idx >= 0) & (idx < shape), axis=1)
        inside &= np.asarray(occ.contains(p), dtype=bool)
        if not inside.any():
            return
        pshape = grid.shape
        strides = np.array([pshape[1] * pshape[2], pshape[2], 1], dtype=np.int64)
        rows = np.flatnonzero(inside)
        ii = idx[inside]
        fine = occ.world_to_index(p[inside])
        sub_id = (fine % 2) @ np.array([4, 2, 1]) if factor == 2 else np.zeros(len(ii), int)
        # Spatially coherent batches (16-cell tiles) let each batch drop tree voxels outside
        # the map for all of its nodes (below the floor, beyond walls).
        tile = ii // 16
        order = np.lexsort((ii[:, 2], tile[:, 1], tile[:, 0]))
        chunk = max(1, (1 << 22) // tree.size)
        for s in range(0, len(order), chunk):
            sel = order[s : s + chunk]
            sub = prune_tree(tree, -ii[sel].max(axis=0), shape - 1 - ii[sel].min(axis=0))
            base = (ii[sel] + grid.pad) @ strides
            yield Batch(rows[sel], grid, sub, sub.offsets @ strides, base, sub_id[sel])


@dataclass(frozen=True)
class Batch:
    """Nodes evaluated together: their row in the input, the padded grid, the tree pruned to
    the map around them, its flat offsets, their flat base indices and (on a tree over
    cells) the sub-voxel of each node in its cell."""

    rows: NDArray[np.int64]
    grid: PaddedGrid
    tree: VisibilityTree
    off: NDArray[np.int64]
    base: NDArray[np.int64]
    sub_id: NDArray[np.int64]


def _positions(positions: ArrayLike) -> NDArray[np.float64]:
    """``(N, 3)`` float positions, or an error naming the shape."""
    p = np.atleast_2d(np.asarray(positions, dtype=np.float64))
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidParameterError(f"expected (N, 3), got {p.shape}", field="positions")
    return p


def _column_tree(
    model: UAVSensorModel,
    groups: list[NDArray[np.float64]],
    start: NDArray[np.float64],
    resolution: float,
) -> VisibilityTree:
    """Visibility tree of a sensor's ray groups, each ray repeated at every layer of the
    sensor's slab (as :meth:`Sensors.sense_uav` / :meth:`Sensors.sense_ugv` integrate it)."""
    lifts = slab_lifts(model, resolution)
    n = len(lifts)
    return build_tree(
        [np.tile(g, (n, 1)) for g in groups],
        model.range_m,
        resolution,
        [np.tile(start, n)] * len(groups),
        [np.repeat(lifts, len(g)) for g in groups],
    )


def _coarsen(grid: NDArray[np.int8], c: int) -> tuple[NDArray[np.int8], NDArray[np.int8]]:
    """2 × 2 × 2 cells: OCCUPIED if any voxel is, else UNKNOWN if any is, else FREE.

    Weights: per cell without occupied voxels, a bit mask of its unknown sub-voxels (bit
    ``4 dx + 2 dy + dz``), 0 elsewhere. The map is padded with OCCUPIED to even sizes.
    """
    if c != 2:
        raise InvalidParameterError("only 2 x 2 x 2 cells are supported", field="ugv_coarsen")
    ext = [(0, (-n) % c) for n in grid.shape]
    g = np.pad(grid, ext, mode="constant", constant_values=OCCUPIED)
    nx, ny, nz = (n // c for n in g.shape)
    b = g.reshape(nx, c, ny, c, nz, c)
    occ_any = (b == OCCUPIED).any(axis=(1, 3, 5))
    bits = np.zeros((nx, ny, nz), dtype=np.uint8)
    for dx in range(2):
        for dy in range(2):
            for dz in range(2):
                unk = b[:, dx, :, dy, :, dz] == UNKNOWN
                bits |= unk.astype(np.uint8) << np.uint8(4 * dx + 2 * dy + dz)
    states = np.where(occ_any, OCCUPIED, np.where(bits > 0, UNKNOWN, np.int8(1))).astype(np.int8)
    bits[occ_any] = 0
    return states, bits.view(np.int8)
