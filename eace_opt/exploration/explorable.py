"""The explorable set of a world: voxels some feasible sensor pose of either robot observes.

"Explored %" needs an honest denominator: the paper's ``(V_free ∪ V_occ) \\ V_res``, where
``V_res`` is what robot size, sensor range and geometry make unobservable (the inside of
solids, the far side of walls, a tunnel interior beyond the camera's reach when only the UAV
flies). It is computed by brute force on the ground truth:

1. Feasible configurations: UAV body boxes free between the flight heights; UGV poses where
   the traversability map lets it drive (body free, floor within the step and slope limits,
   :mod:`eace_opt.exploration.traversability`). Only the connected component containing the
   start counts (a closed room is not reachable).
2. Poses on a lattice (``stride_xy``, ``stride_z``) of those configurations; the UAV levels
   run from the lowest to the highest feasible voxel layer (both included), the top bounded
   by the world's own height. The UAV camera is taken as a panorama (every yaw: the union of
   the 90° × 90° frusta over yaw is the band of elevations within ±45°, rays 0.05 rad
   apart); a planar UAV scanner and the UGV LiDAR as they are, each ray standing for the
   column of its sensor's 2.5-D slab as the sensors integrate it
   (:func:`~eace_opt.mapping.sensors.column_scan`).
3. Every voxel a ray ends in (from the dense lattice) or crosses (marched at one-voxel steps
   from a coarser lattice: free space is seen from afar) is explorable.

What each robot alone observes is kept apart (:class:`ExplorableParts`): the union is the
denominator, the differences are what only one robot can map (the paper's claim (d)).

The result depends on the world's content (boxes, bounds, resolution, start), the robot and
sensor parameters, the options and :data:`ALGORITHM_VERSION`; the on-disk cache
(``~/.cache/eace-opt`` or ``$EACE_CACHE``) is keyed by a SHA-256 of all of them, and the key
is stored in the file and checked on reading, so a stale or foreign file is never used.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from eace_opt.errors import InvalidInstanceError
from eace_opt.exploration.traversability import floor_map
from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.mapping.sensors import (
    LidarModel,
    cast,
    column_scan,
    slab_lifts,
    thinning_starts,
    uav_sensor_model,
)
from eace_opt.robots import UAVParams, UGVParams

__all__ = [
    "ALGORITHM_VERSION",
    "ExplorableParts",
    "GroundTruth",
    "cache_key",
    "cache_path",
    "cached_explorable",
    "cached_explorable_parts",
    "explorable_parts",
    "explorable_set",
    "feasible_uav_poses",
    "feasible_ugv_poses",
    "panorama_directions",
]

ALGORITHM_VERSION = 4
"""Version of the construction below; part of the cache key (2: top UAV level counted,
planar UAV scanner, per-robot parts; 3: planar rays mark their sensor's slab; 4: UGV poses
from the traversability map)."""
ProgressFn = Callable[[int, int], None]
"""Called with (work done, total work) while the explorable set is computed."""


class GroundTruth(Protocol):
    """What the explorable-set computation reads of a world (``worlds.World`` is one)."""

    @property
    def name(self) -> str:
        """Identifier of the world."""

    @property
    def resolution(self) -> float:
        """Voxel edge (m)."""

    @property
    def shape(self) -> tuple[int, ...]:
        """Voxel grid shape."""

    @property
    def start_xy(self) -> np.ndarray:
        """Where both robots start (x, y in m)."""

    @property
    def bounds_min(self) -> np.ndarray:
        """Lower corner of the world box (m)."""

    @property
    def bounds_max(self) -> np.ndarray:
        """Upper corner of the world box (m)."""

    def ground_truth_map(self) -> OccupancyMap:
        """The ground-truth voxels as a fully known occupancy map."""

    def scene(self) -> Any:
        """Open3D ray-casting scene of the world mesh."""

    def key(self) -> str:
        """Stable identifier of the world's geometry (part of the cache key)."""


