"""A small hand-made world for the roadmap tests: a low tunnel and a raised platform.

The ground truth is an :class:`OccupancyMap` with every voxel FREE or OCCUPIED, so the
expected answers are known: the tunnel (0.9 m high) admits the UGV (0.5 m) but not the UAV
(lowest flight height 1.0 m, body half 0.2 m), and the platform top (z = 2.0 m) holds a
crate that only the UAV can see.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eace_opt.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

TUNNEL_INSIDE = ((2.0, -1.4, 0.0), (6.0, 1.4, 0.9))
PLATFORM_TOP = ((-4.5, -3.5, 2.0), (-1.5, -0.5, 2.4))


@dataclass
class Frontier:
    """Stand-in with the fields sampling reads (centre, radius, weight)."""

    center: np.ndarray
    radius_m: float
    weight: float


def make_truth() -> OccupancyMap:
    """Ground truth: 14 x 10 x 3 m, floor slab in the bottom layer."""
    m = OccupancyMap((-6.0, -5.0, -0.1), (8.0, 5.0, 3.0), 0.1)
    m.fill_box((-6, -5, 0.0), (8, 5, 3.0), FREE)
    m.fill_box((-6, -5, -0.1), (8, 5, -0.01), OCCUPIED)
    # Tunnel: two side walls and a roof, open at both ends (x = 2 and x = 6).
    m.fill_box((2.0, -1.6, 0.0), (6.0, -1.45, 1.0), OCCUPIED)
    m.fill_box((2.0, 1.45, 0.0), (6.0, 1.6, 1.0), OCCUPIED)
    m.fill_box((2.0, -1.6, 0.91), (6.0, 1.6, 1.0), OCCUPIED)
    # Platform at 1.9-2.0 m on four posts, a crate on top.
    for x, y in ((-4.5, -3.5), (-4.5, -0.6), (-1.6, -3.5), (-1.6, -0.6)):
        m.fill_box((x, y, 0.0), (x + 0.1, y + 0.1, 1.9), OCCUPIED)
    m.fill_box((-4.5, -3.5, 1.91), (-1.5, -0.5, 2.0), OCCUPIED)
    m.fill_box((-3.3, -2.3, 2.01), (-2.7, -1.7, 2.4), OCCUPIED)
    # A pillar in the open.
    m.fill_box((0.5, 2.0, 0.0), (1.0, 2.5, 3.0), OCCUPIED)
    return m


def mapped_within(truth: OccupancyMap, lo: tuple, hi: tuple) -> OccupancyMap:
    """The truth inside the box ``[lo, hi]``, unknown elsewhere."""
    m = truth.copy()
    keep = np.zeros(m.shape, dtype=bool)
    i0 = np.clip(m.world_to_index(np.asarray(lo, float)), 0, np.asarray(m.shape))
    i1 = np.clip(m.world_to_index(np.asarray(hi, float)), 0, np.asarray(m.shape))
    keep[i0[0] : i1[0], i0[1] : i1[1], i0[2] : i1[2]] = True
    g = m.grid
    g[~keep] = UNKNOWN
    return m


def in_box(p: np.ndarray, box: tuple) -> np.ndarray:
    """Rows of ``p`` inside the axis-aligned box ``(lo, hi)``."""
    lo, hi = (np.asarray(b, float) for b in box)
    return np.all((p >= lo) & (p <= hi), axis=1)
