"""Three-state voxel occupancy map (unknown / free / occupied) as a dense NumPy grid.

Open3D's ``VoxelGrid`` stores only present voxels and cannot tell free from unknown, so the
planning map is an ``int8`` array over axis-aligned bounds; Open3D is used only for display
(:meth:`OccupancyMap.to_voxel_grid`). Voxel ``(i, j, k)`` covers
``origin + [i, i+1) * r`` along x (same for y, z); its centre is ``origin + (i + 0.5) * r``.

Everything outside the bounds reads as ``OCCUPIED``: a robot can never plan through the
border and a sensor ray leaving the map stops there. The worlds of
:mod:`eace_opt.exploration.worlds` put the floor slab in the bottom voxel layer
(``z in [-r, 0)``) so the ground is mapped like any other surface.

Queries used by the roadmap in tight loops (:meth:`boxes_are_free`,
:meth:`segments_are_free`) run on a cached summed-area table of the not-free voxels; the
cache is rebuilt after any change. Changes made through :meth:`integrate`,
:meth:`set_states` or :meth:`fill_box` are tracked automatically; reading the ``grid``
attribute also marks the caches stale because the caller may write through it (use
:attr:`grid_view` for a read-only view that keeps the caches).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eace_opt.atomic import atomic_call
from eace_opt.errors import InstanceFormatError, InvalidInstanceError, InvalidParameterError
from eace_opt.mapping.summed_area import box_counts, summed_area_table

if TYPE_CHECKING:
    import open3d as o3d

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "OccupancyMap"]

UNKNOWN = np.int8(0)
FREE = np.int8(1)
OCCUPIED = np.int8(2)

_STATE_COLORS = {
    int(UNKNOWN): (0.75, 0.75, 0.75),
    int(FREE): (0.55, 0.85, 0.55),
    int(OCCUPIED): (0.35, 0.45, 0.70),
}
_EPS = 1e-9
_UIDS = itertools.count()


def _as_points(P: ArrayLike, name: str) -> tuple[NDArray[np.float64], bool]:
    """Return ``P`` as an ``(N, 3)`` float array and whether the input was a single point."""
    a = np.asarray(P, dtype=np.float64)
    single = a.ndim == 1
    a = np.atleast_2d(a)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InvalidInstanceError(f"expected shape (3,) or (N, 3), got {a.shape}", field=name)
    return a, single


class OccupancyMap:
    """Dense three-state voxel map over ``[bounds_min, bounds_max)`` at ``resolution`` metres.

    Parameters
    ----------
    bounds_min, bounds_max
        Opposite corners (x, y, z) in metres. ``bounds_max`` is rounded up so that the box is
        a whole number of voxels; the stored ``bounds_max`` is ``origin + shape * resolution``.
    resolution
        Voxel edge length r in metres (Table I: 0.1 m).
    """

    def __init__(
        self, bounds_min: ArrayLike, bounds_max: ArrayLike, resolution: float = 0.1
    ) -> None:
        lo = np.asarray(bounds_min, dtype=np.float64).reshape(-1)
        hi = np.asarray(bounds_max, dtype=np.float64).reshape(-1)
        if lo.shape != (3,) or not np.all(np.isfinite(lo)):
            raise InvalidInstanceError("need three finite coordinates", field="bounds_min")
        if hi.shape != (3,) or not np.all(np.isfinite(hi)):
            raise InvalidInstanceError("need three finite coordinates", field="bounds_max")
        if not np.all(hi > lo):
            raise InvalidInstanceError("must exceed bounds_min on every axis", field="bounds_max")
        if not (np.isfinite(resolution) and resolution > 0):
            raise InvalidInstanceError("must be a positive number", field="resolution")
        self.resolution = float(resolution)
        self.origin = lo.copy()
        shape = np.ceil((hi - lo) / self.resolution - 1e-6).astype(np.int64)
        self.shape: tuple[int, int, int] = (int(shape[0]), int(shape[1]), int(shape[2]))
        self._grid = np.zeros(self.shape, dtype=np.int8)
        self._uid = next(_UIDS)
        self._version = 0
        self._sats: dict[bool, tuple[int, NDArray[np.integer[Any]]]] = {}

    # ------------------------------------------------------------------ basic properties
    @property
    def grid(self) -> NDArray[np.int8]:
        """The state array ``(nx, ny, nz)``; writable, so reading it marks query caches stale."""
        self.mark_changed()
        return self._grid

    @grid.setter
    def grid(self, value: ArrayLike) -> None:
        a = np.asarray(value)
        if a.shape != self.shape:
            raise InvalidInstanceError(f"shape {a.shape} != map shape {self.shape}", field="grid")
        if a.size and (a.min() < UNKNOWN or a.max() > OCCUPIED):
            raise InvalidInstanceError("states must be UNKNOWN, FREE or OCCUPIED", field="grid")
        self._grid = a.astype(np.int8, copy=True)
        self.mark_changed()

    @property
    def grid_view(self) -> NDArray[np.int8]:
        """Read-only view of the state array (does not invalidate caches)."""
        v = self._grid.view()
        v.flags.writeable = False
        return v

    @property
    def version(self) -> int:
        """Counter bumped on every change; lets other caches (e.g. gain) detect map updates."""
        return self._version

    @property
    def uid(self) -> int:
        """Identifier unique to this map object in the process (with :attr:`version`, a key
        for caches of derived data; ``id()`` can be reused after garbage collection)."""
        return self._uid

    def mark_changed(self) -> None:
        """Declare that the grid was modified outside the map's own methods."""
        self._version += 1

    @property
    def bounds_min(self) -> NDArray[np.float64]:
        """Lower corner of the map (equals :attr:`origin`)."""
        return self.origin.copy()

    @property
    def bounds_max(self) -> NDArray[np.float64]:
        """Upper corner, ``origin + shape * resolution``."""
        return self.origin + np.asarray(self.shape, dtype=np.float64) * self.resolution

    @property
    def size(self) -> int:
        """Number of voxels."""
        return int(self._grid.size)

    def __repr__(self) -> str:
        counts = self.counts()
        return (
            f"OccupancyMap(shape={self.shape}, resolution={self.resolution}, "
            f"unknown={counts[0]}, free={counts[1]}, occupied={counts[2]})"
        )

    def counts(self) -> tuple[int, int, int]:
        """Numbers of unknown, free and occupied voxels."""
        c = np.bincount(self._grid.reshape(-1), minlength=3)
        return int(c[0]), int(c[1]), int(c[2])

    # ------------------------------------------------------------------ conversions
    def world_to_index(self, P: ArrayLike) -> NDArray[np.int64]:
        """Voxel indices ``(N, 3)`` (or ``(3,)``) containing world points; may lie outside."""
        a, single = _as_points(P, "P")
        idx = np.floor((a - self.origin) / self.resolution + _EPS).astype(np.int64)
        return idx[0] if single else idx

    def index_to_world(self, I: ArrayLike) -> NDArray[np.float64]:
        """World coordinates of voxel centres for indices ``(N, 3)`` or ``(3,)``."""
        a = np.asarray(I, dtype=np.float64)
        return self.origin + (a + 0.5) * self.resolution

    def flat_to_index(self, flat: ArrayLike) -> NDArray[np.int64]:
        """``(N, 3)`` voxel indices of flat (C-order) indices."""
        f = np.asarray(flat, dtype=np.int64).reshape(-1)
        return np.stack(np.unravel_index(f, self.shape), axis=1).astype(np.int64)

    def flat_to_world(self, flat: ArrayLike) -> NDArray[np.float64]:
        """World voxel centres ``(N, 3)`` of flat (C-order) indices."""
        return self.index_to_world(self.flat_to_index(flat))

    def index_to_flat(self, I: ArrayLike) -> NDArray[np.int64]:
        """Flat (C-order) indices of in-bounds voxel indices ``(N, 3)``."""
        a = np.atleast_2d(np.asarray(I, dtype=np.int64))
        return np.ravel_multi_index((a[:, 0], a[:, 1], a[:, 2]), self.shape).astype(np.int64)

    def _inside_index(self, idx: NDArray[np.int64]) -> NDArray[np.bool_]:
        return np.all((idx >= 0) & (idx < np.asarray(self.shape)), axis=-1)

    def contains(self, P: ArrayLike) -> NDArray[np.bool_] | bool:
        """Whether world points lie inside the map bounds."""
        a, single = _as_points(P, "P")
        inside = self._inside_index(self.world_to_index(a))
        return bool(inside[0]) if single else inside

    def states(self, P: ArrayLike) -> NDArray[np.int8]:
        """States of the voxels containing world points; points outside read ``OCCUPIED``."""
        a, single = _as_points(P, "P")
        idx = self.world_to_index(a)
        inside = self._inside_index(idx)
        out = np.full(len(a), OCCUPIED, dtype=np.int8)
        ii = idx[inside]
        out[inside] = self._grid[ii[:, 0], ii[:, 1], ii[:, 2]]
        return out[0] if single else out

    # ------------------------------------------------------------------ edits
    def set_states(self, flat: ArrayLike, state: int) -> None:
        """Set voxels given by flat indices to ``state``."""
        self._check_state(state)
        self._grid.reshape(-1)[np.asarray(flat, dtype=np.int64)] = state
        self.mark_changed()

    def fill_box(self, lo: ArrayLike, hi: ArrayLike, state: int) -> None:
        """Set every voxel whose centre lies in the world box ``[lo, hi]`` to ``state``."""
        self._check_state(state)
        i0, i1 = self._centre_range(lo, hi)
        self._grid[i0[0] : i1[0], i0[1] : i1[1], i0[2] : i1[2]] = state
        self.mark_changed()

    def _centre_range(
        self, lo: ArrayLike, hi: ArrayLike
    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Index range ``[i0, i1)`` of voxels whose centres lie in ``[lo, hi]`` (clipped)."""
        lo_a = np.asarray(lo, dtype=np.float64)
        hi_a = np.asarray(hi, dtype=np.float64)
        i0 = np.ceil((lo_a - self.origin) / self.resolution - 0.5 - _EPS).astype(np.int64)
        i1 = np.floor((hi_a - self.origin) / self.resolution - 0.5 + _EPS).astype(np.int64) + 1
        shape = np.asarray(self.shape)
        return np.clip(i0, 0, shape), np.clip(i1, 0, shape)

    @staticmethod
    def _check_state(state: int) -> None:
        if int(state) not in (int(UNKNOWN), int(FREE), int(OCCUPIED)):
            raise InvalidInstanceError(f"unknown state {state}", field="state")

    # ------------------------------------------------------------------ box / segment queries
    def _sat_of(self, occupied_only: bool) -> NDArray[np.integer[Any]]:
        """Summed-area table, shape ``shape + 1`` with a zero border, of the not-free voxels
        (of the OCCUPIED ones with ``occupied_only``); rebuilt when the map has changed."""
        kept = self._sats.get(occupied_only)
        if kept is not None and kept[0] == self._version:
            return kept[1]
        mask = self._grid == OCCUPIED if occupied_only else self._grid != FREE
        sat = summed_area_table(mask)
        self._sats[occupied_only] = (self._version, sat)
        return sat

    def _aabb_not_free(
        self, lo: NDArray[np.float64], hi: NDArray[np.float64], *, occupied_only: bool = False
    ) -> NDArray[np.bool_]:
        """For world boxes ``[lo, hi]`` (N, 3): does any voxel they touch fail to be FREE (be
        OCCUPIED, with ``occupied_only``; the outside of the map then does not count)?"""
        q_lo = (lo - self.origin) / self.resolution
        q_hi = (hi - self.origin) / self.resolution
        i0 = np.floor(q_lo + 1e-7).astype(np.int64)
        i1 = np.ceil(q_hi - 1e-7).astype(np.int64)
        i1 = np.maximum(i1, i0 + 1)
        shape = np.asarray(self.shape)
        outside = np.any((i0 < 0) | (i1 > shape), axis=1)
        i0 = np.clip(i0, 0, shape)
        i1 = np.clip(i1, 0, shape)
        hit = box_counts(self._sat_of(occupied_only), i0, i1) > 0
        return hit if occupied_only else outside | hit

    def boxes_are_free(
        self, centers: ArrayLike, half_extents: ArrayLike
    ) -> NDArray[np.bool_] | bool:
        """Whether every voxel touched by each box ``center ± half_extents`` is FREE.

        Unknown voxels and the outside of the map block. ``half_extents`` is ``(3,)`` or
        ``(N, 3)``. Returns a boolean array ``(N,)`` (a scalar bool for a single centre).
        """
        c, single = _as_points(centers, "centers")
        h = np.broadcast_to(np.asarray(half_extents, dtype=np.float64), c.shape)
        if np.any(h < 0):
            raise InvalidInstanceError("must be >= 0", field="half_extents")
        free = ~self._aabb_not_free(c - h, c + h)
        return bool(free[0]) if single else free

    def segments_are_free(
        self,
        A: ArrayLike,
        B: ArrayLike,
        half_extents: ArrayLike = (0.0, 0.0, 0.0),
        *,
        unknown_free: bool = False,
    ) -> NDArray[np.bool_] | bool:
        """Whether the box ``half_extents`` swept from each ``A`` to ``B`` stays in FREE voxels
        (with ``unknown_free``: touches no OCCUPIED voxel, unknown ones allowed).

        Each segment is cut into pieces no longer than one voxel, and the axis-aligned box
        around each swept piece is checked; this is conservative (it may reject a segment
        grazing an occupied corner) and never accepts a segment crossing a non-free voxel.
        """
        a, single = _as_points(A, "A")
        b, _ = _as_points(B, "B")
        if a.shape != b.shape:
            raise InvalidInstanceError(f"A has shape {a.shape}, B has {b.shape}", field="B")
        h = np.broadcast_to(np.asarray(half_extents, dtype=np.float64), a.shape)
        if np.any(h < 0):
            raise InvalidInstanceError("must be >= 0", field="half_extents")
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        length = np.linalg.norm(b - a, axis=1)
        pieces = np.maximum(1, np.ceil(length / self.resolution - 1e-9)).astype(np.int64)
        seg = np.repeat(np.arange(len(a)), pieces)
        starts = np.cumsum(pieces) - pieces
        j = np.arange(len(seg)) - starts[seg]
        n = pieces[seg].astype(np.float64)
        d = b - a
        p0 = a[seg] + d[seg] * (j / n)[:, None]
        p1 = a[seg] + d[seg] * ((j + 1) / n)[:, None]
        hs = h[seg]
        blocked = self._aabb_not_free(
            np.minimum(p0, p1) - hs, np.maximum(p0, p1) + hs, occupied_only=unknown_free
        )
        seg_blocked = np.logical_or.reduceat(blocked, starts)
        free = ~seg_blocked
        return bool(free[0]) if single else free

    # ------------------------------------------------------------------ sensor integration
    def integrate(
        self,
        origins: ArrayLike,
        endpoints: ArrayLike,
        hit_mask: ArrayLike,
        *,
        step: float | None = None,
        start: ArrayLike | None = None,
        truth: NDArray[np.bool_] | None = None,
    ) -> NDArray[np.int64]:
        """Integrate a batch of rays: voxels along each ray become FREE, hit voxels OCCUPIED.

        Parameters
        ----------
        origins
            Ray origins ``(3,)`` (shared) or ``(N, 3)``.
        endpoints
            Ray ends ``(N, 3)``: the hit point for hits, the point at maximum range otherwise.
        hit_mask
            ``(N,)`` bool, True where the ray hit a surface at its endpoint.
        step
            Sampling step along the rays (default: half a voxel).
        start
            Optional ``(N,)`` distance from which each ray marks free space (default 0).
            Sensors use it to thin out rays near the origin, where neighbouring rays are
            much closer than a voxel and would only mark the same voxels again.
        truth
            Optional ground-truth occupancy of this grid (flat or shaped, True = occupied).
            A voxel a ray passes through is then revealed as it is: one a surface crosses
            becomes OCCUPIED even when the ray slips past the surface inside it (a ray grazing
            a wall of a mesh world), so nothing the map calls free is occupied in truth.

        Returns
        -------
        Flat indices of the voxels whose state changed. Occupied voxels are never freed
        (the worlds are static), and a hit overrides an earlier free mark.
        """
        E, _ = _as_points(endpoints, "endpoints")
        O = np.broadcast_to(np.asarray(origins, dtype=np.float64), E.shape)
        free_idx, hit_idx = self.ray_voxels(origins, endpoints, hit_mask, step=step, start=start)
        if len(E) == 0:
            return np.zeros(0, dtype=np.int64)
        r = self.resolution
        shape = np.asarray(self.shape, dtype=np.int64)

        # Compare only the block the rays touched to find the changed voxels.
        pts = np.concatenate([O, E])
        b0 = np.clip(np.floor((pts.min(0) - self.origin) / r).astype(np.int64) - 1, 0, shape)
        b1 = np.clip(np.floor((pts.max(0) - self.origin) / r).astype(np.int64) + 2, 0, shape)
        block = (slice(b0[0], b1[0]), slice(b0[1], b1[1]), slice(b0[2], b1[2]))
        before = self._grid[block].copy()

        flat = self._grid.reshape(-1)
        seen = free_idx[flat[free_idx] == UNKNOWN]
        if truth is None:
            flat[seen] = FREE
        else:
            solid = np.asarray(truth, dtype=bool).reshape(-1)
            if solid.size != flat.size:
                raise InvalidParameterError(
                    f"truth has {solid.size} voxels, the map {flat.size}", field="truth"
                )
            flat[seen] = np.where(solid[seen], OCCUPIED, FREE)
        flat[hit_idx] = OCCUPIED

        diff = np.nonzero(self._grid[block] != before)
        if len(diff[0]) == 0:
            return np.zeros(0, dtype=np.int64)
        self.mark_changed()
        return np.ravel_multi_index(tuple(diff[k] + b0[k] for k in range(3)), self.shape)

    def ray_voxels(
        self,
        origins: ArrayLike,
        endpoints: ArrayLike,
        hit_mask: ArrayLike,
        *,
        step: float | None = None,
        start: ArrayLike | None = None,
    ) -> tuple[NDArray[np.integer], NDArray[np.integer]]:
        """Flat indices of the voxels rays pass through (free) and end in (hits), in the map.

        Same arguments as :meth:`integrate`, which applies them; indices may repeat. Useful
        to accumulate what sensors observe without a three-state map.
        """
        E, _ = _as_points(endpoints, "endpoints")
        O = np.broadcast_to(np.asarray(origins, dtype=np.float64), E.shape)
        if O.shape != E.shape:
            raise InvalidInstanceError(f"shape {O.shape} != endpoints {E.shape}", field="origins")
        hit = np.asarray(hit_mask, dtype=bool).reshape(-1)
        if hit.shape != (len(E),):
            raise InvalidInstanceError(f"need shape ({len(E)},), got {hit.shape}", field="hit_mask")
        if len(E) == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        r = self.resolution
        step = 0.5 * r if step is None else float(step)
        if step <= 0:
            raise InvalidInstanceError("must be > 0", field="step")
        d = E - O
        L = np.linalg.norm(d, axis=1)
        u = np.divide(d, L[:, None], out=np.zeros_like(d), where=L[:, None] > 0)
        q0 = (O - self.origin) / r
        du = u / r
        if start is None:
            free_idx = self._ray_samples(q0, du, L, step, 0.0)
        else:
            st = np.asarray(start, dtype=np.float64).reshape(-1)
            if st.shape != L.shape:
                raise InvalidInstanceError(f"need shape {L.shape}, got {st.shape}", field="start")
            groups = [np.flatnonzero(st == v) for v in np.unique(st)]
            free_idx = np.concatenate(
                [self._ray_samples(q0[g], du[g], L[g], step, float(st[g[0]])) for g in groups]
            )
        q_hit = q0[hit] + du[hit] * (L[hit] + 1e-3 * r)[:, None]
        idx_hit = np.floor(q_hit).astype(np.int64)
        shape = np.asarray(self.shape, dtype=np.int64)
        ok_hit = np.all((idx_hit >= 0) & (idx_hit < shape), axis=1)
        hit_idx = np.ravel_multi_index(tuple(idx_hit[ok_hit].T), self.shape)
        return free_idx, hit_idx

    def _ray_samples(
        self,
        q0: NDArray[np.float64],
        du: NDArray[np.float64],
        L: NDArray[np.float64],
        step: float,
        start: float,
    ) -> NDArray[np.integer]:
        """Flat indices of in-map samples at ``start <= t = (k + 0.5) step < L``, and just
        before ``L``.

        ``q0`` are ray origins and ``du`` unit directions, both in voxel units. Computed one
        axis at a time in float32 on ``(rays, samples)`` blocks, which is several times faster
        than working on ``(..., 3)`` arrays.
        """
        r = self.resolution
        Lmax = float(L.max()) if len(L) else 0.0
        K = int(np.ceil(Lmax / step)) if Lmax > 0 else 0
        k0 = max(0, int(np.ceil(start / step - 0.5 - 1e-9)))
        t = ((np.arange(k0, max(K, k0), dtype=np.float64) + 0.5) * step).astype(np.float32)
        K = len(t)
        mult = (self.shape[1] * self.shape[2], self.shape[2], 1)
        dtype: type[np.signedinteger[Any]] = np.int32 if self.size < 2**31 else np.int64
        out = []
        chunk = max(1, (1 << 21) // max(K, 1))
        q0f = q0.astype(np.float32)
        duf = du.astype(np.float32)
        Lf = L.astype(np.float32)
        for s in range(0, len(L), chunk):
            sl = slice(s, s + chunk)
            ok = t[None, :] < (Lf[sl, None] - np.float32(1e-6))
            flat = np.zeros(ok.shape, dtype=dtype)
            for a in range(3):
                q = np.multiply(duf[sl, a : a + 1], t[None, :])
                q += q0f[sl, a : a + 1]
                ok &= q >= 0
                ok &= q < self.shape[a]
                flat += q.astype(dtype) * dtype(mult[a])
            out.append(flat[ok])
        # One more sample just before each endpoint, so the last free voxel is never skipped.
        q_last = q0 + du * np.maximum(L - 1e-4 * r, 0.0)[:, None]
        idx_last = np.floor(q_last).astype(np.int64)
        ok_last = np.all((idx_last >= 0) & (idx_last < np.asarray(self.shape)), axis=1)
        out.append(np.ravel_multi_index(tuple(idx_last[ok_last].T), self.shape).astype(dtype))
        return np.concatenate(out)

    # ------------------------------------------------------------------ statistics
    def explored_fraction(self, mask: ArrayLike) -> float:
        """Fraction of the voxels selected by boolean ``mask`` that are mapped (not UNKNOWN)."""
        m = np.asarray(mask, dtype=bool)
        if m.shape != self.shape:
            raise InvalidInstanceError(f"shape {m.shape} != map shape {self.shape}", field="mask")
        total = int(m.sum())
        if total == 0:
            return 1.0
        return float(np.count_nonzero(self._grid[m] != UNKNOWN)) / total

    # ------------------------------------------------------------------ copy / io
    def copy(self) -> OccupancyMap:
        """Deep copy (independent grid)."""
        other = OccupancyMap.__new__(OccupancyMap)
        other.resolution = self.resolution
        other.origin = self.origin.copy()
        other.shape = self.shape
        other._grid = self._grid.copy()
        other._uid = next(_UIDS)
        other._version = 0
        other._sats = {}
        return other

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OccupancyMap):
            return NotImplemented
        return (
            self.shape == other.shape
            and self.resolution == other.resolution
            and bool(np.array_equal(self.origin, other.origin))
            and bool(np.array_equal(self._grid, other._grid))
        )

    __hash__ = None  # type: ignore[assignment]

    def save(self, path: str | Path) -> Path:
        """Write the map to a compressed ``.npz`` (grid, origin, resolution)."""
        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_suffix(p.suffix + ".npz") if p.suffix else p.with_suffix(".npz")
        return atomic_call(
            p,
            lambda tmp: np.savez_compressed(
                tmp,
                grid=self._grid,
                origin=self.origin,
                resolution=np.float64(self.resolution),
                format=np.array("eace-occupancy-1"),
            ),
        )

    @classmethod
    def load(cls, path: str | Path) -> OccupancyMap:
        """Read a map written by :meth:`save`."""
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as data:
                if str(data.get("format", "")) != "eace-occupancy-1":
                    raise InstanceFormatError("not an eace occupancy map", path=str(p))
                grid = np.asarray(data["grid"], dtype=np.int8)
                origin = np.asarray(data["origin"], dtype=np.float64)
                res = float(data["resolution"])
        except (OSError, KeyError, ValueError) as exc:
            if isinstance(exc, InstanceFormatError):
                raise
            raise InstanceFormatError(f"cannot read occupancy map: {exc}", path=str(p)) from exc
        if grid.ndim != 3 or origin.shape != (3,):
            raise InstanceFormatError("grid must be 3-D and origin (3,)", path=str(p))
        m = cls(origin, origin + np.asarray(grid.shape) * res, res)
        if m.shape != grid.shape:
            raise InstanceFormatError("grid shape does not match bounds", path=str(p))
        m.grid = grid
        return m

    # ------------------------------------------------------------------ display
    def to_voxel_grid(
        self,
        state: int | np.integer[Any] | Sequence[int] = OCCUPIED,
        colors: dict[int, tuple[float, float, float]] | None = None,
    ) -> o3d.geometry.VoxelGrid:
        """Open3D ``VoxelGrid`` holding the voxels in ``state`` (one state or several).

        Voxel indices of the result equal this map's indices (its origin is the map origin).
        Colours default to grey (unknown), green (free) and blue (occupied).
        """
        import open3d as o3d

        wanted = [int(state)] if isinstance(state, int | np.integer) else [int(s) for s in state]
        for s in wanted:
            self._check_state(s)
        palette = {**_STATE_COLORS, **(colors or {})}
        pts_list, col_list = [], []
        for s in wanted:
            ii = np.argwhere(self._grid == s)
            pts_list.append(self.index_to_world(ii))
            col_list.append(np.tile(np.asarray(palette[s], dtype=np.float64), (len(ii), 1)))
        pts = np.concatenate(pts_list) if pts_list else np.zeros((0, 3))
        cols = np.concatenate(col_list) if col_list else np.zeros((0, 3))
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        pcd.colors = o3d.utility.Vector3dVector(cols)
        return o3d.geometry.VoxelGrid.create_from_point_cloud_within_bounds(
            pcd, self.resolution, self.origin, self.bounds_max
        )

    def to_dict(self) -> dict[str, Any]:
        """Small JSON-able summary (shape, origin, resolution, state counts)."""
        u, f, o = self.counts()
        return {
            "shape": list(self.shape),
            "origin": self.origin.tolist(),
            "resolution": self.resolution,
            "unknown": u,
            "free": f,
            "occupied": o,
        }
