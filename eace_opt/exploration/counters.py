"""The explored fraction: an incremental count of mapped voxels in the explorable set."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["ExploredCounter", "map_grid"]


def map_grid(occ: Any) -> np.ndarray:
    """The map's state array, read-only (keeps the map's query caches valid)."""
    view = getattr(occ, "grid_view", None)
    return np.asarray(view if view is not None else occ.grid)


class ExploredCounter:
    """Incremental count of mapped voxels inside the world's explorable set.

    A voxel never returns to unknown, so the count only grows: each sensor integration
    reports the voxels whose state changed and only those are looked at.
    """

    def __init__(self, explorable: np.ndarray, grid: np.ndarray) -> None:
        self._mask = np.asarray(explorable, dtype=bool).ravel()
        self.total = int(self._mask.sum())
        if self.total == 0:
            raise ValueError("the world's explorable set is empty")
        flat = np.asarray(grid).ravel()
        self._known = self._mask & (flat != 0)
        self.count = int(self._known.sum())

    def update(self, grid: np.ndarray, changed: np.ndarray) -> int:
        """Account for ``changed`` flat indices; returns the number of newly mapped voxels."""
        idx = np.asarray(changed, dtype=np.int64).ravel()
        if idx.size == 0:
            return 0
        flat = np.asarray(grid).ravel()
        idx = idx[self._mask[idx] & ~self._known[idx] & (flat[idx] != 0)]
        if idx.size == 0:
            return 0
        idx = np.unique(idx)
        self._known[idx] = True
        self.count += int(idx.size)
        return int(idx.size)

    @property
    def fraction(self) -> float:
        """Explored fraction of the explorable set."""
        return self.count / self.total
