"""Information gain of roadmap nodes: unknown voxels a sensor would see through the map.

The gain of a pose is the number of UNKNOWN voxels its sensor rays reach before a known
OCCUPIED voxel (unknown space does not block: the optimistic count of Xu et al.). Casting
rays per node is too slow in Python, so each sensor is compiled once into a *visibility
tree* over voxel offsets:

- the sensor's own rays (the camera at each of the 16 yaw bins, the LiDAR) are sampled at
  half-voxel steps from the centre of the sensor's voxel; every distinct voxel offset they
  reach is a tree node, and its parent is the previous voxel on the first (nearest) ray that
  reaches it;
- a voxel is visible iff its ancestors are not OCCUPIED (a second parent, from the last ray
  reaching the voxel, must pass light too, which keeps chains of parents from slipping
  around obstacle edges), so visibility propagates level by level, vectorised over all
  voxels of a level and all nodes of a batch at once;
- for the camera, a voxel counts for a yaw bin when a ray of that bin reaches it, and the
  per-bin counts are one matrix product; the UAV gain is the best bin (paper §III-B remark:
  ``S_i = max_ψ G(ξ_i, ψ)``), the UGV gain is yaw-invariant.

Positions are sensor positions (the UAV centre; the LiDAR, ``sensor_z_m`` above the floor,
which is where ground nodes sit) and are snapped to their voxel centre. Because the tree is
built from the same rays as :class:`~eace_opt.mapping.sensors.Sensors`, the gain of a pose
drops to about zero once that pose has been sensed: exactly zero in open space; near
occluders a chain of parents can rarely pass beside an obstacle that stopped the actual
rays (measured around two boxes: camera 0 voxels left of 6279, LiDAR 57 of 72 221 at
0.1 m and 1 at the default 0.2 m cells).

:class:`GainCache` implements UpdateInfoGain: only new nodes and nodes within sensor range
of voxels that changed since the last update are recomputed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Hashable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from eace_opt.errors import InvalidParameterError
from eace_opt.mapping.occupancy import OCCUPIED, UNKNOWN, OccupancyMap
from eace_opt.mapping.sensors import CameraModel, LidarModel, Sensors
from eace_opt.robots import UAVParams, UGVParams

__all__ = ["GainCache", "GainModel", "GainUpdate", "VisibilityTree", "build_tree"]


@dataclass(frozen=True)
class VisibilityTree:
    """Voxel offsets reachable by a sensor, with parents, sorted by depth.

    ``offsets[0]`` is the sensor voxel (the root, no parent). Every other voxel has two
    parents, the previous voxel on the first and on the last ray (in ray order) reaching it;
    it is visible when light passes both (``parent2`` defaults to ``parent``). Requiring two
    rays keeps chains of parents from slipping around the edge of an obstacle. ``levels``
    are ``(a, b)`` slices of equal depth; parents of level ``d`` lie in levels ``< d``.
    ``members[u, g]`` tells whether a ray of group ``g`` (a yaw bin) reaches voxel ``u``.
    For a tree over 2 × 2 × 2 cells, ``submasks[u, s]`` has bit ``4 dx + 2 dy + dz`` set
    when the fine rays of a sensor in sub-voxel ``s`` of its cell reach sub-voxel
    ``(dx, dy, dz)`` of cell ``u``.
    """

    offsets: NDArray[np.int64]
    parent: NDArray[np.int64]
    levels: tuple[tuple[int, int], ...]
    members: NDArray[np.bool_]
    radius: int
    submasks: NDArray[np.uint8] | None = None
    parent2: NDArray[np.int64] | None = None

    @property
    def size(self) -> int:
        """Number of voxels in the tree."""
        return len(self.offsets)


def build_tree(
    groups: Iterable[NDArray[np.float64]],
    range_m: float,
    resolution: float,
    starts: Iterable[NDArray[np.float64]] | None = None,
) -> VisibilityTree:
    """Visibility tree of the rays ``groups`` (each ``(R_g, 3)`` unit directions).

    Rays start at the centre of the sensor voxel and are sampled every half voxel up to
    ``range_m`` (exclusive), as :meth:`OccupancyMap.integrate` does. ``starts`` (one array
    per group, one distance per ray) are the sensors' thinning distances: a voxel counts
    for a group only where a ray of the group marks it, so the counted voxels are exactly
    those a scan from the voxel centre maps.
    """
    groups = [np.asarray(g, dtype=np.float64) for g in groups]
    start_list = (
        [np.asarray(s, dtype=np.float64) for s in starts]
        if starts is not None
        else [np.zeros(len(g)) for g in groups]
    )
    step = 0.5 * resolution
    t = (np.arange(math.ceil(range_m / step)) + 0.5) * step
    t = t[t < range_m]
    P = math.ceil(range_m / resolution) + 1
    W = 2 * P + 1
    root_key = (P * W + P) * W + P
    keys_all, prev_all, j_all, g_all, act_all, ray_all = [], [], [], [], [], []
    ray0 = 0
    for gi, (D, st) in enumerate(zip(groups, start_list, strict=True)):
        off = np.floor(0.5 + D[:, None, :] * (t[None, :, None] / resolution)).astype(np.int64)
        k = ((off[..., 0] + P) * W + (off[..., 1] + P)) * W + (off[..., 2] + P)
        prev = np.concatenate([np.full((len(D), 1), root_key), k[:, :-1]], axis=1)
        nxt = np.concatenate([k[:, 1:], np.full((len(D), 1), -1)], axis=1)
        new = k != prev
        active = t[None, :] >= st[:, None] - 1e-9
        keys_all.append(k[new])
        prev_all.append(prev[new])
        j_all.append(np.broadcast_to(np.arange(len(t)), k.shape)[new])
        g_all.append(np.full(int(new.sum()), gi))
        ray_all.append(np.broadcast_to(ray0 + np.arange(len(D))[:, None], k.shape)[new])
        ray0 += len(D)
        root_run = np.cumsum(new, axis=1) == 0  # samples still in the sensor voxel
        act_all.append(active[(k != nxt) & ~root_run])  # a run is marked if its end is
    keys = np.concatenate(keys_all)
    prevs = np.concatenate(prev_all)
    js = np.concatenate(j_all)
    gs = np.concatenate(g_all)
    acts = np.concatenate(act_all)
    rays = np.concatenate(ray_all)
    uniq, inverse = np.unique(np.concatenate([[root_key], keys]), return_inverse=True)
    inv = inverse[1:]
    root = int(inverse[0])

    # Parents: the previous voxel on the first (nearest) occurrence of every key, and on
    # its occurrence on the last ray.
    def parents_by(order: NDArray[np.int64]) -> NDArray[np.int64]:
        first = order[np.concatenate([[True], inv[order][1:] != inv[order][:-1]])]
        par = np.full(len(uniq), -1, dtype=np.int64)
        par[inv[first]] = np.searchsorted(uniq, prevs[first])
        par[root] = -1
        return par

    parent = parents_by(np.lexsort((js, inv)))
    parent2 = parents_by(np.lexsort((js, -rays, inv)))
    depth = np.zeros(len(uniq), dtype=np.int64)
    has = parent >= 0
    p1, p2 = np.maximum(parent, 0), np.maximum(parent2, 0)
    for _ in range(4 * len(t) + 4):
        nd = np.where(has, np.maximum(depth[p1], depth[p2]) + 1, 0)
        if np.array_equal(nd, depth):
            break
        depth = nd
    perm = np.lexsort((uniq, depth))  # root (depth 0) first
    rank = np.empty_like(perm)
    rank[perm] = np.arange(len(perm))
    new_parent = np.where(parent[perm] >= 0, rank[np.maximum(parent[perm], 0)], -1)
    new_parent2 = np.where(parent2[perm] >= 0, rank[np.maximum(parent2[perm], 0)], -1)
    d_sorted = depth[perm]
    bounds = np.flatnonzero(np.diff(d_sorted)) + 1
    edges = np.concatenate([[0], bounds, [len(perm)]])
    levels = tuple((int(a), int(b)) for a, b in itertools.pairwise(edges))
    members = np.zeros((len(uniq), len(groups)), dtype=bool)
    members[rank[inv[acts]], gs[acts]] = True
    members[0, :] = True  # the sensor voxel itself
    k = uniq[perm]
    offsets = np.stack([k // (W * W) - P, (k // W) % W - P, k % W - P], axis=1)
    return VisibilityTree(offsets, new_parent, levels, members, P, None, new_parent2)


_TREES: dict[tuple, VisibilityTree] = {}
_POPCOUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)


def _ray_starts(
    camera: CameraModel, lidar: LidarModel, resolution: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The thinning distances :class:`Sensors` uses for these models."""
    return Sensors(None, camera=camera, lidar=lidar).ray_starts(resolution)


