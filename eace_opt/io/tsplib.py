"""TSPLIB distance functions (integer distances exactly as TSPLIB 95 defines them).

``EUC_2D`` rounds to the nearest integer (half up), ``CEIL_2D`` rounds up, ``ATT`` is the
pseudo-Euclidean distance rounded up, ``GEO`` the geographic distance of coordinates written
as ``DDD.MM`` (degrees.minutes), with the constants of the TSPLIB reference code.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from eace_opt.memory import check_fits, dense_matrix_bytes

__all__ = [
    "COORD_TYPES",
    "EXPLICIT_FORMATS",
    "coord_distances",
    "expected_weight_count",
    "matrix_from_weights",
]

COORD_TYPES = ("EUC_2D", "CEIL_2D", "ATT", "GEO")
"""Coordinate-based ``EDGE_WEIGHT_TYPE`` values this toolkit computes."""

EXPLICIT_FORMATS = ("FULL_MATRIX", "LOWER_DIAG_ROW", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW")
"""``EDGE_WEIGHT_FORMAT`` values accepted for ``EDGE_WEIGHT_TYPE: EXPLICIT``."""

_GEO_PI = 3.141592
_GEO_RRR = 6378.388


def _geo_radians(x: np.ndarray) -> np.ndarray:
    deg = np.trunc(x)
    minutes = x - deg
    return _GEO_PI * (deg + 5.0 * minutes / 3.0) / 180.0


CHUNK_BYTES = 32 * 2**20
"""Size of the temporaries of one row block of :func:`coord_distances`."""


def _planar_block(out: np.ndarray, x: np.ndarray, y: np.ndarray, lo: int, kind: str) -> None:
    """Rows ``lo:lo + len(out)`` of an ``EUC_2D`` or ``CEIL_2D`` matrix, computed in ``out``.

    ``sqrt(dx*dx + dy*dy)`` with one temporary of the block's size, written in place: large
    matrices are bound by memory traffic, not arithmetic."""
    hi = lo + out.shape[0]
    np.subtract(x[lo:hi, None], x[None, :], out=out)
    np.multiply(out, out, out=out)
    dy = np.subtract(y[lo:hi, None], y[None, :])
    np.multiply(dy, dy, out=dy)
    np.add(out, dy, out=out)
    np.sqrt(out, out=out)
    if kind == "CEIL_2D":
        np.ceil(out, out=out)
    else:
        np.add(out, 0.5, out=out)
        np.floor(out, out=out)


def _block(pts: np.ndarray, lo: int, hi: int, kind: str) -> np.ndarray:
    """Rows ``lo:hi`` of the distance matrix of ``pts`` for ``ATT`` or ``GEO`` (TSPLIB
    rounding)."""
    a = pts[lo:hi]
    if kind == "ATT":
        diff = a[:, None, :2] - pts[None, :, :2]
        r = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff) / 10.0)
        t = np.floor(r + 0.5)
        return np.where(t < r, t + 1.0, t)
    lat = _geo_radians(pts[:, 0])
    lon = _geo_radians(pts[:, 1])
    q1 = np.cos(lon[lo:hi, None] - lon[None, :])
    q2 = np.cos(lat[lo:hi, None] - lat[None, :])
    q3 = np.cos(lat[lo:hi, None] + lat[None, :])
    arg = np.clip(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3), -1.0, 1.0)
    return np.floor(_GEO_RRR * np.arccos(arg) + 1.0)


def coord_distances(
    coords: np.ndarray, edge_weight_type: str, *, chunk_bytes: int = CHUNK_BYTES
) -> np.ndarray:
    """Integer TSPLIB distance matrix (as floats) of ``coords`` for ``edge_weight_type``.

    The matrix is filled in row blocks whose temporaries stay near ``chunk_bytes``, so the
    peak is the float64 matrix itself plus one block per thread; its size is checked against
    the free memory first (:class:`eace_opt.memory.InsufficientMemoryError`). ``EUC_2D`` and
    ``CEIL_2D`` blocks are computed on up to two threads (numpy releases the lock), which
    halves reading a 7397-node file. Every entry is computed by the same expression whatever
    the block size or thread count."""
    pts = np.asarray(coords, dtype=float)
    kind = edge_weight_type.upper()
    if kind not in COORD_TYPES:
        raise ValueError(f"unsupported EDGE_WEIGHT_TYPE {edge_weight_type!r}")
    n = pts.shape[0]
    planar = kind in ("EUC_2D", "CEIL_2D")
    threads = _threads(n) if planar else 1
    check_fits(
        dense_matrix_bytes(n) + threads * int(chunk_bytes),
        f"a {n} x {n} {kind} distance matrix",
    )
    d = np.empty((n, n))
    if planar:
        rows = max(1, int(chunk_bytes) // max(1, 8 * n))
        x = np.ascontiguousarray(pts[:, 0])
        y = np.ascontiguousarray(pts[:, 1])
        starts = range(0, n, rows)

        def fill(lo: int) -> None:
            _planar_block(d[lo : min(n, lo + rows)], x, y, lo, kind)

        if threads > 1:
            with ThreadPoolExecutor(threads) as pool:
                list(pool.map(fill, starts))
        else:
            for lo in starts:
                fill(lo)
    else:
        rows = max(1, int(chunk_bytes) // max(1, 4 * 8 * n))
        for lo in range(0, n, rows):
            hi = min(n, lo + rows)
            d[lo:hi] = _block(pts, lo, hi, kind)
    np.fill_diagonal(d, 0.0)
    return d


THREADED_FROM = 1500
"""Node count from which :func:`coord_distances` computes its blocks on two threads."""


def _threads(n: int) -> int:
    """Threads for an ``n``-node matrix: two from :data:`THREADED_FROM` nodes when the process
    may use two cores, else one (thread start-up outweighs small matrices)."""
    if n < THREADED_FROM:
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    return min(2, cores)


def expected_weight_count(n: int, fmt: str) -> int:
    """How many numbers an ``EDGE_WEIGHT_SECTION`` of format ``fmt`` holds for ``n`` nodes."""
    return {
        "FULL_MATRIX": n * n,
        "LOWER_DIAG_ROW": n * (n + 1) // 2,
        "UPPER_DIAG_ROW": n * (n + 1) // 2,
        "LOWER_ROW": n * (n - 1) // 2,
        "UPPER_ROW": n * (n - 1) // 2,
    }[fmt]


def matrix_from_weights(weights: np.ndarray, n: int, fmt: str) -> np.ndarray:
    """The ``n × n`` matrix of an explicit weight list (its length must already be checked)."""
    w = np.asarray(weights, dtype=float)
    check_fits(dense_matrix_bytes(n), f"a {n} x {n} explicit distance matrix")
    if fmt == "FULL_MATRIX":
        return w.reshape(n, n).copy()
    d = np.zeros((n, n))
    if fmt == "LOWER_DIAG_ROW":
        rows, cols = np.tril_indices(n)
    elif fmt == "LOWER_ROW":
        rows, cols = np.tril_indices(n, -1)
    elif fmt == "UPPER_DIAG_ROW":
        rows, cols = np.triu_indices(n)
    elif fmt == "UPPER_ROW":
        rows, cols = np.triu_indices(n, 1)
    else:
        raise ValueError(f"unsupported EDGE_WEIGHT_FORMAT {fmt!r}")
    # TSPLIB rows run in row-major order for both triangles, which these index orders match.
    d[rows, cols] = w
    d[cols, rows] = w
    return d
