"""Simulated sensors: the UAV's RGB-D camera and the UGV's 3-D LiDAR, ray cast with Open3D.

Both sensors return rays ``(origin, endpoints, hit_mask)``: a ray ends at the first surface
of the ground-truth mesh within range (hit) or at maximum range (miss). Range is the
Euclidean length along the ray. Positions are *sensor* positions: the UAV centre for the
camera, the LiDAR for the UGV (the ground-node convention of the roadmap: ``sensor_z_m``
above the floor).

Ray counts (Table I geometry, r = 0.1 m): the camera is a 64 × 64 pinhole (90° × 90°), so
neighbouring rays are at most 0.031 rad apart, 6 cm at the 2 m range; the LiDAR has 360
azimuths × 32 channels over 30° (1° apart, 8.7 cm at 5 m). Both resolve 0.1 m voxels at
maximum range. One integration of either scan takes a few milliseconds (see
``benchmarks/mapping.py``).

Planar range sensors (the lab scenario) are :class:`LidarModel` with one channel at 0°: the
UGV's RPLIDAR, and the UAV's multi-ranger deck when ``UAVParams.sensor == "planar"``
(:func:`uav_sensor_model`). For a 2.5-D map a model has a *slab* ``slab_m = (below,
above)``: every ray is integrated once per voxel layer from ``below`` under the scan plane
to ``above`` over it, shifted vertically (:func:`column_scan`), so a ray marks the column of
the slab along its path, free up to its end and occupied where it hit. The rays are cast
once, at the scan plane; the slab stands for what a planar scanner cannot tell apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eace_opt.errors import InvalidParameterError
from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.robots import UAVParams, UGVParams

__all__ = [
    "CameraModel",
    "LidarModel",
    "Scan",
    "Sensors",
    "UAVSensorModel",
    "cast",
    "column_scan",
    "slab_lifts",
    "thinning_starts",
    "uav_sensor_model",
]

Scan = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]


@dataclass(frozen=True)
class CameraModel:
    """Pinhole depth camera with zero pitch: ``width × height`` rays over ``hfov × vfov``."""

    range_m: float = 2.0
    hfov_deg: float = 90.0
    vfov_deg: float = 90.0
    width: int = 64
    height: int = 64

    def __post_init__(self) -> None:
        if self.range_m <= 0:
            raise InvalidParameterError("must be > 0", field="range_m")
        for name in ("hfov_deg", "vfov_deg"):
            if not 0 < getattr(self, name) < 180:
                raise InvalidParameterError("must be in (0, 180)", field=name)
        if self.width < 1 or self.height < 1:
            raise InvalidParameterError("need at least one pixel", field="width")

    @classmethod
    def from_params(cls, uav: UAVParams, **kwargs: Any) -> CameraModel:
        """Camera of Table I from the UAV parameters (range, FOVs)."""
        return cls(
            range_m=uav.sensor_range_m, hfov_deg=uav.hfov_deg, vfov_deg=uav.vfov_deg, **kwargs
        )

    @property
    def num_rays(self) -> int:
        """Rays per scan."""
        return self.width * self.height

    @property
    def grid(self) -> tuple[int, int]:
        """``(rows, cols)`` of the ray grid, in the order of :meth:`directions`."""
        return self.height, self.width

    @property
    def spacing_rad(self) -> float:
        """Largest angle between neighbouring rays (at the image centre)."""
        du = 2 * math.tan(math.radians(self.hfov_deg) / 2) / self.width
        return max(du, 2 * math.tan(math.radians(self.vfov_deg) / 2) / self.height)

    def directions(self, yaw: float = 0.0) -> NDArray[np.float64]:
        """Unit ray directions ``(width*height, 3)`` in the world frame for heading ``yaw``."""
        tu = math.tan(math.radians(self.hfov_deg) / 2)
        tv = math.tan(math.radians(self.vfov_deg) / 2)
        u = ((np.arange(self.width) + 0.5) / self.width * 2 - 1) * tu
        v = ((np.arange(self.height) + 0.5) / self.height * 2 - 1) * tv
        U, V = np.meshgrid(u, v)
        d = np.stack([np.ones_like(U), U, V], axis=-1).reshape(-1, 3)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        c, s = math.cos(yaw), math.sin(yaw)
        x = c * d[:, 0] - s * d[:, 1]
        y = s * d[:, 0] + c * d[:, 1]
        return np.stack([x, y, d[:, 2]], axis=1)

    def in_view(self, offsets: ArrayLike, yaw: float = 0.0) -> NDArray[np.bool_]:
        """Whether offsets ``(N, 3)`` from the sensor lie in the frustum and within range."""
        p = np.atleast_2d(np.asarray(offsets, dtype=np.float64))
        c, s = math.cos(yaw), math.sin(yaw)
        fwd = c * p[:, 0] + s * p[:, 1]
        lat = -s * p[:, 0] + c * p[:, 1]
        tu = math.tan(math.radians(self.hfov_deg) / 2)
        tv = math.tan(math.radians(self.vfov_deg) / 2)
        return (
            (fwd > 0)
            & (np.abs(lat) <= fwd * tu)
            & (np.abs(p[:, 2]) <= fwd * tv)
            & (np.linalg.norm(p, axis=1) <= self.range_m)
        )


@dataclass(frozen=True)
class LidarModel:
    """Spinning 3-D LiDAR: ``n_azimuth`` × ``n_channels`` rays, 360° × ``vfov``, zero pitch."""

    range_m: float = 5.0
    vfov_deg: float = 30.0
    n_azimuth: int = 360
    n_channels: int = 32
    slab_m: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if self.range_m <= 0:
            raise InvalidParameterError("must be > 0", field="range_m")
        if len(self.slab_m) != 2 or not all(0 <= v < math.inf for v in self.slab_m):
            raise InvalidParameterError("must be two distances >= 0", field="slab_m")
        if not 0 <= self.vfov_deg < 180:
            raise InvalidParameterError("must be in [0, 180)", field="vfov_deg")
        if self.n_azimuth < 1 or self.n_channels < 1:
            raise InvalidParameterError("need at least one ray", field="n_azimuth")

    @classmethod
    def from_params(cls, ugv: UGVParams, **kwargs: Any) -> LidarModel:
        """The UGV's LiDAR from its parameters (range, vertical FOV, channels, azimuths)."""
        kwargs.setdefault("n_channels", ugv.lidar_channels)
        kwargs.setdefault("n_azimuth", ugv.lidar_azimuths)
        kwargs.setdefault("slab_m", ugv.slab_m)
        return cls(range_m=ugv.sensor_range_m, vfov_deg=ugv.vfov_deg, **kwargs)

    @classmethod
    def planar(
        cls, range_m: float, n_azimuth: int = 360, slab_m: tuple[float, float] = (0.0, 0.0)
    ) -> LidarModel:
        """A 360° planar range scanner: one horizontal ring of ``n_azimuth`` rays."""
        return cls(range_m=range_m, vfov_deg=0.0, n_azimuth=n_azimuth, n_channels=1, slab_m=slab_m)

    def slab_layers(self, resolution: float) -> tuple[int, int]:
        """Voxel layers ``(below, above)`` the scan plane each ray marks (enough to cover
        ``slab_m`` at this resolution; ``(0, 0)``: the ray's own layer only)."""
        below, above = self.slab_m
        return (
            math.ceil(below / resolution - 1e-9),
            math.ceil(above / resolution - 1e-9),
        )

    @property
    def num_rays(self) -> int:
        """Rays per scan."""
        return self.n_azimuth * self.n_channels

    @property
    def grid(self) -> tuple[int, int]:
        """``(rows, cols)`` of the ray grid, in the order of :meth:`directions`."""
        return self.n_channels, self.n_azimuth

    @property
    def spacing_rad(self) -> float:
        """Largest angle between neighbouring rays."""
        ring = math.radians(self.vfov_deg) / max(self.n_channels - 1, 1)
        return max(2 * math.pi / self.n_azimuth, ring)

    def directions(self, yaw: float = 0.0) -> NDArray[np.float64]:
        """Unit ray directions ``(n_azimuth*n_channels, 3)``, azimuths turned by ``yaw``."""
        az = float(yaw) + np.arange(self.n_azimuth) * (2 * math.pi / self.n_azimuth)
        half = math.radians(self.vfov_deg) / 2
        el = np.linspace(-half, half, self.n_channels) if self.n_channels > 1 else np.zeros(1)
        A, E = np.meshgrid(az, el)
        d = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], axis=-1)
        return d.reshape(-1, 3)


