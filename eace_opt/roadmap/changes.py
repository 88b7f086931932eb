"""Where the map changed since the last roadmap update, queried by axis-aligned boxes.

The roadmap re-validates only nodes and edges near voxels that became occupied, and retries
missing connections only near voxels that became free. A changed-voxel mask is reduced to
coarse blocks and turned into a 3-D summed-area table, so "is any changed voxel within
``reach`` of this point?" costs eight lookups per point, for all points at once.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np

from eace_opt.mapping.summed_area import box_counts, summed_area_table

__all__ = ["ChangeIndex"]


class ChangeIndex:
    """Conservative box queries on a boolean voxel mask.

    Parameters
    ----------
    mask
        ``(nx, ny, nz)`` bool, True where a voxel changed.
    corner
        World coordinates of the minimum corner of voxel (0, 0, 0).
    resolution
        Voxel edge (m).
    block
        Voxels per coarse block edge; a block counts as changed if any voxel in it did.
    """

    def __init__(
        self, mask: np.ndarray, corner: np.ndarray, resolution: float, block: int = 5
    ) -> None:
        m = np.asarray(mask, dtype=bool)
        self._corner = np.asarray(corner, dtype=float)
        self._cell = float(resolution) * block
        shape = tuple(-(-s // block) for s in m.shape)
        ijk = np.unravel_index(np.flatnonzero(m), m.shape)
        self.any = len(ijk[0]) > 0
        coarse = np.zeros(shape, dtype=bool)
        coarse[ijk[0] // block, ijk[1] // block, ijk[2] // block] = True
        self._shape = np.array(shape)
        self._sat = summed_area_table(coarse, np.int64)

    def near(self, points: np.ndarray, reach_m: float | np.ndarray) -> np.ndarray:
        """``(N,)`` bool: some changed voxel may lie in the box ``points ± reach_m``."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        if not self.any or len(p) == 0:
            return np.zeros(len(p), dtype=bool)
        reach = np.broadcast_to(np.asarray(reach_m, dtype=float), (3,))
        lo = np.floor((p - reach - self._corner) / self._cell).astype(int)
        hi = np.floor((p + reach - self._corner) / self._cell).astype(int)
        lo = np.clip(lo, 0, self._shape - 1)
        hi = np.clip(hi, 0, self._shape - 1) + 1
        return box_counts(self._sat, lo, hi) > 0

    def near_or_kept(
        self,
        ids: Sequence[int] | np.ndarray,
        points: np.ndarray,
        reach_m: float | np.ndarray,
        keep: Collection[int],
    ) -> list[int]:
        """The ``ids`` (in order) whose point is :meth:`near` a change or that are in ``keep``."""
        near = self.near(points, reach_m)
        return [int(u) for u, k in zip(ids, near, strict=True) if k or u in keep]
