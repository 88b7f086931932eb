"""The undirected GSEC formulation of the OP (Fischetti, Salazar-González & Toth 1998).

Variables: ``x_e`` for every undirected edge of the reduced graph and ``y_v`` for every kept
node (is ``v`` on the route?). Constraints:

* degree ``x(δ(v)) = 2 y_v`` for every node;
* budget ``Σ d_e x_e <= B``;
* logical ``x_e <= y_v`` for both ends of every edge (``x_e <= 2 y_v`` on depot edges of a
  tour, see below);
* GSECs ``x(δ(S)) >= 2 y_k`` (``S`` without the root, ``k ∈ S``), exponentially many, so none
  is in the initial model; they are separated by :mod:`eace_opt.formulations.separation`.

**Open paths** (start ``s`` ≠ end ``t``) are turned into cycles by a *dummy edge* ``t–s``
with length 0 fixed to 1 and ``y_s = y_t = 1``: every Hamiltonian cycle of the support through
the dummy edge is a path ``s → t`` plus that edge, so the degree equations stay uniform and the
separation code needs no special case. The real edge ``s–t`` stays in the model, so the direct
path ``(s, t)`` is the 2-cycle of the real and the dummy edge.

**Closed tours** (``s = t``): depot edges are integer in ``{0, 1, 2}`` (``x_{si} = 2`` is the
tour ``(s, i, s)``), and ``y_s`` is a binary variable, so ``y_s = 0`` (nothing but the depot)
is the trivial tour ``(s,)``; the GSEC for ``S = V \\ {s}`` then forces every other ``y`` to 0.

**Reductions** (valid; on unless ``reachability=False``; ``sp`` is the shortest-path closure
of ``d``, equal to ``d`` when the triangle inequality holds, which rounded TSPLIB distances need
not satisfy): nodes
with ``sp(s, i) + sp(i, t) > B`` and edges with ``min(sp(s, i) + sp(j, t), sp(s, j) +
sp(i, t)) + d(i, j) > B`` are dropped, and two nodes with ``min(sp(s, i) + sp(j, t),
sp(s, j) + sp(i, t)) + sp(i, j) > B`` cannot both be visited: the *conflict* row
``y_i + y_j <= 1`` is added (many such pairs exist when the budget is small, and SCIP's
clique machinery merges them into strong clique inequalities).

Beyond the GSECs, :meth:`GSECModel.parity_rows` and :meth:`GSECModel.cover_rows` separate the
2-matching (blossom) and triple cover inequalities of :mod:`eace_opt.formulations.cuts`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from eace_opt.errors import InvalidInstanceError
from eace_opt.formulations.cuts import cover_cuts, parity_cuts
from eace_opt.formulations.model import MILPModel, RowBuilder
from eace_opt.formulations.separation import GSEC, gsec_row, separate_gsecs
from eace_opt.instance import OPInstance
from eace_opt.tolerance import budget_slack

__all__ = ["GSECModel", "build_gsec"]


@dataclass(frozen=True)
class GSECModel:
    """Index maps of a GSEC model and the operations the cut loop needs.

    Model node ``p`` is instance node ``nodes[p]``; model node 0 is the start (the root of
    every cut) and, for paths, model node 1 the end. Edge ``e`` joins model nodes
    ``tails[e] < heads[e]``; edge ``dummy`` (paths only, else -1) is the fixed ``t–s`` edge.
    Variable ``e`` is ``x_e``; variable ``num_edges + p`` is ``y_p``.
    """

    instance: OPInstance
    nodes: np.ndarray
    tails: np.ndarray
    heads: np.ndarray
    dummy: int

    @property
    def num_nodes(self) -> int:
        """Kept nodes (start and end included)."""
        return int(self.nodes.size)

    @property
    def num_edges(self) -> int:
        """Edges, the dummy edge included."""
        return int(self.tails.size)

    @property
    def root(self) -> int:
        """The model node every route contains (the start)."""
        return 0

    @property
    def num_vars(self) -> int:
        """``num_edges + num_nodes``."""
        return self.num_edges + self.num_nodes

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Edge values and node values of a full variable vector."""
        x = np.asarray(x, dtype=float)
        return x[: self.num_edges], x[self.num_edges : self.num_vars]

    def separate(
        self,
        x: np.ndarray,
        *,
        exact: bool = True,
        tol: float = 1e-6,
        max_cuts: int | None = None,
        skip_covered: bool = True,
        heuristic: Sequence[float] = (),
        shrink: bool = False,
    ) -> list[GSEC]:
        """Violated GSECs at point ``x`` (components, then max-flow when ``exact``, on the
        graph with edges at 1 shrunk when ``shrink``)."""
        xe, yv = self.split(x)
        return separate_gsecs(
            self.num_nodes,
            self.tails,
            self.heads,
            np.clip(xe, 0.0, None),
            np.clip(yv, 0.0, None),
            self.root,
            tol=tol,
            max_cuts=max_cuts,
            exact=exact,
            skip_covered=skip_covered,
            heuristic=heuristic,
            shrink=shrink,
        )

    @property
    def first_free(self) -> int:
        """The first model node whose visit is not fixed (1 for tours, 2 for paths)."""
        return 1 if self.dummy < 0 else 2

    def parity_rows(
        self,
        x: np.ndarray,
        *,
        tol: float = 1e-6,
        max_cuts: int | None = None,
        rows: RowBuilder | None = None,
    ) -> RowBuilder:
        """Violated 2-matching rows ``x(T) - x(δ(H) \\ T) <= |T| - 1`` at ``x`` (teeth are
        edges with upper bound 1: not the depot edges of a tour), appended to ``rows``."""
        rows = RowBuilder(self.num_vars) if rows is None else rows
        xe, _ = self.split(x)
        eligible = np.ones(self.num_edges, dtype=bool)
        if self.dummy < 0:
            eligible &= (self.tails != 0) & (self.heads != 0)
        cuts = parity_cuts(
            self.num_nodes, self.tails, self.heads, np.clip(xe, 0.0, None), eligible,
            tol=tol, max_cuts=max_cuts,
        )  # fmt: skip
        for cut in cuts:
            cols = np.array([*cut.teeth, *cut.others], dtype=int)
            vals = np.concatenate([np.ones(len(cut.teeth)), -np.ones(len(cut.others))])
            rows.add(cols, vals, -np.inf, len(cut.teeth) - 1.0)
        return rows

    def cover_rows(
        self,
        x: np.ndarray,
        *,
        tol: float = 1e-6,
        max_cuts: int | None = None,
        rows: RowBuilder | None = None,
    ) -> RowBuilder:
        """Violated triple covers ``y_i + y_j + y_k <= 2`` at ``x`` (no walk through the three
        fits the budget on ``d*``), appended to ``rows``."""
        rows = RowBuilder(self.num_vars) if rows is None else rows
        _, yv = self.split(x)
        sq = self.instance.shortest[np.ix_(self.nodes, self.nodes)]
        ds, dt = sq[0, :], sq[:, 0 if self.dummy < 0 else 1]
        cand = np.arange(self.first_free, self.num_nodes)
        slack = budget_slack(self.instance.budget)
        for cut in cover_cuts(yv, cand, ds, dt, sq, slack, tol=tol, max_cuts=max_cuts):
            rows.add(self.num_edges + np.array(cut.nodes), 1.0, -np.inf, 2.0)
        return rows

    def logical_rows(
        self, x: np.ndarray, *, tol: float = 1e-6, rows: RowBuilder | None = None
    ) -> RowBuilder:
        """The logical rows ``x_e <= y_v`` (``<= 2 y_v`` on depot edges of a tour) violated
        by more than ``tol`` at ``x``, appended to ``rows`` (a new builder by default)."""
        rows = RowBuilder(self.num_vars) if rows is None else rows
        xe, yv = self.split(x)
        closed = self.dummy < 0
        real = np.ones(self.num_edges, dtype=bool)
        if not closed:
            real[self.dummy] = False
        depot_edge = (self.tails == 0) | (self.heads == 0)
        coef = np.where(closed & depot_edge, 2.0, 1.0)
        fixed = 0 if closed else 2
        for ends in (self.tails, self.heads):
            viol = real & (ends >= fixed) & (xe - coef * yv[ends] > tol)
            if closed:
                viol &= ends != 0
            for e in np.flatnonzero(viol):
                rows.add([int(e), self.num_edges + int(ends[e])], [1.0, -coef[e]], -np.inf, 0.0)
        return rows

    def cut_rows(self, cuts: Sequence[GSEC], *, form: str = "auto") -> RowBuilder:
        """The rows of ``cuts`` over this model's variables."""
        rows = RowBuilder(self.num_vars)
        for cut in cuts:
            r = gsec_row(cut, self.num_nodes, self.tails, self.heads, self.root, form=form)
            cols = np.concatenate([r.edges, self.num_edges + r.nodes])
            vals = np.concatenate([r.edge_coef, r.node_coef])
            rows.add(cols, vals, r.lb, r.ub)
        return rows

    def decode(self, x: np.ndarray) -> list[int]:
        """Instance route of the root's cycle in an integer point (subtours elsewhere ignored).

        For paths the dummy edge is removed, giving ``s → t``; for tours the cycle is written
        ``(s, ..., s)`` and ``(s,)`` when nothing is chosen.
        """
        xe, _ = self.split(x)
        rem = np.rint(np.clip(xe, 0.0, None)).astype(int)
        if self.dummy >= 0:
            rem[self.dummy] = 0
        adj: dict[int, list[tuple[int, int]]] = {}
        for edge in np.flatnonzero(rem > 0).tolist():
            a, b = int(self.tails[edge]), int(self.heads[edge])
            adj.setdefault(a, []).append((b, edge))
            adj.setdefault(b, []).append((a, edge))
        s = self.root
        t = s if self.dummy < 0 else 1
        if s not in adj:
            if t != s:
                raise ValueError("no edge leaves the start")
            return [int(self.nodes[s])]
        path, prev_edge, cur = [s], -1, s
        while True:
            options = [(v, e) for v, e in adj.get(cur, []) if rem[e] > 0]
            fresh = [(v, e) for v, e in options if e != prev_edge]
            if not options:
                raise ValueError("the root's component is not a cycle")
            v, e = (fresh or options)[0]
            rem[e] -= 1
            path.append(v)
            prev_edge, cur = e, v
            if cur == t or len(path) > self.num_nodes + 1:
                break
        if path[-1] != t:
            raise ValueError("the root's component does not end at the end node")
        return [int(self.nodes[p]) for p in path]

    def encode(self, route: Sequence[int]) -> np.ndarray:
        """The integer point of an instance route (for warm starts); raises if not representable."""
        pos = {int(v): p for p, v in enumerate(self.nodes)}
        x = np.zeros(self.num_vars)
        edge_of = {
            (int(a), int(b)): e
            for e, (a, b) in enumerate(zip(self.tails, self.heads, strict=True))
            if e != self.dummy
        }
        if self.dummy >= 0:
            x[self.dummy] = 1.0
        r = [pos[int(v)] for v in route]
        if len(r) <= 1 or (len(r) == 2 and r[0] == r[1]):
            if self.dummy >= 0:
                raise ValueError("a path needs at least its two end nodes")
            return x
        for a, b in itertools.pairwise(r):
            e = edge_of[(min(a, b), max(a, b))]
            x[e] += 1.0
        for p in set(r):
            x[self.num_edges + p] = 1.0
        return x


