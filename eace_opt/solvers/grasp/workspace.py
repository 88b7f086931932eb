"""The Python side of the GRASP kernels: an instance as kernel arrays, solutions, and the
buffers and random draws of one run."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from eace_opt.instance import OPInstance
from eace_opt.solvers.grasp.arrays import Arrays, Uniforms, route_length, route_reward
from eace_opt.solvers.grasp.construct import construct, perturb
from eace_opt.solvers.grasp.granular import (
    Granular,
    construct_g,
    local_search_g,
    neighbour_lists,
    perturb_g,
    reverse_lists,
    tour_drop_g,
)
from eace_opt.solvers.grasp.improve import local_search
from eace_opt.solvers.grasp.relink import relink
from eace_opt.tolerance import budget_slack

__all__ = [
    "DEFAULT_NEIGHBOURS",
    "GRANULAR_MIN_NODES",
    "GranularProblem",
    "GranularWorkspace",
    "Problem",
    "Solution",
    "Workspace",
    "dense_memory_bytes",
    "granular_memory_bytes",
]


@dataclass
class Problem:
    """Kernel-ready data of one instance."""

    arrays: Arrays
    allowed: np.ndarray
    is_tour: bool
    start: int
    end: int
    base: np.ndarray
    """The route every construction starts from (:meth:`OPInstance.base_route`)."""

    @classmethod
    def of(cls, instance: OPInstance) -> Problem:
        """The kernel arrays of ``instance``; the search keeps half the budget tolerance in
        reserve so lengths summed in another order still fit.

        Every array is a fresh writable C-contiguous float64 copy, symmetric or not, so the
        kernels see one type signature and the warm-up compilation covers every instance."""
        dist = np.array(instance.dist, dtype=np.float64, order="C")
        rewards = np.array(instance.rewards, dtype=np.float64, order="C")
        allowed = rewards > 0
        base = np.array(instance.base_route(), dtype=np.int64)
        allowed[[instance.start, instance.end]] = False
        budget = instance.budget
        symmetric = bool(np.array_equal(dist, dist.T))
        arrays = Arrays(
            d=dist,
            dt=dist if symmetric else np.array(dist.T, order="C"),
            rewards=rewards,
            limit=budget + 0.5 * (budget_slack(budget) - budget),
            sym=symmetric,
        )
        return cls(arrays, allowed, instance.is_tour, instance.start, instance.end, base)

    @property
    def n(self) -> int:
        """Number of nodes."""
        return int(self.arrays.rewards.size)


@dataclass
class Solution:
    """A route with its reward, length and node set."""

    route: np.ndarray
    reward: float
    length: float
    nodes: np.ndarray = field(repr=False)

    def key(self) -> tuple[float, float]:
        """Lexicographic quality: more reward, then shorter."""
        return (self.reward, -self.length)


class Workspace:
    """Buffers shared by the kernel calls of one run, and the run's random generator."""

    def __init__(self, prob: Problem, rng: np.random.Generator) -> None:
        self.prob = prob
        self.rng = rng
        cap = prob.n + 2
        self.route = np.empty(cap, np.int64)
        self.buf = np.empty(cap, np.int64)
        self.work = np.empty(cap, np.int64)
        self.best_route = np.empty(cap, np.int64)
        self.visited = np.zeros(prob.n, dtype=np.bool_)

    def _random(self) -> Uniforms:
        return Uniforms(self.rng.random(4 * self.prob.n + 64), np.zeros(1, np.int64))

    def _load(self, route: np.ndarray) -> int:
        m = route.size
        self.route[:m] = route
        self.visited[:] = False
        self.visited[route] = True
        return m

    def _solution(self, m: int, length: float) -> Solution:
        p = self.prob
        route = self.route[:m].copy()
        reward = route_reward(route, m, p.arrays.rewards, p.is_tour)
        return Solution(route, float(reward), float(length), self.visited.copy())

    def construct(self, mode: int, alpha: float) -> Solution:
        """A randomised construction from the empty route."""
        p = self.prob
        m = self._load(p.base)
        m, length = construct(
            self.route, m, p.arrays, self.visited, p.allowed, mode, alpha, self._random(), self.buf
        )
        return self._solution(m, length)

    def perturb(self, sol: Solution, mode: int, alpha: float) -> Solution:
        """``sol`` with a random segment removed and refilled without its nodes."""
        p = self.prob
        m = self._load(sol.route)
        if m <= 2:
            return sol
        inner = m - 2
        seg = 1 + int(self.rng.integers(max(1, int(np.ceil(0.3 * inner)))))
        i = 1 + int(self.rng.integers(max(1, inner - seg + 1)))
        rs = self._random()
        m, length = perturb(
            self.route, m, p.arrays, self.visited, p.allowed, i, seg, mode, alpha, rs, self.buf
        )
        return self._solution(m, length)

    def local_search(self, sol: Solution) -> Solution:
        """The local search of :mod:`.improve` from ``sol``."""
        p = self.prob
        m = self._load(sol.route)
        rs = self._random()
        order = self.rng.random(p.n)
        m, length = local_search(
            self.route, m, p.arrays, self.visited, p.allowed, order, rs, self.buf, self.work
        )
        return self._solution(m, length)

    def relink(self, initiating: Solution, guiding: Solution) -> Solution | None:
        """Best intermediate of the relinking path, after local search (None if none)."""
        p = self.prob
        m = self._load(initiating.route)
        best_m, _ = relink(
            self.route, m, p.arrays, self.visited, p.allowed, guiding.nodes, self.buf,
            self.best_route,
        )  # fmt: skip
        if best_m == 0:
            return None
        route = self.best_route[:best_m].copy()
        nodes = np.zeros(p.n, dtype=np.bool_)
        nodes[route] = True
        length = route_length(route, best_m, p.arrays.d)
        reward = route_reward(route, best_m, p.arrays.rewards, p.is_tour)
        return self.local_search(Solution(route, float(reward), float(length), nodes))


