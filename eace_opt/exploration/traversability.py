"""Where the UGV can drive: a 2.5-D traversability map of the floor, from the ground truth.

The UGV drives on the floor level ``z = 0`` of a world (the level its roadmap, sensor height
and body checks are built on). Per floor cell (one column of the voxel grid) the map holds:

- **floor height** ``h``: a ray cast straight down against the world's mesh (boxes and model
  triangles: the surface itself, not its voxels) from the top of the UGV's body
  (``height_m``) finds the highest surface under the body; ``NaN`` when nothing lies above
  the bottom of the map (a hole, a drop, a stairwell going down);
- **slope** of that surface, from its normal;
- **supported**: a floor under every cell of the footprint, each within ``max_step_m`` of
  ``z = 0`` and no steeper than ``max_slope_deg``;
- **body free**: the body box (footprint, from half a voxel above the floor to ``height_m``)
  meets no occupied voxel, the same test the planner makes on its map;
- **traversable** = supported and body free; **reachable** = the traversable cells connected
  to the start through 4-neighbours whose floors differ by at most ``max_step_m``.

So a raised platform or a stair above the step limit blocks the body; an upper storey is
above the body's top and is not this floor; a ramp is drivable while it stays within the step
limit of ``z = 0``. Step and slope limits are the scenario's (``UGVParams.max_step_m``,
``max_slope_deg``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.robots import UGVParams

__all__ = ["FloorMap", "body_free_cells", "floor_map", "footprint_cells"]

_EPS = 1e-6
_CHUNK = 1 << 20


@dataclass(frozen=True)
class FloorMap:
    """Per floor cell ``(nx, ny)`` of a world: floor height, slope and where the UGV drives."""

    origin_xy: tuple[float, float]
    resolution: float
    floor_z: NDArray[np.float64]
    slope_deg: NDArray[np.float64]
    supported: NDArray[np.bool_]
    body_free: NDArray[np.bool_]
    reachable: NDArray[np.bool_]
    max_step_m: float
    max_slope_deg: float

    @property
    def traversable(self) -> NDArray[np.bool_]:
        """Supported cells where the body fits (reachable or not)."""
        return self.supported & self.body_free

    def area_m2(self, mask: NDArray[np.bool_]) -> float:
        """Floor area of the cells in ``mask``."""
        return float(np.count_nonzero(mask)) * self.resolution**2

    def summary(self) -> dict[str, float]:
        """Areas in m²: with a floor, supported, traversable, reachable from the start."""
        return {
            "floor_m2": round(self.area_m2(np.isfinite(self.floor_z)), 3),
            "supported_m2": round(self.area_m2(self.supported), 3),
            "traversable_m2": round(self.area_m2(self.traversable), 3),
            "reachable_m2": round(self.area_m2(self.reachable), 3),
        }


def footprint_cells(half_m: float, resolution: float) -> int:
    """Cells either side of a cell centre that a footprint of half-extent ``half_m`` touches."""
    return max(0, math.ceil(half_m / resolution - 0.5 - 1e-9))


def body_free_cells(
    truth: OccupancyMap, shape_xy: tuple[int, int], ugv: UGVParams
) -> NDArray[np.bool_]:
    """``(nx, ny)``: the UGV's body box over each cell centre meets no occupied voxel."""
    r = truth.resolution
    ii, jj = np.meshgrid(np.arange(shape_xy[0]), np.arange(shape_xy[1]), indexing="ij")
    xy = truth.origin[:2] + (np.stack([ii.ravel(), jj.ravel()], axis=1) + 0.5) * r
    bottom = 0.5 * r
    half_z = (ugv.height_m - bottom) / 2 - _EPS
    centers = np.column_stack([xy, np.full(len(xy), bottom + half_z)])
    half = (ugv.footprint_half_m, ugv.footprint_half_m, half_z)
    return np.asarray(truth.boxes_are_free(centers, half), dtype=bool).reshape(shape_xy)


