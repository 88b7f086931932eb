"""Occupied voxels merged into a few axis-aligned boxes (for box-based collision checks).

Runs of occupied voxels along z are merged first, then equal runs of neighbouring columns
along y, then equal strips along x. The boxes cover exactly the occupied voxel cells, so a
body overlaps a box iff it overlaps an occupied voxel (a wall of a mesh world becomes a
handful of boxes, not thousands of cubes).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eace_opt.boxes import Box

__all__ = ["voxel_runs", "voxels_to_boxes"]


def _runs_1d(mask: NDArray[np.bool_]) -> tuple[NDArray[np.int64], ...]:
    """Runs of True along the last axis of a 2-D mask: ``(row, start, stop)`` arrays."""
    pad = np.zeros((mask.shape[0], 1), dtype=np.int8)
    d = np.diff(np.concatenate([pad, mask.astype(np.int8), pad], axis=1), axis=1)
    r0, c0 = np.nonzero(d == 1)
    _, c1 = np.nonzero(d == -1)
    return r0.astype(np.int64), c0.astype(np.int64), c1.astype(np.int64)


def _merge(keys: NDArray[np.int64], pos: NDArray[np.int64]) -> NDArray[np.int64]:
    """Merge rows with equal ``keys`` at consecutive ``pos``: ``(key..., pos0, pos1)`` rows."""
    if len(pos) == 0:
        return np.zeros((0, keys.shape[1] + 2), dtype=np.int64)
    order = np.lexsort((pos, *keys.T[::-1]))
    k, p = keys[order], pos[order]
    new = np.ones(len(p), dtype=bool)
    new[1:] = np.any(k[1:] != k[:-1], axis=1) | (p[1:] != p[:-1] + 1)
    starts = np.flatnonzero(new)
    ends = np.r_[starts[1:], len(p)] - 1
    return np.column_stack([k[starts], p[starts], p[ends] + 1])


def voxel_runs(occupied: NDArray[np.bool_]) -> NDArray[np.int64]:
    """``(m, 6)`` index boxes ``[i0, j0, k0, i1, j1, k1)`` covering exactly the occupied voxels."""
    nx, ny, nz = occupied.shape
    col, k0, k1 = _runs_1d(occupied.reshape(nx * ny, nz))
    i, j = col // ny, col % ny
    # merge along y: key (i, k0, k1), position j
    strips = _merge(np.column_stack([i, k0, k1]), j)  # i, k0, k1, j0, j1
    # merge along x: key (j0, j1, k0, k1), position i
    slabs = _merge(strips[:, [3, 4, 1, 2]], strips[:, 0])  # j0, j1, k0, k1, i0, i1
    return np.column_stack(
        [slabs[:, 4], slabs[:, 0], slabs[:, 2], slabs[:, 5], slabs[:, 1], slabs[:, 3]]
    )


def voxels_to_boxes(
    occupied: NDArray[np.bool_], origin: ArrayLike, resolution: float, kind: str = "voxels"
) -> tuple[Box, ...]:
    """The occupied voxels of a grid with corner ``origin`` as merged world boxes."""
    o = np.asarray(origin, dtype=np.float64)
    idx = voxel_runs(np.asarray(occupied, dtype=bool))
    lo = o + idx[:, :3] * resolution
    hi = o + idx[:, 3:] * resolution
    return tuple(Box(tuple(a), tuple(b), kind) for a, b in zip(lo, hi, strict=True))
