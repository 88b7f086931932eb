"""Separation of generalized subtour elimination constraints (GSECs) on an undirected graph.

The functions here are pure: they take a support graph (edge endpoint arrays ``tails`` /
``heads`` over nodes ``0..n-1``, edge values ``x``, node values ``y``) and a ``root`` that every
route contains, and return violated GSECs

    x(δ(S)) >= 2 y_k        for S ⊆ V \\ {root}, k ∈ S

(Fischetti, Salazar-González & Toth 1998). They know nothing about a particular model, so any
formulation with undirected edge variables and node-visit variables can reuse them; a
directed model passes ``x_ij + x_ji`` as the undirected value. Two separators are offered:

* :func:`component_gsecs` — connected components of the support graph that miss the root. This
  is exact for integer points (a subtour is such a component) and a cheap pre-pass on
  fractional ones.
* :func:`mincut_gsecs` — exact separation for fractional points: a minimum root–k cut for every
  node k with ``y_k > 0`` (a compiled max-flow on the dense capacity matrix, stopped as soon as
  the flow shows that no GSEC of ``k`` is violated; or :func:`scipy.sparse.csgraph.maximum_flow`
  on capacities scaled to integers). Every returned cut is re-checked with the real values, so
  each one is truly violated. With
  ``shrink``, the ends of every edge with ``x_e = 1`` away from the root are merged first
  (:func:`shrink_labels`), which keeps the separation exact and makes the graph smaller.

:func:`gsec_row` turns a cut into a sparse row in the "cut" form above or the equivalent
"inside" form ``x(E(S)) - y(S) + y_k <= 0`` (valid when the degree equations
``x(δ(v)) = 2 y_v`` hold), choosing the side of the cut with fewer nonzeros.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, maximum_flow

from eace_opt.jit import njit

__all__ = [
    "GSEC",
    "GSECRow",
    "component_gsecs",
    "cut_value",
    "gsec_row",
    "mincut_gsecs",
    "prepare_separation",
    "separate_gsecs",
    "shrink_labels",
    "support_components",
]


@dataclass(frozen=True)
class GSEC:
    """A GSEC ``x(δ(S)) >= 2 y_k``: ``nodes`` is ``S`` (root excluded), ``k`` a node of ``S``.

    ``violation`` is ``2 y_k - x(δ(S))`` at the point it was separated from (> 0).
    """

    nodes: tuple[int, ...]
    k: int
    violation: float


@dataclass(frozen=True)
class GSECRow:
    """A GSEC as a sparse row ``lb <= x_coef·x[edges] + y_coef·y[nodes] <= ub``."""

    edges: np.ndarray
    edge_coef: np.ndarray
    nodes: np.ndarray
    node_coef: np.ndarray
    lb: float
    ub: float


def _check(num_nodes: int, tails: np.ndarray, heads: np.ndarray, x: np.ndarray) -> None:
    if tails.shape != heads.shape or tails.shape != x.shape:
        raise ValueError(
            f"tails {tails.shape}, heads {heads.shape} and x {x.shape} must have one shape"
        )
    if tails.size and (
        min(tails.min(), heads.min()) < 0 or max(tails.max(), heads.max()) >= num_nodes
    ):
        raise ValueError(f"edge endpoints must lie in 0..{num_nodes - 1}")


@njit(cache=True)
def _component_labels(num_nodes: int, tails: np.ndarray, heads: np.ndarray) -> np.ndarray:
    """Connected-component label of every node of the graph with edges ``tails[e]–heads[e]``
    (union-find), numbered by smallest node as :func:`scipy.sparse.csgraph.connected_components`
    numbers them."""
    parent = np.arange(num_nodes)
    for e in range(tails.size):
        a, b = tails[e], heads[e]
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a != b:
            parent[max(a, b)] = min(a, b)
    labels = np.empty(num_nodes, np.int64)
    count = 0
    for v in range(num_nodes):
        r = v
        while parent[r] != r:
            r = parent[r]
        if r == v:
            labels[v] = count
            count += 1
        else:
            labels[v] = labels[r]
    return labels


def support_components(
    num_nodes: int,
    tails: Sequence[int] | np.ndarray,
    heads: Sequence[int] | np.ndarray,
    x: Sequence[float] | np.ndarray,
    *,
    tol: float = 1e-6,
) -> np.ndarray:
    """Component label of every node in the support graph (edges with ``x > tol``)."""
    tails, heads, x = np.asarray(tails, int), np.asarray(heads, int), np.asarray(x, float)
    _check(num_nodes, tails, heads, x)
    on = x > tol
    return _component_labels(num_nodes, tails[on].astype(np.int64), heads[on].astype(np.int64))


def cut_value(
    nodes: Sequence[int] | np.ndarray,
    num_nodes: int,
    tails: Sequence[int] | np.ndarray,
    heads: Sequence[int] | np.ndarray,
    x: Sequence[float] | np.ndarray,
) -> float:
    """``x(δ(S))``: the total value of edges with exactly one end in ``S = nodes``."""
    inside = np.zeros(num_nodes, dtype=bool)
    inside[np.asarray(nodes, int)] = True
    tails, heads, x = np.asarray(tails, int), np.asarray(heads, int), np.asarray(x, float)
    return float(x[inside[tails] != inside[heads]].sum())


def component_gsecs(
    num_nodes: int,
    tails: Sequence[int] | np.ndarray,
    heads: Sequence[int] | np.ndarray,
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    root: int,
    *,
    tol: float = 1e-6,
    support: float | None = None,
) -> list[GSEC]:
    """One violated GSEC per support component that misses ``root`` and has some ``y_k > tol``.

    ``k`` is the node of the component with the largest ``y``. On an integer point the cuts
    returned are exactly the subtours; an empty list means the point is connected. The
    support graph has the edges with ``x > support`` (``tol`` by default); a larger
    ``support`` makes this a heuristic for fractional points (the violation is always
    checked with every edge).
    """
    tails, heads = np.asarray(tails, int), np.asarray(heads, int)
    x, y = np.asarray(x, float), np.asarray(y, float)
    labels = support_components(num_nodes, tails, heads, x, tol=tol if support is None else support)
    top = np.full(int(labels.max()) + 1 if labels.size else 0, -np.inf)
    np.maximum.at(top, labels, y)
    cuts: list[GSEC] = []
    for lab in np.flatnonzero(2.0 * top > tol):
        if lab == labels[root]:
            continue
        members = np.flatnonzero(labels == lab)
        k = int(members[np.argmax(y[members])])
        viol = 2.0 * y[k] - cut_value(members, num_nodes, tails, heads, x)
        if viol > tol:
            cuts.append(GSEC(tuple(int(v) for v in members), k, float(viol)))
    return cuts


def _residual_reachable(cap: np.ndarray, flow: np.ndarray, source: int) -> np.ndarray:
    """Nodes reachable from ``source`` in the residual graph (dense capacity and flow)."""
    residual = (cap - flow) > 0
    seen = np.zeros(cap.shape[0], dtype=bool)
    seen[source] = True
    frontier = seen.copy()
    while frontier.any():
        new = residual[frontier].any(axis=0) & ~seen
        seen |= new
        frontier = new
    return seen


SHRINK_TOL = 1e-9
"""An edge is shrunk when ``x_e >= 1 - SHRINK_TOL``."""


def shrink_labels(
    num_nodes: int, tails: np.ndarray, heads: np.ndarray, x: np.ndarray, root: int
) -> np.ndarray:
    """Super-node label of every node after merging the ends of each edge with ``x_e = 1``
    that does not touch ``root``; the labels are ``0..q-1``.

    Exactness: let ``S`` (``k ∈ S``, root outside) violate its GSEC and split such an edge,
    ``u ∈ S``, ``v ∉ S``. Adding ``v`` changes the cut by ``x(δ(v)) - 2 x(v, S) <= 2 y_v - 2
    <= 0`` (degree equation, ``x_uv = 1``, ``y_v <= 1``), so ``S ∪ {v}`` is violated at least
    as much; repeating, some most violated set splits no shrunk edge. Edges at the root are
    kept: merging a node into the root loses cuts whose ``k`` is that node.
    """
    one = (x >= 1.0 - SHRINK_TOL) & (tails != root) & (heads != root)
    g = sp.coo_array(
        (np.ones(int(one.sum())), (tails[one], heads[one])), shape=(num_nodes, num_nodes)
    ).tocsr()
    _, labels = connected_components(g, directed=False)
    return labels


@njit(cache=True)
def _dense_max_flow(
    cap: np.ndarray, source: int, sink: int, need: float, eps: float
) -> tuple[float, np.ndarray]:
    """Shortest augmenting paths on the dense symmetric capacities ``cap`` from ``source`` to
    ``sink``, stopped as soon as the flow reaches ``need``.

    Returns the flow value and the nodes reachable from ``source`` in the residual graph (the
    source side of the unique minimal minimum cut when the value is below ``need``).
    """
    n = cap.shape[0]
    flow = np.zeros((n, n))
    parent = np.empty(n, np.int64)
    queue = np.empty(n, np.int64)
    total = 0.0
    while total < need:
        parent[:] = -1
        parent[source] = source
        queue[0] = source
        head, tail = 0, 1
        while head < tail and parent[sink] < 0:
            u = queue[head]
            head += 1
            for v in range(n):
                if parent[v] < 0 and cap[u, v] - flow[u, v] > eps:
                    parent[v] = u
                    queue[tail] = v
                    tail += 1
        if parent[sink] < 0:
            break
        push = np.inf
        v = sink
        while v != source:
            u = parent[v]
            push = min(push, cap[u, v] - flow[u, v])
            v = u
        v = sink
        while v != source:
            u = parent[v]
            flow[u, v] += push
            flow[v, u] -= push
            v = u
        total += push
    return total, parent >= 0


def prepare_separation() -> float:
    """Load (or compile) the max-flow and component kernels once, so that a solver's clock
    does not pay for them (about 0.2 s from numba's disk cache, 1-2 s to compile); returns
    the seconds it took."""
    t0 = time.perf_counter()
    cap = np.zeros((2, 2))
    _dense_max_flow(cap, 0, 1, 1.0, 1e-12)
    _component_labels(2, np.zeros(1, np.int64), np.ones(1, np.int64))
    return time.perf_counter() - t0


FLOW_METHODS = ("dense", "scipy")
"""Max-flow codes of :func:`mincut_gsecs`: ``dense`` (shortest augmenting paths on a dense
matrix, compiled with numba, stopped once the flow shows no violation) and ``scipy``
(:func:`scipy.sparse.csgraph.maximum_flow` on integer-scaled capacities)."""


def mincut_gsecs(
    num_nodes: int,
    tails: Sequence[int] | np.ndarray,
    heads: Sequence[int] | np.ndarray,
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    root: int,
    *,
    tol: float = 1e-6,
    max_cuts: int | None = None,
    scale: float = 1e6,
    skip_covered: bool = True,
    shrink: bool = False,
    method: str = "dense",
) -> list[GSEC]:
    """Exact GSEC separation by minimum root–k cuts (max-flow), for fractional points.

    Nodes k are taken by decreasing ``y_k``; with ``skip_covered`` a node already inside a cut
    found in this call is skipped (its cut would mostly repeat). With ``shrink`` the max-flows
    run on the graph with edges at value 1 shrunk (:func:`shrink_labels`), one per super-node
    (its node of largest ``y`` as ``k``). Returns the violated cuts, most violated first, at
    most ``max_cuts`` of them. ``method`` picks the max-flow code (:data:`FLOW_METHODS`; both
    return the sink side of the minimal minimum cut, so the same cuts up to round-off;
    ``dense`` is about 7 times faster on Chao-sized graphs); ``scipy`` uses the capacities
    ``round(x * scale)``. Every cut is re-checked with the real ``x`` before it is returned.
    """
    if method not in FLOW_METHODS:
        raise ValueError(f"unknown max-flow method {method!r}; use one of {FLOW_METHODS}")
    tails, heads = np.asarray(tails, int), np.asarray(heads, int)
    x, y = np.asarray(x, float), np.asarray(y, float)
    _check(num_nodes, tails, heads, x)
    if y.shape != (num_nodes,):
        raise ValueError(f"y has shape {y.shape}, expected ({num_nodes},)")
    labels = shrink_labels(num_nodes, tails, heads, x, root) if shrink else np.arange(num_nodes)
    q = int(labels.max()) + 1 if num_nodes else 0
    on = (x > tol) & (labels[tails] != labels[heads])
    t, h = labels[tails[on]], labels[heads[on]]
    if method == "dense":
        dense = np.zeros((q, q))
        np.add.at(dense, (t, h), x[on])
        dense += dense.T
    else:
        w = np.maximum(np.rint(x[on] * scale), 1).astype(np.int32)
        cap = sp.coo_array(
            (np.concatenate([w, w]), (np.concatenate([t, h]), np.concatenate([h, t]))),
            shape=(q, q),
        ).tocsr()
        cap.sum_duplicates()
        cap = sp.csr_array(cap, dtype=np.int32)
        cap_dense = cap.toarray()
    src = int(labels[root])
    covered = np.zeros(q, dtype=bool)
    covered[src] = True
    cuts: list[GSEC] = []
    seen_sets: set[tuple[int, ...]] = set()
    for k in np.argsort(-y, kind="stable"):
        k = int(k)
        if covered[labels[k]] or y[k] <= tol:
            continue
        if shrink:
            covered[labels[k]] = True
        need = 2.0 * y[k] - tol
        if method == "dense":
            value, reach = _dense_max_flow(dense, src, int(labels[k]), need, 1e-12)
            if value >= need:
                continue
        else:
            res = maximum_flow(cap, src, int(labels[k]))
            if res.flow_value / scale >= need:
                continue
            reach = _residual_reachable(cap_dense, res.flow.toarray(), src)
        members = np.flatnonzero(~reach[labels])
        key = tuple(int(v) for v in members)
        viol = 2.0 * y[k] - cut_value(members, num_nodes, tails, heads, x)
        if viol <= tol or key in seen_sets:
            continue
        seen_sets.add(key)
        if skip_covered:
            covered[labels[members]] = True
        cuts.append(GSEC(key, k, float(viol)))
        if max_cuts is not None and len(cuts) >= max_cuts:
            break
    cuts.sort(key=lambda c: -c.violation)
    return cuts


def separate_gsecs(
    num_nodes: int,
    tails: Sequence[int] | np.ndarray,
    heads: Sequence[int] | np.ndarray,
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    root: int,
    *,
    tol: float = 1e-6,
    max_cuts: int | None = None,
    exact: bool = True,
    skip_covered: bool = True,
    heuristic: Sequence[float] = (),
    shrink: bool = False,
) -> list[GSEC]:
    """Components first, then (``exact``) components of the edges above ``heuristic``
    thresholds, and only if these find nothing the exact max-flow separator (on the shrunk
    graph with ``shrink``)."""
    cuts = component_gsecs(num_nodes, tails, heads, x, y, root, tol=tol)
    if not cuts and exact:
        seen: set[tuple[int, ...]] = set()
        for level in heuristic:
            for cut in component_gsecs(num_nodes, tails, heads, x, y, root, tol=tol, support=level):
                if cut.nodes not in seen:
                    seen.add(cut.nodes)
                    cuts.append(cut)
    if not cuts and exact:
        cuts = mincut_gsecs(
            num_nodes, tails, heads, x, y, root,
            tol=tol, max_cuts=max_cuts, skip_covered=skip_covered, shrink=shrink,
        )  # fmt: skip
    return cuts if max_cuts is None else cuts[:max_cuts]


def gsec_row(
    cut: GSEC,
    num_nodes: int,
    tails: Sequence[int] | np.ndarray,
    heads: Sequence[int] | np.ndarray,
    root: int,
    *,
    form: str = "auto",
) -> GSECRow:
    """A sparse row for ``cut``.

    ``form="cut"`` gives ``x(δ(S)) - 2 y_k >= 0``. ``form="inside"`` gives the equivalent
    (under ``x(δ(v)) = 2 y_v``) ``x(E(T)) - y(T) + y_j <= 0`` written on whichever of
    ``T = S`` (``j = k``) or ``T = V \\ S`` (``j = k``; ``y_root`` appears with coefficient -1
    inside ``y(T)``) has fewer edges; ``form="auto"`` picks the sparsest of these.
    """
    tails, heads = np.asarray(tails, int), np.asarray(heads, int)
    inside = np.zeros(num_nodes, dtype=bool)
    inside[list(cut.nodes)] = True
    if root < num_nodes and inside[root]:
        raise ValueError("a GSEC set must not contain the root")
    crossing = np.flatnonzero(inside[tails] != inside[heads])
    in_s = np.flatnonzero(inside[tails] & inside[heads])
    in_c = np.flatnonzero(~inside[tails] & ~inside[heads])
    options = {"cut": crossing.size, "inside": min(in_s.size, in_c.size)}
    if form == "auto":
        form = min(options, key=lambda f: options[f])
    if form == "cut":
        return GSECRow(
            crossing, np.ones(crossing.size), np.array([cut.k]), np.array([-2.0]), 0.0, np.inf
        )
    if form != "inside":
        raise ValueError(f"unknown GSEC form {form!r}; use 'cut', 'inside' or 'auto'")
    if in_s.size <= in_c.size:
        side, edges = np.flatnonzero(inside), in_s
    else:
        side, edges = np.flatnonzero(~inside), in_c
    coef = {int(v): -1.0 for v in side}
    coef[cut.k] = coef.get(cut.k, 0.0) + 1.0
    nodes = np.array([v for v, c in coef.items() if c != 0.0], dtype=int)
    node_coef = np.array([coef[int(v)] for v in nodes])
    return GSECRow(edges, np.ones(edges.size), nodes, node_coef, -np.inf, 0.0)
