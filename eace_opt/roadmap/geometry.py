"""Configuration and motion validity of the two robots against the occupancy map.

Every check asks the map for *known-free* space (unknown blocks), in batches, so one call
validates many candidate configurations or edges at once.

- Air configuration: the UAV body box (half-extent ``body_half_m``) is free and the centre
  lies between the flight heights.
- Ground configuration: the node sits at the UGV sensor height; the body box spans from
  half a voxel above the floor plane z = 0 (wheel clearance; the first voxel layer above the
  floor is still checked) up to ``height_m`` over the footprint, and must be free; the floor
  under the footprint must not be known-free (a known-free voxel there is a hole or a drop).
- Air edge: the body box swept along the segment is free. Ground edge: the body box swept
  along the segment is free and the floor under the centre line is not known-free.
- Take-off / landing column between an air node and a ground node: the UAV body swept from
  its landing pose on top of the UGV (``height_m + body_half_m``) to the air node is free.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eace_opt.mapping.occupancy import FREE, OccupancyMap
from eace_opt.robots import UAVParams, UGVParams

__all__ = ["RobotGeometry"]

_EPS = 1e-6


@dataclass(frozen=True)
class RobotGeometry:
    """Boxes and heights used by every validity check of the dual-layer PRM.

    Build it with :meth:`from_params`; all lengths are metres.
    """

    uav_half: tuple[float, float, float]
    air_z_min: float
    air_z_max: float
    ground_z: float
    ugv_half: tuple[float, float, float]
    ugv_body_z: float
    land_z: float
    takeoff_z: float
    resolution: float

    @classmethod
    def from_params(cls, uav: UAVParams, ugv: UGVParams, resolution: float = 0.1) -> RobotGeometry:
        """Derive the boxes from the robot parameters and the map resolution."""
        if resolution <= 0:
            raise ValueError(f"resolution must be > 0, got {resolution}")
        if ugv.height_m <= resolution:
            raise ValueError(f"UGVParams.height_m must exceed one voxel ({resolution} m)")
        b = float(uav.body_half_m)
        bottom = resolution / 2.0
        half_z = (ugv.height_m - bottom) / 2.0 - _EPS
        land_z = float(ugv.height_m + b)
        return cls(
            uav_half=(b, b, b),
            air_z_min=float(uav.min_flight_z_m),
            air_z_max=float(uav.max_flight_z_m),
            ground_z=float(ugv.sensor_z_m),
            ugv_half=(float(ugv.footprint_half_m), float(ugv.footprint_half_m), half_z),
            ugv_body_z=float((bottom + ugv.height_m) / 2.0),
            land_z=land_z,
            takeoff_z=float(max(uav.min_flight_z_m, land_z)),
            resolution=float(resolution),
        )

    # ------------------------------------------------------------------ air layer
    def air_free(self, occ: OccupancyMap, points: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: UAV body box free at each point and the point between flight heights."""
        p = _as_points(points)
        if len(p) == 0:
            return np.zeros(0, dtype=bool)
        z_ok = (p[:, 2] >= self.air_z_min - _EPS) & (p[:, 2] <= self.air_z_max + _EPS)
        out = np.zeros(len(p), dtype=bool)
        if z_ok.any():
            out[z_ok] = occ.boxes_are_free(p[z_ok], np.asarray(self.uav_half))
        return out

    def air_segments_free(self, occ: OccupancyMap, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: the UAV body swept from ``a[i]`` to ``b[i]`` stays in free space."""
        a, b = _as_points(a), _as_points(b)
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        return np.asarray(occ.segments_are_free(a, b, np.asarray(self.uav_half)), dtype=bool)

    # ------------------------------------------------------------------ ground layer
    def ground_free(self, occ: OccupancyMap, points: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: UGV body free over the footprint at ``points[:, :2]``, floor below."""
        p = _as_points(points)
        if len(p) == 0:
            return np.zeros(0, dtype=bool)
        body = self._body(p)
        ok = np.asarray(occ.boxes_are_free(body, np.asarray(self.ugv_half)), dtype=bool)
        if ok.any():
            ok[ok] = self._floor_ok(occ, p[ok, :2])
        return ok

    def ground_segments_free(self, occ: OccupancyMap, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: the UGV body swept from ``a[i]`` to ``b[i]`` is free, floor below."""
        a, b = _as_points(a), _as_points(b)
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        ok = np.asarray(
            occ.segments_are_free(self._body(a), self._body(b), np.asarray(self.ugv_half)),
            dtype=bool,
        )
        if not ok.any():
            return ok
        idx = np.flatnonzero(ok)
        length = np.linalg.norm(b[idx, :2] - a[idx, :2], axis=1)
        steps = np.maximum(1, np.ceil(length / self.resolution).astype(int))
        owner = np.repeat(np.arange(len(idx)), steps + 1)
        first = np.cumsum(steps + 1) - (steps + 1)
        t = (np.arange(len(owner)) - first[owner]) / steps[owner]
        xy = a[idx[owner], :2] + t[:, None] * (b[idx[owner], :2] - a[idx[owner], :2])
        floor = self._floor_ok(occ, xy, corners=False)
        bad = np.zeros(len(idx), dtype=bool)
        np.logical_or.at(bad, owner, ~floor)
        ok[idx[bad]] = False
        return ok

    # ------------------------------------------------------------------ rendezvous
    def landing_pose(self, ground: np.ndarray) -> np.ndarray:
        """UAV centre when sitting on the UGV at ground node positions ``ground``."""
        g = _as_points(ground).copy()
        g[:, 2] = self.land_z
        return g

    def column_free(self, occ: OccupancyMap, air: np.ndarray, ground: np.ndarray) -> np.ndarray:
        """``(N,)`` bool: take-off/landing between ``air[i]`` and the UGV at ``ground[i]``."""
        air = _as_points(air)
        if len(air) == 0:
            return np.zeros(0, dtype=bool)
        return self.air_segments_free(occ, self.landing_pose(ground), air)

    # ------------------------------------------------------------------ helpers
    def _body(self, p: np.ndarray) -> np.ndarray:
        body = np.array(p, dtype=float, copy=True)
        body[:, 2] = self.ugv_body_z
        return body

    def _floor_ok(self, occ: OccupancyMap, xy: np.ndarray, *, corners: bool = True) -> np.ndarray:
        """No known-free voxel right below the floor plane nor in the floor layer.

        Probes z = -r/2 and z = +r/2 under the centre (and the footprint corners): a map that
        starts at z = 0 answers OCCUPIED below it, a mapped floor answers OCCUPIED in its layer.
        """
        offsets = [(0.0, 0.0)]
        if corners:
            h = self.ugv_half[0]
            offsets += [(-h, -h), (-h, h), (h, -h), (h, h)]
        off = np.asarray(offsets)
        n, k = len(xy), len(off)
        pts_xy = (xy[:, None, :] + off[None, :, :]).reshape(-1, 2)
        r = self.resolution
        below = np.column_stack([pts_xy, np.full(len(pts_xy), -r / 2)])
        layer = np.column_stack([pts_xy, np.full(len(pts_xy), r / 2)])
        hole = (occ.states(below) == FREE) & (occ.states(layer) == FREE)
        return ~hole.reshape(n, k).any(axis=1)


def _as_points(p: np.ndarray) -> np.ndarray:
    arr = np.asarray(p, dtype=float)
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"expected points of shape (N, 3), got {arr.shape}")
    return arr
