"""The joint coupled MILP: choose the collect pair and both robots' paths in one model.

Two directed path models (one per layer, on the metric closure of the layer's useful nodes)
share binaries ``z_c`` over the feasible collect candidates, ``Σ_c z_c = 1``. On layer ℓ
with start node 0 and budget B_ℓ:

- arcs ``x_ij`` (i -> j), visit variables ``y_k`` for the other model nodes;
- ``out(0) = 1``; for every other node ``k``: ``in(k) = y_k`` and
  ``out(k) = y_k - t_k(z)``, where ``t_k(z) = Σ_{c: end_ℓ(c) = k} z_c`` (the path ends at the
  chosen candidate's node on that layer: the air node c on the UAV layer, π(c) on the UGV layer);
- when a candidate ends at the start itself (a closed tour) a copy of the start is added
  with ``in(copy) = Σ_{c: end_ℓ(c) = 0} z_c`` and no outgoing arcs;
- ``Σ d_ij x_ij <= B_ℓ``; 2-cycle inequalities ``x_ij + x_ji <= y_i`` and ``<= y_j``;
- reach links ``y_k <= Σ_{c: d(0, k) + d(k, end_ℓ(c)) <= B_ℓ} z_c``;
- a zero-reward end node has no outgoing arcs (so ``y_k = t_k``): on a metric closure
  passing through it is never needed;
- subtours are excluded by GSECs ``x(δ⁻(S)) >= y_k`` (S ∌ 0, k ∈ S), added by a cut loop.

Objective: ``Σ_ℓ (r_0^ℓ + Σ_k r_k^ℓ y_k)`` = S^uav + S^ugv collected.

**Several vehicles on one layer** (k UAVs, vehicle-indexed): ``groups`` marks layer data
given several times as copies of one layer, one path model per vehicle with its own arcs,
visits, budget row and GSECs, all ending at the chosen candidate's node. The copies share
the layer's rewards: ``Σ_v y^v_k <= 1 + (m-1)·t_k(z)`` (a node is visited by one vehicle,
the chosen end by all m), merged with the reach test into the team reach row
``Σ_v y^v_k <= (m-1)·t_k(z) + Σ_{c: d(0,k) + d(k,end(c)) <= B} z_c`` when some candidate's
end leaves no room for ``k`` (valid: with ``c`` chosen, either ``k`` is its end, both sides
``m``, or at most one vehicle visits ``k`` and only when ``c`` reaches it; stronger than the
per-vehicle reach rows on fractional points, two half visits against half a reaching ``z``),
the start's reward counts once, the end's reward once (the
objective takes ``(m-1)·r_end(c)`` off ``z_c``), and the symmetry between identical vehicles
is cut as in ``team_gsec``: a vehicle visits a node only if the one before it visits a lower
one, ``w^{v+1}_p <= Σ_{q<p} w^v_q`` with ``w^v_p = y^v_p - t_p(z)`` (interior visits).

Nodes and arcs that no feasible path can use are dropped first:
``d(0, i) + d(i, j) + min_e d(j, e) > B`` with ``e`` ranging over the layer's possible end
nodes.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from eace_opt.formulations.model import MILPModel, RowBuilder
from eace_opt.tolerance import budget_slack

__all__ = ["JointLayer", "LayerData", "build_coupled_joint", "decode_layer_path", "gsec_rows"]


@dataclass(frozen=True)
class LayerData:
    """One layer's closure for the joint model (pure data).

    ``dist`` (q, q) distances between closure nodes, node 0 the start; ``rewards`` (q,);
    ``budget``; ``ends[c]`` the closure node where the layer's path ends if candidate ``c``
    is chosen (0 = back at the start, a closed tour).
    """

    name: str
    dist: np.ndarray
    rewards: np.ndarray
    budget: float
    ends: Sequence[int]


@dataclass(frozen=True)
class JointLayer:
    """Index maps of one layer inside the joint model.

    ``nodes[p]`` is the closure node of model node ``p`` (model node 0 the start; the last
    one the start copy when ``has_copy``); arcs ``tails[a] -> heads[a]`` are variables
    ``arc0 + a``; the visit variable of model node ``p`` (``1 <= p``, not the copy) is
    ``y_var[p]`` (-1 elsewhere).
    """

    name: str
    nodes: np.ndarray
    tails: np.ndarray
    heads: np.ndarray
    arc0: int
    y_var: np.ndarray
    has_copy: bool
    end_of: np.ndarray

    @property
    def num_nodes(self) -> int:
        """Number of model nodes (copy included)."""
        return int(self.nodes.size)

    @property
    def copy(self) -> int | None:
        """Model index of the start copy, or None."""
        return self.num_nodes - 1 if self.has_copy else None

    @property
    def arc_vars(self) -> np.ndarray:
        """Variable indices of the arcs."""
        return self.arc0 + np.arange(self.tails.size)


def build_coupled_joint(
    layers: Sequence[LayerData], num_candidates: int, *, groups: Sequence[int] | None = None
) -> tuple[MILPModel, list[JointLayer], np.ndarray]:
    """The joint model, the per-layer index maps and the variable indices of ``z``.

    ``groups[i]`` names the layer that ``layers[i]`` is a vehicle copy of (default: every
    entry its own layer); copies of one layer must be the same data (module docstring).
    """
    if num_candidates < 1:
        raise ValueError("the joint model needs at least one feasible candidate")
    groups = list(range(len(layers))) if groups is None else list(groups)
    if len(groups) != len(layers):
        raise ValueError("groups needs one entry per layer")
    prepared = [_prepare(layer) for layer in layers]
    nv = 0
    maps: list[JointLayer] = []
    for layer, (nodes, tails, heads, has_copy, end_of) in zip(layers, prepared, strict=True):
        arc0 = nv
        nv += tails.size
        y_var = np.full(nodes.size, -1, dtype=np.int64)
        interior = np.arange(1, nodes.size - (1 if has_copy else 0))
        y_var[interior] = nv + np.arange(interior.size)
        nv += interior.size
        maps.append(JointLayer(layer.name, nodes, tails, heads, arc0, y_var, has_copy, end_of))
    z = nv + np.arange(num_candidates)
    nv += num_candidates
    rows = RowBuilder(nv)
    c = np.zeros(nv)
    offset = 0.0
    names = [""] * nv
    rows.add(z, 1.0, 1.0, 1.0)
    seen_groups: set[int] = set()
    for layer, jl, group in zip(layers, maps, groups, strict=True):
        dist = _model_dist(layer.dist, jl.nodes, jl.has_copy)
        arcs = jl.arc_vars
        q = jl.num_nodes
        out_of = [arcs[jl.tails == p] for p in range(q)]
        in_of = [arcs[jl.heads == p] for p in range(q)]
        rows.add(out_of[0], 1.0, 1.0, 1.0)
        for p in range(1, q):
            ends_here = z[jl.end_of == p]
            if jl.y_var[p] < 0:
                rows.add(
                    np.append(in_of[p], ends_here),
                    [1.0] * in_of[p].size + [-1.0] * ends_here.size,
                    0.0,
                    0.0,
                )
                continue
            y = jl.y_var[p]
            rows.add(np.append(in_of[p], y), [1.0] * in_of[p].size + [-1.0], 0.0, 0.0)
            cols = np.concatenate([out_of[p], [y], ends_here])
            vals = [1.0] * out_of[p].size + [-1.0] + [1.0] * ends_here.size
            rows.add(cols, vals, 0.0, 0.0)
        rows.add(arcs, dist[jl.tails, jl.heads], -np.inf, layer.budget)
        pair = {(int(i), int(j)): int(a) for i, j, a in zip(jl.tails, jl.heads, arcs, strict=True)}
        for (i, j), a in pair.items():
            if i < j and (j, i) in pair and jl.y_var[i] >= 0 and jl.y_var[j] >= 0:
                b = pair[(j, i)]
                rows.add([a, b, jl.y_var[i]], [1.0, 1.0, -1.0], -np.inf, 0.0)
                rows.add([a, b, jl.y_var[j]], [1.0, 1.0, -1.0], -np.inf, 0.0)
        _reach_rows(rows, layer, jl, dist, z)
        rewards = np.asarray(layer.rewards, dtype=float)
        if group not in seen_groups:
            offset += float(rewards[0])
        seen_groups.add(group)
        for p in range(1, q):
            if jl.y_var[p] >= 0:
                c[jl.y_var[p]] = rewards[jl.nodes[p]]
                names[jl.y_var[p]] = f"y_{jl.name}[{jl.nodes[p]}]"
        for i, j, a in zip(jl.tails, jl.heads, arcs, strict=True):
            names[a] = (
                f"x_{jl.name}[{jl.nodes[i]},{'s*' if jl.has_copy and j == q - 1 else jl.nodes[j]}]"
            )
    for k, v in enumerate(z):
        names[v] = f"z[{k}]"
    _vehicle_rows(rows, c, layers, maps, groups, z)
    model = MILPModel(
        c,
        rows.matrix(),
        np.array(rows.lb),
        np.array(rows.ub),
        np.zeros(nv),
        np.ones(nv),
        np.ones(nv),
        names,
        offset,
        {"formulation": "coupled-joint", "num_candidates": num_candidates},
    )
    return model, maps, z


def _vehicle_rows(
    rows: RowBuilder,
    c: np.ndarray,
    layers: Sequence[LayerData],
    maps: Sequence[JointLayer],
    groups: Sequence[int],
    z: np.ndarray,
) -> None:
    """Shared visits, the end's reward counted once and the reward order of the vehicle
    copies of each layer given several times (no-op for one vehicle per layer)."""
    for group in dict.fromkeys(groups):
        members = [i for i, g in enumerate(groups) if g == group]
        m = len(members)
        if m < 2:
            continue
        layer = layers[members[0]]
        rewards = np.asarray(layer.rewards, dtype=float)
        ends = np.asarray(layer.ends, dtype=int)
        for cand, e in enumerate(ends):
            if e != 0:
                c[z[cand]] -= (m - 1) * rewards[e]
        first = maps[members[0]]
        reach = _reach_table(layer, first, _model_dist(layer.dist, first.nodes, first.has_copy))
        for p in range(1, first.num_nodes - (1 if first.has_copy else 0)):
            cols = [int(maps[i].y_var[p]) for i in members]
            coef = dict.fromkeys(cols, 1.0)
            for col in z[first.end_of == p]:
                coef[int(col)] = -(m - 1.0)
            if reach[p].all():
                rows.add(list(coef), list(coef.values()), -np.inf, 1.0)
                continue
            for col in z[reach[p]]:
                coef[int(col)] = coef.get(int(col), 0.0) - 1.0
            rows.add(list(coef), list(coef.values()), -np.inf, 0.0)
        for a, b in itertools.pairwise(members):
            _lowest_node_rows(rows, maps[a], maps[b], z)


def _lowest_node_rows(rows: RowBuilder, ja: JointLayer, jb: JointLayer, z: np.ndarray) -> None:
    """Vehicle ``b`` visits model node ``p`` as an interior node only if vehicle ``a`` (the one
    before it) visits a lower one: ``w^b_p <= Σ_{q<p} w^a_q`` with ``w^v_p = y^v_p - t_p(z)``
    (the chosen end is every vehicle's, not an interior visit). Every solution has exactly
    one order of its routes by lowest interior node (empty routes last), so none is lost."""
    free = np.flatnonzero(ja.y_var >= 0)
    for k, p in enumerate(free):
        coef: dict[int, float] = {int(jb.y_var[p]): 1.0}
        for c in np.flatnonzero(ja.end_of == p):
            coef[int(z[c])] = coef.get(int(z[c]), 0.0) - 1.0
        for q in free[:k]:
            coef[int(ja.y_var[q])] = coef.get(int(ja.y_var[q]), 0.0) - 1.0
            for c in np.flatnonzero(ja.end_of == q):
                coef[int(z[c])] = coef.get(int(z[c]), 0.0) + 1.0
        cols = [col for col, v in coef.items() if v != 0.0]
        rows.add(cols, [coef[col] for col in cols], -np.inf, 0.0)


def gsec_rows(
    jl: JointLayer, num_vars: int, cuts: Sequence[tuple[Sequence[int], int]]
) -> tuple[sp.csr_array, np.ndarray, np.ndarray]:
    """Rows ``x(δ⁻(S)) - y_k >= 0`` for cuts ``(S, k)`` given as model node sets of ``jl``."""
    rows = RowBuilder(num_vars)
    for s_nodes, k in cuts:
        inside = np.zeros(jl.num_nodes, dtype=bool)
        inside[np.asarray(list(s_nodes), dtype=int)] = True
        entering = jl.arc_vars[~inside[jl.tails] & inside[jl.heads]]
        rows.add(np.append(entering, jl.y_var[k]), [1.0] * entering.size + [-1.0], 0.0, np.inf)
    return rows.matrix(), np.array(rows.lb), np.array(rows.ub)


def decode_layer_path(jl: JointLayer, x: np.ndarray) -> list[int]:
    """Closure nodes of the layer's path: follow chosen arcs from the start (cycles ignored).

    A closed tour ends with closure node 0 again (the copy maps back to the start).
    """
    vals = np.asarray(x)[jl.arc_vars]
    chosen = np.flatnonzero(vals > 0.5)
    nxt = {int(jl.tails[a]): int(jl.heads[a]) for a in chosen}
    path = [0]
    while path[-1] in nxt and len(path) <= jl.num_nodes:
        path.append(nxt[path[-1]])
    return [int(jl.nodes[p]) for p in path]


def _reach_rows(
    rows: RowBuilder, layer: LayerData, jl: JointLayer, dist: np.ndarray, z: np.ndarray
) -> None:
    """``y_k <= Σ z_c`` over the candidates whose end leaves room for a detour through ``k``.

    Node ``k`` can lie on the path to end ``e`` only if ``d(0, k) + d(k, e) <= B``; when that
    fails for some candidates the row is added (it is the strongest link between z and y).
    """
    ok = _reach_table(layer, jl, dist)
    for p in range(1, jl.num_nodes):
        if jl.y_var[p] < 0 or ok[p].all():
            continue
        cols = np.append(z[ok[p]], jl.y_var[p])
        rows.add(cols, [-1.0] * int(ok[p].sum()) + [1.0], -np.inf, 0.0)


def _reach_table(layer: LayerData, jl: JointLayer, dist: np.ndarray) -> np.ndarray:
    """``ok[p, c]``: model node ``p`` fits on a path from the start to candidate ``c``'s end,
    ``d(0, p) + d(p, e_c) <= B`` (``dist``: the layer's model distances)."""
    return dist[0][:, None] + dist[:, jl.end_of] <= budget_slack(layer.budget)


def _prepare(layer: LayerData) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool, np.ndarray]:
    dist = np.asarray(layer.dist, dtype=float)
    ends = np.asarray(layer.ends, dtype=int)
    slack = budget_slack(layer.budget)
    g = dist[0]
    end_set = np.unique(ends)
    h = dist[:, end_set].min(axis=1)
    keep = g + h <= slack
    keep[0] = True
    keep[end_set] = True
    has_copy = bool(np.any(ends == 0))
    nodes = np.flatnonzero(keep)
    nodes = np.concatenate([[0], nodes[nodes != 0]])
    model_of = {int(u): p for p, u in enumerate(nodes)}
    full = nodes if not has_copy else np.append(nodes, 0)
    m = full.size
    md = _model_dist(dist, full, has_copy)
    gm = md[0]
    hm = np.array([0.0 if (has_copy and p == m - 1) else h[full[p]] for p in range(m)])
    ii, jj = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
    ok = (ii != jj) & (jj != 0)
    if has_copy:
        ok &= ii != m - 1
    ok &= gm[ii] + md + hm[jj] <= slack
    rewards = np.asarray(layer.rewards, dtype=float)
    dead_end = np.array([p > 0 and p < nodes.size and rewards[full[p]] <= 0 for p in range(m)])
    ok &= ~dead_end[ii]
    end_of = np.array([m - 1 if e == 0 else model_of[int(e)] for e in ends], dtype=int)
    return full, ii[ok].ravel(), jj[ok].ravel(), has_copy, end_of


def _model_dist(dist: np.ndarray, nodes: np.ndarray, has_copy: bool) -> np.ndarray:
    """Distances between model nodes (the copy is the start: same row and column)."""
    return np.asarray(dist, dtype=float)[np.ix_(nodes, nodes)]
