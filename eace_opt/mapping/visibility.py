"""Visibility trees: a sensor's rays compiled once into a tree over voxel offsets.

The sensor's own rays (the camera at each yaw bin, the LiDAR) are sampled at half-voxel
steps from the centre of the sensor's voxel; every distinct voxel offset they reach is a
tree node, and its parent is the previous voxel on the first (nearest) ray that reaches it.
A voxel is visible iff its ancestors are not OCCUPIED (a second parent, from the last ray
reaching the voxel, must pass light too, which keeps chains of parents from slipping around
obstacle edges), so visibility propagates level by level, vectorised over all voxels of a
level and all nodes of a batch at once (:func:`visible_unknown`, counted by
:func:`count_visible_unknown`). The gain model of
:mod:`eace_opt.mapping.gain` evaluates these trees on a padded map (:class:`PaddedGrid`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from eace_opt.mapping.occupancy import OCCUPIED, UNKNOWN

__all__ = [
    "PaddedGrid",
    "VisibilityTree",
    "build_tree",
    "count_visible_unknown",
    "prune_tree",
    "visible_unknown",
    "with_submasks",
]

_POPCOUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)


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


@dataclass(frozen=True)
class _RaySamples:
    """Every voxel change along the sampled rays: the voxel key, the key before it, the
    sample index, the ray group and ray, and whether the run ending there is marked."""

    keys: NDArray[np.int64]
    prevs: NDArray[np.int64]
    samples: NDArray[np.int64]
    groups: NDArray[np.int64]
    rays: NDArray[np.int64]
    active: NDArray[np.bool_]


def _sample_rays(
    groups: list[NDArray[np.float64]],
    starts: list[NDArray[np.float64]],
    lifts: list[NDArray[np.int64]],
    t: NDArray[np.floating[Any]],
    resolution: float,
    P: int,
) -> _RaySamples:
    """Sample every ray at distances ``t`` (shifted up by its lift in voxel layers); keys
    are offsets packed in a ``(2P+1)^3`` box."""
    W = 2 * P + 1
    root_key = (P * W + P) * W + P
    keys_all, prev_all, j_all, g_all, act_all, ray_all = [], [], [], [], [], []
    ray0 = 0
    for gi, (D, st, lift) in enumerate(zip(groups, starts, lifts, strict=True)):
        off = np.floor(0.5 + D[:, None, :] * (t[None, :, None] / resolution)).astype(np.int64)
        off[..., 2] += lift[:, None]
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
    return _RaySamples(
        np.concatenate(keys_all),
        np.concatenate(prev_all),
        np.concatenate(j_all),
        np.concatenate(g_all),
        np.concatenate(ray_all),
        np.concatenate(act_all),
    )


def build_tree(
    groups: Iterable[NDArray[np.float64]],
    range_m: float,
    resolution: float,
    starts: Iterable[NDArray[np.float64]] | None = None,
    lifts: Iterable[NDArray[np.int64]] | None = None,
) -> VisibilityTree:
    """Visibility tree of the rays ``groups`` (each ``(R_g, 3)`` unit directions).

    Rays start at the centre of the sensor voxel and are sampled every half voxel up to
    ``range_m`` (exclusive), as :meth:`OccupancyMap.integrate` does. ``starts`` (one array
    per group, one distance per ray) are the sensors' thinning distances: a voxel counts
    for a group only where a ray of the group marks it, so the counted voxels are exactly
    those a scan from the voxel centre maps. ``lifts`` (one array per group, one integer
    per ray) shift rays vertically by whole voxel layers: the columns of a 2.5-D slab
    (:func:`~eace_opt.mapping.sensors.column_scan`); a lifted ray's first voxel hangs
    from the sensor voxel.
    """
    groups = [np.asarray(g, dtype=np.float64) for g in groups]
    start_list = (
        [np.asarray(s, dtype=np.float64) for s in starts]
        if starts is not None
        else [np.zeros(len(g)) for g in groups]
    )
    lift_list = (
        [np.asarray(v, dtype=np.int64) for v in lifts]
        if lifts is not None
        else [np.zeros(len(g), dtype=np.int64) for g in groups]
    )
    step = 0.5 * resolution
    t = (np.arange(math.ceil(range_m / step)) + 0.5) * step
    t = t[t < range_m]
    P = math.ceil(range_m / resolution) + 1
    P += int(max((np.abs(v).max(initial=0) for v in lift_list), default=0))
    W = 2 * P + 1
    root_key = (P * W + P) * W + P
    s = _sample_rays(groups, start_list, lift_list, t, resolution, P)
    uniq, inverse = np.unique(np.concatenate([[root_key], s.keys]), return_inverse=True)
    inv = inverse[1:]
    root = int(inverse[0])

    # Parents: the previous voxel on the first (nearest) occurrence of every key, and on
    # its occurrence on the last ray.
    def parents_by(order: NDArray[np.int64]) -> NDArray[np.int64]:
        first = order[np.concatenate([[True], inv[order][1:] != inv[order][:-1]])]
        par = np.full(len(uniq), -1, dtype=np.int64)
        par[inv[first]] = np.searchsorted(uniq, s.prevs[first])
        par[root] = -1
        return par

    parent = parents_by(np.lexsort((s.samples, inv)))
    parent2 = parents_by(np.lexsort((s.samples, -s.rays, inv)))
    depth = _depths(parent, parent2, 4 * len(t) + 4)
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
    members[rank[inv[s.active]], s.groups[s.active]] = True
    members[0, :] = True  # the sensor voxel itself
    k = uniq[perm]
    offsets = np.stack([k // (W * W) - P, (k // W) % W - P, k % W - P], axis=1)
    return VisibilityTree(offsets, new_parent, levels, members, P, None, new_parent2)


def _depths(
    parent: NDArray[np.int64], parent2: NDArray[np.int64], max_rounds: int
) -> NDArray[np.int64]:
    """Depth of every voxel: one more than the deeper of its two parents (root: 0)."""
    depth = np.zeros(len(parent), dtype=np.int64)
    has = parent >= 0
    p1, p2 = np.maximum(parent, 0), np.maximum(parent2, 0)
    for _ in range(max_rounds):
        nd = np.where(has, np.maximum(depth[p1], depth[p2]) + 1, 0)
        if np.array_equal(nd, depth):
            break
        depth = nd
    return depth


def with_submasks(coarse: VisibilityTree, fine: VisibilityTree) -> VisibilityTree:
    """``coarse`` (a tree over 2 × 2 × 2 cells) with the sub-voxel masks of ``fine``'s rays.

    ``fine`` is the same sensor's tree at half the cell size; a sub-voxel counts for a
    sensor in sub-voxel ``s`` of its cell when a fine ray reaches it.
    """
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
    return VisibilityTree(
        coarse.offsets,
        coarse.parent,
        coarse.levels,
        coarse.members,
        coarse.radius,
        masks,
        coarse.parent2,
    )


@dataclass(frozen=True)
class PaddedGrid:
    """Flattened padded states (and, when coarsened, unknown-voxel weights) of a map."""

    states: NDArray[np.int8]
    weights: NDArray[np.int8] | None
    shape: tuple[int, ...]
    pad: int
    resolution: float


def prune_tree(
    tree: VisibilityTree, lo: NDArray[np.int64], hi: NDArray[np.int64]
) -> VisibilityTree:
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


def visible_unknown(
    grid: PaddedGrid,
    tree: VisibilityTree,
    off: NDArray[np.int64],
    base: NDArray[np.int64],
) -> NDArray[np.bool_]:
    """Per tree voxel and node (``base`` flat indices in the padded grid): unknown and visible.

    Level by level: a voxel passes light when both parents do and it is not OCCUPIED; it
    is marked when both parents pass light and it is UNKNOWN. Map states are gathered only for
    voxels whose parent passes light for at least one node of the batch, so rays stopped by
    mapped walls and floor cost nothing further. Returns a ``(tree.size, len(base))`` mask.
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
    return V


def count_visible_unknown(
    grid: PaddedGrid,
    tree: VisibilityTree,
    off: NDArray[np.int64],
    base: NDArray[np.int64],
    sub_id: NDArray[np.int64],
) -> NDArray[np.float64]:
    """Per node (``base`` flat indices in the padded grid) and group, visible unknown voxels
    (the voxels of :func:`visible_unknown`, counted per ray group or, on a tree over cells,
    per unknown sub-voxel in the view of the node's sub-voxel ``sub_id``)."""
    V = visible_unknown(grid, tree, off, base)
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
