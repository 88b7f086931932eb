"""Coverage-aware orienteering: GRASP on the union of the nodes' voxel sets.

Each node ``i`` of an :class:`~eace_opt.instance.OPInstance` carries a set ``S_i`` of voxel
ids (the unknown voxels it would observe); the reward of a route is ``|∪_{i ∈ route} S_i|``
minus voxels already ``covered`` (by the other robot of the tour), a monotone submodular
function, so the OP rewards distinct voxels instead of summing overlapping views.

The GRASP keeps, per voxel, how many route nodes see it (``cnt``), so the marginal gain of a
node is ``|{v ∈ S_i : cnt_v = 0}|`` and the loss of dropping one is ``|{v ∈ S_i : cnt_v = 1}|``.

- construction inserts, at its cheapest position, a node drawn from a restricted candidate
  list of marginal gain per unit extra length (within ``1 - alpha`` of the best); gains are
  evaluated lazily: candidates sit in a priority queue keyed by a stale upper bound of their
  ratio (marginal gains only shrink while nodes are added), and only popped ones are
  re-evaluated, until the list is known exactly;
- local search shortens the route (2-opt and or-opt of the plain GRASP's kernels), drops
  nodes whose loss is zero, refills greedily, and swaps a route node for an outside node
  when that raises the union and fits the budget, until nothing changes;
- the first iteration is the deterministic greedy (``alpha = 0``) followed by local search,
  which never lowers the objective, so the result is never worse than
  :func:`greedy_coverage`. Every route fits the budget; runs are deterministic per seed.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from eace_opt.errors import InvalidParameterError
from eace_opt.instance import OPInstance
from eace_opt.solvers.grasp.arrays import RATIO_EPS
from eace_opt.solvers.grasp.moves import shorten
from eace_opt.tolerance import budget_slack

__all__ = [
    "CoverageRoute",
    "greedy_coverage",
    "route_voxels",
    "solve_coverage",
    "union_value",
]


@dataclass(frozen=True)
class CoverageRoute:
    """A route (instance node indices, start to end), its length and its union objective."""

    route: tuple[int, ...]
    length: float
    value: int


def route_voxels(sets: Sequence[ArrayLike], route: Sequence[int]) -> NDArray[np.int64]:
    """Sorted distinct voxels of the route's sets."""
    parts = [np.asarray(sets[i], dtype=np.int64) for i in dict.fromkeys(route)]
    return np.unique(np.concatenate(parts)) if parts else np.zeros(0, dtype=np.int64)


def union_value(
    sets: Sequence[ArrayLike], route: Sequence[int], covered: ArrayLike | None = None
) -> int:
    """``|∪_{i ∈ route} S_i \\ covered|``: the objective, computed directly from the sets."""
    vox = route_voxels(sets, route)
    if covered is not None:
        vox = np.setdiff1d(vox, np.asarray(covered, dtype=np.int64))
    return len(vox)


@dataclass(frozen=True)
class _Problem:
    """Read-only inputs of one run."""

    inst: OPInstance
    d: NDArray[np.float64]
    dt: NDArray[np.float64]
    sym: bool
    slack: float
    sets: tuple[NDArray[np.int64], ...]
    sizes: NDArray[np.float64]
    universe: int
    covered: NDArray[np.int64]

    @classmethod
    def build(
        cls, inst: OPInstance, sets: Sequence[ArrayLike], covered: ArrayLike | None
    ) -> _Problem:
        if len(sets) != inst.num_nodes:
            raise InvalidParameterError(
                f"{len(sets)} sets for {inst.num_nodes} nodes", field="sets"
            )
        s = tuple(np.unique(np.asarray(x, dtype=np.int64).reshape(-1)) for x in sets)
        cov = np.zeros(0, np.int64) if covered is None else np.asarray(covered, np.int64)
        top = max([int(x.max()) for x in s if x.size] + [int(cov.max()) if cov.size else -1])
        if any(x.size and x.min() < 0 for x in s) or (cov.size and cov.min() < 0):
            raise InvalidParameterError("voxel ids must be >= 0", field="sets")
        d = np.ascontiguousarray(inst.dist, dtype=np.float64)
        sym = bool(np.array_equal(d, d.T))
        dt = d if sym else np.ascontiguousarray(d.T)
        sizes = np.array([float(len(x)) for x in s])
        return cls(inst, d, dt, sym, budget_slack(inst.budget), s, sizes, top + 1, cov)