class GainModel:
    """Information gain of UAV (camera, best of the yaw bins) and UGV (LiDAR) poses.

    Parameters
    ----------
    uav, ugv
        Robot parameters (Table I); ``uav.num_yaw_bins`` bins of yaw.
    camera, lidar
        Sensor models; default the ones :class:`~eace_opt.mapping.sensors.Sensors` uses.
    ugv_coarsen
        The LiDAR sees about 150 000 voxels at 0.1 m, too many to evaluate hundreds of ground
        nodes per tour, so its gain is computed on cells of ``ugv_coarsen`` voxels per axis
        (2: 0.2 m cells, eight times fewer; the default): a cell blocks when it holds an
        occupied voxel, and a visible cell without occupied voxels counts its unknown voxels
        that the LiDAR's own rays reach from the node (a per-cell sub-voxel mask, so voxels
        outside the vertical field of view never count). Cells holding a known surface do
        not count, so the inside of mapped obstacles leaves no residual gain. 1 gives the
        exact voxel count (about 8 times slower).
    """

    def __init__(
        self,
        uav: UAVParams | None = None,
        ugv: UGVParams | None = None,
        *,
        camera: CameraModel | None = None,
        lidar: LidarModel | None = None,
        ugv_coarsen: int = 2,
    ) -> None:
        if int(ugv_coarsen) not in (1, 2):
            raise InvalidParameterError("must be 1 or 2", field="ugv_coarsen")
        self.ugv_coarsen = int(ugv_coarsen)
        self.uav = uav or UAVParams()
        self.ugv = ugv or UGVParams()
        self.camera = camera or CameraModel.from_params(self.uav)
        self.lidar = lidar or LidarModel.from_params(self.ugv)
        self.num_yaw_bins = int(self.uav.num_yaw_bins)
        if self.num_yaw_bins < 1:
            raise InvalidParameterError("must be >= 1", field="num_yaw_bins")
        self._padded: dict[int, tuple[int, int, _Grid]] = {}

    @property
    def yaws(self) -> NDArray[np.float64]:
        """Yaw of every bin (radians), ``2π b / B``."""
        return np.arange(self.num_yaw_bins) * (2 * math.pi / self.num_yaw_bins)

    def tree(self, sensor: Literal["camera", "lidar"], resolution: float) -> VisibilityTree:
        """The (cached) visibility tree of a sensor at a map resolution."""
        if sensor == "camera":
            key: tuple = ("camera", self.camera, self.num_yaw_bins, float(resolution))
        elif sensor == "lidar":
            key = ("lidar", self.lidar, float(resolution))
        else:
            raise InvalidParameterError(f"unknown sensor {sensor!r}", field="sensor")
        tree = _TREES.get(key)
        if tree is None:
            cam_start, lid_start = _ray_starts(self.camera, self.lidar, resolution)
            if sensor == "camera":
                groups = [self.camera.directions(float(y)) for y in self.yaws]
                tree = build_tree(
                    groups, self.camera.range_m, resolution, [cam_start] * len(groups)
                )
            else:
                tree = build_tree(
                    [self.lidar.directions()], self.lidar.range_m, resolution, [lid_start]
                )
            if len(_TREES) >= 8:
                _TREES.clear()
            _TREES[key] = tree
        return tree

    def warm_up(self, resolution: float) -> None:
        """Build every visibility tree the gains at ``resolution`` use (a one-off 1-3 s)."""
        self.tree("camera", resolution)
        if self.ugv_coarsen == 1:
            self.tree("lidar", resolution)
        else:
            self._coarse_lidar_tree(resolution)

    # ------------------------------------------------------------------ evaluation
    def uav_gain(
        self, occ: OccupancyMap, positions: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Camera gain of UAV positions ``(N, 3)``: ``(gains (N,), best_yaws (N,))``.

        The gain is the maximum over yaw bins of the unknown voxels visible; the best yaw is
        the bin's yaw (the first bin on ties; 0 when nothing is visible).
        """
        counts = self.uav_gain_bins(occ, positions)
        best = np.argmax(counts, axis=1) if counts.size else np.zeros(0, dtype=np.int64)
        gains = counts[np.arange(len(counts)), best] if counts.size else np.zeros(0)
        return gains.astype(np.float64), self.yaws[best] if len(best) else np.zeros(0)

    def uav_gain_bins(self, occ: OccupancyMap, positions: ArrayLike) -> NDArray[np.float64]:
        """Per-bin camera gains ``(N, num_yaw_bins)``."""
        return self._visible_unknown(occ, positions, self.tree("camera", occ.resolution))

    def ugv_gain(self, occ: OccupancyMap, positions: ArrayLike) -> NDArray[np.float64]:
        """LiDAR gain of UGV sensor positions ``(N, 3)`` (yaw-invariant): ``(N,)``."""
        if self.ugv_coarsen == 1:
            tree = self.tree("lidar", occ.resolution)
        else:
            tree = self._coarse_lidar_tree(occ.resolution)
        return self._visible_unknown(occ, positions, tree, self.ugv_coarsen)[:, 0]

    def _coarse_lidar_tree(self, resolution: float) -> VisibilityTree:
        """LiDAR tree over 2 × 2 × 2 cells with the fine rays' sub-voxel masks."""
        key = ("lidar-coarse", self.lidar, float(resolution))
        tree = _TREES.get(key)
        if tree is not None:
            return tree
        coarse = self.tree("lidar", 2 * resolution)
        fine = self.tree("lidar", resolution)
        fo = fine.offsets[fine.members[:, 0]]
        W = 2 * coarse.radius + 3
        ckey = ((coarse.offsets[:, 0] + coarse.radius + 1) * W + coarse.offsets[:, 1]) * W
        ckey = ckey + coarse.offsets[:, 2] + (coarse.radius + 1) * (W + 1)
        order = np.argsort(ckey)
        masks = np.zeros((coarse.size, 8), dtype=np.uint8)
        for sub in range(8):
            sv = np.array([(sub >> 2) & 1, (sub >> 1) & 1, sub & 1])
            q = sv + fo
            co = q // 2
            bit = (q % 2) @ np.array([4, 2, 1])
            k = ((co[:, 0] + coarse.radius + 1) * W + co[:, 1]) * W
            k = k + co[:, 2] + (coarse.radius + 1) * (W + 1)
            pos = np.searchsorted(ckey[order], k)
            pos = np.minimum(pos, len(order) - 1)
            hit = ckey[order][pos] == k
            u = order[pos[hit]]
            np.bitwise_or.at(masks[:, sub], u, (1 << bit[hit]).astype(np.uint8))
        tree = VisibilityTree(
            coarse.offsets,
            coarse.parent,
            coarse.levels,
            coarse.members,
            coarse.radius,
            masks,
            coarse.parent2,
        )
        _TREES[key] = tree
        return tree

    def _grid(self, occ: OccupancyMap, factor: int) -> _Grid:
        """Padded (coarsened) states and weights of ``occ``, cached per map version."""
        c = self._padded.get(factor)
        if c is not None and c[0] == occ.uid and c[1] == occ.version:
            return c[2]
        r = occ.resolution * factor
        pad = math.ceil(max(self.camera.range_m, self.lidar.range_m) / r) + 1
        w = None
        if factor == 1:
            g = np.pad(occ.grid_view, pad, mode="constant", constant_values=OCCUPIED)
        else:
            states, weights = _coarsen(occ.grid_view, factor)
            g = np.pad(states, pad, mode="constant", constant_values=OCCUPIED)
            w = np.pad(weights, pad, mode="constant", constant_values=0)
        grid = _Grid(g.reshape(-1), None if w is None else w.reshape(-1), g.shape, pad, r)
        self._padded[factor] = (occ.uid, occ.version, grid)
        return grid

    def _visible_unknown(
        self, occ: OccupancyMap, positions: ArrayLike, tree: VisibilityTree, factor: int = 1
    ) -> NDArray[np.float64]:
        """Visible unknown voxel counts per group: ``(N, groups)``."""
        p = np.atleast_2d(np.asarray(positions, dtype=np.float64))
        if p.ndim != 2 or p.shape[1] != 3:
            raise InvalidParameterError(f"expected (N, 3), got {p.shape}", field="positions")
        G = tree.members.shape[1]
        out = np.zeros((len(p), G), dtype=np.float64)
        if len(p) == 0:
            return out
        grid = self._grid(occ, factor)
        if tree.radius > grid.pad:
            raise InvalidParameterError("sensor range exceeds the padding", field="range_m")
        idx = np.floor((p - occ.origin) / grid.resolution + 1e-9).astype(np.int64)
        shape = np.asarray(grid.shape) - 2 * grid.pad
        inside = np.all((idx >= 0) & (idx < shape), axis=1)
        inside &= np.asarray(occ.contains(p), dtype=bool)
        if not inside.any():
            return out
        pshape = grid.shape
        strides = np.array([pshape[1] * pshape[2], pshape[2], 1], dtype=np.int64)
        rows = np.flatnonzero(inside)
        ii = idx[inside]
        fine = occ.world_to_index(p[inside])
        sub_id = (fine % 2) @ np.array([4, 2, 1]) if factor == 2 else np.zeros(len(ii), int)
        # Spatially coherent batches (16-cell tiles) let each batch drop tree voxels outside
        # the map for all of its nodes (below the floor, beyond walls).
        tile = ii // 16
        order = np.lexsort((ii[:, 2], tile[:, 1], tile[:, 0]))
        chunk = max(1, (1 << 22) // tree.size)
        for s in range(0, len(order), chunk):
            sel = order[s : s + chunk]
            sub = _prune(tree, -ii[sel].max(axis=0), shape - 1 - ii[sel].min(axis=0))
            base = (ii[sel] + grid.pad) @ strides
            out[rows[sel]] = _count_visible_unknown(
                grid, sub, sub.offsets @ strides, base, sub_id[sel]
            )
        return out


@dataclass(frozen=True)
class _Grid:
    """Flattened padded states (and, when coarsened, unknown-voxel weights) of a map."""

    states: NDArray[np.int8]
    weights: NDArray[np.int8] | None
    shape: tuple[int, ...]
    pad: int
    resolution: float


def _coarsen(grid: NDArray[np.int8], c: int) -> tuple[NDArray[np.int8], NDArray[np.int8]]:
    """2 × 2 × 2 cells: OCCUPIED if any voxel is, else UNKNOWN if any is, else FREE.

    Weights: per cell without occupied voxels, a bit mask of its unknown sub-voxels (bit
    ``4 dx + 2 dy + dz``), 0 elsewhere. The map is padded with OCCUPIED to even sizes.
    """
    if c != 2:
        raise InvalidParameterError("only 2 x 2 x 2 cells are supported", field="ugv_coarsen")
    ext = [(0, (-n) % c) for n in grid.shape]
    g = np.pad(grid, ext, mode="constant", constant_values=OCCUPIED)
    nx, ny, nz = (n // c for n in g.shape)
    b = g.reshape(nx, c, ny, c, nz, c)
    occ_any = (b == OCCUPIED).any(axis=(1, 3, 5))
    bits = np.zeros((nx, ny, nz), dtype=np.uint8)
    for dx in range(2):
        for dy in range(2):
            for dz in range(2):
                unk = b[:, dx, :, dy, :, dz] == UNKNOWN
                bits |= unk.astype(np.uint8) << np.uint8(4 * dx + 2 * dy + dz)
    states = np.where(occ_any, OCCUPIED, np.where(bits > 0, UNKNOWN, np.int8(1))).astype(np.int8)
    bits[occ_any] = 0
    return states, bits.view(np.int8)


def _prune(tree: VisibilityTree, lo: NDArray[np.int64], hi: NDArray[np.int64]) -> VisibilityTree:
    """Sub-tree of the voxels with offsets in ``[lo, hi]`` (per axis; contains the root).

    Along a straight ray every coordinate is monotone, so a voxel's ancestors lie between it
    and the root: the box is closed under parents and the sub-tree stays a tree.
    """
    keep = np.all((tree.offsets >= lo) & (tree.offsets <= hi), axis=1)
    if keep.all():
        return tree
    new_index = np.cumsum(keep) - 1
    par = tree.parent[keep]
    parent = np.where(par >= 0, new_index[np.maximum(par, 0)], -1)
    parent2 = None
    if tree.parent2 is not None:
        par2 = tree.parent2[keep]
        parent2 = np.where(par2 >= 0, new_index[np.maximum(par2, 0)], -1)
    sizes = [int(keep[a:b].sum()) for a, b in tree.levels]
    edges = np.concatenate([[0], np.cumsum(sizes)])
    levels = tuple((int(a), int(b)) for a, b in itertools.pairwise(edges) if b > a)
    sm = None if tree.submasks is None else tree.submasks[keep]
    return VisibilityTree(
        tree.offsets[keep], parent, levels, tree.members[keep], tree.radius, sm, parent2
    )


def _count_visible_unknown(
    grid: _Grid,
    tree: VisibilityTree,
    off: NDArray[np.int64],
    base: NDArray[np.int64],
    sub_id: NDArray[np.int64],
) -> NDArray[np.float64]:
    """Per node (``base`` flat indices in the padded grid) and group, visible unknown voxels.

    Level by level: a voxel passes light when both parents do and it is not OCCUPIED; it
    counts when both parents pass light and it is UNKNOWN. Map states are gathered only for
    voxels whose parent passes light for at least one node of the batch, so rays stopped by
    mapped walls and floor cost nothing further.
    """
    flat = grid.states
    n = len(base)
    U = tree.size
    T = np.zeros((U, n), dtype=bool)  # light passes through the voxel
    V = np.zeros((U, n), dtype=bool)  # the voxel is unknown and visible
    a0, b0 = tree.levels[0]
    st = flat[off[a0:b0, None] + base[None, :]]
    T[a0:b0] = st != OCCUPIED
    V[a0:b0] = st == UNKNOWN
    parent = tree.parent
    parent2 = tree.parent if tree.parent2 is None else tree.parent2
    for a, e in tree.levels[1:]:
        tp = T[parent[a:e]] & T[parent2[a:e]]
        alive = np.flatnonzero(tp.any(axis=1))
        if len(alive) == 0:
            continue
        rows = a + alive
        st = flat[off[rows, None] + base[None, :]]
        tpa = tp[alive]
        T[rows] = tpa & (st != OCCUPIED)
        V[rows] = tpa & (st == UNKNOWN)
    members = tree.members
    if grid.weights is not None:  # coarse cells: count their unknown sub-voxels in view
        assert tree.submasks is not None
        rows = np.flatnonzero(V.any(axis=1))
        bits = grid.weights[off[rows, None] + base[None, :]].view(np.uint8)
        bits = bits & tree.submasks[rows][:, sub_id] & np.where(V[rows], 0xFF, 0).astype(np.uint8)
        return _POPCOUNT[bits].sum(axis=0, dtype=np.int64)[:, None].astype(np.float64)
    if members.shape[1] == 1:
        V &= members
        return np.add.reduce(V.view(np.uint8), axis=0, dtype=np.int64)[:, None].astype(float)
    return (V.T.astype(np.float32) @ members.astype(np.float32)).astype(np.float64)


@dataclass
class GainUpdate:
    """What one :meth:`GainCache.update` did: ids recomputed, ids dropped, seconds."""

    recomputed: list[Hashable] = field(default_factory=list)
    dropped: list[Hashable] = field(default_factory=list)
    seconds: float = 0.0


class GainCache:
    """Gains of roadmap nodes of one layer, recomputed only near newly mapped space.

    Parameters
    ----------
    model
        The gain model.
    layer
        ``"uav"`` (camera, best yaw) or ``"ugv"`` (LiDAR).

    Usage: after each sensing step pass the changed flat indices to :meth:`mark_changed`
    (or to :meth:`update` directly), then call :meth:`update` with the current nodes.
    """

    def __init__(self, model: GainModel, layer: Literal["uav", "ugv"]) -> None:
        if layer not in ("uav", "ugv"):
            raise InvalidParameterError(f"must be 'uav' or 'ugv', got {layer!r}", field="layer")
        self.model = model
        self.layer = layer
        self._gain: dict[Hashable, float] = {}
        self._yaw: dict[Hashable, float] = {}
        self._pos: dict[Hashable, NDArray[np.float64]] = {}
        self._pending: list[NDArray[np.int64]] = []

    @property
    def range_m(self) -> float:
        """Sensor range of the layer."""
        return self.model.camera.range_m if self.layer == "uav" else self.model.lidar.range_m

    def __len__(self) -> int:
        return len(self._gain)

    def __contains__(self, node: object) -> bool:
        return node in self._gain

    def gain(self, node: Hashable) -> float:
        """Cached gain of ``node`` (KeyError when never computed)."""
        return self._gain[node]

    def best_yaw(self, node: Hashable) -> float:
        """Cached best yaw of ``node`` (0 for the UGV layer)."""
        return self._yaw[node]

    def gains(self) -> dict[Hashable, float]:
        """All cached gains."""
        return dict(self._gain)

    def yaws(self) -> dict[Hashable, float]:
        """All cached best yaws."""
        return dict(self._yaw)

    def mark_changed(self, changed: ArrayLike) -> None:
        """Record flat indices of voxels whose state changed (e.g. ``Sensors.sense_uav``)."""
        c = np.asarray(changed, dtype=np.int64).reshape(-1)
        if c.size:
            self._pending.append(c)

    def invalidate(self, nodes: Iterable[Hashable] | None = None) -> None:
        """Forget cached gains (of ``nodes``, or all)."""
        for n in list(self._gain) if nodes is None else list(nodes):
            self._gain.pop(n, None)
            self._yaw.pop(n, None)
            self._pos.pop(n, None)

    def _dirty(self, occ: OccupancyMap, changed: NDArray[np.int64]) -> set[Hashable]:
        """Cached nodes within sensor range (+ one cell) of any changed voxel."""
        if changed.size == 0 or not self._pos:
            return set()
        cell = 5
        ijk = np.unravel_index(changed, occ.shape)
        mark = np.zeros(tuple(-(-n // cell) for n in occ.shape), dtype=bool)
        mark[ijk[0] // cell, ijk[1] // cell, ijk[2] // cell] = True
        cells = np.argwhere(mark)
        centers = occ.origin + (cells + 0.5) * cell * occ.resolution
        reach = self.range_m + (math.sqrt(3) / 2 * cell + math.sqrt(3)) * occ.resolution
        ids = list(self._pos)
        P = np.array([self._pos[n] for n in ids])
        d, _ = cKDTree(centers).query(P, distance_upper_bound=reach)
        return {n for n, dist in zip(ids, d, strict=True) if np.isfinite(dist)}

    def update(
        self,
        occ: OccupancyMap,
        nodes: Mapping[Hashable, ArrayLike],
        changed: ArrayLike | None = None,
    ) -> GainUpdate:
        """UpdateInfoGain: recompute new, moved and nearby-changed nodes; drop vanished ones.

        Valid while the map only gains information (voxels never return to UNKNOWN, occupied
        ones are never freed), as :meth:`OccupancyMap.integrate` guarantees; after any other
        edit call :meth:`invalidate`.

        Parameters
        ----------
        occ
            Current map.
        nodes
            Node id -> sensor position (3,) for every current node of the layer.
        changed
            Changed voxels since the last update, in addition to those given to
            :meth:`mark_changed`.
        """
        import time

        t0 = time.perf_counter()
        if changed is not None:
            self.mark_changed(changed)
        pending = np.concatenate(self._pending) if self._pending else np.zeros(0, np.int64)
        self._pending = []
        res = GainUpdate()
        for n in [n for n in self._gain if n not in nodes]:
            res.dropped.append(n)
            self.invalidate([n])
        # Gains never grow (voxels only leave UNKNOWN, and only become more blocking), so a
        # node at zero stays at zero: only positive-gain nodes near changes are recomputed.
        todo = {n for n in self._dirty(occ, pending) if self._gain.get(n, 1.0) > 0}
        for n, p in nodes.items():
            pa = np.asarray(p, dtype=np.float64).reshape(3)
            old = self._pos.get(n)
            if old is None or not np.array_equal(old, pa):
                todo.add(n)
            self._pos[n] = pa
        ids = [n for n in nodes if n in todo]
        if ids:
            P = np.array([self._pos[n] for n in ids])
            if self.layer == "uav":
                g, y = self.model.uav_gain(occ, P)
            else:
                g = self.model.ugv_gain(occ, P)
                y = np.zeros(len(ids))
            for n, gi, yi in zip(ids, g, y, strict=True):
                self._gain[n] = float(gi)
                self._yaw[n] = float(yi)
        res.recomputed = ids
        res.seconds = time.perf_counter() - t0
        return res
