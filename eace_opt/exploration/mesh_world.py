"""Triangle meshes as ground truth: reading, transforming, cropping and voxelising a model.

Any triangle mesh Open3D reads (:data:`MESH_SUFFIXES`) is read once, its vertices merged,
then scaled, rotated (or turned from Y-up to Z-up) and translated (:class:`MeshTransform`).
Triangles entirely outside a crop box are dropped.

Occupancy at resolution r, correct for surfaces of zero thickness and for open models:

- **surfaces**: every triangle is sampled on a barycentric lattice whose spacing is at most
  ``r / 4`` along each edge, and the voxel holding each sample is occupied. Every voxel the
  surface crosses with more than a sliver (a patch that holds a disc of radius ``r / 4``) is
  occupied, so a wall of zero thickness is a closed layer of voxels. Samples exactly on a
  voxel face follow :func:`face_rule` (a floor at ``z = 0`` fills the floor slab below
  ``z = 0``, as in the box worlds, :mod:`eace_opt.exploration.worlds`);
- **closed solids**: each connected part of the mesh whose every edge is shared by exactly
  two triangles (watertight) is also filled inside, by Open3D's ``RaycastingScene``
  occupancy test (ray parity) at the voxel centres of that part's bounding box.

The grid's memory is estimated before anything is allocated (:func:`check_memory`).
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eace_opt.boxes import Box
from eace_opt.errors import InstanceFormatError, InvalidInstanceError

__all__ = [
    "BYTES_PER_VOXEL",
    "MAX_COORD_M",
    "MESH_SUFFIXES",
    "UP_AXES",
    "MeshTransform",
    "check_memory",
    "closed_parts",
    "crop_triangles",
    "face_rule",
    "fill_solids",
    "frame_boxes",
    "grid_shape",
    "memory_limit_bytes",
    "read_mesh",
    "surface_voxels",
]

MESH_SUFFIXES = (".ply", ".obj", ".stl", ".off", ".gltf", ".glb")
"""File name endings of the triangle-mesh formats read (through Open3D)."""

UP_AXES = ("z", "y")
"""Up axis of a model: ``z`` (kept) or ``y`` (turned so that +y becomes +z)."""

BYTES_PER_VOXEL = 160
"""Assumed peak bytes per voxel of loading a world and exploring it (ground truth, map,
explorable parts, summed-area tables, caches). Measured: loading the MORSE apartment model at
0.05 m and computing its explorable set took about 140 bytes per voxel more than at 0.1 m."""

MAX_COORD_M = 1.0e5
"""Largest coordinate accepted after the transform (100 km: anything beyond is a unit error)."""

_SAMPLES_PER_VOXEL = 4  # lattice spacing r / 4
_CHUNK_POINTS = 1_000_000
_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class MeshTransform:
    """``p -> R (scale · p) + translation``; ``R`` is ``rotation`` or given by ``up``."""

    scale: float = 1.0
    up: str = "z"
    rotation: tuple[tuple[float, float, float], ...] | None = None
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise InvalidInstanceError(
                f"must be a finite number > 0, got {self.scale}", field="scale"
            )
        if self.up not in UP_AXES:
            raise InvalidInstanceError(f"must be one of z, y, got {self.up!r}", field="up")
        t = tuple(float(v) for v in self.translation)
        if len(t) != 3 or not all(math.isfinite(v) for v in t):
            raise InvalidInstanceError("must be three finite numbers", field="translation")
        object.__setattr__(self, "translation", t)
        if self.rotation is not None:
            R = np.asarray(self.rotation, dtype=np.float64)
            if R.shape != (3, 3) or not np.all(np.isfinite(R)):
                raise InvalidInstanceError("must be a 3 × 3 matrix of numbers", field="rotation")
            if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
                raise InvalidInstanceError(
                    "must be a rotation (orthonormal, det +1)", field="rotation"
                )
            if self.up != "z":
                raise InvalidInstanceError("give either rotation or up, not both", field="up")
            object.__setattr__(self, "rotation", tuple(tuple(float(v) for v in r) for r in R))

    def linear(self) -> NDArray[np.float64]:
        """The 3 × 3 matrix ``R · scale``."""
        R = np.asarray(self.rotation) if self.rotation is not None else np.eye(3)
        if self.up == "y":
            R = _Y_UP
        return R * self.scale

    def apply(self, V: NDArray[np.float64]) -> NDArray[np.float64]:
        """Transformed copy of the ``(n, 3)`` vertices."""
        return V @ self.linear().T + np.asarray(self.translation)


@contextmanager
def _quiet_native_output() -> Iterator[None]:
    """Silence what the C++ readers print on the process's stdout/stderr (a failure is
    reported by us, in one line)."""
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = [os.dup(1), os.dup(2)]
    except (OSError, ValueError):
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


def read_mesh(
    path: str | Path, transform: MeshTransform | None = None
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Vertices ``(n, 3)`` and triangles ``(m, 3)`` of a mesh file, transformed.

    Raises :class:`InstanceFormatError` naming the file for a missing, empty or unreadable
    file, an unknown format, no triangles, non-finite or absurd coordinates.
    """
    import open3d as o3d

    p = Path(path)
    where = str(p)
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        known = ", ".join(s[1:] for s in MESH_SUFFIXES)
        raise InstanceFormatError(
            f"unknown mesh format {p.suffix or '(no suffix)'!r} (supported: {known})", path=where
        )
    if not p.is_file():
        raise InstanceFormatError("no such mesh file", path=where)
    if p.stat().st_size == 0:
        raise InstanceFormatError("empty mesh file", path=where)
    with (
        _quiet_native_output(),
        o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error),
    ):
        mesh = o3d.io.read_triangle_mesh(p)
    if len(mesh.triangles) == 0:
        raise InstanceFormatError("no triangles (unreadable, or not a triangle mesh)", path=where)
    V = np.asarray(mesh.vertices, dtype=np.float64)
    T = np.asarray(mesh.triangles, dtype=np.int64)
    bad = np.flatnonzero(~np.all(np.isfinite(V), axis=1))
    if len(bad):
        raise InstanceFormatError(
            f"vertex {int(bad[0])} has a non-finite coordinate ({len(bad)} such vertices)",
            path=where,
        )
    if T.min() < 0 or T.max() >= len(V):
        raise InstanceFormatError("a triangle refers to a vertex that does not exist", path=where)
    V, T = _merge_vertices(V, T)
    if transform is not None:
        V = transform.apply(V)
    big = float(np.abs(V).max())
    if big > MAX_COORD_M:
        raise InstanceFormatError(
            f"absurd coordinates: up to {big:.3g} m after the transform "
            f"(limit {MAX_COORD_M:g} m; wrong scale or units?)",
            path=where,
        )
    return V, T