def default_cache_dir() -> Path:
    """``$EACE_CACHE`` if set, else ``~/.cache/eace-opt``."""
    env = os.environ.get("EACE_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "eace-opt"


def panorama_directions(
    range_m: float, vfov_deg: float, resolution: float
) -> tuple[NDArray[np.float64], int, int, float]:
    """Ray grid of a camera turned through every yaw: elevations within ±vfov/2, 360° azimuth.

    Rays are at most one voxel apart at maximum range. Returns ``(dirs, rows, cols, spacing)``.
    """
    spacing = resolution / range_m
    cols = math.ceil(2 * math.pi / spacing / 8) * 8
    half = math.radians(vfov_deg) / 2
    rows = math.ceil(2 * half / spacing) + 1
    az = np.arange(cols) * (2 * math.pi / cols)
    el = np.linspace(-half, half, rows)
    E, A = np.meshgrid(el, az, indexing="ij")
    d = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], axis=-1)
    return d.reshape(-1, 3), rows, cols, max(2 * math.pi / cols, 2 * half / max(rows - 1, 1))


def _start_component(free: NDArray[np.bool_], seed: tuple[int, ...]) -> NDArray[np.bool_]:
    """Connected component (face connectivity) of ``free`` containing ``seed``."""
    if not free[seed]:
        return np.zeros_like(free)
    labels, _ = ndimage.label(free)
    return labels == labels[seed]


def _flight_layers(world: GroundTruth, uav: UAVParams) -> NDArray[np.int64]:
    """Voxel z indices whose centres lie between the flight heights and below the world's
    top minus the body (the world's own height bounds the poses, not only the robot's)."""
    zc = world.bounds_min[2] + (np.arange(world.shape[2]) + 0.5) * world.resolution
    top = min(uav.max_flight_z_m, float(world.bounds_max[2]) - uav.body_half_m)
    return np.flatnonzero((zc >= uav.min_flight_z_m - 1e-9) & (zc <= top + 1e-9))


def feasible_uav_poses(world: GroundTruth, uav: UAVParams) -> NDArray[np.bool_]:
    """Voxel centres where the UAV body fits, between its flight heights, reachable from start.

    Returns a boolean grid of the world's shape. The UAV takes off from the UGV at
    ``start_xy``; the seed is the lowest feasible voxel in that column.
    """
    truth = world.ground_truth_map()
    kz = _flight_layers(world, uav)
    feas = np.zeros(world.shape, dtype=bool)
    if len(kz) == 0:
        return feas
    ii, jj, kk = np.meshgrid(
        np.arange(world.shape[0]), np.arange(world.shape[1]), kz, indexing="ij"
    )
    idx = np.stack([ii.ravel(), jj.ravel(), kk.ravel()], axis=1)
    ok = truth.boxes_are_free(truth.index_to_world(idx), (uav.body_half_m,) * 3)
    feas[idx[:, 0], idx[:, 1], idx[:, 2]] = ok
    sx, sy = truth.world_to_index([world.start_xy[0], world.start_xy[1], 0.0])[:2]
    column = np.flatnonzero(feas[sx, sy])
    if len(column) == 0:
        return np.zeros_like(feas)
    return _start_component(feas, (int(sx), int(sy), int(column[0])))


def feasible_ugv_poses(world: GroundTruth, ugv: UGVParams) -> NDArray[np.bool_]:
    """2-D ``(nx, ny)`` grid: the UGV can drive there from the start.

    The reachable cells of the world's traversability map
    (:func:`eace_opt.exploration.traversability.floor_map`): the body (the footprint from
    half a voxel above the floor to ``height_m``) fits, a floor within the step and slope
    limits lies under the footprint, and the cell connects to the start.
    """
    return floor_map(world, ugv).reachable


def _lattice(
    mask: NDArray[np.bool_], stride: tuple[int, ...], anchor: tuple[int, ...]
) -> NDArray[np.int64]:
    """Indices of ``mask`` voxels on the lattice ``anchor + k * stride`` (all axes)."""
    idx = np.argwhere(mask)
    keep = np.ones(len(idx), dtype=bool)
    for a, (s, o) in enumerate(zip(stride, anchor, strict=True)):
        keep &= (idx[:, a] - o) % s == 0
    return idx[keep]


