"""The three sampling stages of Algorithm 1, shared by the air and the ground layer.

A :class:`Layer` says where a layer's nodes may lie (a box; ``z`` fixed for the ground) and
how to validate a batch of configurations against the map. :class:`NodeSet` holds the
layer's node positions, old and new, for the kNN and NN queries (``scipy.spatial.cKDTree``).

- :func:`frontier_guided` — lines 3–13 (and 22–32): pick a frontier by weight, take the k
  nearest nodes, extend each towards the target by a random distance in ``[d_min, d_max]``,
  keep an extension that is free and whose nearest node lies within ``[d_min, d_max]``;
  every spacing rejection is a failure, the stage ends at ``N_max`` failures.
- :func:`region_sampling` — lines 14–15 (and 33–34): uniform draws in a box (around the
  robot for the local stage, the whole layer for the global stage), validated in batches;
  a free draw closer than ``d_min`` to a node is a failure.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["Layer", "NodeSet", "StageStats", "frontier_guided", "region_sampling"]


class FrontierLike(Protocol):
    """What sampling needs of a frontier: a centre, a radius and a weight."""

    @property
    def center(self) -> np.ndarray:
        """Centre of the frontier region (x, y, z)."""

    @property
    def radius_m(self) -> float:
        """Radius of the region (m)."""

    @property
    def weight(self) -> float:
        """Sampling weight of the frontier."""


@dataclass(frozen=True)
class Layer:
    """Sampling domain and validity test of one roadmap layer.

    ``lo``/``hi`` bound node positions (for the ground layer ``lo[2] == hi[2]``);
    ``is_free`` maps ``(N, 3)`` positions to an ``(N,)`` bool array.
    """

    name: str
    lo: np.ndarray
    hi: np.ndarray
    is_free: Callable[[np.ndarray], np.ndarray]

    @property
    def planar(self) -> bool:
        """True when the layer has a single height (the ground)."""
        return bool(self.hi[2] - self.lo[2] <= 1e-9)

    def clip(self, p: np.ndarray) -> np.ndarray:
        """Clip positions to the layer box."""
        return np.clip(p, self.lo, self.hi)


@dataclass
class StageStats:
    """Outcome of one sampling stage."""

    added: int = 0
    failures: int = 0
    attempts: int = 0


class NodeSet:
    """Node positions of one layer with nearest-neighbour queries.

    Spacing checks (:meth:`nearest_distance`) use a kd-tree of the nodes given at
    construction plus a brute-force pass over the few nodes added since; kNN queries
    (:meth:`knn_many`) use a kd-tree of all nodes, rebuilt only when nodes were added.
    """

    def __init__(self, positions: np.ndarray) -> None:
        self._base = np.asarray(positions, dtype=float).reshape(-1, 3)
        self._base_tree = cKDTree(self._base) if len(self._base) else None
        self._new: list[np.ndarray] = []
        self._tree: cKDTree | None = self._base_tree
        self._tree_n = len(self._base)

    def __len__(self) -> int:
        return len(self._base) + len(self._new)

    @property
    def positions(self) -> np.ndarray:
        """All positions, old then new, ``(N, 3)``."""
        if not self._new:
            return self._base
        return np.vstack([self._base, np.asarray(self._new)])

    @property
    def added(self) -> np.ndarray:
        """Positions added since construction, ``(M, 3)``."""
        return np.asarray(self._new, dtype=float).reshape(-1, 3)

    def add(self, p: np.ndarray) -> None:
        """Append one position."""
        self._new.append(np.asarray(p, dtype=float).copy())

    def _ensure_tree(self) -> cKDTree | None:
        n = len(self)
        if n == 0:
            return None
        if self._tree is None or self._tree_n != n:
            self._tree = cKDTree(self.positions)
            self._tree_n = n
        return self._tree

    def knn_many(self, q: np.ndarray, k: int) -> np.ndarray:
        """``(M, k', 3)`` positions of the ``k' = min(k, N)`` nodes nearest each row of ``q``."""
        q = np.asarray(q, dtype=float).reshape(-1, 3)
        tree = self._ensure_tree()
        if tree is None:
            return np.zeros((len(q), 0, 3))
        k = min(k, len(self))
        _, idx = tree.query(q, k=k)
        return self.positions[np.asarray(idx).reshape(len(q), k)]

    def nearest_distance(self, q: np.ndarray) -> np.ndarray:
        """Distance from each row of ``q`` to its nearest node (``inf`` when empty)."""
        q = np.asarray(q, dtype=float).reshape(-1, 3)
        d = np.full(len(q), np.inf)
        if self._base_tree is not None:
            d = self._base_tree.query(q)[0]
        if self._new:
            new = np.asarray(self._new)
            d = np.minimum(d, np.linalg.norm(q[:, None, :] - new[None, :, :], axis=2).min(axis=1))
        return d


def _spacing_filter(
    nodes: NodeSet,
    cand: np.ndarray,
    free: np.ndarray,
    d_min: float,
    d_max: float,
    stats: StageStats,
    max_failures: int,
) -> None:
    """Accept free candidates in order under the spacing rule, counting failures.

    The nearest distance to the nodes present before this batch comes from one vectorised
    query; nodes accepted earlier in the batch are checked one by one.
    """
    if not free.any():
        return
    idx = np.flatnonzero(free)
    d_old = nodes.nearest_distance(cand[idx])
    accepted: list[np.ndarray] = []
    for j, d in zip(idx, d_old, strict=True):
        p = cand[j]
        if accepted:
            d = min(d, float(np.linalg.norm(np.asarray(accepted) - p, axis=1).min()))
        if d_min <= d <= d_max:
            accepted.append(p)
            stats.added += 1
        else:
            stats.failures += 1
            if stats.failures >= max_failures:
                break
    for p in accepted:
        nodes.add(p)


def _frontier_target(
    frontiers: Sequence[FrontierLike], weights: np.ndarray, layer: Layer, rng: np.random.Generator
) -> np.ndarray:
    """WeightedSampling: a frontier by weight, then a point in the square of half-side r/√2."""
    f = frontiers[int(rng.choice(len(frontiers), p=weights))]
    half = float(f.radius_m) / np.sqrt(2.0)
    c = np.asarray(f.center, dtype=float)
    t = c + np.array([rng.uniform(-half, half), rng.uniform(-half, half), 0.0])
    return layer.clip(t)


def frontier_guided(
    layer: Layer,
    nodes: NodeSet,
    frontiers: Sequence[FrontierLike],
    rng: np.random.Generator,
    *,
    d_min: float,
    d_max: float,
    k: int,
    max_failures: int,
    max_picks: int,
    picks_per_batch: int = 8,
) -> StageStats:
    """Frontier-guided sampling (Algorithm 1, lines 3–13); adds accepted nodes to ``nodes``.

    Ends after ``max_failures`` spacing failures, after ``max_picks`` frontier picks, or at
    once when the layer has no node yet or no frontier is given (footnote of §III-A).
    ``picks_per_batch`` picks share one kNN query and one map query; their extensions are
    then accepted in pick order, so nodes added by a pick are seen by the spacing check of
    the next picks but not by their kNN.
    """
    stats = StageStats()
    if len(nodes) == 0 or not frontiers:
        return stats
    w = np.array([max(float(f.weight), 0.0) for f in frontiers])
    if not np.isfinite(w).all() or w.sum() <= 0:
        w = np.ones(len(frontiers))
    w = w / w.sum()
    while stats.failures < max_failures and stats.attempts < max_picks:
        n = min(picks_per_batch, max_picks - stats.attempts)
        stats.attempts += n
        targets = np.array([_frontier_target(frontiers, w, layer, rng) for _ in range(n)])
        near = nodes.knn_many(targets, k)  # (n, k', 3)
        direction = targets[:, None, :] - near
        if layer.planar:
            direction[..., 2] = 0.0
        near, direction = near.reshape(-1, 3), direction.reshape(-1, 3)
        norm = np.linalg.norm(direction, axis=1)
        keep = norm > 1e-9
        if not keep.any():
            continue
        near, direction, norm = near[keep], direction[keep], norm[keep]
        step = rng.uniform(d_min, d_max, size=len(near))
        ext = layer.clip(near + direction / norm[:, None] * step[:, None])
        free = np.asarray(layer.is_free(ext), dtype=bool)
        _spacing_filter(nodes, ext, free, d_min, d_max, stats, max_failures)
    return stats


def region_sampling(
    layer: Layer,
    nodes: NodeSet,
    lo: np.ndarray,
    hi: np.ndarray,
    rng: np.random.Generator,
    *,
    d_min: float,
    max_failures: int,
    max_draws: int,
    batch_size: int,
) -> StageStats:
    """Local or global sampling (lines 14–15): uniform draws in ``[lo, hi]`` ∩ layer box.

    A free draw at least ``d_min`` from every node is added; a free draw closer is a
    failure. Ends at ``max_failures`` failures or ``max_draws`` draws.
    """
    stats = StageStats()
    lo = np.maximum(np.asarray(lo, dtype=float), layer.lo)
    hi = np.minimum(np.asarray(hi, dtype=float), layer.hi)
    if np.any(hi < lo):
        return stats
    while stats.failures < max_failures and stats.attempts < max_draws:
        n = min(batch_size, max_draws - stats.attempts)
        stats.attempts += n
        cand = rng.uniform(lo, hi, size=(n, 3))
        free = np.asarray(layer.is_free(cand), dtype=bool)
        _spacing_filter(nodes, cand, free, d_min, np.inf, stats, max_failures)
    return stats