def _cast_down(
    scene: Any, xy: NDArray[np.float64], z_top: float, depth: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Height of the first surface below ``z_top`` within ``depth`` (NaN: none) and |n_z|."""
    import open3d as o3d

    z = np.full(len(xy), np.nan)
    nz = np.ones(len(xy))
    for s in range(0, len(xy), _CHUNK):
        part = xy[s : s + _CHUNK]
        rays = np.zeros((len(part), 6), dtype=np.float32)
        rays[:, :2] = part
        rays[:, 2] = z_top
        rays[:, 5] = -1.0
        out = scene.cast_rays(o3d.core.Tensor(rays))  # type: ignore[call-overload]
        t = out["t_hit"].numpy().astype(np.float64)
        hit = np.isfinite(t) & (t <= depth + _EPS)
        z[s : s + len(part)][hit] = z_top - t[hit]
        normals = out["primitive_normals"].numpy().astype(np.float64)
        nz[s : s + len(part)][hit] = np.abs(normals[hit, 2])
    return z, nz


def _reachable(
    traversable: NDArray[np.bool_],
    floor_z: NDArray[np.float64],
    start: tuple[int, int],
    max_step: float,
) -> NDArray[np.bool_]:
    """Traversable cells connected to ``start`` by 4-neighbour moves of at most ``max_step``."""
    out = np.zeros_like(traversable)
    if not traversable[start]:
        return out
    nx, ny = traversable.shape
    idx = np.arange(nx * ny).reshape(nx, ny)
    rows, cols = [], []
    for a, b, za, zb in (
        (idx[:-1, :], idx[1:, :], floor_z[:-1, :], floor_z[1:, :]),
        (idx[:, :-1], idx[:, 1:], floor_z[:, :-1], floor_z[:, 1:]),
    ):
        ta = traversable.ravel()[a]
        tb = traversable.ravel()[b]
        with np.errstate(invalid="ignore"):
            ok = ta & tb & (np.abs(za - zb) <= max_step + _EPS)
        rows.append(a[ok])
        cols.append(b[ok])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r), dtype=np.int8), (r, c)), shape=(nx * ny, nx * ny))
    _, labels = connected_components(graph, directed=False)
    labels = labels.reshape(nx, ny)
    return traversable & (labels == labels[start])


def floor_map(world: Any, ugv: UGVParams | None = None) -> FloorMap:
    """The :class:`FloorMap` of ``world`` (anything with ``ground_truth_map()``, ``scene()``,
    ``shape``, ``start_xy``) for the UGV ``ugv`` (default: the world's scenario's)."""
    if ugv is None:
        ugv = world.scenario.ugv
    assert ugv is not None
    truth = world.ground_truth_map()
    r = float(world.resolution)
    nx, ny = (int(v) for v in world.shape[:2])
    origin = truth.origin[:2]
    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    xy = origin + (np.stack([ii.ravel(), jj.ravel()], axis=1) + 0.5) * r
    step = float(ugv.max_step_m)
    depth = float(ugv.height_m) - float(world.bounds_min[2])
    z, nz = _cast_down(world.scene(), xy, float(ugv.height_m), depth)
    floor_z = z.reshape(nx, ny)
    slope = np.degrees(np.arccos(np.clip(nz, 0.0, 1.0))).reshape(nx, ny)
    with np.errstate(invalid="ignore"):
        good = (np.abs(floor_z) <= step + _EPS) & (slope <= ugv.max_slope_deg + _EPS)
    k = footprint_cells(ugv.footprint_half_m, r)
    supported = (
        ndimage.binary_erosion(good, structure=np.ones((2 * k + 1, 2 * k + 1), dtype=bool))
        if k
        else good
    )
    free = body_free_cells(truth, (nx, ny), ugv)
    si, sj = (int(v) for v in truth.world_to_index([world.start_xy[0], world.start_xy[1], 0.0])[:2])
    reach = _reachable(supported & free, floor_z, (si, sj), step)
    return FloorMap(
        origin_xy=(float(origin[0]), float(origin[1])),
        resolution=r,
        floor_z=floor_z,
        slope_deg=slope,
        supported=supported,
        body_free=free,
        reachable=reach,
        max_step_m=step,
        max_slope_deg=float(ugv.max_slope_deg),
    )
