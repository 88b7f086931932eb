"""The orienteering instance: immutable, validated data that every solver reads.

An :class:`OPInstance` holds ``n`` nodes with rewards, an ``n × n`` distance matrix, a start,
an end and a distance budget. A route is a sequence of node indices from ``start`` to
``end``; each node's reward counts once. When ``start == end`` the route is a closed tour
written with the depot at both ends (``(s, a, b, s)``); the trivial tour is ``(s,)``.

**Distances that break the triangle inequality.** ``dist`` is taken as given: a route is a
sequence of distinct nodes joined by the edges of ``dist`` (the classical OP, as OPLib defines
it), whether or not ``dist`` is metric. Rounded TSPLIB distances (``EUC_2D`` and the others)
and explicit matrices often are not (most OPLib files have a pair ``i, j`` with a shorter
detour ``i -> k -> j``). No part of the toolkit assumes the
triangle inequality: wherever a lower bound on the length between two nodes is needed (the
infeasibility test, reachability pruning of the formulations, the validator's check of an
``infeasible`` claim), it is the shortest-path distance ``d*`` over the edges of ``dist``
(:attr:`OPInstance.from_start`, :attr:`OPInstance.to_end`, :attr:`OPInstance.shortest`),
never ``dist`` itself. An instance has a route exactly when ``d*(start, end) <= budget``: a
shortest path is a route. On a metric ``dist``, ``d*`` equals ``dist``.

**Several vehicles (the team orienteering problem).** ``vehicles`` (``m``, default 1) vehicles
each drive one route from ``start`` to ``end`` within the same ``budget`` (a per-vehicle
limit, as in Chao, Golden & Wasil 1996); a node's reward counts once, for the one vehicle that
visits it. At ``m = 1`` the instance is the single-vehicle OP, exactly as before.

Instances built from a roadmap graph (:meth:`OPInstance.from_roadmap`) keep the graph: the
solvers work on the metric closure of the reward nodes plus start and end, and
:meth:`OPInstance.expand` maps a closure route back to a walk on roadmap node ids along
shortest paths. The walk may pass a node more than once; its objective counts every
distinct rewarded node it passes (see :meth:`OPInstance.walk_objective`).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from eace_opt.errors import InfeasibleInstanceError, InvalidInstanceError
from eace_opt.tolerance import fits_budget

if TYPE_CHECKING:  # imported where used: networkx and csgraph add about 1 s to start-up
    import networkx as nx

__all__ = ["OPInstance", "Roadmap", "euclidean_matrix", "roadmap_coords"]


def euclidean_matrix(coords: np.ndarray) -> np.ndarray:
    """Real-valued Euclidean distance matrix of points given as rows of ``coords``."""
    pts = np.asarray(coords, dtype=float)
    diff = pts[:, None, :] - pts[None, :, :]
    return np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))


def _readonly(a: np.ndarray) -> np.ndarray:
    """A read-only copy of ``a``, or ``a`` itself when it is already a read-only array that owns
    its data (a reader's fresh matrix: copying 437 MB for pla7397 took half a second)."""
    if isinstance(a, np.ndarray) and a.flags.owndata and not a.flags.writeable:
        return a
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Roadmap:
    """A roadmap graph behind an instance, with the closure node of each instance index.

    ``closure_nodes[i]`` is the roadmap node id of instance node ``i``; ``paths[(i, j)]`` the
    shortest roadmap path (node ids, both ends included) between closure nodes ``i`` and ``j``.
    """

    graph: nx.Graph
    closure_nodes: tuple[Hashable, ...]
    paths: Mapping[tuple[int, int], tuple[Hashable, ...]]
    node_rewards: Mapping[Hashable, float]
    weight: str = "weight"

    def edge_length(self, u: Hashable, v: Hashable) -> float:
        """Length of roadmap edge ``(u, v)``; raises ``KeyError`` when there is no such edge."""
        data = self.graph.edges[u, v]
        return float(data.get(self.weight, 1.0))


@dataclass(frozen=True, eq=False)
class OPInstance:
    """An orienteering problem: maximise collected reward on a start→end path within a budget.

    ``dist`` need not satisfy the triangle inequality: routes use its edges as given, and
    every lower bound on a distance uses the shortest-path distances ``d*`` (see the module
    docstring).

    Parameters
    ----------
    rewards
        Non-negative finite reward of each node, shape ``(n,)``; their sum must be finite.
    dist
        Non-negative finite distances, shape ``(n, n)``, zero diagonal; not necessarily
        metric.
    start, end
        Node indices; equal for a closed tour.
    budget
        Maximum route length (same unit as ``dist``), ``>= 0``; per vehicle.
    vehicles
        Number of vehicles ``m >= 1``, each with its own route and ``budget`` (1: the OP).
    name
        A label used in tables and file names.
    coords
        Optional coordinates, shape ``(n, 2)`` or ``(n, 3)``, for plots and writers.
    node_ids
        Optional external id of each node (OPLib ids, roadmap ids), used in outputs.
    roadmap
        The roadmap behind a closure instance, or ``None``.
    metadata
        Free-form facts about the source (format, distance convention, generator seed).
    """

    rewards: np.ndarray
    dist: np.ndarray
    start: int
    end: int
    budget: float
    name: str = "instance"
    vehicles: int = 1
    coords: np.ndarray | None = None
    node_ids: tuple[Hashable, ...] | None = None
    roadmap: Roadmap | None = None
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        try:
            rewards = np.asarray(self.rewards, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInstanceError("must be numbers", field="rewards") from exc
        try:
            dist = np.asarray(self.dist, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInstanceError("must be numbers", field="dist") from exc
        if rewards.ndim != 1 or rewards.size == 0:
            raise InvalidInstanceError(
                f"expected a non-empty 1-D array, got shape {rewards.shape}", field="rewards"
            )
        n = rewards.size
        if dist.shape != (n, n):
            raise InvalidInstanceError(
                f"expected shape ({n}, {n}) to match {n} rewards, got {dist.shape}", field="dist"
            )
        bad = np.flatnonzero(~np.isfinite(rewards) | (rewards < 0))
        if bad.size:
            raise InvalidInstanceError(
                f"node {bad[0]} has reward {rewards[bad[0]]}; rewards must be finite and >= 0",
                field="rewards",
            )
        with np.errstate(over="ignore"):
            total = float(rewards.sum())
        if not np.isfinite(total):
            raise InvalidInstanceError("sum of rewards overflows", field="rewards")
        if dist.size and not (dist.min() >= 0 and np.isfinite(dist.max())):
            i, j = np.argwhere(~np.isfinite(dist) | (dist < 0))[0]
            raise InvalidInstanceError(
                f"d({i}, {j}) = {dist[i, j]}; distances must be finite and >= 0", field="dist"
            )
        for label, idx in (("start", self.start), ("end", self.end)):
            if isinstance(idx, bool) or not isinstance(idx, int | np.integer):
                raise InvalidInstanceError(f"must be an integer index, got {idx!r}", field=label)
            if not 0 <= int(idx) < n:
                raise InvalidInstanceError(f"{idx} is out of range 0..{n - 1}", field=label)
        budget = float(self.budget)
        if not np.isfinite(budget) or budget < 0:
            raise InvalidInstanceError(f"{self.budget} must be finite and >= 0", field="budget")
        m = self.vehicles
        if isinstance(m, bool) or not isinstance(m, int | np.integer) or int(m) < 1:
            raise InvalidInstanceError(f"must be an integer >= 1, got {m!r}", field="vehicles")
        object.__setattr__(self, "vehicles", int(m))
        if self.vehicles > 1 and self.roadmap is not None:
            raise InvalidInstanceError(
                "roadmap instances have one vehicle; several vehicles need a matrix or "
                "coordinate instance",
                field="vehicles",
            )
        object.__setattr__(self, "rewards", _readonly(rewards))
        object.__setattr__(self, "dist", _readonly(dist))
        object.__setattr__(self, "start", int(self.start))
        object.__setattr__(self, "end", int(self.end))
        object.__setattr__(self, "budget", budget)
        if self.coords is not None:
            coords = np.asarray(self.coords, dtype=float)
            if coords.ndim != 2 or coords.shape[0] != n or coords.shape[1] not in (2, 3):
                raise InvalidInstanceError(
                    f"expected shape ({n}, 2) or ({n}, 3), got {coords.shape}", field="coords"
                )
            object.__setattr__(self, "coords", _readonly(coords))
        if self.node_ids is not None:
            ids = tuple(self.node_ids)
            if len(ids) != n:
                raise InvalidInstanceError(f"expected {n} ids, got {len(ids)}", field="node_ids")
            if len(set(ids)) != n:
                raise InvalidInstanceError("ids must be unique", field="node_ids")
            object.__setattr__(self, "node_ids", ids)
        object.__setattr__(self, "metadata", dict(self.metadata))

    def __getstate__(self) -> dict[str, Any]:
        """The fields only: cached shortest paths are recomputed on demand after unpickling."""
        return {k: v for k, v in self.__dict__.items() if k not in _CACHED}

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore a pickled instance with its arrays read-only again (pickle drops the flag)."""
        self.__dict__.update(state)
        for name in ("rewards", "dist", "coords"):
            arr = state.get(name)
            if isinstance(arr, np.ndarray):
                arr.setflags(write=False)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_coords(
        cls,
        coords: Sequence[Sequence[float]] | np.ndarray,
        rewards: Sequence[float] | np.ndarray,
        *,
        start: int = 0,
        end: int | None = None,
        budget: float,
        name: str = "instance",
        **kwargs: Any,
    ) -> OPInstance:
        """Build an instance with real-valued Euclidean distances between ``coords``."""
        pts = np.asarray(coords, dtype=float)
        if pts.ndim != 2 or pts.shape[1] not in (2, 3):
            raise InvalidInstanceError(
                f"expected (n, 2) or (n, 3), got {pts.shape}", field="coords"
            )
        if not np.all(np.isfinite(pts)):
            raise InvalidInstanceError("coordinates must be finite", field="coords")
        return cls.from_matrix(
            euclidean_matrix(pts), rewards, start=start, end=end, budget=budget, name=name,
            coords=pts, **kwargs,
        )  # fmt: skip

    @classmethod
    def from_matrix(
        cls,
        dist: Sequence[Sequence[float]] | np.ndarray,
        rewards: Sequence[float] | np.ndarray,
        *,
        start: int = 0,
        end: int | None = None,
        budget: float,
        name: str = "instance",
        **kwargs: Any,
    ) -> OPInstance:
        """Build an instance from an explicit distance matrix."""
        return cls(
            rewards=np.asarray(rewards, dtype=float),
            dist=np.asarray(dist, dtype=float),
            start=start,
            end=start if end is None else end,
            budget=budget,
            name=name,
            **kwargs,
        )

    @classmethod
    def from_roadmap(
        cls,
        graph: nx.Graph,
        rewards: Mapping[Hashable, float] | str = "reward",
        *,
        start: Hashable,
        end: Hashable | None = None,
        budget: float,
        weight: str = "weight",
        name: str = "roadmap",
        metadata: Mapping[str, Any] | None = None,
    ) -> OPInstance:
        """Build the metric-closure instance of a roadmap graph.

        ``rewards`` maps roadmap node ids to rewards, or names a node attribute. Closure nodes
        are ``start``, ``end`` and every node with a positive reward reachable from ``start``
        (nodes not reachable cannot be visited by any route). Edge lengths come from the
        ``weight`` attribute. Raises :class:`InvalidInstanceError` when ``start`` or ``end``
        is not in the graph or a length or reward is invalid, and
        :class:`InfeasibleInstanceError` when ``end`` cannot be reached from ``start``: no
        route exists, and an instance with an infinite ``d(start, end)`` cannot be built.
        """
        end = start if end is None else end
        for label, node in (("start", start), ("end", end)):
            if node not in graph:
                raise InvalidInstanceError(f"node {node!r} is not in the roadmap", field=label)
        if isinstance(rewards, str):
            attr = rewards
            node_rewards = {u: float(d.get(attr, 0.0)) for u, d in graph.nodes(data=True)}
        else:
            node_rewards = {u: float(rewards.get(u, 0.0)) for u in graph.nodes}
        for u, r in node_rewards.items():
            if not np.isfinite(r) or r < 0:
                raise InvalidInstanceError(
                    f"node {u!r} has reward {r}; rewards must be finite and >= 0", field="rewards"
                )
        for u, v, d in graph.edges(data=True):
            w = d.get(weight, 1.0)
            if not np.isfinite(w) or w < 0:
                raise InvalidInstanceError(
                    f"edge ({u!r}, {v!r}) has length {w}; lengths must be finite and >= 0",
                    field=weight,
                )
        import networkx as nx

        lengths, paths = nx.single_source_dijkstra(graph, start, weight=weight)
        if end not in lengths:
            raise InfeasibleInstanceError(
                f"end: start {start!r} and end {end!r} are not connected in the roadmap"
            )
        closure: list[Hashable] = [start]
        if end != start:
            closure.append(end)
        closure += [
            u for u in graph.nodes if u not in (start, end) and node_rewards[u] > 0 and u in lengths
        ]
        index = {u: i for i, u in enumerate(closure)}
        n = len(closure)
        dist = np.zeros((n, n))
        route_paths: dict[tuple[int, int], tuple[Hashable, ...]] = {}
        for i, u in enumerate(closure):
            lu, pu = (
                (lengths, paths)
                if u == start
                else nx.single_source_dijkstra(graph, u, weight=weight)
            )
            for v, j in index.items():
                dist[i, j] = lu[v]
                route_paths[(i, j)] = tuple(pu[v])
        s, t = 0, index[end]
        return cls(
            rewards=np.array([node_rewards[u] for u in closure]),
            dist=dist,
            start=s,
            end=t,
            budget=budget,
            name=name,
            coords=roadmap_coords(graph, closure),
            node_ids=tuple(closure),
            roadmap=Roadmap(graph, tuple(closure), route_paths, node_rewards, weight),
            metadata=dict(metadata or {}, format="roadmap"),
        )

    # ------------------------------------------------------------------ queries
    @property
    def num_nodes(self) -> int:
        """Number of nodes ``n`` (start and end included)."""
        return int(self.rewards.size)

    @property
    def is_team(self) -> bool:
        """True with several vehicles (a team orienteering instance)."""
        return self.vehicles > 1

    @property
    def is_tour(self) -> bool:
        """True when start equals end (a closed tour)."""
        return self.start == self.end

    @property
    def is_trivially_infeasible(self) -> bool:
        """True when no route fits: even the shortest start→end path ``d*(start, end)``
        exceeds the budget (on a non-metric ``dist`` it may be shorter than the direct move)."""
        return not self.fits(self.shortest_start_end)

    @property
    def shortest_start_end(self) -> float:
        """The shortest-path distance ``d*(start, end)`` over the edges of ``dist``."""
        return float(self.from_start[self.end])

    @functools.cached_property
    def _from_start(self) -> tuple[np.ndarray, np.ndarray]:
        lengths, pred = _dijkstra(self.dist, self.start)
        return _readonly(lengths), pred

    @property
    def from_start(self) -> np.ndarray:
        """Shortest-path distances ``d*(start, k)`` to every node ``k`` (read-only)."""
        return self._from_start[0]

    @functools.cached_property
    def to_end(self) -> np.ndarray:
        """Shortest-path distances ``d*(k, end)`` from every node ``k`` (read-only)."""
        return _readonly(_dijkstra(self.dist.T, self.end)[0])

    @functools.cached_property
    def _closure(self) -> tuple[np.ndarray, np.ndarray]:
        from scipy.sparse.csgraph import csgraph_from_dense, floyd_warshall

        edges = csgraph_from_dense(self.dist, null_value=np.inf)
        lengths, pred = floyd_warshall(edges, return_predecessors=True)
        return _readonly(lengths), pred

    @property
    def shortest(self) -> np.ndarray:
        """All-pairs shortest-path distances ``d*`` over the edges of ``dist`` (the metric
        closure, read-only); computed once per instance in ``O(n^3)``, so only the parts that
        need every pair ask for it."""
        return self._closure[0]

    @functools.cached_property
    def is_metric(self) -> bool:
        """Whether ``dist`` satisfies the triangle inequality (within ``1e-9`` relative), that
        is ``d*`` equals ``dist``."""
        return bool(np.all(self.shortest >= self.dist - 1e-9 * np.maximum(1.0, self.dist)))

    def shortest_path(self, i: int, j: int) -> tuple[int, ...]:
        """Nodes of a shortest path from ``i`` to ``j`` over the edges of ``dist`` (both ends
        included, no node twice); the direct move ``(i, j)`` when nothing is shorter."""
        pred = self._from_start[1] if i == self.start else self._closure[1][i]
        if i == j:
            return (i,)
        path = [j]
        while path[-1] != i and pred[path[-1]] >= 0:
            path.append(int(pred[path[-1]]))
        if path[-1] != i:
            return (i, j)
        return tuple(reversed(path))

    def base_route(self) -> tuple[int, ...]:
        """The route heuristics start from: ``(start, end)`` when the direct move fits the
        budget (the trivial tour ``(s, s)`` for tours), else a shortest start→end path."""
        if self.is_tour or self.fits(float(self.dist[self.start, self.end])):
            return (self.start, self.end)
        return self.shortest_path(self.start, self.end)

    def fits(self, length: float) -> bool:
        """Whether ``length`` respects the budget, within the shared :mod:`eace_opt.tolerance`."""
        return fits_budget(length, self.budget)

    def route_length(self, route: Sequence[int]) -> float:
        """Length of a route given as node indices (consecutive pairs summed)."""
        r = np.asarray(route, dtype=int)
        if r.size < 2:
            return 0.0
        return float(self.dist[r[:-1], r[1:]].sum())

    def route_objective(self, route: Sequence[int]) -> float:
        """Reward of the distinct nodes of a route (closure objective, without expansion)."""
        return (
            float(self.rewards[np.unique(np.asarray(route, dtype=int))].sum())
            if len(route)
            else 0.0
        )

    def expand(self, route: Sequence[int]) -> tuple[Hashable, ...]:
        """Roadmap walk (node ids) of a closure route; the route's ids when no roadmap."""
        if self.roadmap is None:
            ids = self.node_ids
            return tuple(ids[i] for i in route) if ids is not None else tuple(int(i) for i in route)
        walk: list[Hashable] = [self.roadmap.closure_nodes[route[0]]] if len(route) else []
        for a, b in itertools.pairwise(route):
            walk.extend(self.roadmap.paths[(int(a), int(b))][1:])
        return tuple(walk)

    def walk_objective(self, walk: Iterable[Hashable]) -> float:
        """Reward of the distinct rewarded roadmap nodes a walk passes."""
        if self.roadmap is None:
            raise InvalidInstanceError("instance has no roadmap", field="roadmap")
        rewards = self.roadmap.node_rewards
        return float(sum(rewards.get(u, 0.0) for u in set(walk)))

    def walk_length(self, walk: Sequence[Hashable]) -> float:
        """Length of a roadmap walk along its edges."""
        if self.roadmap is None:
            raise InvalidInstanceError("instance has no roadmap", field="roadmap")
        return float(sum(self.roadmap.edge_length(u, v) for u, v in itertools.pairwise(walk)))

    def replace(self, **changes: Any) -> OPInstance:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def __repr__(self) -> str:
        kind = "tour" if self.is_tour else "path"
        team = f", vehicles={self.vehicles}" if self.is_team else ""
        return (
            f"OPInstance(name={self.name!r}, n={self.num_nodes}, {kind} "
            f"{self.start}->{self.end}, budget={self.budget:g}{team})"
        )


_CACHED = frozenset({"_from_start", "to_end", "_closure", "is_metric"})
"""Names of the cached properties of :class:`OPInstance` (left out of pickles)."""


def _dijkstra(dist: np.ndarray, source: int) -> tuple[np.ndarray, np.ndarray]:
    """Shortest-path lengths from ``source`` over the dense matrix ``dist`` and each node's
    predecessor (-1 for the source); ``O(n^2)`` time, no copy of ``dist``."""
    n = dist.shape[0]
    lengths = np.full(n, np.inf)
    lengths[source] = 0.0
    pred = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=bool)
    for _ in range(n):
        u = int(np.argmin(np.where(done, np.inf, lengths)))
        done[u] = True
        cand = lengths[u] + dist[u]
        better = ~done & (cand < lengths)
        lengths[better] = cand[better]
        pred[better] = u
    return lengths, pred


def roadmap_coords(graph: nx.Graph, nodes: Sequence[Hashable]) -> np.ndarray | None:
    """The ``pos`` attributes of ``nodes`` as an ``(n, 2)`` or ``(n, 3)`` array; None when a
    node has none or they are not 2-D/3-D points."""
    pos = [graph.nodes[u].get("pos") for u in nodes]
    if any(p is None for p in pos):
        return None
    arr = np.asarray(pos, dtype=float)
    return arr if arr.ndim == 2 and arr.shape[1] in (2, 3) else None