UAVSensorModel = CameraModel | LidarModel
"""What the UAV carries: the depth camera, or a planar scanner (a one-channel LiDAR)."""


def uav_sensor_model(uav: UAVParams) -> UAVSensorModel:
    """The UAV's sensor from its parameters: the camera, or a planar scanner at its height."""
    if uav.sensor == "planar":
        return LidarModel.planar(uav.sensor_range_m, uav.planar_rays, uav.slab_m)
    return CameraModel.from_params(uav)


def slab_lifts(model: UAVSensorModel, resolution: float) -> NDArray[np.int64]:
    """Vertical shifts, in voxel layers, at which each ray of ``model`` is integrated
    (``[0]`` for a sensor without a slab)."""
    if not isinstance(model, LidarModel):
        return np.zeros(1, dtype=np.int64)
    below, above = model.slab_layers(resolution)
    return np.arange(-below, above + 1, dtype=np.int64)


def column_scan(
    scan: Scan, lifts: NDArray[np.int64], resolution: float, start: NDArray[np.float64]
) -> tuple[Scan, NDArray[np.float64]]:
    """The rays of ``scan`` (and their thinning ``start``) repeated at each vertical shift of
    ``lifts`` voxel layers: the 2.5-D column a planar ray marks."""
    if len(lifts) == 1 and lifts[0] == 0:
        return scan, start
    origins, ends, hit = scan
    up = np.zeros((len(lifts), 1, 3))
    up[:, 0, 2] = lifts * resolution
    o = np.broadcast_to(origins, ends.shape)
    column = (
        (o[None] + up).reshape(-1, 3),
        (ends[None] + up).reshape(-1, 3),
        np.tile(hit, len(lifts)),
    )
    return column, np.tile(start, len(lifts))


