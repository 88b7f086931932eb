"""The Python side of the GRASP kernels: an instance as kernel arrays, solutions, and the
buffers and random draws of one run."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from eace_opt.instance import OPInstance
from eace_opt.solvers.grasp.arrays import Arrays, Uniforms, route_length, route_reward
from eace_opt.solvers.grasp.construct import construct, perturb
from eace_opt.solvers.grasp.improve import local_search
from eace_opt.solvers.grasp.relink import relink
from eace_opt.tolerance import budget_slack

__all__ = ["Problem", "Solution", "Workspace"]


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