class _Route:
    """A route buffer with its length, the per-voxel cover counts and the union objective."""

    def __init__(self, p: _Problem) -> None:
        self.p = p
        self.buf = np.zeros(p.inst.num_nodes + 2, dtype=np.int64)
        base = p.inst.base_route()
        self.m = len(base)
        self.buf[: self.m] = base
        self.visited = np.zeros(p.inst.num_nodes, dtype=bool)
        self.cnt = np.zeros(max(p.universe, 1), dtype=np.int32)
        self.cnt[np.unique(p.covered)] += 1
        self.value = 0
        for i in dict.fromkeys(base):
            self._cover(int(i))
        self.length = p.inst.route_length(self.route)

    @property
    def route(self) -> tuple[int, ...]:
        """The route as node indices."""
        return tuple(int(v) for v in self.buf[: self.m])

    def gain(self, i: int) -> int:
        """Voxels of ``S_i`` nobody covers yet."""
        return int(np.count_nonzero(self.cnt[self.p.sets[i]] == 0))

    def loss(self, i: int) -> int:
        """Voxels only ``i`` covers (``i`` on the route)."""
        return int(np.count_nonzero(self.cnt[self.p.sets[i]] == 1))

    def _cover(self, i: int) -> None:
        self.value += self.gain(i)
        self.cnt[self.p.sets[i]] += 1
        self.visited[i] = True

    def insert(self, i: int, pos: int, delta: float) -> None:
        """Insert ``i`` after position ``pos`` (detour ``delta``)."""
        self.buf[pos + 2 : self.m + 1] = self.buf[pos + 1 : self.m].copy()
        self.buf[pos + 1] = i
        self.m += 1
        self.length += delta
        self._cover(i)

    def remove(self, k: int) -> int:
        """Remove the interior node at position ``k``; returns it."""
        i = int(self.buf[k])
        d = self.p.d
        a, b = self.buf[k - 1], self.buf[k + 1]
        self.length += d[a, b] - d[a, i] - d[i, b]
        self.value -= self.loss(i)
        self.cnt[self.p.sets[i]] -= 1
        self.visited[i] = False
        self.buf[k : self.m - 1] = self.buf[k + 1 : self.m].copy()
        self.m -= 1
        return i

    def shorten(self) -> None:
        """2-opt and or-opt on length (node set and endpoints kept)."""
        if self.m > 3:
            work = np.zeros_like(self.buf)
            self.length = float(shorten(self.buf, self.m, self.p.d, self.p.sym, work))

    def insertion_costs(
        self, cand: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """Cheapest detour of each candidate and the position after which it goes."""
        r = self.buf[: self.m]
        a, b = r[:-1], r[1:]
        cost = self.p.dt[cand][:, a] + self.p.d[cand][:, b] - self.p.d[a, b][None, :]
        pos = np.argmin(cost, axis=1)
        return cost[np.arange(len(cand)), pos], pos


def _select(
    st: _Route, ub: NDArray[np.float64], rng: np.random.Generator | None, alpha: float
) -> tuple[int, int, float] | None:
    """Lazy restricted candidate list: the node to insert next, its position and detour.

    ``ub`` holds upper bounds of the marginal gains (tightened in place when evaluated).
    """
    cand = np.flatnonzero(~st.visited & (ub > 0))
    if not cand.size:
        return None
    delta, pos = st.insertion_costs(cand)
    ok = st.length + delta <= st.p.slack
    cand, delta, pos = cand[ok], delta[ok], pos[ok]
    den = np.maximum(delta, 0.0) + RATIO_EPS
    heap = [(-ub[c] / den[k], k, False) for k, c in enumerate(cand)]
    heapq.heapify(heap)
    best: float | None = None
    rcl: list[int] = []
    while heap:
        neg, k, exact = heap[0]
        if best is not None and -neg < (1.0 - alpha) * best:
            break
        heapq.heappop(heap)
        if exact:
            best = -neg if best is None else best
            rcl.append(k)
            continue
        g = st.gain(int(cand[k]))
        ub[cand[k]] = g
        if g > 0:
            heapq.heappush(heap, (-g / den[k], k, True))
    if not rcl:
        return None
    k = rcl[0] if rng is None or len(rcl) == 1 else rcl[int(rng.integers(len(rcl)))]
    return int(cand[k]), int(pos[k]), float(delta[k])


def _fill(
    st: _Route, ub: NDArray[np.float64], rng: np.random.Generator | None, alpha: float
) -> None:
    """Insert nodes while any fits and adds voxels."""
    while (pick := _select(st, ub, rng, alpha)) is not None:
        st.insert(*pick)


def _drop_useless(st: _Route) -> bool:
    """Drop interior nodes that add no voxel of their own; True if any was dropped."""
    dropped = False
    k = 1
    while k < st.m - 1:
        if st.loss(int(st.buf[k])) == 0:
            st.remove(k)
            dropped = True
        else:
            k += 1
    return dropped


def _swap(st: _Route, ub: NDArray[np.float64], width: int) -> bool:
    """First improving swap of a route node for an outside one (at most ``width`` outside
    nodes evaluated per route node, by upper bound); True if one was made."""
    order = sorted(range(1, st.m - 1), key=lambda k: (st.loss(int(st.buf[k])), k))
    for k in [int(st.buf[k]) for k in order]:
        pos_k = int(np.flatnonzero(st.buf[: st.m] == k)[0])
        loss = st.loss(k)
        length, value = st.length, st.value
        st.remove(pos_k)
        bound = np.minimum(ub + loss, st.p.sizes)
        cand = np.flatnonzero(~st.visited & (bound > loss))
        cand = cand[cand != k]
        if cand.size:
            delta, pos = st.insertion_costs(cand)
            ok = st.length + delta <= st.p.slack
            cand, delta, pos = cand[ok], delta[ok], pos[ok]
            top = np.lexsort((cand, -bound[cand]))[:width]
            for t in top:
                j = int(cand[t])
                g = st.gain(j)  # w.r.t. the route without k: also a bound with k
                ub[j] = min(ub[j], g)
                if g > loss:
                    st.insert(j, int(pos[t]), float(delta[t]))
                    ub += loss
                    np.minimum(ub, st.p.sizes, out=ub)
                    return True
        st.insert(k, pos_k - 1, 0.0)
        st.length, st.value = length, value
    return False


def _improve(st: _Route, ub: NDArray[np.float64], width: int) -> None:
    """Local search until no move changes the route (the objective never decreases)."""
    while True:
        st.shorten()
        if _drop_useless(st):  # the dropped nodes' voxels stay covered: bounds stay valid
            st.shorten()
        _fill(st, ub, None, 0.0)
        if not _swap(st, ub, width):
            break
    st.shorten()


def greedy_coverage(
    inst: OPInstance, sets: Sequence[ArrayLike], covered: ArrayLike | None = None
) -> CoverageRoute:
    """Greedy insertion by marginal gain per unit extra length, no local search."""
    p = _Problem.build(inst, sets, covered)
    st = _Route(p)
    _fill(st, p.sizes.copy(), None, 0.0)
    return CoverageRoute(st.route, p.inst.route_length(st.route), st.value)


def solve_coverage(
    inst: OPInstance,
    sets: Sequence[ArrayLike],
    covered: ArrayLike | None = None,
    *,
    seed: int = 0,
    iterations: int = 10,
    alpha: float = 0.3,
    swap_width: int = 8,
) -> CoverageRoute:
    """GRASP for the union objective (see the module docstring); the best route found."""
    if iterations < 1:
        raise InvalidParameterError("must be >= 1", field="iterations")
    if not 0.0 <= alpha <= 1.0:
        raise InvalidParameterError("must be in [0, 1]", field="alpha")
    p = _Problem.build(inst, sets, covered)
    rng = np.random.default_rng(seed)
    best: CoverageRoute | None = None
    for it in range(iterations):
        st = _Route(p)
        ub = p.sizes.copy()
        _fill(st, ub, rng if it else None, alpha if it else 0.0)
        _improve(st, ub, swap_width)
        cand = CoverageRoute(st.route, p.inst.route_length(st.route), st.value)
        if best is None or (cand.value, -cand.length) > (best.value, -best.length):
            best = cand
    assert best is not None
    return best
