"""What every GRASP kernel shares: the numba decorator, the read-only inputs bundled in one
tuple, the random stream and the route measures.

Kernels work in place on a route buffer ``route`` (int64, capacity ``n + 2``) whose first
``m`` entries are the route from start to end (a closed tour repeats the depot at both ends,
so tours and paths share one code path with fixed endpoints). ``visited`` flags the nodes on
the route; ``allowed`` flags the nodes that may be inserted (positive reward, not an
endpoint, not forbidden by the caller). The inputs that never change during a run travel
together as one :class:`Arrays` tuple, the random stream as one :class:`Uniforms` tuple;
numba compiles both as plain tuples, so the bundles cost nothing at run time.

The kernels are compiled with numba when it is installed (``cache=True``); without numba, or
with ``NUMBA_DISABLE_JIT=1``, they run as plain Python with identical results. Numba's disk
cache does not notice edits to a kernel called from another module: after changing one of
these modules, delete the ``__pycache__`` entries of the package (or set
``NUMBA_CACHE_DIR`` to a fresh directory) before measuring.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from eace_opt.jit import njit

__all__ = [
    "EPS",
    "RATIO_EPS",
    "Arrays",
    "Uniforms",
    "draw",
    "njit",
    "route_length",
    "route_reward",
]

EPS = 1e-9
"""Minimum length decrease that counts as an improvement (avoids cycling on round-off)."""

RATIO_EPS = 1e-9
"""Added to insertion detours in the ratio score / detour."""


class Arrays(NamedTuple):
    """The read-only inputs of every kernel call of one run."""

    d: np.ndarray
    """Distances, C-contiguous float64 ``(n, n)``."""
    dt: np.ndarray
    """The transpose of ``d`` (``d`` itself when symmetric), so insertion scans read rows."""
    rewards: np.ndarray
    """Node rewards, float64 ``(n,)``."""
    limit: float
    """The budget plus the feasibility tolerance used inside the search."""
    sym: bool
    """Whether ``d`` is symmetric (2-opt and reversed or-opt are valid only then)."""


class Uniforms(NamedTuple):
    """Uniforms in [0, 1) drawn by the caller's generator, read cyclically through ``state[0]``.

    The kernels hold no random state of their own, so results are the same with and without
    numba.
    """

    values: np.ndarray
    state: np.ndarray


@njit(cache=True)
def draw(rs):
    """Next uniform from the cyclic random stream ``rs``."""
    k = rs.state[0]
    rs.state[0] = k + 1
    return rs.values[k % rs.values.size]


@njit(cache=True)
def route_length(route, m, d):
    """Length of the first ``m`` entries of ``route``."""
    s = 0.0
    for i in range(m - 1):
        s += d[route[i], route[i + 1]]
    return s


@njit(cache=True)
def route_reward(route, m, rewards, is_tour):
    """Reward of the route (a tour's depot counted once)."""
    s = 0.0
    last = m - 1 if is_tour and m > 1 else m
    for i in range(last):
        s += rewards[route[i]]
    return s
