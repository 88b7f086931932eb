"""3-D summed-area tables: the count of set voxels in any axis-aligned box in eight lookups.

Used by the occupancy map (is a robot box free?) and by the roadmap's change index (did any
voxel change near this point?), for many boxes at once.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["box_counts", "summed_area_table"]


def summed_area_table(mask: ArrayLike, dtype: type = np.int32) -> NDArray[np.integer]:
    """Summed-area table of a 3-D mask, shape ``mask.shape + 1`` with a zero border."""
    m = np.asarray(mask)
    sat = np.zeros(tuple(s + 1 for s in m.shape), dtype=dtype)
    sat[1:, 1:, 1:] = m.astype(dtype).cumsum(0).cumsum(1).cumsum(2)
    return sat


def box_counts(sat: NDArray[np.integer], lo: ArrayLike, hi: ArrayLike) -> NDArray[np.integer]:
    """Set voxels in the half-open index boxes ``[lo, hi)``; ``lo``, ``hi`` are ``(N, 3)``."""
    x0, y0, z0 = np.asarray(lo).T
    x1, y1, z1 = np.asarray(hi).T
    return (
        sat[x1, y1, z1]
        - sat[x0, y1, z1]
        - sat[x1, y0, z1]
        - sat[x1, y1, z0]
        + sat[x0, y0, z1]
        + sat[x0, y1, z0]
        + sat[x1, y0, z0]
        - sat[x0, y0, z0]
    )
