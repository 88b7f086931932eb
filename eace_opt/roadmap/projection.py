"""The projection π of air configurations to the ground (paper §II and §III-A).

π(ξ^uav) is the nearest feasible ground configuration below ξ^uav: the ground position
straight below when the UGV fits there, otherwise the nearest position on rings of growing
radius around it. A ground position is feasible when the UGV body and floor are valid
there (:meth:`RobotGeometry.ground_free`) and the take-off/landing column between the UGV
and the air node is free (:meth:`RobotGeometry.column_free`). All air nodes of a batch are
projected with two vectorised map queries.
"""

from __future__ import annotations

import numpy as np

from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.roadmap.geometry import RobotGeometry

__all__ = ["project_to_ground", "ring_offsets"]


def ring_offsets(radius_m: float, step_m: float) -> list[np.ndarray]:
    """Horizontal offset rings: ``[(1, 2) origin, (m1, 2) ring at step, ...]`` up to ``radius_m``.

    Rings come in order of distance, so the first valid offset found ring by ring is the
    nearest (up to the ring spacing).
    """
    rings = [np.zeros((1, 2))]
    n_rings = int(np.floor(radius_m / step_m + 1e-9))
    for i in range(1, n_rings + 1):
        rho = i * step_m
        m = max(6, int(np.ceil(2 * np.pi * rho / step_m)))
        ang = 2 * np.pi * np.arange(m) / m
        rings.append(np.column_stack([rho * np.cos(ang), rho * np.sin(ang)]))
    return rings


def project_to_ground(
    geom: RobotGeometry, occ: OccupancyMap, air: np.ndarray, rings: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Project air positions ``(N, 3)`` to the ground, ring by ring.

    Only the air positions still unresolved are tried on the next ring, so the common case
    (the UGV fits straight below) costs one batched query.

    Returns
    -------
    ground : (N, 3) float
        π of each air position (meaningless where ``ok`` is False).
    ok : (N,) bool
        Whether a feasible ground configuration with a free column exists.
    """
    air = np.asarray(air, dtype=float).reshape(-1, 3)
    n = len(air)
    ground = np.zeros((n, 3))
    ok = np.zeros(n, dtype=bool)
    for offsets in rings:
        todo = np.flatnonzero(~ok)
        if len(todo) == 0:
            break
        k = len(offsets)
        cand = np.empty((len(todo), k, 3))
        cand[:, :, :2] = air[todo, None, :2] + offsets[None, :, :]
        cand[:, :, 2] = geom.ground_z
        flat = cand.reshape(-1, 3)
        valid = geom.ground_free(occ, flat)
        if not valid.any():
            continue
        idx = np.flatnonzero(valid)
        valid[idx] = geom.column_free(occ, air[todo[idx // k]], flat[idx])
        valid = valid.reshape(len(todo), k)
        hit = valid.any(axis=1)
        first = np.argmax(valid, axis=1)
        ground[todo[hit]] = cand[np.flatnonzero(hit), first[hit]]
        ok[todo[hit]] = True
    return ground, ok
