"""Shortest paths and small OP closures on one roadmap layer.

Algorithm 2 needs, per tour, one single-source Dijkstra per layer from the release node and
then one OP per layer. Building the OP with :meth:`OPInstance.from_roadmap` would put every
rewarded node of the layer in the closure; here the closure keeps only the rewarded nodes
``k`` with ``d(s, k) + d(k, t) <= budget`` — the only ones any feasible route can visit — so
the OP stays small on a large roadmap and its optimum is unchanged. Shortest paths run on a
CSR copy of the layer with ``scipy.sparse.csgraph.dijkstra``; roadmap paths are rebuilt from
the predecessor matrix only for the closure pairs a route uses.
"""

from __future__ import annotations

import itertools
from collections.abc import Hashable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from eace_opt.instance import OPInstance, Roadmap, roadmap_coords
from eace_opt.tolerance import budget_slack

__all__ = ["LayerGraph", "MultiEndClosure"]

LENGTH = "length"
REWARD = "reward"


@dataclass(frozen=True, eq=False)
class LayerGraph:
    """One layer as arrays: node ids, their index, rewards, positions and a symmetric CSR."""

    graph: nx.Graph
    ids: tuple[Hashable, ...]
    index: Mapping[Hashable, int]
    rewards: np.ndarray
    csr: sp.csr_array
    node_rewards: Mapping[Hashable, float]

    @classmethod
    def from_graph(cls, graph: nx.Graph) -> LayerGraph:
        """Convert a layer graph (node attr ``reward``, edge attr ``length``)."""
        ids = tuple(graph.nodes)
        index = {u: i for i, u in enumerate(ids)}
        node_rewards = {u: float(d.get(REWARD, 0.0)) for u, d in graph.nodes(data=True)}
        rewards = np.fromiter((node_rewards[u] for u in ids), dtype=float, count=len(ids))
        m = graph.number_of_edges()
        rows = np.empty(m, dtype=np.int64)
        cols = np.empty(m, dtype=np.int64)
        vals = np.empty(m, dtype=float)
        k = 0
        for u, v, w in graph.edges(data=LENGTH):
            if u == v:
                continue
            rows[k], cols[k], vals[k] = index[u], index[v], float(w)
            k += 1
        n = len(ids)
        r, c, x = rows[:k], cols[:k], vals[:k]
        csr = sp.csr_array(
            (np.concatenate([x, x]), (np.concatenate([r, c]), np.concatenate([c, r]))),
            shape=(n, n),
        )
        csr.sum_duplicates()
        return cls(graph, ids, index, rewards, csr, node_rewards)

    @property
    def num_nodes(self) -> int:
        """Number of nodes of the layer."""
        return len(self.ids)

    def dijkstra(self, sources: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
        """Distances and predecessors, shape ``(len(sources), n)``, from node indices."""
        if self.num_nodes == 0 or not len(sources):
            return np.zeros((0, self.num_nodes)), np.zeros((0, self.num_nodes), dtype=np.int32)
        d, p = dijkstra(
            self.csr,
            directed=False,
            indices=np.asarray(sources, dtype=np.int64),
            return_predecessors=True,
        )
        return np.atleast_2d(d), np.atleast_2d(p)

    def path(self, pred_row: np.ndarray, source: int, target: int) -> tuple[Hashable, ...]:
        """Node ids of the shortest path ``source -> target`` read from a predecessor row."""
        out = [target]
        while out[-1] != source:
            prev = int(pred_row[out[-1]])
            if prev < 0:
                raise ValueError(f"{self.ids[target]!r} is not reachable from {self.ids[source]!r}")
            out.append(prev)
        return tuple(self.ids[i] for i in reversed(out))

    def op_instance(
        self,
        start: int,
        end: int,
        budget: float,
        *,
        d_start: np.ndarray | None = None,
        name: str = "layer",
    ) -> OPInstance:
        """The pruned closure OP ``start -> end`` within ``budget`` (node indices of the layer).

        ``d_start`` (distances from ``start``) saves one Dijkstra when the caller has it. The
        caller guarantees ``d(start, end) <= budget`` (else the instance is trivially infeasible).
        """
        if d_start is None:
            d_start = self.dijkstra([start])[0][0]
        d_end = d_start if end == start else self.dijkstra([end])[0][0]
        reach = (self.rewards > 0) & (d_start + d_end <= budget_slack(budget))
        reach[[start, end]] = False
        closure = [start] if end == start else [start, end]
        closure += np.flatnonzero(reach).tolist()
        dist, pred = self.dijkstra(closure)
        sub = dist[:, closure]
        sub = np.minimum(sub, sub.T)
        np.fill_diagonal(sub, 0.0)
        ids = tuple(self.ids[i] for i in closure)
        paths = _LazyPaths(self, closure, pred)
        coords = roadmap_coords(self.graph, ids)
        return OPInstance(
            rewards=self.rewards[closure],
            dist=sub,
            start=0,
            end=0 if end == start else 1,
            budget=budget,
            name=name,
            coords=coords,
            node_ids=ids,
            roadmap=Roadmap(self.graph, ids, paths, self.node_rewards, LENGTH),
            metadata={"format": "roadmap", "closure": "pruned"},
        )


class _LazyPaths(Mapping[tuple[int, int], tuple[Hashable, ...]]):
    """``(i, j) -> roadmap path`` between closure nodes, rebuilt from predecessors on demand."""

    def __init__(self, layer: LayerGraph, closure: Sequence[int], pred: np.ndarray) -> None:
        self._layer = layer
        self._closure = list(closure)
        self._pred = pred
        self._cache: dict[tuple[int, int], tuple[Hashable, ...]] = {}

    def __getitem__(self, key: tuple[int, int]) -> tuple[Hashable, ...]:
        i, j = int(key[0]), int(key[1])
        if (i, j) not in self._cache:
            n = len(self._closure)
            if not (0 <= i < n and 0 <= j < n):
                raise KeyError(key)
            a, b = self._closure[i], self._closure[j]
            self._cache[(i, j)] = self._layer.path(self._pred[i], a, b)
        return self._cache[(i, j)]

    def __iter__(self) -> Iterator[tuple[int, int]]:
        n = len(self._closure)
        return ((i, j) for i in range(n) for j in range(n))

    def __len__(self) -> int:
        return len(self._closure) ** 2


@dataclass(frozen=True)
class MultiEndClosure:
    """A closure with several possible end nodes (the joint model's layer data).

    ``closure[0]`` is the start, then the distinct ends other than the start, then every
    rewarded node ``k`` with ``d(s, k) + min_e d(k, e) <= budget``. ``dist`` holds the
    distances between closure nodes, ``pred`` the predecessor rows of each closure node.
    """

    layer: LayerGraph
    closure: list[int]
    dist: np.ndarray
    pred: np.ndarray

    @classmethod
    def build(
        cls, layer: LayerGraph, start: int, ends: Sequence[int], budget: float, d_start: np.ndarray
    ) -> MultiEndClosure:
        """Closure of ``layer`` for paths from ``start`` to any of ``ends`` within ``budget``."""
        distinct = list(dict.fromkeys(int(e) for e in ends))
        d_end, _ = layer.dijkstra(distinct)
        reach = (layer.rewards > 0) & (d_start + d_end.min(axis=0) <= budget_slack(budget))
        reach[[start, *distinct]] = False
        closure = [start] + [e for e in distinct if e != start] + np.flatnonzero(reach).tolist()
        dist, pred = layer.dijkstra(closure)
        sub = dist[:, closure]
        sub = np.minimum(sub, sub.T)
        np.fill_diagonal(sub, 0.0)
        return cls(layer, closure, sub, pred)

    def position(self, node: int) -> int:
        """Closure position of layer node index ``node``."""
        return self.closure.index(node)

    def op_instance(self, end: int, budget: float, *, name: str = "layer") -> OPInstance:
        """The pruned closure OP ``start -> end`` (layer index), read from this closure's
        distances: the same nodes and distances as :meth:`LayerGraph.op_instance` builds
        with its own Dijkstra runs."""
        lg, e = self.layer, self.position(end)
        nodes = np.asarray(self.closure)
        inside = (self.dist[0] + self.dist[e] <= budget_slack(budget)) & (lg.rewards[nodes] > 0)
        inside[[0, e]] = False
        rest = np.flatnonzero(inside)
        pos = [0] if e == 0 else [0, e]
        pos += rest[np.argsort(nodes[rest], kind="stable")].tolist()
        layer_nodes = nodes[pos].tolist()
        ids = tuple(lg.ids[k] for k in layer_nodes)
        paths = _LazyPaths(lg, layer_nodes, self.pred[pos])
        return OPInstance(
            rewards=lg.rewards[layer_nodes],
            dist=self.dist[np.ix_(pos, pos)],
            start=0,
            end=0 if e == 0 else 1,
            budget=budget,
            name=name,
            coords=roadmap_coords(lg.graph, ids),
            node_ids=ids,
            roadmap=Roadmap(lg.graph, ids, paths, lg.node_rewards, LENGTH),
            metadata={"format": "roadmap", "closure": "pruned"},
        )

    def expand(self, route: Sequence[int]) -> tuple[Hashable, ...]:
        """Roadmap walk (node ids) of a route given as closure positions."""
        walk: list[Hashable] = [self.layer.ids[self.closure[route[0]]]]
        for a, b in itertools.pairwise(route):
            walk.extend(self.layer.path(self.pred[a], self.closure[a], self.closure[b])[1:])
        return tuple(walk)
