"""The explorable set of a world: voxels some feasible sensor pose of either robot observes.

"Explored %" needs an honest denominator: the paper's ``(V_free ∪ V_occ) \\ V_res``, where
``V_res`` is what robot size, sensor range and geometry make unobservable (the inside of
solids, the far side of walls, a tunnel interior beyond the camera's reach when only the UAV
flies). It is computed by brute force on the ground truth:

1. Feasible configurations: UAV body boxes free between the flight heights; UGV bodies
   free on the floor. Only the connected component containing the start counts (a closed
   room is not reachable).
2. Poses on a lattice (``stride_xy``, ``stride_z``) of those configurations. The UAV camera
   is taken as a panorama (every yaw: the union of the 90° × 90° frusta over yaw is the band
   of elevations within ±45°, rays 0.05 rad apart); the UGV LiDAR as it is.
3. Every voxel a ray ends in (from the dense lattice) or crosses (marched at one-voxel steps
   from a coarser lattice: free space is seen from afar) is explorable.

The result depends on the world, the robot parameters and the options, all of which enter
the on-disk cache key (``~/.cache/eace-opt`` or ``$EACE_CACHE``).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from eace_opt.errors import InvalidInstanceError
from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.mapping.sensors import LidarModel, cast, thinning_starts
from eace_opt.robots import UAVParams, UGVParams

__all__ = [
    "GroundTruth",
    "cache_path",
    "cached_explorable",
    "explorable_set",
    "feasible_uav_poses",
    "feasible_ugv_poses",
    "panorama_directions",
]

_VERSION = 1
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


def feasible_uav_poses(world: GroundTruth, uav: UAVParams) -> NDArray[np.bool_]:
    """Voxel centres where the UAV body fits, between its flight heights, reachable from start.

    Returns a boolean grid of the world's shape. The UAV takes off from the UGV at
    ``start_xy``; the seed is the lowest feasible voxel in that column.
    """
    truth = world.ground_truth_map()
    r = world.resolution
    zc = world.bounds_min[2] + (np.arange(world.shape[2]) + 0.5) * r
    kz = np.flatnonzero((zc >= uav.min_flight_z_m - 1e-9) & (zc <= uav.max_flight_z_m + 1e-9))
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
    """2-D ``(nx, ny)`` grid: the UGV body fits on the floor there and is reachable from start.

    The body spans the footprint from half a voxel above the floor to ``height_m``.
    """
    truth = world.ground_truth_map()
    r = world.resolution
    ii, jj = np.meshgrid(np.arange(world.shape[0]), np.arange(world.shape[1]), indexing="ij")
    xy = truth.origin[:2] + (np.stack([ii.ravel(), jj.ravel()], axis=1) + 0.5) * r
    bottom = 0.5 * r
    half_z = (ugv.height_m - bottom) / 2 - 1e-6
    centers = np.column_stack([xy, np.full(len(xy), bottom + half_z)])
    half = (ugv.footprint_half_m, ugv.footprint_half_m, half_z)
    ok = np.asarray(truth.boxes_are_free(centers, half), dtype=bool).reshape(world.shape[:2])
    sx, sy = truth.world_to_index([world.start_xy[0], world.start_xy[1], 0.0])[:2]
    return _start_component(ok, (int(sx), int(sy)))


def _lattice(
    mask: NDArray[np.bool_], stride: tuple[int, ...], anchor: tuple[int, ...]
) -> NDArray[np.int64]:
    """Indices of ``mask`` voxels on the lattice ``anchor + k * stride`` (all axes)."""
    idx = np.argwhere(mask)
    keep = np.ones(len(idx), dtype=bool)
    for a, (s, o) in enumerate(zip(stride, anchor, strict=True)):
        keep &= (idx[:, a] - o) % s == 0
    return idx[keep]


def _levels(lo: float, hi: float, stride: float, world: GroundTruth) -> NDArray[np.int64]:
    """Voxel z indices of evenly spaced heights from ``lo`` to ``hi`` (both included)."""
    n = max(1, math.ceil((hi - lo) / stride - 1e-9) + 1)
    z = np.linspace(lo, hi, n) if n > 1 else np.array([lo])
    k = np.floor((z - world.bounds_min[2]) / world.resolution + 1e-9).astype(np.int64)
    return np.unique(np.clip(k, 0, world.shape[2] - 1))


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
    batch_rays: int = 1 << 17,
) -> int:
    """Cast ``dirs`` from every origin; mark hit voxels (and crossed ones) in ``seen``."""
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
        o, E, hit = cast(scene, o_rep, d_rep, range_m)
        if mark_free:
            free_idx, hit_idx = truth.ray_voxels(
                o, E, hit, start=np.tile(start, n), step=world.resolution
            )
            flat[free_idx] = True
        else:
            q = E[hit] + d_rep[hit] * (1e-3 * world.resolution)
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
        z_top = min(uav.max_flight_z_m, float(world.bounds_max[2]) - uav.body_half_m)
        levels = _levels(uav.min_flight_z_m, z_top, sz_m, world)
        a_idx = a_idx[np.isin(a_idx[:, 2], levels)]
        g_idx = _lattice(self.ugv_ok, (sxy, sxy), tuple(int(v) for v in anchor[:2]))
        g_xy = truth.origin[:2] + (g_idx + 0.5) * r
        return (
            truth.index_to_world(a_idx),
            np.column_stack([g_xy, np.full(len(g_idx), self.ugv.sensor_z_m)]),
        )


def explorable_set(
    world: GroundTruth,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    *,
    stride_xy: float = 0.7,
    stride_z: float = 0.6,
    free_stride_xy: float = 1.0,
    free_stride_z: float = 1.2,
    lidar: LidarModel | None = None,
    robots: tuple[str, ...] = ("uav", "ugv"),
    progress: ProgressFn | None = None,
) -> NDArray[np.bool_]:
    """Boolean grid of voxels observed from some feasible UAV or UGV pose (see module doc).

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
    robots
        Which robots' poses count: both (default), or ``("uav",)`` / ``("ugv",)`` for what
        one robot alone could observe.
    progress
        Called with ``(poses done, poses total)``.
    """
    uav = uav or UAVParams()
    ugv = ugv or UGVParams()
    lidar = lidar or LidarModel.from_params(ugv)
    r = world.resolution
    cam_dirs, rows, cols, spacing = panorama_directions(uav.sensor_range_m, uav.vfov_deg, r)
    cam_start = thinning_starts(rows, cols, spacing, r)
    lid_dirs = lidar.directions()
    lid_spacing = max(
        2 * math.pi / lidar.n_azimuth, math.radians(lidar.vfov_deg) / max(lidar.n_channels - 1, 1)
    )
    lid_start = thinning_starts(lidar.n_channels, lidar.n_azimuth, lid_spacing, r)
    poses = _PoseLattice(world, uav, ugv).poses

    bad = set(robots) - {"uav", "ugv"}
    if bad or not robots:
        raise InvalidInstanceError(f"unknown robots {sorted(bad)}", field="robots")
    passes = [(*poses(stride_xy, stride_z), False), (*poses(free_stride_xy, free_stride_z), True)]
    if "uav" not in robots:
        passes = [(np.zeros((0, 3)), g, f) for _, g, f in passes]
    if "ugv" not in robots:
        passes = [(a, np.zeros((0, 3)), f) for a, _, f in passes]
    total = sum(len(a) + len(g) for a, g, _ in passes)
    seen = np.zeros(world.shape, dtype=bool)
    done = 0
    for air, ground, mark_free in passes:
        for origins, dirs, start, range_m in (
            (air, cam_dirs, cam_start, uav.sensor_range_m),
            (ground, lid_dirs, lid_start, lidar.range_m),
        ):
            done = _observe(
                world,
                seen,
                origins,
                dirs,
                start,
                range_m,
                progress,
                done,
                total,
                mark_free=mark_free,
            )
    return seen


def _options_key(
    world: GroundTruth, uav: UAVParams, ugv: UGVParams, options: dict[str, Any]
) -> str:
    opts = {k: (asdict(v) if hasattr(v, "__dataclass_fields__") else v) for k, v in options.items()}
    blob = {
        "version": _VERSION,
        "world": world.key(),
        "uav": asdict(uav),
        "ugv": asdict(ugv),
        "options": opts,
    }
    text = json.dumps(blob, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def cache_path(
    world: GroundTruth,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    cache_dir: str | Path | None = None,
    **options: Any,
) -> Path:
    """Where :func:`cached_explorable` stores the explorable set of these inputs."""
    key = _options_key(world, uav or UAVParams(), ugv or UGVParams(), options)
    base = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    return base / "explorable" / f"{world.name}-{key}.npz"


def cached_explorable(
    world: GroundTruth,
    uav: UAVParams | None = None,
    ugv: UGVParams | None = None,
    *,
    cache_dir: str | Path | None = None,
    use_cache: bool = True,
    progress: ProgressFn | None = None,
    **options: Any,
) -> NDArray[np.bool_]:
    """:func:`explorable_set`, read from / written to the disk cache when ``use_cache``.

    ``progress`` (if given) is called as the computation advances; nothing is drawn here.
    """
    uav = uav or UAVParams()
    ugv = ugv or UGVParams()
    path = cache_path(world, uav, ugv, cache_dir, **options)
    n = int(np.prod(world.shape))
    if use_cache and path.exists():
        try:
            with np.load(path) as data:
                bits = np.unpackbits(data["explorable"])[:n]
            if bits.size == n:
                return bits.astype(bool).reshape(world.shape)
        except (OSError, KeyError, ValueError):
            pass  # unreadable cache entry: recompute and overwrite it
    seen = explorable_set(world, uav, ugv, progress=progress, **options)
    if use_cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.stem + f".{os.getpid()}.tmp.npz")
        np.savez_compressed(tmp, explorable=np.packbits(seen.reshape(-1)))
        os.replace(tmp, path)
    return seen
