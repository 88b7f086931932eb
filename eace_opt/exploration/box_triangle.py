"""Exact overlap of axis-aligned boxes and triangles (separating-axis test), vectorised.

The trajectory checks of a mesh world test every sampled body box against the model's
triangles themselves (:func:`boxes_hit_triangles`), not against their voxelisation: a body
6 cm from a wall whose voxel it enters does not collide; a body that cuts a triangle of zero
thickness does. Touching (overlap within ``tol``) is not a collision.

For a box of centre ``c`` and half-extents ``h`` and a triangle ``v0 v1 v2`` the test
(Akenine-Möller 2001) looks for a separating axis among the box's three axes (done by the
bounding-box prefilter), the triangle's normal and the nine cross products of a triangle
edge with a box axis.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["box_triangle_pairs_overlap", "boxes_hit_triangles"]

_CHUNK = 256


def box_triangle_pairs_overlap(
    centers: NDArray[np.float64], halves: NDArray[np.float64], tris: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """``(P,)`` bool: box ``centers[p] ± halves[p]`` meets triangle ``tris[p]`` (``(P, 3, 3)``),
    given that their bounding boxes overlap."""
    v = tris - centers[:, None, :]  # (P, 3 vertices, 3)
    e = np.stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 1], v[:, 0] - v[:, 2]], axis=1)
    sep = np.zeros(len(v), dtype=bool)
    # triangle normal
    n = np.cross(e[:, 0], e[:, 1])
    d = np.einsum("pi,pi->p", n, v[:, 0])
    sep |= np.abs(d) > np.einsum("pi,pi->p", np.abs(n), halves)
    # edge x box-axis
    for j in range(3):
        unit = np.zeros(3)
        unit[j] = 1.0
        a = np.cross(e, unit)  # (P, 3 edges, 3)
        p = np.einsum("pei,pki->pek", a, v)  # projections of the 3 vertices on each axis
        r = np.einsum("pei,pi->pe", np.abs(a), halves)
        sep |= np.any((p.min(axis=2) > r) | (p.max(axis=2) < -r), axis=1)
    return ~sep


def boxes_hit_triangles(
    lo: ArrayLike, hi: ArrayLike, tris: ArrayLike, tol: float = 1e-6
) -> NDArray[np.bool_]:
    """``(n,)`` bool: box ``[lo[i], hi[i]]`` overlaps some triangle of ``tris`` ``(m, 3, 3)``
    by more than ``tol`` (the box is shrunk by ``tol`` first)."""
    lo_a = np.atleast_2d(np.asarray(lo, dtype=np.float64)) + tol
    hi_a = np.atleast_2d(np.asarray(hi, dtype=np.float64)) - tol
    T = np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)
    out = np.zeros(len(lo_a), dtype=bool)
    if len(T) == 0 or len(lo_a) == 0:
        return out
    t_lo, t_hi = T.min(axis=1), T.max(axis=1)
    keep = np.all((t_hi >= lo_a.min(axis=0)) & (t_lo <= hi_a.max(axis=0)), axis=1)
    T, t_lo, t_hi = T[keep], t_lo[keep], t_hi[keep]
    for s in range(0, len(lo_a), _CHUNK):
        blo, bhi = lo_a[s : s + _CHUNK], hi_a[s : s + _CHUNK]
        near = np.all((t_hi[None] >= blo[:, None]) & (t_lo[None] <= bhi[:, None]), axis=2)
        bi, ti = np.nonzero(near)
        if len(bi) == 0:
            continue
        c = (blo[bi] + bhi[bi]) / 2
        h = np.maximum((bhi[bi] - blo[bi]) / 2, 0.0)
        hit = box_triangle_pairs_overlap(c, h, T[ti])
        out[s + np.unique(bi[hit])] = True
    return out