def _merge_vertices(
    V: NDArray[np.float64], T: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Merge bit-identical vertices (STL repeats them per triangle); drop degenerate faces."""
    U, inverse = np.unique(V, axis=0, return_inverse=True)
    T = inverse.reshape(-1)[T]
    keep = (T[:, 0] != T[:, 1]) & (T[:, 1] != T[:, 2]) & (T[:, 0] != T[:, 2])
    return U, T[keep]


def crop_triangles(
    V: NDArray[np.float64], T: NDArray[np.int64], lo: ArrayLike, hi: ArrayLike
) -> NDArray[np.int64]:
    """The triangles whose bounding box meets the box ``[lo, hi]`` (the others are dropped)."""
    lo_a, hi_a = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    P = V[T]
    keep = np.all((P.min(axis=1) <= hi_a) & (P.max(axis=1) >= lo_a), axis=1)
    return T[keep]


def grid_shape(bounds_min: ArrayLike, bounds_max: ArrayLike, resolution: float) -> tuple[int, ...]:
    """Voxel counts of the grid over the bounds (as :class:`OccupancyMap` snaps them)."""
    ext = np.asarray(bounds_max, dtype=np.float64) - np.asarray(bounds_min, dtype=np.float64)
    return tuple(int(max(1, math.ceil(e / resolution - 1e-9))) for e in ext)


def memory_limit_bytes() -> int:
    """Default budget for a world's grids: half the memory available now (``MemAvailable``),
    or half the physical memory where that is not known."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024 // 2
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    except (ValueError, OSError, AttributeError):
        return 4 << 30


def check_memory(
    bounds_min: ArrayLike,
    bounds_max: ArrayLike,
    resolution: float,
    limit_bytes: int | None = None,
    *,
    where: str | None = None,
    hint: str = "",
) -> int:
    """Estimated bytes of the world's grids; raise naming a resolution that fits if too many
    (``hint`` is appended to the message)."""
    limit = memory_limit_bytes() if limit_bytes is None else int(limit_bytes)
    shape = grid_shape(bounds_min, bounds_max, resolution)
    need = int(np.prod(shape, dtype=np.float64)) * BYTES_PER_VOXEL
    if need <= limit:
        return need
    ext = np.asarray(bounds_max, dtype=np.float64) - np.asarray(bounds_min, dtype=np.float64)

    def fits(r: float) -> bool:
        # derived bounds grow with r (snapping, frame, headroom): allow 4 r more per axis
        return float(np.prod(np.ceil(ext / r + 4.0))) * BYTES_PER_VOXEL <= limit

    fit = math.ceil(resolution * (need / max(limit, 1)) ** (1.0 / 3.0) * 100.0 - 1e-9) / 100.0
    while not fits(fit):
        fit = round(fit * 1.05 + 0.01, 2)
    message = (
        f"resolution: {resolution:g} m gives {shape[0]} x {shape[1]} x {shape[2]} voxels, "
        f"about {_size(need)}, more than the {_size(limit)} available; "
        f"resolution {fit:g} m would fit{hint}"
    )
    raise InstanceFormatError(message, path=where) if where else InvalidInstanceError(message)


def _size(n_bytes: float) -> str:
    """``n_bytes`` in MiB or GiB."""
    return f"{n_bytes / 2**30:.1f} GiB" if n_bytes >= 2**30 else f"{n_bytes / 2**20:.1f} MiB"


def _lattice(n: int) -> NDArray[np.float64]:
    """Barycentric weights ``(P, 2)`` of the lattice of a triangle cut into ``n²`` pieces."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    return np.column_stack([i[keep], j[keep]]).astype(np.float64) / n


def _levels(n: NDArray[np.int64]) -> NDArray[np.int64]:
    """Round lattice sizes up to 1, 2, 3, 4, 6, 8, 12, 16, ... (few groups to vectorise)."""
    out = n.copy()
    big = n > 4
    e = np.floor(np.log2(np.maximum(n[big], 1) - 1e-9)).astype(np.int64)
    lo = 2**e
    out[big] = np.where(n[big] <= lo + lo // 2, lo + lo // 2, 2 * lo)
    return np.maximum(out, 1)


def surface_voxels(
    V: NDArray[np.float64],
    T: NDArray[np.int64],
    origin: ArrayLike,
    shape: tuple[int, int, int],
    resolution: float,
    closed: NDArray[np.bool_] | None = None,
) -> NDArray[np.bool_]:
    """Boolean grid of the voxels the triangles pass through (lattice spacing ``r / 4``).

    ``closed[t]`` marks the triangles of closed parts (see :func:`face_rule`)."""
    o = np.asarray(origin, dtype=np.float64)
    lim = np.asarray(shape, dtype=np.int64)
    occ = np.zeros(shape, dtype=bool)
    if len(T) == 0:
        return occ
    closed = np.zeros(len(T), dtype=bool) if closed is None else np.asarray(closed, dtype=bool)
    A, B, C = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    longest = np.max(
        np.stack([np.linalg.norm(B - A, axis=1), np.linalg.norm(C - A, axis=1),
                  np.linalg.norm(C - B, axis=1)]), axis=0,
    )  # fmt: skip
    spacing = resolution / _SAMPLES_PER_VOXEL
    n = _levels(np.ceil(longest / spacing).astype(np.int64))
    for level in np.unique(n):
        W = _lattice(int(level))
        per = max(1, _CHUNK_POINTS // len(W))
        for is_closed in (False, True):
            sel = np.flatnonzero((n == level) & (closed == is_closed))
            for s in range(0, len(sel), per):
                t = sel[s : s + per]
                a = A[t][:, None, :]
                P = (
                    a
                    + W[None, :, 0:1] * (B[t] - A[t])[:, None, :]
                    + W[None, :, 1:2] * (C[t] - A[t])[:, None, :]
                )
                face_rule(occ, P.reshape(-1, 3), o, lim, resolution, closed=is_closed)
    return occ


def face_rule(
    occ: NDArray[np.bool_],
    P: NDArray[np.float64],
    origin: NDArray[np.float64],
    lim: NDArray[np.int64],
    resolution: float,
    *,
    closed: bool,
) -> None:
    """Occupy the voxels holding surface points ``P``; a point on a voxel face:

    - of a closed part is skipped: the inside fill decides, with the box worlds' rule (a voxel
      is solid when its centre is), so a crate with faces on the lattice is not a voxel fat;
    - of an open surface, on a face normal to z, goes to the voxel below (a floor at z = 0
      fills the floor slab, and the UGV's body above it stays free); on a face normal to x or
      y, to the voxels on both sides (a wall on the lattice is two voxels thick, never a gap
      the sensors' map would put on the other side).
    """
    u = (P - origin) / resolution
    k = np.round(u)
    on_face = np.abs(u - k) < 1e-6
    idx = np.where(on_face, k - 1, np.floor(u)).astype(np.int64)
    idx[:, 2] = np.where(on_face[:, 2] & (k[:, 2] == 0), 0, idx[:, 2])  # bottom border stays in
    if closed:
        idx = idx[~on_face.any(axis=1)]
        variants = [idx]
    else:
        variants = [idx]
        for dx, dy in ((1, 0), (0, 1), (1, 1)):
            sel = np.ones(len(idx), dtype=bool)
            if dx:
                sel &= on_face[:, 0]
            if dy:
                sel &= on_face[:, 1]
            variants.append(idx[sel] + np.array([dx, dy, 0]))
    for v in variants:
        v = v[np.all((v >= 0) & (v < lim), axis=1)]
        occ[v[:, 0], v[:, 1], v[:, 2]] = True


def closed_parts(V: NDArray[np.float64], T: NDArray[np.int64]) -> list[NDArray[np.int64]]:
    """Triangle index arrays of the connected parts whose every edge joins two triangles."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if len(T) == 0:
        return []
    E = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    graph = coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(len(V), len(V)))
    _, label = connected_components(graph, directed=False)
    label = np.asarray(label, dtype=np.int64)
    part = label[T[:, 0]]
    edges = np.sort(E, axis=1)
    owner = np.concatenate([part, part, part])
    keyed = np.column_stack([owner, edges])
    _, inverse, counts = np.unique(keyed, axis=0, return_inverse=True, return_counts=True)
    open_edge = counts[inverse.reshape(-1)] != 2
    open_parts = np.unique(owner[open_edge])
    closed = np.setdiff1d(np.unique(part), open_parts)
    order = np.argsort(part, kind="stable")
    starts = np.searchsorted(part[order], closed).tolist()
    stops = np.searchsorted(part[order], closed + 1).tolist()
    return [order[a:b] for a, b in zip(starts, stops, strict=True)]


def fill_solids(
    V: NDArray[np.float64],
    T: NDArray[np.int64],
    origin: ArrayLike,
    shape: tuple[int, int, int],
    resolution: float,
    parts: list[NDArray[np.int64]] | None = None,
) -> NDArray[np.bool_]:
    """Boolean grid of the voxel centres inside the mesh's closed parts (ray parity);
    ``parts`` as :func:`closed_parts` returns them (computed when omitted)."""
    import open3d as o3d

    o = np.asarray(origin, dtype=np.float64)
    lim = np.asarray(shape, dtype=np.int64)
    occ = np.zeros(shape, dtype=bool)
    for tris in closed_parts(V, T) if parts is None else parts:
        P = V[T[tris]].reshape(-1, 3)
        i0 = np.clip(np.floor((P.min(axis=0) - o) / resolution).astype(np.int64), 0, lim)
        i1 = np.clip(np.ceil((P.max(axis=0) - o) / resolution).astype(np.int64), 0, lim)
        if np.any(i1 <= i0):
            continue
        axes = [np.arange(a, b) for a, b in zip(i0, i1, strict=True)]
        I = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        centres = (o + (I + 0.5) * resolution).astype(np.float32)
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(
            o3d.core.Tensor(V.astype(np.float32)),  # type: ignore[call-overload]
            o3d.core.Tensor(T[tris].astype(np.uint32)),  # type: ignore[call-overload]
        )
        query = o3d.core.Tensor(centres)  # type: ignore[call-overload]
        inside = scene.compute_occupancy(query, nsamples=3).numpy() > 0.5
        J = I[inside]
        occ[J[:, 0], J[:, 1], J[:, 2]] = True
    return occ


def frame_boxes(bounds_min: ArrayLike, bounds_max: ArrayLike, resolution: float) -> list[Box]:
    """Floor slab ``z in [-r, 0]`` and one-voxel bounding walls up to the top of the bounds."""
    lo = np.asarray(bounds_min, dtype=np.float64)
    hi = np.asarray(bounds_max, dtype=np.float64)
    r, (x0, y0, _), (x1, y1, h) = resolution, lo, hi
    return [
        Box((x0, y0, -r), (x1, y1, 0.0), "floor"),
        Box((x0, y0, 0.0), (x1, y0 + r, h), "wall"),
        Box((x0, y1 - r, 0.0), (x1, y1, h), "wall"),
        Box((x0, y0 + r, 0.0), (x0 + r, y1 - r, h), "wall"),
        Box((x1 - r, y0 + r, 0.0), (x1, y1 - r, h), "wall"),
    ]
