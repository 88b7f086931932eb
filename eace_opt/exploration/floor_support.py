"""The floor under a body, from the ground truth's boxes and triangles (for the trajectory checks).

:func:`floor_heights` finds, for points ``(x, y)``, the highest surface at or below a height
``z_top``: the top of a box over the point (a box reaching above ``z_top`` counts as
``z_top``) or a triangle crossed by the vertical line through the point (its height there by
barycentric interpolation). It reads only box corners and triangle vertices, so the trajectory
checker can ask it where the UGV stood without importing the planner's map or the world's
traversability code (which ray casts through Open3D).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from eace_opt.boxes import Box

__all__ = ["floor_heights"]

_CELL_M = 1.0
_EPS = 1e-9


def _box_floor(xy: NDArray[np.float64], boxes: Sequence[Box], z_top: float) -> NDArray[np.float64]:
    out = np.full(len(xy), -np.inf)
    for b in boxes:
        if b.lo[2] > z_top:
            continue
        over = (
            (xy[:, 0] >= b.lo[0] - _EPS)
            & (xy[:, 0] <= b.hi[0] + _EPS)
            & (xy[:, 1] >= b.lo[1] - _EPS)
            & (xy[:, 1] <= b.hi[1] + _EPS)
        )
        out[over] = np.maximum(out[over], min(float(b.hi[2]), z_top))
    return out


def _triangle_floor(
    xy: NDArray[np.float64], tris: NDArray[np.float64], z_top: float
) -> NDArray[np.float64]:
    out = np.full(len(xy), -np.inf)
    tris = tris[tris[:, :, 2].min(axis=1) <= z_top]
    if len(tris) == 0 or len(xy) == 0:
        return out
    lo, hi = tris[:, :, :2].min(axis=1), tris[:, :, :2].max(axis=1)
    cell = np.floor(xy / _CELL_M).astype(np.int64)
    for key in np.unique(cell, axis=0):
        here = np.flatnonzero((cell == key).all(axis=1))
        c_lo, c_hi = key * _CELL_M, (key + 1) * _CELL_M
        near = np.flatnonzero((lo <= c_hi + _EPS).all(axis=1) & (hi >= c_lo - _EPS).all(axis=1))
        if len(near) == 0:
            continue
        t = tris[near]
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        p = xy[here][:, None, :]  # (k, 1, 2)
        v0, v1 = (b - a)[None, :, :2], (c - a)[None, :, :2]
        v2 = p - a[None, :, :2]
        den = v0[..., 0] * v1[..., 1] - v1[..., 0] * v0[..., 1]
        flat = np.abs(den) < 1e-12  # vertical triangles: no height under a point
        den = np.where(flat, 1.0, den)
        u = (v2[..., 0] * v1[..., 1] - v1[..., 0] * v2[..., 1]) / den
        w = (v0[..., 0] * v2[..., 1] - v2[..., 0] * v0[..., 1]) / den
        inside = ~flat & (u >= -_EPS) & (w >= -_EPS) & (u + w <= 1 + _EPS)
        z = a[None, :, 2] + u * (b - a)[None, :, 2] + w * (c - a)[None, :, 2]
        z = np.where(inside & (z <= z_top + _EPS), z, -np.inf)
        out[here] = np.maximum(out[here], z.max(axis=1))
    return out


def floor_heights(
    xy: NDArray[np.float64],
    boxes: Sequence[Box],
    triangles: NDArray[np.float64] | None,
    z_top: float,
) -> NDArray[np.float64]:
    """``(n,)``: the highest box top or triangle at or below ``z_top`` under each point
    ``xy[i]`` (``-inf`` where there is none)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    out = _box_floor(xy, boxes, z_top)
    if triangles is not None and len(triangles):
        out = np.maximum(out, _triangle_floor(xy, np.asarray(triangles, float), z_top))
    return out
