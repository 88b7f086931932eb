"""Read exported maps back with other tools' readers (Open3D for PLY, OctoMap for .bt)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from eace_opt.mapping.occupancy import OccupancyMap


def indices_of(occ: OccupancyMap, points: np.ndarray) -> set[tuple[int, int, int]]:
    """The voxel indices of ``occ`` whose centres are nearest ``points`` (within half a voxel)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    ijk = np.rint((p - occ.origin) / occ.resolution - 0.5).astype(np.int64)
    return {tuple(int(v) for v in row) for row in ijk}


def state_set(occ: OccupancyMap, state: int) -> set[tuple[int, int, int]]:
    """The voxel indices of ``occ`` in ``state``."""
    return {tuple(int(v) for v in row) for row in np.argwhere(occ.grid_view == state)}


def ply_occupied(path: Path, occ: OccupancyMap) -> set[tuple[int, int, int]]:
    """Voxel indices of the points of a PLY file as Open3D reads them."""
    import open3d as o3d

    cloud = o3d.io.read_point_cloud(str(path))
    return indices_of(occ, np.asarray(cloud.points))


def octomap_sets(
    path: Path, occ: OccupancyMap
) -> tuple[set[tuple[int, int, int]], set[tuple[int, int, int]]]:
    """Occupied and free voxel indices of a ``.bt`` file as OctoMap reads it."""
    import octomap

    tree = octomap.OcTree(str(path).encode())
    assert abs(tree.getResolution() - occ.resolution) < 1e-9
    occupied, free = tree.extractPointCloud()
    return indices_of(occ, occupied), indices_of(occ, free)