GRANULAR_MIN_NODES = 401
"""Instances with at least this many nodes use the granular kernels by default."""

DEFAULT_NEIGHBOURS = 12
"""Neighbour-list length ``k`` of the granular kernels."""

MAX_PERTURB_SEGMENT = 64
"""Longest segment a granular perturbation removes (the dense path removes up to 30 %)."""


def dense_memory_bytes(n: int, symmetric: bool = True) -> int:
    """Estimated bytes the dense kernels allocate for ``n`` nodes: the float64 matrix copy
    (two when asymmetric) and ``O(n)`` buffers; the top-3 tables of the local search."""
    copies = 1 if symmetric else 2
    return copies * 8 * n * n + 64 * n * 8 + 2 * n * 3 * 8


def granular_memory_bytes(n: int, k: int = DEFAULT_NEIGHBOURS, elite: int = 10) -> int:
    """Estimated bytes the granular kernels allocate for ``n`` nodes and ``k`` neighbours: the
    neighbour and reverse lists, the ``O(n)`` buffers and the elite routes (no matrix copy)."""
    lists = 2 * n * k * 8 + (n + 1) * 8
    buffers = 24 * n * 8 + 4 * (4 * n + 64) * 8
    pool = (elite + 4) * (n + n * 8)
    return lists + buffers + pool


@dataclass
class GranularProblem:
    """Kernel-ready data of a large instance for the granular kernels."""

    arrays: Granular
    allowed: np.ndarray
    is_tour: bool
    start: int
    end: int
    base: np.ndarray

    @classmethod
    def of(cls, instance: OPInstance, k: int = DEFAULT_NEIGHBOURS) -> GranularProblem:
        """The granular inputs of ``instance``: its own read-only distance matrix (no copy)
        and the ``k``-nearest neighbour lists."""
        dist = instance.dist
        if dist.dtype != np.float64 or not dist.flags.c_contiguous:
            dist = np.ascontiguousarray(dist, dtype=np.float64)
        rewards = np.array(instance.rewards, dtype=np.float64, order="C")
        allowed = rewards > 0
        allowed[[instance.start, instance.end]] = False
        base = np.array(instance.base_route(), dtype=np.int64)
        symmetric = _is_symmetric(dist)
        nb = neighbour_lists(dist, int(k), symmetric)
        ptr, idx = reverse_lists(nb)
        budget = instance.budget
        arrays = Granular(
            d=dist,
            rewards=rewards,
            limit=budget + 0.5 * (budget_slack(budget) - budget),
            sym=symmetric,
            nb=nb,
            rev_ptr=ptr,
            rev_idx=idx,
        )
        return cls(arrays, allowed, instance.is_tour, instance.start, instance.end, base)

    @property
    def n(self) -> int:
        """Number of nodes."""
        return int(self.arrays.rewards.size)


def _is_symmetric(dist: np.ndarray, rows: int = 256) -> bool:
    """Whether ``dist`` equals its transpose, checked in row blocks (no ``n × n`` temporary)."""
    n = dist.shape[0]
    for lo in range(0, n, rows):
        hi = min(n, lo + rows)
        if not np.array_equal(dist[lo:hi], dist[:, lo:hi].T):
            return False
    return True


