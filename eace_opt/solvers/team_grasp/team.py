"""Team solutions and their moves: parallel construction, per-route local search on the
single-vehicle kernels, moves between routes, path relinking, perturbation.

A team solution is ``m`` routes (int64 arrays from start to end, a tour's depot at both ends)
and one ``visited`` array over all nodes, so a node on one route is never inserted into
another. The single-vehicle GRASP kernels (:mod:`eace_opt.solvers.grasp`) run on one route at
a time with that shared ``visited``: their insertions and exchanges then only take nodes no
vehicle visits. The parallel construction and the moves between routes are the compiled
kernels of :mod:`.kernels`; path relinking is vectorised numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from eace_opt.solvers.grasp.arrays import RATIO_EPS, Uniforms, route_length
from eace_opt.solvers.grasp.improve import local_search
from eace_opt.solvers.grasp.moves import shorten
from eace_opt.solvers.grasp.workspace import Problem
from eace_opt.solvers.team_grasp.kernels import (
    best_cross,
    best_relocation,
    best_swap,
    parallel_fill,
)

__all__ = ["TeamSolution", "TeamWorkspace"]


@dataclass
class TeamSolution:
    """``m`` routes with their lengths, the total reward and the visited node set."""

    routes: tuple[np.ndarray, ...]
    lengths: np.ndarray
    reward: float
    nodes: np.ndarray = field(repr=False)

    def key(self) -> tuple[float, float]:
        """Lexicographic quality: more reward, then a shorter total length."""
        return (self.reward, -float(self.lengths.sum()))


class TeamWorkspace:
    """Buffers, problem data and the random generator of one run for ``m`` vehicles."""

    def __init__(self, prob: Problem, vehicles: int, rng: np.random.Generator) -> None:
        self.prob = prob
        self.m = vehicles
        self.rng = rng
        cap = prob.n + 2
        self.buf = np.empty(cap, np.int64)
        self.work = np.empty(cap, np.int64)
        self.route = np.empty(cap, np.int64)
        self.rewards = prob.arrays.rewards
        self.fixed = float(self.rewards[prob.start]) + (
            0.0 if prob.is_tour else float(self.rewards[prob.end])
        )

    # -------------------------------------------------------------- solutions
    def solution(self, routes: list[np.ndarray]) -> TeamSolution:
        """A solution from routes (lengths and reward recounted)."""
        d = self.prob.arrays.d
        lengths = np.array([route_length(r, r.size, d) for r in routes])
        nodes = np.zeros(self.prob.n, dtype=np.bool_)
        for r in routes:
            nodes[r] = True
        inner = nodes.copy()
        inner[[self.prob.start, self.prob.end]] = False
        reward = self.fixed + float(self.rewards[inner].sum())
        return TeamSolution(tuple(r.copy() for r in routes), lengths, reward, nodes)

    def empty(self) -> list[np.ndarray]:
        """Every vehicle on the base route (start, end)."""
        return [self.prob.base.copy() for _ in range(self.m)]

    def _uniforms(self) -> Uniforms:
        return Uniforms(self.rng.random(4 * self.prob.n + 64), np.zeros(1, np.int64))

    # -------------------------------------------------------------- construction
    def _pack(self, routes: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Routes as the kernels' ``(R, ms, ls)``."""
        d = self.prob.arrays.d
        R = np.empty((len(routes), self.prob.n + 2), np.int64)
        ms = np.empty(len(routes), np.int64)
        ls = np.empty(len(routes))
        for k, r in enumerate(routes):
            R[k, : r.size] = r
            ms[k] = r.size
            ls[k] = route_length(r, r.size, d)
        return R, ms, ls

    @staticmethod
    def _unpack(R: np.ndarray, ms: np.ndarray) -> list[np.ndarray]:
        return [R[k, : ms[k]].copy() for k in range(ms.size)]

    def fill(
        self, routes: list[np.ndarray], visited: np.ndarray, alpha: float, tabu: np.ndarray | None
    ) -> list[np.ndarray]:
        """Parallel randomised insertion (:func:`.kernels.parallel_fill`): every step takes a
        node from the restricted candidate list of reward / cheapest feasible detour over all
        routes, until no node fits any route; ``tabu`` nodes are not inserted."""
        p = self.prob
        allowed = p.allowed if tabu is None else p.allowed & ~tabu
        R, ms, ls = self._pack(routes)
        n = p.n
        parallel_fill(
            R, ms, ls, p.arrays, visited, allowed, alpha, self._uniforms(),
            np.empty(n), np.empty(n, np.int64), np.empty(n, np.int64),
        )  # fmt: skip
        return self._unpack(R, ms)

    def construct(self, alpha: float) -> TeamSolution:
        """Fill from empty routes, shorten every route, fill again while shortening frees
        budget."""
        routes = self.empty()
        visited = np.zeros(self.prob.n, dtype=np.bool_)
        visited[self.prob.base] = True
        while True:
            before = sum(r.size for r in routes)
            routes = self.fill(routes, visited, alpha, None)
            routes = [self._shorten(r)[0] for r in routes]
            if sum(r.size for r in routes) == before:
                break
        return self.solution(routes)

    def _shorten(self, route: np.ndarray) -> tuple[np.ndarray, float]:
        d, _, _, _, sym = self.prob.arrays
        m = route.size
        self.route[:m] = route
        length = shorten(self.route, m, d, sym, self.buf)
        return self.route[:m].copy(), float(length)

    # -------------------------------------------------------------- local search
    def local_search(self, sol: TeamSolution) -> TeamSolution:
        """Per-route local search (2-opt, or-opt, insert, exchange, insert-and-drop,
        remove-and-refill, all with the team's visited set) alternated with relocations and
        swaps between routes that shorten the pair, until nothing improves."""
        routes = [r.copy() for r in sol.routes]
        visited = sol.nodes.copy()
        best = self.solution(routes)
        while True:
            routes = self._per_route(routes, visited)
            if self._between_routes(routes):
                routes = self._per_route(routes, visited)
            cur = self.solution(routes)
            if cur.key() <= best.key():
                return cur if cur.key() == best.key() else best
            best = cur

    def _per_route(self, routes: list[np.ndarray], visited: np.ndarray) -> list[np.ndarray]:
        p = self.prob
        out = []
        for k in self.rng.permutation(len(routes)):
            r = routes[k]
            m = r.size
            self.route[:m] = r
            order = self.rng.random(p.n)
            m, _ = local_search(
                self.route, m, p.arrays, visited, p.allowed, order, self._uniforms(),
                self.buf, self.work,
            )  # fmt: skip
            out.append((int(k), self.route[:m].copy()))
        return [r for _, r in sorted(out, key=lambda kr: kr[0])]

    def _between_routes(self, routes: list[np.ndarray]) -> bool:
        """Best relocation of a node to another route, else best swap of two nodes of two
        routes, else best exchange of two routes' tails (2-opt*), that shortens the two
        routes' total length and keeps both within the budget (:mod:`.kernels`); repeated
        while one applies. True if any move was made."""
        R, ms, ls = self._pack(routes)
        arrays = self.prob.arrays
        moved = False
        for _ in range(4 * self.prob.n):
            if not (
                best_relocation(R, ms, ls, arrays)
                or best_swap(R, ms, ls, arrays)
                or best_cross(R, ms, ls, arrays, self.buf)
            ):
                break
            moved = True
        if moved:
            routes[:] = self._unpack(R, ms)
        return moved

    # -------------------------------------------------------------- path relinking
    def relink(self, init: TeamSolution, guide: TeamSolution) -> TeamSolution | None:
        """Walk from ``init`` towards the node set of ``guide``: insert the guiding node with
        the best reward / cheapest detour over all routes; a route over the budget is
        shortened, then loses its initiating-only nodes of worst reward / saving. The best
        feasible intermediate gets the local search (None when there is none)."""
        p = self.prob
        d, dt, rewards, limit, _ = p.arrays
        routes = [r.copy() for r in init.routes]
        visited = init.nodes.copy()
        add = guide.nodes & ~init.nodes & p.allowed
        best: TeamSolution | None = None
        while add.any():
            cand = np.flatnonzero(add)
            best_g, pick = -np.inf, (0, 0, 0, 0.0)
            for k, r in enumerate(routes):
                a, b = r[:-1], r[1:]
                cost = d[a][:, cand] + dt[b][:, cand] - d[a, b][:, None]
                pos = np.argmin(cost, axis=0)
                c = cost[pos, np.arange(cand.size)]
                g = rewards[cand] / (np.maximum(c, 0.0) + RATIO_EPS)
                j = int(np.argmax(g))
                if g[j] > best_g:
                    best_g, pick = float(g[j]), (int(cand[j]), k, int(pos[j]), float(c[j]))
            u, k, pos, _ = pick
            routes[k] = np.insert(routes[k], pos + 1, u)
            visited[u], add[u] = True, False
            routes[k], length = self._shorten(routes[k])
            while length > limit:
                r = routes[k]
                v = r[1:-1]
                keep = guide.nodes[v]
                if keep.all():
                    return None if best is None else self.local_search(best)
                saving = d[r[:-2], v] + d[v, r[2:]] - d[r[:-2], r[2:]]
                ratio = np.where(keep, np.inf, rewards[v] / (np.maximum(saving, 0.0) + RATIO_EPS))
                i = int(np.argmin(ratio))
                visited[v[i]] = False
                routes[k] = np.delete(r, i + 1)
                length = route_length(routes[k], routes[k].size, d)
            if add.any():
                cur = self.solution(routes)
                if best is None or cur.key() > best.key():
                    best = cur
        return None if best is None else self.local_search(best)

    # -------------------------------------------------------------- route recombination
    def recombine(self, members: list[TeamSolution]) -> TeamSolution:
        """A team built from the elite's routes: repeatedly take the route that collects the
        most reward from nodes no chosen route has (those removed from it, when it then still
        fits the budget), ties broken at random; the team is refilled in parallel."""
        p = self.prob
        d, _, rewards, limit, _ = p.arrays
        pool = [r for sol in members for r in sol.routes]
        taken = np.zeros(p.n, dtype=np.bool_)
        taken[[p.start, p.end]] = True
        routes: list[np.ndarray] = []
        while len(routes) < self.m and pool:
            best_gain, best_k, best_r = 0.0, -1, None
            for k in self.rng.permutation(len(pool)):
                r = pool[k]
                keep = np.concatenate([r[:1], r[1:-1][~taken[r[1:-1]]], r[-1:]])
                gain = float(rewards[keep[1:-1]].sum())
                if gain > best_gain and route_length(keep, keep.size, d) <= limit:
                    best_gain, best_k, best_r = gain, int(k), keep
            if best_r is None:
                break
            routes.append(best_r)
            taken[best_r] = True
            pool.pop(best_k)
        routes += [p.base.copy() for _ in range(self.m - len(routes))]
        visited = taken.copy()
        visited[p.base] = True
        routes = self.fill(routes, visited, 0.0, None)
        return self.solution(routes)

    # -------------------------------------------------------------- perturbation
    def perturb(self, sol: TeamSolution, share: float = 0.6) -> TeamSolution:
        """Remove nodes from ``sol`` and refill in parallel without them: with even odds a
        random segment (up to ``share`` of its interior) of every route, or up to ``share``
        of all visited nodes picked at random."""
        visited = sol.nodes.copy()
        removed = np.zeros(self.prob.n, dtype=np.bool_)
        if self.rng.random() < 0.5:
            routes = []
            for r in sol.routes:
                inner = r.size - 2
                if inner <= 0:
                    routes.append(r.copy())
                    continue
                seg = 1 + int(self.rng.integers(max(1, int(np.ceil(share * inner)))))
                i = 1 + int(self.rng.integers(max(1, inner - seg + 1)))
                removed[r[i : i + seg]] = True
                routes.append(np.concatenate([r[:i], r[i + seg :]]))
        else:
            pool = np.concatenate([r[1:-1] for r in sol.routes])
            if pool.size:
                k = 1 + int(self.rng.integers(max(1, int(np.ceil(share * pool.size)))))
                removed[self.rng.choice(pool, size=min(k, pool.size), replace=False)] = True
            routes = [
                np.concatenate([r[:1], r[1:-1][~removed[r[1:-1]]], r[-1:]]) for r in sol.routes
            ]
        visited[removed] = False
        routes = self.fill(routes, visited, float(self.rng.random()), removed)
        return self.solution(routes)
