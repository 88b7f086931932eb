"""GRASP with path relinking for the orienteering problem (after Campos et al., JORS 2014).

Campos, Martí, Sánchez-Oro and Duarte combine several randomised constructions, a local
search over two neighbourhoods and path relinking over an elite pool. Their exact
definitions were not available to us; the choices below are ours and are what a strong OP
heuristic needs.

Design
------
* **Representation.** A route is an int array from start to end; a closed tour repeats the
  depot at both ends, so tours and open paths share every move (endpoints fixed). Roadmap
  instances are solved on their metric closure and expanded by :meth:`Result.from_route`.
  Nodes with zero reward and the endpoints are never inserted.
* **Constructions** (``construction=``): ``"greedy-random"`` (RCL on reward / cheapest
  detour, threshold ``g_max - alpha (g_max - g_min)``), ``"random-greedy"`` (best ratio in a
  random sample of ``ceil((1 - alpha) |CL|)`` candidates), ``"score"`` (RCL on reward alone),
  ``"segment"`` (greedy-random filling, then insertions that remove a path segment when the
  budget is exceeded, RCL on the reward gain), and ``"mixed"`` (default: one of the four drawn
  per iteration). Each construction alternates filling with 2-opt/or-opt while shortening
  frees budget. ``alpha`` is fixed, or drawn per iteration from U[0, 1] when ``None``
  (default). Iteration 0 is always the pure greedy ratio construction.
* **Elite perturbation** (``perturb=``, default 0.9; our addition, not from the paper): once
  the elite pool is non-empty, an iteration starts with this probability from a random elite
  member with a random path segment (up to 30 % of its nodes) removed and refilled by the
  drawn construction rule with those nodes forbidden, instead of from the empty route. Full
  restarts alone were too slow to reach best-known values on the 200-400-node OPLib
  instances within 10 s; perturbing elite routes keeps GRASP's randomised constructions but
  spends the local search near good solutions.
* **Local search** alternates the two neighbourhoods until neither improves: length at a fixed
  node set (first-improvement 2-opt and or-opt of 1-3 nodes, reversed or not, endpoints
  fixed; 2-opt only when distances are symmetric) and reward (insert the best reward/detour
  node that fits, with O(1) updates of every candidate's cheapest insertion; exchange a
  visited node for an unvisited one when the reward rises, or stays equal with a shorter
  route; remove one or two consecutive nodes and refill greedily with them forbidden,
  accepted when lexicographically better in (reward, -length)).
* **Path relinking.** An elite pool (``elite_size``, default 10) admits a solution better than
  the best, or better than the worst and at least two nodes (symmetric difference) away from
  every member; it replaces the most similar worse member. After each iteration the new
  local optimum is relinked with a random elite member in both directions: insert guiding
  nodes by best ratio, shorten and drop initiating-only nodes with the worst reward / saving
  while over budget; the best intermediate gets the local search.
* **Stopping** through :mod:`eace_opt.solvers.grasp.stop` objects (``stop=``), combined with
  ``time_limit`` (MaxRuntime), ``iterations`` (MaxIterations), ``target`` (TargetObjective)
  and the sum of all rewards (nothing can beat it). Without any of them the search runs
  ``DEFAULT_ITERATIONS`` iterations. The criteria are checked between iterations only, so
  the same seed and the same iteration count give the same route.
* **Randomness** comes from one ``numpy.random.default_rng(seed)``: it draws ``alpha``, the
  construction, the elite partner and arrays of uniforms handed to the compiled kernels.
* **Speed.** Distances are one contiguous matrix (plus its transpose when asymmetric, so
  every insertion scan reads rows); candidate insertion costs are updated in O(1) per
  insertion; the inner loops (:mod:`.kernels`) are compiled with numba, about 120 times
  faster than the same code in plain Python with identical routes
  (``benchmarks/results/heuristic_numba.md``). The kernels are loaded once per process
  before the clock starts (the first compilation, cached on disk, takes tens of seconds).
* **Time.** ``time_limit`` is wall-clock; ``stop=MaxRuntime(s, clock="cpu")`` limits process
  CPU time instead (used by the benchmarks on a shared machine).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.solvers.grasp import kernels as K
from eace_opt.solvers.grasp.stop import (
    MaxIterations,
    MaxRuntime,
    MultipleCriteria,
    NoImprovement,
    SearchState,
    StoppingCriterion,
    TargetObjective,
)
from eace_opt.solvers.registry import register

__all__ = [
    "CONSTRUCTIONS",
    "DEFAULT_ITERATIONS",
    "MaxIterations",
    "MaxRuntime",
    "MultipleCriteria",
    "NoImprovement",
    "SearchState",
    "StoppingCriterion",
    "TargetObjective",
    "solve_grasp",
]

CONSTRUCTIONS = {"greedy-random": 0, "random-greedy": 1, "score": 2, "segment": 3}
"""Construction methods by name and kernel code; ``"mixed"`` draws one per iteration."""

DEFAULT_ITERATIONS = 200
"""Iterations run when no time limit, iteration count or stopping criterion is given."""


@dataclass
class _Problem:
    """Kernel-ready arrays of one instance."""

    dist: np.ndarray
    dist_t: np.ndarray
    rewards: np.ndarray
    allowed: np.ndarray
    limit: float
    symmetric: bool
    is_tour: bool
    start: int
    end: int

    @classmethod
    def of(cls, instance: OPInstance) -> _Problem:
        dist = np.ascontiguousarray(instance.dist, dtype=np.float64)
        rewards = np.ascontiguousarray(instance.rewards, dtype=np.float64)
        allowed = rewards > 0
        allowed[[instance.start, instance.end]] = False
        tol = max(1e-7, 1e-9 * abs(instance.budget))
        symmetric = bool(np.array_equal(dist, dist.T))
        return cls(
            dist=dist,
            dist_t=dist if symmetric else np.ascontiguousarray(dist.T),
            rewards=rewards,
            allowed=allowed,
            limit=instance.budget + 0.5 * tol,
            symmetric=symmetric,
            is_tour=instance.is_tour,
            start=instance.start,
            end=instance.end,
        )

    @property
    def n(self) -> int:
        return int(self.rewards.size)


@dataclass
class _Solution:
    """A route with its reward, length and node set."""

    route: np.ndarray
    reward: float
    length: float
    nodes: np.ndarray = field(repr=False)

    def key(self) -> tuple[float, float]:
        """Lexicographic quality: more reward, then shorter."""
        return (self.reward, -self.length)


class _Workspace:
    """Buffers shared by the kernel calls of one run."""

    def __init__(self, prob: _Problem, rng: np.random.Generator) -> None:
        self.prob = prob
        self.rng = rng
        cap = prob.n + 2
        self.route = np.empty(cap, np.int64)
        self.buf = np.empty(cap, np.int64)
        self.work = np.empty(cap, np.int64)
        self.best_route = np.empty(cap, np.int64)
        self.visited = np.zeros(prob.n, dtype=np.bool_)

    def _random(self) -> tuple[np.ndarray, np.ndarray]:
        return self.rng.random(4 * self.prob.n + 64), np.zeros(1, np.int64)

    def _load(self, route: np.ndarray) -> int:
        m = route.size
        self.route[:m] = route
        self.visited[:] = False
        self.visited[route] = True
        return m

    def _solution(self, m: int, length: float) -> _Solution:
        p = self.prob
        route = self.route[:m].copy()
        reward = K.route_reward(route, m, p.rewards, p.is_tour)
        return _Solution(route, float(reward), float(length), self.visited.copy())

    def construct(self, mode: int, alpha: float) -> _Solution:
        """A randomised construction from the empty route."""
        p = self.prob
        m = self._load(np.array([p.start, p.end], np.int64))
        rnd, state = self._random()
        m, length = K.construct(
            self.route, m, p.dist, p.dist_t, p.rewards, self.visited, p.allowed, p.limit,
            p.symmetric, mode, alpha, rnd, state, self.buf,
        )  # fmt: skip
        return self._solution(m, length)

    def perturb(self, sol: _Solution, mode: int, alpha: float) -> _Solution:
        """``sol`` with a random segment removed and refilled without its nodes."""
        p = self.prob
        m = self._load(sol.route)
        if m <= 2:
            return sol
        inner = m - 2
        seg = 1 + int(self.rng.integers(max(1, int(np.ceil(0.3 * inner)))))
        i = 1 + int(self.rng.integers(max(1, inner - seg + 1)))
        rnd, state = self._random()
        m, length = K.perturb(
            self.route, m, p.dist, p.dist_t, p.rewards, self.visited, p.allowed, p.limit,
            p.symmetric, i, seg, mode, alpha, rnd, state, self.buf,
        )  # fmt: skip
        return self._solution(m, length)

    def local_search(self, sol: _Solution) -> _Solution:
        """The local search of :mod:`.kernels` from ``sol``."""
        p = self.prob
        m = self._load(sol.route)
        rnd, state = self._random()
        order = self.rng.random(p.n)
        m, length = K.local_search(
            self.route, m, p.dist, p.dist_t, p.rewards, self.visited, p.allowed, p.limit,
            p.symmetric, order, rnd, state, self.buf, self.work,
        )  # fmt: skip
        return self._solution(m, length)

    def relink(self, initiating: _Solution, guiding: _Solution) -> _Solution | None:
        """Best intermediate of the relinking path, after local search (None if none)."""
        p = self.prob
        m = self._load(initiating.route)
        best_m, _ = K.relink(
            self.route, m, p.dist, p.dist_t, p.rewards, self.visited, p.allowed, p.limit,
            p.symmetric, guiding.nodes, self.buf, self.best_route,
        )  # fmt: skip
        if best_m == 0:
            return None
        route = self.best_route[:best_m].copy()
        nodes = np.zeros(p.n, dtype=np.bool_)
        nodes[route] = True
        length = K.route_length(route, best_m, p.dist)
        reward = K.route_reward(route, best_m, p.rewards, p.is_tour)
        return self.local_search(_Solution(route, float(reward), float(length), nodes))


class ElitePool:
    """Elite solutions admitted by quality and diversity (symmetric difference of node sets)."""

    def __init__(self, size: int, min_distance: int = 2) -> None:
        self.size = size
        self.min_distance = min_distance
        self.members: list[_Solution] = []

    def __len__(self) -> int:
        return len(self.members)

    def add(self, sol: _Solution) -> bool:
        """Try to admit ``sol``; True when it entered the pool."""
        if self.size <= 0:
            return False
        dists = [int(np.count_nonzero(sol.nodes != e.nodes)) for e in self.members]
        for i, dd in enumerate(dists):
            if dd == 0:
                if sol.key() > self.members[i].key():
                    self.members[i] = sol
                    return True
                return False
        if len(self.members) < self.size:
            self.members.append(sol)
            return True
        worst = min(self.members, key=_Solution.key)
        if sol.key() <= worst.key():
            return False
        best = max(self.members, key=_Solution.key)
        if sol.key() <= best.key() and min(dists) < self.min_distance:
            return False
        worse = [i for i, e in enumerate(self.members) if e.key() < sol.key()]
        i = min(worse, key=lambda j: dists[j])
        self.members[i] = sol
        return True


_warm = False


def _warm_up() -> None:
    """Load (or compile) the numba kernels once per process, outside any solver clock."""
    global _warm
    if _warm:
        return
    _warm = True
    coords = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [0.5, 0.5]])
    for end in (0, 3):
        inst = OPInstance.from_coords(coords, [0, 1, 2, 1, 3], start=0, end=end, budget=3.5)
        solve_grasp(inst, iterations=4, seed=0, construction="segment")
        solve_grasp(inst, iterations=4, seed=0)


def _criteria(
    instance: OPInstance,
    time_limit: float | None,
    iterations: int | None,
    target: float | None,
    stop: StoppingCriterion | None,
) -> MultipleCriteria:
    crit: list[StoppingCriterion] = [TargetObjective(float(_positive_total(instance)))]
    if time_limit is not None:
        crit.append(MaxRuntime(float(time_limit)))
    if iterations is not None:
        crit.append(MaxIterations(iterations))
    if target is not None:
        crit.append(TargetObjective(float(target)))
    if stop is not None:
        if not isinstance(stop, StoppingCriterion):
            raise ValueError(f"stop must be a StoppingCriterion, got {stop!r}")
        crit.append(stop)
    if time_limit is None and iterations is None and stop is None:
        crit.append(MaxIterations(DEFAULT_ITERATIONS))
    return MultipleCriteria(tuple(crit))


def _positive_total(instance: OPInstance) -> float:
    """Sum of all rewards: no route can collect more."""
    return float(instance.rewards.sum())


def _check_options(alpha: float | None, construction: str, elite_size: int) -> None:
    if alpha is not None and not (isinstance(alpha, int | float) and 0.0 <= alpha <= 1.0):
        raise ValueError(f"alpha must be in [0, 1] or None, got {alpha!r}")
    if construction != "mixed" and construction not in CONSTRUCTIONS:
        known = ", ".join([*CONSTRUCTIONS, "mixed"])
        raise ValueError(f"construction must be one of {known}, got {construction!r}")
    if isinstance(elite_size, bool) or not isinstance(elite_size, int) or elite_size < 0:
        raise ValueError(f"elite_size must be an integer >= 0, got {elite_size!r}")


@register(
    "grasp",
    exact=False,
    description="GRASP with path relinking (Campos et al. 2014), numba local search",
    options=(
        "iterations",
        "alpha",
        "construction",
        "elite_size",
        "stop",
        "target",
        "relink",
        "perturb",
    ),
)
def solve_grasp(
    instance: OPInstance,
    *,
    time_limit: float | None = None,
    seed: int | None = None,
    iterations: int | None = None,
    alpha: float | None = None,
    construction: str = "mixed",
    elite_size: int = 10,
    stop: StoppingCriterion | None = None,
    target: float | None = None,
    relink: bool = True,
    perturb: float = 0.9,
) -> Result:
    """Solve ``instance`` with GRASP and path relinking.

    Parameters
    ----------
    time_limit
        Wall-clock limit in seconds (checked between iterations).
    seed
        Seed of the one random generator of the run.
    iterations
        Maximum number of GRASP iterations.
    alpha
        RCL parameter in [0, 1] (0 greedy, 1 random); ``None`` draws it per iteration.
    construction
        One of :data:`CONSTRUCTIONS` or ``"mixed"``.
    elite_size
        Size of the elite pool used by path relinking (0 disables relinking).
    stop
        An extra stopping criterion.
    target
        Stop as soon as this objective is reached.
    relink
        Whether to run path relinking.
    perturb
        Probability in [0, 1] that an iteration starts from a perturbed elite route.
    """
    _warm_up()
    t0 = time.perf_counter()
    c0 = time.process_time()
    _check_options(alpha, construction, elite_size)
    if not (isinstance(perturb, int | float) and 0.0 <= perturb <= 1.0):
        raise ValueError(f"perturb must be in [0, 1], got {perturb!r}")
    criteria = _criteria(instance, time_limit, iterations, target, stop)
    if instance.is_trivially_infeasible:
        return Result.infeasible(instance, solver="grasp")
    prob = _Problem.of(instance)
    rng = np.random.default_rng(seed)
    ws = _Workspace(prob, rng)
    pool = ElitePool(elite_size)
    names = list(CONSTRUCTIONS)
    best: _Solution | None = None
    best_iter = 0
    time_to_best = 0.0
    it = 0
    n_relinks = 0
    n_perturb = 0
    counts = dict.fromkeys(names, 0)
    while True:
        state = SearchState(
            iteration=it,
            elapsed_s=time.perf_counter() - t0,
            best_objective=-np.inf if best is None else best.reward,
            last_improvement=best_iter,
            cpu_s=time.process_time() - c0,
        )
        if it > 0 and criteria.should_stop(state):
            break
        if it == 0:
            name, a = "greedy-random", 0.0
        else:
            name = names[int(rng.integers(len(names)))] if construction == "mixed" else construction
            a = float(rng.random()) if alpha is None else float(alpha)
        counts[name] += 1
        if perturb > 0 and len(pool) and rng.random() < perturb:
            base = pool.members[int(rng.integers(len(pool)))]
            start_sol = ws.perturb(base, min(CONSTRUCTIONS[name], 2), a)
            n_perturb += 1
        else:
            start_sol = ws.construct(CONSTRUCTIONS[name], a)
        cands = [ws.local_search(start_sol)]
        timed_out = time_limit is not None and time.perf_counter() - t0 >= time_limit
        if relink and len(pool) and not timed_out:
            partner = pool.members[int(rng.integers(len(pool)))]
            for x, y in ((cands[0], partner), (partner, cands[0])):
                r = ws.relink(x, y)
                n_relinks += 1
                if r is not None:
                    cands.append(r)
        for c in cands:
            pool.add(c)
            if best is None or c.key() > best.key():
                if best is None or c.reward > best.reward:
                    best_iter = it
                    time_to_best = time.perf_counter() - t0
                best = c
        it += 1
    assert best is not None
    route = [int(v) for v in best.route]
    stats: dict[str, Any] = {
        "iterations": it,
        "best_iteration": best_iter,
        "time_to_best_s": time_to_best,
        "relinks": n_relinks,
        "perturbations": n_perturb,
        "constructions": counts,
        "seed": seed,
        "cpu_s": time.process_time() - c0,
    }
    return Result.from_route(
        instance,
        route,
        status=Status.FEASIBLE,
        solver="grasp",
        runtime_s=time.perf_counter() - t0,
        stats=stats,
    )
