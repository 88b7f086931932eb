"""Box primitives for ground-truth worlds: mesh, analytic voxelisation and collision queries.

A world is a list of axis-aligned boxes. The boxes give both the Open3D triangle mesh the
sensors ray cast against and the ground-truth occupancy grid, computed analytically (a voxel
is occupied when its centre lies in a box). Open3D's ``compute_occupancy`` is not used: its
parity test is unreliable on touching boxes. Box corners are placed on the voxel lattice of
the default resolution (0.1 m), so at that resolution mesh and grid agree exactly.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eace_opt.boxes import Box

if TYPE_CHECKING:
    import open3d as o3d

__all__ = ["KIND_COLORS", "Box", "boxes_to_mesh", "voxelise_boxes"]

KIND_COLORS: dict[str, tuple[float, float, float]] = {
    "floor": (0.80, 0.78, 0.74),
    "wall": (0.62, 0.64, 0.68),
    "tunnel": (0.80, 0.52, 0.30),
    "scaffold": (0.30, 0.52, 0.80),
    "object": (0.85, 0.70, 0.25),
    "clutter": (0.55, 0.60, 0.45),
}


def boxes_to_mesh(boxes: Iterable[Box]) -> o3d.geometry.TriangleMesh:
    """One Open3D triangle mesh (12 triangles per box, vertex colours by kind)."""
    import open3d as o3d

    verts, tris, cols = [], [], []
    unit = np.array(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1]],
        dtype=np.float64,
    )
    faces = np.array(
        [
            [0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
            [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5],
        ],
        dtype=np.int32,
    )  # fmt: skip
    for i, b in enumerate(boxes):
        lo, hi = np.asarray(b.lo), np.asarray(b.hi)
        verts.append(lo + unit * (hi - lo))
        tris.append(faces + 8 * i)
        cols.append(np.tile(KIND_COLORS.get(b.kind, KIND_COLORS["clutter"]), (8, 1)))
    mesh = o3d.geometry.TriangleMesh()
    if verts:
        mesh.vertices = o3d.utility.Vector3dVector(np.concatenate(verts))
        mesh.triangles = o3d.utility.Vector3iVector(np.concatenate(tris))
        mesh.vertex_colors = o3d.utility.Vector3dVector(np.concatenate(cols))
        mesh.compute_triangle_normals()
    return mesh


def voxelise_boxes(
    boxes: Sequence[Box],
    origin: ArrayLike,
    shape: tuple[int, int, int],
    resolution: float,
) -> NDArray[np.bool_]:
    """Boolean grid: voxel occupied iff its centre lies in (the closed) one of ``boxes``."""
    o = np.asarray(origin, dtype=np.float64)
    occ = np.zeros(shape, dtype=bool)
    lim = np.asarray(shape)
    for b in boxes:
        i0 = np.ceil((np.asarray(b.lo) - o) / resolution - 0.5 - 1e-9).astype(np.int64)
        i1 = np.floor((np.asarray(b.hi) - o) / resolution - 0.5 + 1e-9).astype(np.int64) + 1
        i0 = np.clip(i0, 0, lim)
        i1 = np.clip(i1, 0, lim)
        occ[i0[0] : i1[0], i0[1] : i1[1], i0[2] : i1[2]] = True
    return occ