class GranularWorkspace:
    """Buffers and random generator of one granular run (the interface of :class:`Workspace`;
    no path relinking)."""

    def __init__(self, prob: GranularProblem, rng: np.random.Generator) -> None:
        self.prob = prob
        self.rng = rng
        n = prob.n
        cap = n + 2
        self.route = np.empty(cap, np.int64)
        self.buf = np.empty(cap, np.int64)
        self.visited = np.zeros(n, dtype=np.bool_)
        self.pos = np.full(n, -1, np.int64)
        self.constructed = False
        self.bufs = (
            np.empty(n, np.int64),
            np.empty(n),
            np.empty(n, np.int64),
            np.zeros(n, np.bool_),
            np.empty(n, np.int64),
            np.empty(n),
            np.empty(n, np.int64),
            np.empty(n, np.int64),
            np.full(2, -1, np.int64),
            np.ones(n, np.bool_),
            np.ones(n, np.bool_),
            np.zeros(n, np.bool_),
        )
        """The granular kernels' state: candidates, their insertion cost and edge
        (``bnode``, ``bnext``), membership, two scratch arrays, the record of touched nodes
        and its counters, the don't-look bits of 2-opt and or-opt, and a scratch mark."""

    def _random(self) -> Uniforms:
        return Uniforms(self.rng.random(4 * self.prob.n + 64), np.zeros(1, np.int64))

    def _load(self, route: np.ndarray) -> int:
        m = route.size
        self.route[:m] = route
        self.visited[:] = False
        self.visited[route] = True
        self.pos[:] = -1
        return m

    def _solution(self, m: int, length: float) -> Solution:
        p = self.prob
        route = self.route[:m].copy()
        reward = route_reward(route, m, p.arrays.rewards, p.is_tour)
        return Solution(route, float(reward), float(length), self.visited.copy())

    def construct(self, mode: int, alpha: float) -> Solution:
        """A randomised granular construction from the base route: ``mode`` 3 (segment
        insertions are not granular) builds a ratio-RCL tour of every node and drops the worst
        (:func:`tour_drop_g`), the others grow the route from the depot by rule ``mode``. The
        first call runs both greedily, each with the local search, and keeps the better:
        dropping from a tour wins where rewards are unrelated to the geometry, growing where
        they are uniform or grow with the distance from the depot."""
        if not self.constructed:
            self.constructed = True
            a = self.local_search(self._build(tour_drop_g, 0, 0.0))
            b = self.local_search(self._build(construct_g, 0, 0.0))
            return a if a.key() >= b.key() else b
        if mode == 3:
            return self._build(tour_drop_g, 0, alpha)
        return self._build(construct_g, mode, alpha)

    def _build(self, kernel: Any, mode: int, alpha: float) -> Solution:
        p = self.prob
        m = self._load(p.base)
        m, length = kernel(
            self.route, m, p.arrays, self.visited, p.allowed, self.pos, mode, alpha,
            self._random(), self.buf, self.bufs,
        )  # fmt: skip
        return self._solution(m, length)

    def perturb(self, sol: Solution, mode: int, alpha: float) -> Solution:
        """``sol`` with a random segment (up to 30 % of its nodes, at most
        :data:`MAX_PERTURB_SEGMENT`) removed and refilled without its nodes."""
        p = self.prob
        m = self._load(sol.route)
        if m <= 2:
            return sol
        inner = m - 2
        top = min(MAX_PERTURB_SEGMENT, max(1, int(np.ceil(0.3 * inner))))
        seg = 1 + int(self.rng.integers(top))
        i = 1 + int(self.rng.integers(max(1, inner - seg + 1)))
        m, length = perturb_g(
            self.route, m, p.arrays, self.visited, p.allowed, self.pos, i, seg, min(mode, 2),
            alpha, self._random(), self.buf, self.bufs,
        )  # fmt: skip
        return self._solution(m, length)

    def local_search(self, sol: Solution) -> Solution:
        """The granular local search from ``sol``."""
        p = self.prob
        m = self._load(sol.route)
        m, length = local_search_g(
            self.route, m, p.arrays, self.visited, p.allowed, self.pos, self._random(),
            self.buf, self.bufs,
        )  # fmt: skip
        return self._solution(m, length)

    def relink(self, initiating: Solution, guiding: Solution) -> Solution | None:
        """No path relinking on the granular path (its walk costs ``O(n m)`` per step)."""
        return None