def thinning_starts(
    rows: int, cols: int, spacing_rad: float, resolution: float, levels: int = 3
) -> NDArray[np.float64]:
    """Distance from which each ray of a ``rows × cols`` ray grid must mark free space.

    Rays whose grid indices are both multiples of ``p`` form a grid ``p`` times coarser,
    dense enough (one ray per voxel) up to ``resolution / (p * spacing_rad)``. A ray of
    level ``q`` (largest power of two up to ``2**levels`` dividing both indices) is then
    needed only beyond ``resolution / (2 q spacing_rad)``; rays of the top level start at 0.
    Every ray still reports its hit. This halves the work of integrating a LiDAR scan
    without leaving holes near the sensor.
    """
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    level = np.ones((rows, cols), dtype=np.int64)
    top = 2**levels
    for p in (2**k for k in range(1, levels + 1)):
        level[(i % p == 0) & (j % p == 0)] = p
    start = resolution / (2.0 * level * spacing_rad)
    start[level == top] = 0.0
    return np.asarray(start.reshape(-1), dtype=np.float64)


def _position(p: ArrayLike) -> NDArray[np.float64]:
    a = np.asarray(p, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InvalidParameterError(f"need a finite (3,) position, got {a.shape}", field="position")
    return a


def cast(scene: Any, origin: ArrayLike, directions: NDArray[np.float64], range_m: float) -> Scan:
    """Cast unit ``directions`` from one origin (or one per ray) into an Open3D scene.

    Returns ``(origins, endpoints, hit_mask)``; ``origins`` is ``(3,)`` for a shared origin.
    """
    import open3d as o3d

    o = np.asarray(origin, dtype=np.float64)
    rays = np.empty((len(directions), 6), dtype=np.float32)
    rays[:, :3] = o
    rays[:, 3:] = directions
    tensor = o3d.core.Tensor(rays)  # type: ignore[call-overload]  # stubs require dtype, device
    t = scene.cast_rays(tensor)["t_hit"].numpy().astype(np.float64)
    hit = t <= range_m
    t = np.where(hit, t, range_m)
    return o, o + directions * t[:, None], hit


class Sensors:
    """The team's two sensors against one world's ground truth.

    Parameters
    ----------
    world
        Anything with a ``scene()`` method returning an Open3D ``RaycastingScene``
        (:class:`~eace_opt.exploration.worlds.World`).
    uav, ugv
        Robot parameters (Table I defaults) giving ranges and fields of view.
    camera, lidar
        Explicit sensor models (override ``uav`` / ``ugv``); ``camera`` is whatever the UAV
        carries (:func:`uav_sensor_model`).
    """

    def __init__(
        self,
        world: Any,
        uav: UAVParams | None = None,
        ugv: UGVParams | None = None,
        *,
        camera: UAVSensorModel | None = None,
        lidar: LidarModel | None = None,
    ) -> None:
        self.world = world
        self.camera = camera or uav_sensor_model(uav or UAVParams())
        self.lidar = lidar or LidarModel.from_params(ugv or UGVParams())
        self._lidar_dirs = self.lidar.directions()
        self._cam_dirs: dict[float, NDArray[np.float64]] = {}
        self._starts: dict[float, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        occupied = getattr(world, "occupied", None)
        self._truth = None if occupied is None else np.asarray(occupied, dtype=bool)

    def _truth_for(self, occ: OccupancyMap) -> NDArray[np.bool_] | None:
        """The world's ground-truth occupancy when ``occ`` is a map of the same grid: a
        voxel the rays pass through is then revealed as occupied or free as it truly is."""
        if self._truth is None or tuple(self._truth.shape) != tuple(occ.shape):
            return None
        return self._truth

    def ray_starts(self, resolution: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-ray free-space start distances ``(camera, lidar)`` for a map resolution.

        See :func:`thinning_starts`; pass them as ``start=`` to ``OccupancyMap.integrate``.
        """
        key = float(resolution)
        if key not in self._starts:
            cam, lid = self.camera, self.lidar
            self._starts[key] = (
                thinning_starts(*cam.grid, cam.spacing_rad, key),
                thinning_starts(*lid.grid, lid.spacing_rad, key),
            )
        return self._starts[key]

    def _camera_dirs(self, yaw: float) -> NDArray[np.float64]:
        key = round(float(yaw) % (2 * math.pi), 9)
        dirs = self._cam_dirs.get(key)
        if dirs is None:
            if len(self._cam_dirs) > 64:
                self._cam_dirs.clear()
            dirs = self._cam_dirs[key] = self.camera.directions(key)
        return dirs

    def scan_camera(self, position: ArrayLike, yaw: float) -> Scan:
        """UAV sensor rays from ``position`` looking along ``yaw`` (radians, from +x)."""
        p = _position(position)
        return cast(self.world.scene(), p, self._camera_dirs(yaw), self.camera.range_m)

    def scan_lidar(self, position: ArrayLike) -> Scan:
        """LiDAR rays from ``position`` (the LiDAR itself, ``sensor_z_m`` above the floor)."""
        p = _position(position)
        return cast(self.world.scene(), p, self._lidar_dirs, self.lidar.range_m)

    def sense_uav(self, occ: OccupancyMap, position: ArrayLike, yaw: float) -> NDArray[np.int64]:
        """Scan with the UAV's sensor and integrate into ``occ`` (its slab's column for a
        planar scanner); returns the changed flat indices."""
        r = occ.resolution
        scan, start = column_scan(
            self.scan_camera(position, yaw), slab_lifts(self.camera, r), r, self.ray_starts(r)[0]
        )
        return occ.integrate(*scan, start=start, truth=self._truth_for(occ))

    def sense_ugv(self, occ: OccupancyMap, position: ArrayLike) -> NDArray[np.int64]:
        """Scan with the LiDAR and integrate into ``occ`` (its slab's column, if any);
        returns the changed flat indices."""
        r = occ.resolution
        scan, start = column_scan(
            self.scan_lidar(position), slab_lifts(self.lidar, r), r, self.ray_starts(r)[1]
        )
        return occ.integrate(*scan, start=start, truth=self._truth_for(occ))
