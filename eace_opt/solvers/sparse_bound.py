"""A certified upper bound for large OP instances: an LP on a sparse edge set, valid for all.

The LP is the undirected OP relaxation (symmetric distances): visit variables ``y_v`` in
[0, 1] (start and end fixed at 1), edge variables ``x_e`` in [0, 1] on a *candidate* edge set
(the ``k`` nearest neighbours of every node), the degree rows ``x(δ(v)) = 2 y_v`` (1 at the
ends of a path), the budget row ``Σ d_e x_e <= B`` and generalised subtour elimination cuts
in cut form ``x(δ(S)) >= 2 y_v`` for node sets ``S`` that hold neither end (``x(δ(S)) >= 1``
for a set holding the end but not the start of a path), separated from the connected
components of the LP's support at several thresholds.

**Why the value is a bound for the full graph.** The returned value is not the LP value but
the Lagrangian bound of the *full* LP (every edge a variable) at the row duals ``λ`` of the
restricted one: for every ``x`` in the box and any ``λ`` of the right signs,
``c·x <= Σ_j max(0, r_j ub_j) + λ·b`` with ``r = c - Aᵀλ``. The sum runs over *all* edges:
an edge outside the candidate set enters with its reduced cost computed from ``λ`` (its
coefficients in the degree, budget and cut rows are known without it being in the LP). Edges
whose reduced cost is positive are priced into the LP and it is solved again; whenever the
loop stops (no such edge, a round or time limit), the bound stays valid, only weaker. The
duals come from HiGHS through :func:`scipy.optimize.linprog`; whatever their accuracy, the
evaluation is valid, with a floating-point margin. Tours visiting at most one customer (the
only routes that use an edge twice) are covered by taking the maximum with their best value.

Cost: one LP of ``n + O(k n)`` columns per round and an ``O(n^2)`` pricing pass (row blocks,
no ``n × n`` matrix kept), so it reaches a few thousand nodes.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import highspy
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, connected_components, maximum_flow

from eace_opt.instance import OPInstance

__all__ = ["SparseBound", "candidate_edges", "proven_gap", "sparse_lp_bound"]

_TOL = 1e-6
_THRESHOLDS = (1e-6, 0.2, 0.4, 0.6, 0.8, 0.95)


@dataclass
class SparseBound:
    """The outcome of :func:`sparse_lp_bound`."""

    bound: float
    """Certified upper bound on the optimum (valid for the full edge set)."""
    lp_value: float
    """Value of the last restricted LP (for reference; not itself certified)."""
    rounds: int
    cuts: int
    edges: int
    """Size of the final candidate edge set."""
    priced: int
    """Edges added by pricing."""
    runtime_s: float
    stats: dict[str, Any] = field(default_factory=dict)


def candidate_edges(dist: np.ndarray, k: int) -> np.ndarray:
    """Undirected edges ``(i, j)``, ``i < j``, to the ``k`` nearest neighbours of every node
    (sorted, unique), as an ``(E, 2)`` int64 array."""
    n = dist.shape[0]
    k = max(1, min(k, n - 1))
    rows = []
    for lo in range(0, n, 512):
        hi = min(n, lo + 512)
        block = np.array(dist[lo:hi], dtype=float)
        block[np.arange(hi - lo), np.arange(lo, hi)] = np.inf
        nb = np.argpartition(block, k - 1, axis=1)[:, :k]
        src = np.repeat(np.arange(lo, hi), k)
        rows.append(np.stack([src, nb.reshape(-1)], axis=1))
    e = np.concatenate(rows)
    e = np.sort(e, axis=1)
    return np.unique(e, axis=0).astype(np.int64)


class _Infeasible(Exception):
    """The restricted LP has no solution (its edges cannot form a route)."""


def _initial_edges(inst: OPInstance, k: int) -> np.ndarray:
    """The ``k``-nearest edges plus every edge at the start and the end and a shortest
    start-end path, so a restricted LP is feasible whenever a route with two nodes or the
    shortest path fits."""
    n = inst.num_nodes
    extra = [np.stack([np.full(n, t), np.arange(n)], 1) for t in {inst.start, inst.end}]
    path = inst.shortest_path(inst.start, inst.end)
    if len(path) > 1:
        extra.append(np.array(list(itertools.pairwise(path))))
    e = np.sort(np.concatenate([candidate_edges(inst.dist, k), *extra]), axis=1)
    e = e[e[:, 0] != e[:, 1]]
    return np.unique(e, axis=0).astype(np.int64)


@dataclass
class _Cuts:
    """Cut rows ``coef_y * y_v - x(δ(S)) <= rhs`` (``S`` as a boolean membership column)."""

    sets: list[np.ndarray] = field(default_factory=list)
    node: list[int] = field(default_factory=list)
    """The node ``v`` of ``2 y_v`` (-1 for the ``x(δ(S)) >= 1`` form)."""

    def __len__(self) -> int:
        return len(self.sets)


class _LP:
    """The restricted LP of one instance in a live HiGHS model (cuts added as rows, priced
    edges as columns, each solve warm-started) and its Lagrangian evaluation.

    Rows: ``0..n-1`` degree (``x(δ(v)) - 2 y_v = 0``; ``- y_v`` at the ends of a path), ``n``
    the budget, then one per cut. Columns: ``y`` (``n``), then the candidate edges in the
    order they were added."""

    def __init__(self, inst: OPInstance, edges: np.ndarray) -> None:
        from eace_opt.solvers.milp.highs_backend import _new_highs

        self.inst = inst
        n = self.n = inst.num_nodes
        self.tour = inst.is_tour
        self.cuts = _Cuts()
        self.edges = np.zeros((0, 2), np.int64)
        self.ycoef = np.full(n, -2.0)
        if not self.tour:
            self.ycoef[[inst.start, inst.end]] = -1.0
        self.row_ub = [0.0] * n + [float(inst.budget)]
        self.h = h = _new_highs()
        # no "threads" option: HiGHS sizes one scheduler per process at its first run, and a
        # later run asking for another size stops at once ("Not Set"); the simplex is serial
        lb = np.zeros(n)
        lb[[inst.start, inst.end]] = 1.0
        cost = -np.asarray(inst.rewards, dtype=float)
        h.addCols(n, cost, lb, np.ones(n), 0, np.zeros(0, np.int32), np.zeros(0, np.int32),
                  np.zeros(0))  # fmt: skip
        idx = np.arange(n, dtype=np.int32)
        h.addRows(n, np.zeros(n), np.zeros(n), n, idx, idx, self.ycoef)
        h.addRows(1, np.array([-highspy.kHighsInf]), np.array([float(inst.budget)]), 0,
                  np.zeros(1, np.int32), np.zeros(0, np.int32), np.zeros(0))  # fmt: skip
        self.add_edges(edges)

    def add_edges(self, edges: np.ndarray) -> None:
        """Add edge columns with their degree, budget and cut coefficients."""
        if len(edges) == 0:
            return
        n = self.n
        d = np.asarray(self.inst.dist[edges[:, 0], edges[:, 1]], dtype=float)
        starts, rows, vals = [], [], []
        nnz = 0
        for t, (i, j) in enumerate(edges.tolist()):
            rr = [i, j, n]
            vv = [1.0, 1.0, d[t]]
            for k, sk in enumerate(self.cuts.sets):
                if sk[i] != sk[j]:
                    rr.append(n + 1 + k)
                    vv.append(-1.0)
            starts.append(nnz)
            nnz += len(rr)
            rows += rr
            vals += vv
        m = len(edges)
        self.h.addCols(m, np.zeros(m), np.zeros(m), np.ones(m), nnz,
                       np.asarray(starts, np.int32), np.asarray(rows, np.int32),
                       np.asarray(vals, float))  # fmt: skip
        self.edges = np.concatenate([self.edges, edges.astype(np.int64)])

    def add_cut(self, s: np.ndarray, v: int) -> None:
        """Add the row ``2 y_v - x(δ(S)) <= 0`` (``-x(δ(S)) <= -1`` when ``v < 0``)."""
        e = self.edges
        cross = np.flatnonzero(s[e[:, 0]] != s[e[:, 1]])
        idx = list((self.n + cross).tolist())
        val = [-1.0] * cross.size
        if v >= 0:
            idx.append(v)
            val.append(2.0)
        ub = 0.0 if v >= 0 else -1.0
        self.h.addRows(1, np.array([-highspy.kHighsInf]), np.array([ub]), len(idx),
                       np.zeros(1, np.int32), np.asarray(idx, np.int32),
                       np.asarray(val, float))  # fmt: skip
        self.cuts.sets.append(s)
        self.cuts.node.append(v)
        self.row_ub.append(ub)

    def solve(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Solve; returns ``(z, row_duals, lp_value)`` (``z`` stacks ``y`` and ``x``)."""
        self.h.run()
        status = self.h.getModelStatus()
        if status == highspy.HighsModelStatus.kInfeasible:
            raise _Infeasible
        if status != highspy.HighsModelStatus.kOptimal:
            raise RuntimeError(
                f"sparse LP bound: HiGHS stopped: {self.h.modelStatusToString(status)}"
            )
        sol = self.h.getSolution()
        value = float(self.h.getInfo().objective_function_value)
        return np.asarray(sol.col_value), np.asarray(sol.row_dual, dtype=float), -value

    def certified(self, duals: np.ndarray) -> tuple[float, np.ndarray]:
        """The best Lagrangian bound over *all* edges at ``±duals`` and the edges outside the
        LP with a reduced cost that can raise it (best first)."""
        best = math.inf
        out = np.zeros((0, 2), np.int64)
        for lam in (duals, -duals):
            value, cand = self._lagrangian(lam)
            if value < best:
                best, out = value, cand
        return best, out

    def _lagrangian(self, lam_in: np.ndarray) -> tuple[float, np.ndarray]:
        n = self.n
        lam = lam_in.copy()
        ub = np.asarray(self.row_ub)
        lam[n:][lam[n:] > 0] = 0.0  # rows n.. have no finite lower side
        lam_d, lam_b, lam_c = lam[:n], float(lam[n]), lam[n + 1 :]
        inst = self.inst
        # y columns: c_v - ycoef_v λ_v - 2 Σ_{cuts at v} λ_k, box [lb, 1]
        ry = -np.asarray(inst.rewards, dtype=float) - self.ycoef * lam_d
        for k, v in enumerate(self.cuts.node):
            if v >= 0:
                ry[v] -= 2.0 * lam_c[k]
        lb = np.zeros(n)
        lb[[inst.start, inst.end]] = 1.0
        terms = [np.minimum(ry * lb, ry), lam[n:] * ub[n:]]
        active = np.flatnonzero(lam_c != 0.0)
        memb = np.zeros((n, active.size))
        for t, kk in enumerate(active.tolist()):
            memb[:, t] = self.cuts.sets[kk]
        lam_c = lam_c[active]
        a = memb @ lam_c
        ids = np.sort(self.edges[:, 0] * n + self.edges[:, 1])
        found_i: list[np.ndarray] = []
        found_j: list[np.ndarray] = []
        found_r: list[np.ndarray] = []
        edge_sum = 0.0
        j = np.arange(n)
        for lo in range(0, n, 256):
            hi = min(n, lo + 256)
            # every edge (i, j), i < j: r = -(λ_i + λ_j) - d λ_budget + Σ_k λ_k [e in δ(S_k)]
            rr = -(lam_d[lo:hi, None] + lam_d[None, :]) - np.asarray(inst.dist[lo:hi]) * lam_b
            if active.size:
                rr += a[lo:hi, None] + a[None, :] - 2.0 * (memb[lo:hi] * lam_c) @ memb.T
            ii, jj = np.nonzero((j[None, :] > np.arange(lo, hi)[:, None]) & (rr < 0))
            if not ii.size:
                continue
            vals = rr[ii, jj]
            edge_sum += math.fsum(vals)
            eid = (ii + lo) * n + jj
            pos = np.minimum(np.searchsorted(ids, eid), max(ids.size - 1, 0))
            keep = ids[pos] != eid if ids.size else np.ones(eid.size, bool)
            keep &= vals < -_TOL
            found_i.append(ii[keep] + lo)
            found_j.append(jj[keep])
            found_r.append(vals[keep])
        flat = np.concatenate([*terms, [edge_sum]])
        low = math.fsum(flat)
        margin = 1e-9 * (float(np.abs(flat).sum()) + 1.0)
        if found_i:
            cand = np.stack([np.concatenate(found_i), np.concatenate(found_j)], 1)
            order = np.argsort(np.concatenate(found_r), kind="stable")
            cand = cand[order]
        else:
            cand = np.zeros((0, 2), np.int64)
        return -low + margin, cand

    def separate(self, z: np.ndarray, max_flows: int = 0) -> int:
        """Add cuts violated by ``z`` from the components of its support at several
        thresholds; when there are none, from up to ``max_flows`` minimum cuts between the
        start (merged with the end) and the nodes of largest ``y``. Returns how many were
        added."""
        added = self._components(z)
        if added == 0 and max_flows > 0:
            added = self._min_cuts(z, max_flows)
        return added

    def _min_cuts(self, z: np.ndarray, max_flows: int) -> int:
        """GSECs from minimum cuts of the support graph (capacities ``x`` scaled to integers
        for the max-flow; every cut found is checked again in floating point)."""
        n, e = self.n, self.edges
        y, x = z[:n], z[n:]
        s0, t0 = self.inst.start, self.inst.end
        keep = x > 1e-9
        scale = 1e6
        cap = np.floor(x[keep] * scale).astype(np.int32)
        rows = [e[keep, 0], e[keep, 1]]
        cols = [e[keep, 1], e[keep, 0]]
        data = [cap, cap]
        if s0 != t0:
            big = np.array([np.iinfo(np.int32).max // 4], np.int32)
            rows += [np.array([s0]), np.array([t0])]
            cols += [np.array([t0]), np.array([s0])]
            data += [big, big]
        g = sp.csr_matrix(
            (np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        )
        g.sum_duplicates()
        ends = {s0, t0}
        order = [int(v) for v in np.argsort(-y, kind="stable") if y[v] > 1e-3 and v not in ends]
        covered = np.zeros(n, bool)
        added = 0
        for v in order[:max_flows]:
            if covered[v]:
                continue
            res = maximum_flow(g, s0, v)
            if res.flow_value / scale >= 2.0 * y[v] - 1e-4:
                continue
            resid = (g - sp.csr_matrix(res.flow)).tocsr()
            resid.data[resid.data < 0] = 0
            resid.eliminate_zeros()
            reach = breadth_first_order(resid, s0, directed=True, return_predecessors=False)
            side = np.ones(n, bool)
            side[reach] = False
            if side[s0] or side[t0] or not side[v]:
                continue
            cross = float(x[side[e[:, 0]] != side[e[:, 1]]].sum())
            if cross < 2.0 * y[v] - _TOL:
                self.add_cut(side, v)
                covered |= side
                added += 1
        return added

    def _components(self, z: np.ndarray) -> int:
        """Cuts from the connected components of the support at several thresholds."""
        n, e = self.n, self.edges
        y, x = z[:n], z[n:]
        s0, t0 = self.inst.start, self.inst.end
        seen: set[bytes] = set()
        new: list[tuple[np.ndarray, int]] = []
        for thr in _THRESHOLDS:
            keep = x > thr
            g = sp.coo_matrix((np.ones(int(keep.sum())), (e[keep, 0], e[keep, 1])), shape=(n, n))
            ncomp, label = connected_components(g, directed=False)
            if ncomp == 1:
                continue
            for comp in range(ncomp):
                s = label == comp
                if s[s0] and (self.tour or s[t0]):
                    continue
                key = np.packbits(s).tobytes()
                if key in seen:
                    continue
                seen.add(key)
                cross = float(x[s[e[:, 0]] != s[e[:, 1]]].sum())
                if bool(s[s0]) != bool(s[t0]):
                    if cross < 1.0 - _TOL:
                        new.append((s, -1))
                    continue
                members = np.flatnonzero(s)
                v = int(members[np.argmax(y[members])])
                if cross < 2.0 * y[v] - _TOL:
                    new.append((s, v))
        for s, v in new:
            self.add_cut(s, v)
        return len(new)


def _single_customer_tours(inst: OPInstance) -> float:
    """Best value of a route with at most one node besides the ends (the routes that may use
    an edge twice)."""
    r, d, s, t = inst.rewards, inst.dist, inst.start, inst.end
    base = float(r[s]) + (0.0 if inst.is_tour else float(r[t]))
    best = base if inst.fits(float(d[s, t])) else -math.inf
    via = np.asarray(d[s, :], dtype=float) + np.asarray(d[:, t], dtype=float)
    ok = np.array([inst.fits(float(v)) for v in via])
    ok[[s, t]] = False
    if ok.any():
        best = max(best, base + float(r[ok].max()))
    return best


def sparse_lp_bound(
    instance: OPInstance,
    *,
    k: int = 10,
    max_rounds: int = 2000,
    time_limit: float | None = None,
    price_batch: int = 2000,
    max_flows: int = 200,
) -> SparseBound:
    """A certified upper bound on the optimum of a symmetric single-vehicle ``instance`` from
    the sparse LP with separated GSECs and priced edges (see the module docstring).

    ``k`` sets the initial candidate edges, ``max_rounds`` caps the LP solves, ``time_limit``
    (seconds) stops the loop early (the bound stays valid), ``price_batch`` caps the edges
    priced in per round, ``max_flows`` the minimum cuts tried per separation round once the
    component cuts run dry (0: components only). Raises ``ValueError`` on an asymmetric or
    team instance."""
    t0 = time.perf_counter()
    if instance.is_team:
        raise ValueError("sparse_lp_bound is for single-vehicle instances")
    if not _symmetric(instance.dist):
        raise ValueError("sparse_lp_bound needs symmetric distances")
    lp = _LP(instance, _initial_edges(instance, k))
    best = math.inf
    lp_value = math.inf
    rounds = priced = 0
    loose = True  # the last certificate is well above the LP value: price every round
    while True:
        rounds += 1
        try:
            z, duals, lp_value = lp.solve()
        except _Infeasible:
            best = min(best, float(np.asarray(instance.rewards).sum()))
            break
        late = time_limit is not None and time.perf_counter() - t0 >= time_limit
        last = late or rounds >= max_rounds
        outside = None
        if last or loose or rounds % 10 == 0:  # certify with this LP's duals, before new rows
            bound, outside = lp.certified(duals)
            best = min(best, bound)
            loose = bound > lp_value + 1e-3 * abs(lp_value) + 1e-6
            if last:
                break
        if lp.separate(z, max_flows) == 0:
            if outside is None:
                bound, outside = lp.certified(duals)
                best = min(best, bound)
                loose = bound > lp_value + 1e-3 * abs(lp_value) + 1e-6
            if len(outside) == 0:
                break
        if outside is not None and len(outside):
            add = outside[:price_batch]
            lp.add_edges(add)
            priced += len(add)
    best = min(best, float(np.asarray(instance.rewards).sum()))
    value = max(best, _single_customer_tours(instance))
    rewards = np.asarray(instance.rewards)
    if np.all(rewards == np.round(rewards)):
        value = math.floor(value + 1e-6)
    return SparseBound(
        bound=float(value),
        lp_value=lp_value,
        rounds=rounds,
        cuts=len(lp.cuts),
        edges=len(lp.edges),
        priced=priced,
        runtime_s=time.perf_counter() - t0,
    )


def _symmetric(dist: np.ndarray, rows: int = 256) -> bool:
    n = dist.shape[0]
    return all(
        np.array_equal(dist[lo : lo + rows], dist[:, lo : lo + rows].T) for lo in range(0, n, rows)
    )


def proven_gap(value: float, bound: float) -> float:
    """The gap ``100 (bound - value) / bound`` in percent of a route of objective ``value``
    under a certified ``bound``; ``ValueError`` when the value is above the bound (one of the
    two is wrong) or the bound is not positive."""
    if not bound > 0:
        raise ValueError(f"the bound must be positive, got {bound}")
    if value > bound * (1 + 1e-9) + 1e-9:
        raise ValueError(f"route value {value} is above the bound {bound}")
    return max(0.0, 100.0 * (bound - value) / bound)