def build_gsec(
    instance: OPInstance,
    *,
    logical: bool | str = "lazy",
    conflicts: bool = True,
    reachability: bool = True,
) -> tuple[MILPModel, GSECModel]:
    """The GSEC model of ``instance`` without GSECs, and its index maps.

    ``logical=True`` adds the rows ``x_e <= y_v`` (they tighten the LP bound a lot on OP
    instances but cost ``2|E|`` rows); ``"lazy"`` leaves them out so a separator adds only the
    violated ones (:meth:`GSECModel.logical_rows`; on integer points they follow from the
    degree equations, so they are never needed for correctness); ``False`` omits them.
    ``conflicts`` adds ``y_i + y_j <= 1`` for every pair of nodes that no route can visit
    together (see the module docstring). ``reachability=False`` keeps every node and edge
    (the ablation of the reductions; the conflict rows stay as ``conflicts`` says).
    """
    if logical not in (True, False, "lazy"):
        raise ValueError(f"logical must be True, False or 'lazy', got {logical!r}")
    s, t = instance.start, instance.end
    closed = s == t
    d = instance.dist
    if not np.allclose(d, d.T, rtol=1e-9, atol=1e-9):
        raise InvalidInstanceError(
            "the GSEC model needs symmetric distances; use milp-flow or milp-mtz", field="dist"
        )
    slack = budget_slack(instance.budget)
    sp = instance.shortest
    others = [
        k
        for k in range(instance.num_nodes)
        if k not in (s, t) and (sp[s, k] + sp[k, t] <= slack or not reachability)
    ]
    nodes = np.array([s, *others] if closed else [s, t, *others], dtype=int)
    q = nodes.size
    dd = d[np.ix_(nodes, nodes)]
    sq = sp[np.ix_(nodes, nodes)]
    ds, dt = sq[0, :], sq[:, 0 if closed else 1]
    ii, jj = np.triu_indices(q, 1)
    ends = np.minimum(ds[ii] + dt[jj], ds[jj] + dt[ii])
    keep = (ends + 0.5 * (dd[ii, jj] + dd[jj, ii]) <= slack) | (not reachability)
    first = 1 if closed else 2
    clash = (ends + sq[ii, jj] > slack) & (ii >= first)
    tails, heads = ii[keep], jj[keep]
    lengths = 0.5 * (dd[tails, heads] + dd[heads, tails])
    dummy = -1
    if not closed:
        dummy = tails.size
        tails, heads = np.append(tails, 0), np.append(heads, 1)
        lengths = np.append(lengths, 0.0)
    m = tails.size
    nv = m + q
    lb, ub, integ = np.zeros(nv), np.ones(nv), np.ones(nv)
    if closed:
        ub[:m][tails == 0] = 2.0
    else:
        lb[dummy] = 1.0
        lb[m + 0] = lb[m + 1] = 1.0
    rows = RowBuilder(nv)
    incident: list[list[int]] = [[] for _ in range(q)]
    for e in range(m):
        incident[int(tails[e])].append(e)
        incident[int(heads[e])].append(e)
    for p in range(q):
        cols = np.array([*incident[p], m + p])
        vals = np.append(np.ones(len(incident[p])), -2.0)
        rows.add(cols, vals, 0.0, 0.0)
    real = np.arange(m) if dummy < 0 else np.delete(np.arange(m), dummy)
    rows.add(real, lengths[real], -np.inf, instance.budget)
    if logical is True:
        for e in real:
            for p in (int(tails[e]), int(heads[e])):
                if not closed and p in (0, 1):
                    continue
                coef = 2.0 if closed and 0 in (int(tails[e]), int(heads[e])) else 1.0
                rows.add([int(e), m + p], [1.0, -coef], -np.inf, 0.0)
    if conflicts:
        for a, b in zip(ii[clash], jj[clash], strict=True):
            rows.add([m + int(a), m + int(b)], [1.0, 1.0], -np.inf, 1.0)
    c = np.zeros(nv)
    c[m + first : m + q] = instance.rewards[nodes[first:]]
    offset = float(instance.rewards[s]) + (0.0 if closed else float(instance.rewards[t]))
    names = [f"x[{nodes[a]},{nodes[b]}]" for a, b in zip(tails, heads, strict=True)]
    if dummy >= 0:
        names[dummy] = f"dummy[{nodes[1]},{nodes[0]}]"
    names += [f"y[{v}]" for v in nodes]
    model = rows.model(
        c,
        lb,
        ub,
        integ,
        names,
        offset,
        {
            "formulation": "gsec",
            "num_edges": m,
            "num_nodes": q,
            "logical": logical,
            "conflicts": int(clash.sum()) if conflicts else 0,
            "reachability": reachability,
        },
    )
    return model, GSECModel(instance, nodes, tails.astype(int), heads.astype(int), dummy)