def _levels(layers: NDArray[np.int64], stride: float, resolution: float) -> NDArray[np.int64]:
    """Evenly spaced voxel layers from the lowest to the highest of ``layers`` (both kept)."""
    if len(layers) == 0:
        return layers
    lo, hi = int(layers[0]), int(layers[-1])
    n = max(1, math.ceil((hi - lo) * resolution / stride - 1e-9) + 1)
    return np.unique(np.rint(np.linspace(lo, hi, n)).astype(np.int64))


def _observe(
    world: GroundTruth,
    seen: NDArray[np.bool_],
    origins: NDArray[np.float64],
    dirs: NDArray[np.float64],
    start: NDArray[np.float64],
    range_m: float,
    progress: ProgressFn | None,
    done: int,
    total: int,
    *,
    mark_free: bool,
    lifts: NDArray[np.int64] | None = None,
    batch_rays: int = 1 << 17,
) -> int:
    """Cast ``dirs`` from every origin; mark hit voxels (and crossed ones) in ``seen``,
    each ray repeated at the vertical shifts ``lifts`` (voxel layers; default none)."""
    truth = world.ground_truth_map()
    flat = seen.reshape(-1)
    per = max(1, batch_rays // len(dirs))
    scene = world.scene()
    if len(origins) == 0:
        return done
    for b in range(0, len(origins), per):
        O = origins[b : b + per]
        n = len(O)
        o_rep = np.repeat(O, len(dirs), axis=0)
        d_rep = np.tile(dirs, (n, 1))
        scan = cast(scene, o_rep, d_rep, range_m)
        lift = np.zeros(1, dtype=np.int64) if lifts is None else lifts
        (o, E, hit), st = column_scan(scan, lift, world.resolution, np.tile(start, n))
        if mark_free:
            free_idx, hit_idx = truth.ray_voxels(o, E, hit, start=st, step=world.resolution)
            flat[free_idx] = True
        else:
            q = E[hit] + np.tile(d_rep, (len(lift), 1))[hit] * (1e-3 * world.resolution)
            idx = truth.world_to_index(q)
            inside = np.all((idx >= 0) & (idx < np.asarray(world.shape)), axis=1)
            hit_idx = truth.index_to_flat(idx[inside])
        flat[hit_idx] = True
        done += n
        if progress is not None:
            progress(done, total)
    return done


class _PoseLattice:
    """Feasible UAV and UGV poses of a world on lattices anchored at the start position."""

    def __init__(self, world: GroundTruth, uav: UAVParams, ugv: UGVParams) -> None:
        self.world, self.uav, self.ugv = world, uav, ugv
        self.truth = world.ground_truth_map()
        self.anchor = self.truth.world_to_index(
            [world.start_xy[0], world.start_xy[1], uav.min_flight_z_m]
        )
        self.uav_ok = feasible_uav_poses(world, uav)
        self.ugv_ok = feasible_ugv_poses(world, ugv)

    def poses(self, sxy_m: float, sz_m: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(air positions, ground sensor positions)`` at spacing ``sxy_m`` / ``sz_m``."""
        world, uav, truth, anchor = self.world, self.uav, self.truth, self.anchor
        r = world.resolution
        sxy = max(1, round(sxy_m / r))
        a_idx = _lattice(self.uav_ok, (sxy, sxy), tuple(int(v) for v in anchor[:2]))
        levels = _levels(_flight_layers(world, uav), sz_m, r)
        a_idx = a_idx[np.isin(a_idx[:, 2], levels)]
        g_idx = _lattice(self.ugv_ok, (sxy, sxy), tuple(int(v) for v in anchor[:2]))
        g_xy = truth.origin[:2] + (g_idx + 0.5) * r
        return (
            truth.index_to_world(a_idx),
            np.column_stack([g_xy, np.full(len(g_idx), self.ugv.sensor_z_m)]),
        )


@dataclass(frozen=True)
class ExplorableParts:
    """What the UAV's poses and the UGV's poses observe, apart (boolean grids)."""

    air: NDArray[np.bool_]
    ground: NDArray[np.bool_]

    @property
    def union(self) -> NDArray[np.bool_]:
        """The explorable set: observed by some pose of either robot."""
        return np.asarray(self.air | self.ground, dtype=bool)

    @property
    def only_air(self) -> NDArray[np.bool_]:
        """Voxels only UAV poses observe."""
        return np.asarray(self.air & ~self.ground, dtype=bool)

    @property
    def only_ground(self) -> NDArray[np.bool_]:
        """Voxels only UGV poses observe."""
        return np.asarray(self.ground & ~self.air, dtype=bool)


_Rays = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]


def _sensor_rays(uav: UAVParams, lidar: LidarModel, r: float) -> tuple[_Rays, _Rays]:
    """``((uav dirs, starts, lifts), (lidar dirs, starts, lifts))``: the UAV's panorama
    (camera turned through every yaw) or its planar scanner, and the UGV's LiDAR."""
    model = uav_sensor_model(uav)
    if isinstance(model, LidarModel):
        starts = thinning_starts(*model.grid, model.spacing_rad, r)
        air = (model.directions(), starts, slab_lifts(model, r))
    else:
        dirs, rows, cols, spacing = panorama_directions(uav.sensor_range_m, uav.vfov_deg, r)
        air = (dirs, thinning_starts(rows, cols, spacing, r), slab_lifts(model, r))
    starts = thinning_starts(*lidar.grid, lidar.spacing_rad, r)
    return air, (lidar.directions(), starts, slab_lifts(lidar, r))


def explorable_parts(
    world: GroundTruth,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    *,
    stride_xy: float = 0.7,
    stride_z: float = 0.6,
    free_stride_xy: float = 1.0,
    free_stride_z: float = 1.2,
    lidar: LidarModel | None = None,
    progress: ProgressFn | None = None,
) -> ExplorableParts:
    """What feasible UAV poses and feasible UGV poses observe (see the module doc).

    Parameters
    ----------
    stride_xy, stride_z
        Pose lattice spacing in metres (rounded to whole voxels) for surfaces: from these
        poses only the voxels the rays end in are marked (cheap: no ray marching).
    free_stride_xy, free_stride_z
        Coarser lattice from which whole rays are marched to mark the free voxels they cross.
        Free space is seen from afar, so a coarse lattice finds nearly all of it.
    lidar
        LiDAR model (default: :meth:`LidarModel.from_params` of ``ugv``).
    progress
        Called with ``(poses done, poses total)``.
    """
    uav = uav or UAVParams()
    ugv = ugv or UGVParams()
    lidar = lidar or LidarModel.from_params(ugv)
    (cam_dirs, cam_start, cam_lift), (lid_dirs, lid_start, lid_lift) = _sensor_rays(
        uav, lidar, world.resolution
    )
    poses = _PoseLattice(world, uav, ugv).poses
    passes = [(*poses(stride_xy, stride_z), False), (*poses(free_stride_xy, free_stride_z), True)]
    total = sum(len(a) + len(g) for a, g, _ in passes)
    air = np.zeros(world.shape, dtype=bool)
    ground = np.zeros(world.shape, dtype=bool)
    done = 0
    for air_poses, ground_poses, mark_free in passes:
        for seen, origins, dirs, start, lift, range_m in (
            (air, air_poses, cam_dirs, cam_start, cam_lift, uav.sensor_range_m),
            (ground, ground_poses, lid_dirs, lid_start, lid_lift, lidar.range_m),
        ):
            done = _observe(
                world, seen, origins, dirs, start, range_m, progress, done, total,
                mark_free=mark_free, lifts=lift,
            )  # fmt: skip
    return ExplorableParts(air, ground)


def explorable_set(
    world: GroundTruth,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    *,
    robots: tuple[str, ...] = ("uav", "ugv"),
    **options: Any,
) -> NDArray[np.bool_]:
    """Boolean grid of voxels observed from some feasible UAV or UGV pose.

    ``robots`` selects whose poses count: both (default), or ``("uav",)`` / ``("ugv",)`` for
    what one robot alone could observe. ``options`` go to :func:`explorable_parts`.
    """
    bad = set(robots) - {"uav", "ugv"}
    if bad or not robots:
        raise InvalidInstanceError(f"unknown robots {sorted(bad)}", field="robots")
    parts = explorable_parts(world, uav, ugv, **options)
    seen = np.zeros(world.shape, dtype=bool)
    if "uav" in robots:
        seen |= parts.air
    if "ugv" in robots:
        seen |= parts.ground
    return seen


def cache_key(
    world: GroundTruth,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    **options: Any,
) -> str:
    """SHA-256 of everything the explorable set depends on (see the module doc)."""
    opts = {k: (asdict(v) if hasattr(v, "__dataclass_fields__") else v) for k, v in options.items()}
    opts.pop("progress", None)
    blob = {
        "version": ALGORITHM_VERSION,
        "world": world.key(),
        "shape": list(world.shape),
        "uav": asdict(uav or UAVParams()),
        "ugv": asdict(ugv or UGVParams()),
        "options": opts,
    }
    text = json.dumps(blob, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def cache_path(
    world: GroundTruth,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    cache_dir: str | Path | None = None,
    **options: Any,
) -> Path:
    """Where :func:`cached_explorable` stores the explorable set of these inputs."""
    key = cache_key(world, uav, ugv, **options)
    base = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    return base / "explorable" / f"{_file_stem(world.name)}-{key[:20]}.npz"


def _file_stem(name: str) -> str:
    """``name`` as a file name part: letters, digits, ``.-_`` only (a world file names its
    world; no separator or ``..`` may reach the cache path), at most 60 characters."""
    stem = re.sub(r"[^A-Za-z0-9._-]", "_", str(name)).strip("._")[:60]
    return stem or "world"


def _read_cache(path: Path, key: str, shape: tuple[int, ...]) -> ExplorableParts | None:
    """The parts stored at ``path`` if the file is readable and was written for ``key``."""
    n = int(np.prod(shape))
    try:
        with np.load(path, allow_pickle=False) as data:
            if str(data["key"]) != key:
                return None
            grids = [np.unpackbits(data[name]) for name in ("air", "ground")]
    except (OSError, KeyError, ValueError, EOFError):
        return None
    if any(g.size < n or g[n:].any() for g in grids):
        return None
    air, ground = (g[:n].astype(bool).reshape(shape) for g in grids)
    return ExplorableParts(air, ground)


def cached_explorable_parts(
    world: GroundTruth,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    *,
    cache_dir: str | Path | None = None,
    use_cache: bool = True,
    progress: ProgressFn | None = None,
    **options: Any,
) -> ExplorableParts:
    """:func:`explorable_parts`, read from / written to the disk cache when ``use_cache``.

    A cache file is used only when it holds the key of these inputs and grids of the world's
    size; anything else (stale, foreign, truncated) is recomputed and overwritten.
    """
    uav = uav or UAVParams()
    ugv = ugv or UGVParams()
    key = cache_key(world, uav, ugv, **options)
    path = cache_path(world, uav, ugv, cache_dir, **options)
    shape = tuple(int(v) for v in world.shape)
    if use_cache and path.exists():
        parts = _read_cache(path, key, shape)
        if parts is not None:
            return parts
    parts = explorable_parts(world, uav, ugv, progress=progress, **options)
    if use_cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.stem + f".{os.getpid()}.tmp.npz")
        np.savez_compressed(
            tmp,
            key=np.array(key),
            air=np.packbits(parts.air.reshape(-1)),
            ground=np.packbits(parts.ground.reshape(-1)),
        )
        os.replace(tmp, path)
    return parts


def cached_explorable(
    world: GroundTruth,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    **kwargs: Any,
) -> NDArray[np.bool_]:
    """The explorable set (union of :func:`cached_explorable_parts`)."""
    return cached_explorable_parts(world, uav, ugv, **kwargs).union
