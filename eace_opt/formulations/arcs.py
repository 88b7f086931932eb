"""Directed arc sets shared by the arc-based formulations (MTZ, flow).

A closed tour (start = end) is modelled as a path from the depot to a copy of it, so every
arc formulation only has to handle open paths. Interior nodes that cannot lie on any feasible
path (``d*(s, k) + d*(k, t) > budget``) and arcs that cannot (``d*(s, i) + d(i, j) + d*(j, t) >
budget``) are dropped before the model is built; ``d*`` is the shortest-path distance, so the
reductions stay valid when ``d`` breaks the triangle inequality.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eace_opt.formulations.model import RowBuilder
from eace_opt.instance import OPInstance
from eace_opt.tolerance import budget_slack

__all__ = [
    "ArcSet",
    "add_path_rows",
    "arc_names",
    "build_arcs",
    "decode_arc_path",
    "visit_objective",
]


@dataclass(frozen=True)
class ArcSet:
    """Model nodes and arcs of an instance.

    ``nodes[p]`` is the instance index of model node ``p``; model node 0 is the start and
    model node ``len(nodes) - 1`` the end (a copy of the start for tours). ``interior``
    lists the model nodes strictly between them; ``tails``/``heads`` the arcs.
    """

    nodes: np.ndarray
    dist: np.ndarray
    interior: np.ndarray
    tails: np.ndarray
    heads: np.ndarray

    @property
    def source(self) -> int:
        """Model index of the start."""
        return 0

    @property
    def sink(self) -> int:
        """Model index of the end."""
        return int(self.nodes.size - 1)

    @property
    def num_arcs(self) -> int:
        """Number of arcs."""
        return int(self.tails.size)

    @property
    def lengths(self) -> np.ndarray:
        """Length of each arc."""
        return self.dist[self.tails, self.heads]


def build_arcs(instance: OPInstance) -> ArcSet:
    """The reduced arc set of ``instance`` (see the module docstring)."""
    s, t = instance.start, instance.end
    others = [k for k in range(instance.num_nodes) if k not in (s, t)]
    nodes = np.array([s, *others, t], dtype=int)
    slack = budget_slack(instance.budget)
    keep = np.ones(nodes.size, dtype=bool)
    keep[1:-1] = (instance.from_start + instance.to_end)[nodes[1:-1]] <= slack
    nodes = nodes[keep]
    dist = instance.dist[np.ix_(nodes, nodes)]
    ds, dt = instance.from_start[nodes], instance.to_end[nodes]
    q = nodes.size
    src, snk = 0, q - 1
    ii, jj = np.meshgrid(np.arange(q), np.arange(q), indexing="ij")
    ok = (ii != jj) & (ii != snk) & (jj != src)
    ok &= ds[ii] + dist + dt[jj] <= slack
    tails, heads = ii[ok], jj[ok]
    return ArcSet(nodes, dist, np.arange(1, q - 1), tails.ravel(), heads.ravel())


def decode_arc_path(arcs: ArcSet, x_arcs: np.ndarray) -> list[int]:
    """Instance route from arc values: follow the chosen arcs from the source to the sink."""
    chosen = np.flatnonzero(x_arcs > 0.5)
    nxt = {int(arcs.tails[a]): int(arcs.heads[a]) for a in chosen}
    path = [arcs.source]
    while path[-1] != arcs.sink and path[-1] in nxt and len(path) <= arcs.nodes.size:
        path.append(nxt[path[-1]])
    if path[-1] != arcs.sink:
        raise ValueError("chosen arcs do not form a source-sink path")
    return [int(arcs.nodes[p]) for p in path]


def arc_names(arcs: ArcSet, var: str) -> list[str]:
    """Variable names ``var[i,j]`` of the arcs, in arc order, with instance node indices."""
    return [
        f"{var}[{arcs.nodes[i]},{arcs.nodes[j]}]"
        for i, j in zip(arcs.tails, arcs.heads, strict=True)
    ]


def add_path_rows(
    rows: RowBuilder, arcs: ArcSet, y_of: dict[int, int], budget: float
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Add the rows every arc model shares; return the out- and in-arcs of each model node.

    One arc leaves the source and one enters the sink; an interior node ``k`` has one arc out
    and one in exactly when it is visited (``y_k``, column ``y_of[k]``); the arc lengths sum
    to at most ``budget``.
    """
    q = arcs.nodes.size
    out_arcs = [np.flatnonzero(arcs.tails == p) for p in range(q)]
    in_arcs = [np.flatnonzero(arcs.heads == p) for p in range(q)]
    rows.add(out_arcs[arcs.source], 1.0, 1.0, 1.0)
    rows.add(in_arcs[arcs.sink], 1.0, 1.0, 1.0)
    for k in arcs.interior:
        y = y_of[int(k)]
        rows.add(np.append(out_arcs[k], y), np.append(np.ones(out_arcs[k].size), -1.0), 0.0, 0.0)
        rows.add(np.append(in_arcs[k], y), np.append(np.ones(in_arcs[k].size), -1.0), 0.0, 0.0)
    rows.add(np.arange(arcs.num_arcs), arcs.lengths, -np.inf, budget)
    return out_arcs, in_arcs


def visit_objective(
    instance: OPInstance, arcs: ArcSet, y_of: dict[int, int], num_vars: int
) -> tuple[np.ndarray, float]:
    """Objective ``c`` (the reward on each visit variable) and the offset of start and end."""
    c = np.zeros(num_vars)
    rewards = instance.rewards[arcs.nodes]
    for k in arcs.interior:
        c[y_of[int(k)]] = rewards[k]
    offset = float(instance.rewards[instance.start])
    if not instance.is_tour:
        offset += float(instance.rewards[instance.end])
    return c, offset
