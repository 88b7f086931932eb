"""Directed arc sets shared by the arc-based formulations (MTZ, flow).

A closed tour (start = end) is modelled as a path from the depot to a copy of it, so every
arc formulation only has to handle open paths. Interior nodes that cannot lie on any feasible
path (``d(s, k) + d(k, t) > budget``) and arcs that cannot (``d(s, i) + d(i, j) + d(j, t) >
budget``) are dropped before the model is built.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eace_opt.instance import OPInstance
from eace_opt.tolerance import budget_slack

__all__ = ["ArcSet", "build_arcs", "decode_arc_path"]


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
    dist = instance.dist[np.ix_(nodes, nodes)]
    q = nodes.size
    src, snk = 0, q - 1
    slack = budget_slack(instance.budget)
    through = dist[src, :] + dist[:, snk]
    keep = np.ones(q, dtype=bool)
    keep[1:-1] = through[1:-1] <= slack
    kept = np.flatnonzero(keep)
    nodes, dist = nodes[kept], dist[np.ix_(kept, kept)]
    q = nodes.size
    src, snk = 0, q - 1
    ii, jj = np.meshgrid(np.arange(q), np.arange(q), indexing="ij")
    ok = (ii != jj) & (ii != snk) & (jj != src)
    ok &= dist[src, ii] + dist + dist[jj, snk] <= slack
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
