"""A seeded generator of orienteering instances, with the OPLib score generations.

Points are placed ``uniform``-ly in a square or ``clustered`` around a few Gaussian centres.
Scores follow the generations of Fischetti et al. (1998) used by OPLib:

* ``gen1``: every node scores 1;
* ``gen2``: node ``i`` (1-based) scores ``1 + (7141 (i - 1) + 73) mod 100`` (pseudo-random);
* ``gen3``: distance-correlated, ``1 + floor(99 d(s, i) / max_j d(s, j))`` (far nodes pay);
* ``random``: independent integers in ``1..100`` drawn from the seeded generator.

On open instances (start != end) the start and end score 0, as in the Tsiligirides and
Chao sets; on tours the depot keeps its generation score except for ``gen3`` (0, as in
OPLib). The budget is ``budget_fraction`` times the length of a good tour through every node
(nearest neighbour + 2-opt; a Hamiltonian start->end path on open instances), rounded up to an
integer with TSPLIB distances (OPLib uses ``ceil(alpha * TSP)`` with ``alpha = 0.5``).
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np

from eace_opt.errors import InvalidInstanceError
from eace_opt.instance import OPInstance, euclidean_matrix
from eace_opt.io.tsplib import coord_distances
from eace_opt.solvers.greedy import two_opt

__all__ = ["LAYOUTS", "SCORES", "generate", "generate_roadmap", "tour_length"]

LAYOUTS = ("uniform", "clustered")
SCORES = ("gen1", "gen2", "gen3", "random")
DISTANCES = ("euclidean", "EUC_2D")


def generate(
    n: int,
    *,
    layout: str = "uniform",
    scores: str = "gen2",
    closed: bool = True,
    budget_fraction: float = 0.5,
    distance: str = "euclidean",
    seed: int = 0,
    side: float = 100.0,
    clusters: int = 3,
    decimals: int | None = None,
    name: str | None = None,
) -> OPInstance:
    """A random instance with ``n`` nodes (start and end included).

    Parameters
    ----------
    n
        Number of nodes, at least 2 (3 for open instances with an interior node).
    layout
        ``"uniform"`` in ``[0, side]^2`` or ``"clustered"`` (``clusters`` Gaussian blobs).
    scores
        ``"gen1"``, ``"gen2"``, ``"gen3"`` or ``"random"`` (see the module docstring).
    closed
        A tour from node 0 (True) or a path from node 0 to node 1 (False).
    budget_fraction
        Budget as a fraction of the tour (path) length through all nodes, in ``(0, 1]``.
    distance
        ``"euclidean"`` (real distances) or ``"EUC_2D"`` (TSPLIB nearest-integer).
    seed
        Seed of the ``numpy.random.default_rng`` generator; same seed, same instance.
    decimals
        Coordinates are rounded to this many decimals (default 0 for EUC_2D, 1 otherwise).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise InvalidInstanceError(f"{n!r} must be an integer >= 2", field="n")
    for label, value, allowed in (
        ("layout", layout, LAYOUTS),
        ("scores", scores, SCORES),
        ("distance", distance, DISTANCES),
    ):
        if value not in allowed:
            raise InvalidInstanceError(f"{value!r} is not one of {', '.join(allowed)}", field=label)
    if not 0 < budget_fraction <= 1:
        raise InvalidInstanceError(f"{budget_fraction} must be in (0, 1]", field="budget_fraction")
    rng = np.random.default_rng(seed)
    coords = _points(rng, n, layout, side, clusters)
    decimals = (0 if distance == "EUC_2D" else 1) if decimals is None else decimals
    coords = np.round(coords, decimals)
    dist = coord_distances(coords, "EUC_2D") if distance == "EUC_2D" else euclidean_matrix(coords)
    start, end = (0, 0) if closed else (0, 1)
    rewards = _scores(rng, dist, scores, start)
    if not closed:
        rewards[[start, end]] = 0.0
    length = tour_length(dist, start, end)
    budget = budget_fraction * length
    budget = float(math.ceil(budget - 1e-9)) if distance == "EUC_2D" else round(budget, 2)
    label = name or (f"{layout}-{scores}-n{n}-{'tour' if closed else 'path'}-s{seed}")
    metadata = {
        "generator": "eace_opt.generate",
        "layout": layout,
        "scores": scores,
        "closed": closed,
        "budget_fraction": budget_fraction,
        "tour_length": length,
        "distance": distance,
        "seed": seed,
    }
    if distance == "EUC_2D":
        metadata["edge_weight_type"] = "EUC_2D"
    return OPInstance(
        rewards=rewards,
        dist=dist,
        start=start,
        end=end,
        budget=budget,
        name=label,
        coords=coords,
        node_ids=tuple(range(1, n + 1)) if distance == "EUC_2D" else None,
        metadata=metadata,
    )


def _points(
    rng: np.random.Generator, n: int, layout: str, side: float, clusters: int
) -> np.ndarray:
    if layout == "uniform":
        return rng.uniform(0.0, side, size=(n, 2))
    k = max(1, min(int(clusters), n))
    centres = rng.uniform(0.15 * side, 0.85 * side, size=(k, 2))
    which = rng.integers(0, k, size=n)
    pts = centres[which] + rng.normal(0.0, 0.07 * side, size=(n, 2))
    return np.clip(pts, 0.0, side)


def _scores(rng: np.random.Generator, dist: np.ndarray, scores: str, start: int) -> np.ndarray:
    n = dist.shape[0]
    ids = np.arange(1, n + 1)
    if scores == "gen1":
        return np.ones(n)
    if scores == "gen2":
        return 1.0 + (7141 * (ids - 1) + 73) % 100
    if scores == "random":
        return rng.integers(1, 101, size=n).astype(float)
    far = float(dist[start].max())
    out = 1.0 + np.floor(99.0 * dist[start] / far) if far > 0 else np.ones(n)
    out[start] = 0.0
    return out


def tour_length(dist: np.ndarray, start: int, end: int) -> float:
    """Length of a nearest-neighbour + 2-opt tour (start = end) or path through all nodes."""
    n = dist.shape[0]
    route = _nearest_neighbour(dist, start, end, n)
    route = two_opt(dist, route)
    return float(dist[route[:-1], route[1:]].sum())


def _nearest_neighbour(dist: np.ndarray, start: int, end: int, n: int) -> list[int]:
    free = np.ones(n, dtype=bool)
    free[[start, end]] = False
    route = [start]
    while free.any():
        cand = np.flatnonzero(free)
        nxt = int(cand[np.argmin(dist[route[-1], cand])])
        route.append(nxt)
        free[nxt] = False
    route.append(end)
    return route


def generate_roadmap(
    n: int,
    *,
    k: int = 4,
    reward_fraction: float = 0.5,
    budget_fraction: float = 0.3,
    closed: bool = False,
    seed: int = 0,
    side: float = 20.0,
    name: str | None = None,
) -> OPInstance:
    """A random roadmap instance: ``n`` points joined to their ``k`` nearest neighbours.

    Edge lengths are the rounded (0.01) Euclidean lengths; about ``reward_fraction`` of the
    nodes carry an integer reward in ``1..10``. The start is node 0 and, on open instances,
    the end is the node farthest from it. The graph is made connected by joining each
    component to its nearest point of the first one. The budget is the start-end distance
    plus ``budget_fraction`` times the total edge length of a minimum spanning tree.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise InvalidInstanceError(f"{n!r} must be an integer >= 2", field="n")
    if not 0 <= reward_fraction <= 1:
        raise InvalidInstanceError(f"{reward_fraction} must be in [0, 1]", field="reward_fraction")
    rng = np.random.default_rng(seed)
    pts = np.round(rng.uniform(0.0, side, size=(n, 2)), 2)
    d = euclidean_matrix(pts)
    g = nx.Graph()
    for u in range(n):
        g.add_node(u, pos=pts[u], reward=0.0)
        for v in np.argsort(d[u])[1 : k + 1]:
            g.add_edge(u, int(v), weight=round(float(d[u, v]), 2))
    comps = [sorted(c) for c in nx.connected_components(g)]
    main = comps[0]
    for comp in comps[1:]:
        sub = d[np.ix_(comp, main)]
        a, b = np.unravel_index(int(np.argmin(sub)), sub.shape)
        g.add_edge(comp[a], main[b], weight=round(float(sub[a, b]), 2))
    rewarded = rng.random(n) < reward_fraction
    for u in range(1, n):
        if rewarded[u]:
            g.nodes[u]["reward"] = float(rng.integers(1, 11))
    lengths = nx.single_source_dijkstra_path_length(g, 0, weight="weight")
    end = 0 if closed else max(lengths, key=lambda u: (lengths[u], -u))
    mst = nx.minimum_spanning_tree(g, weight="weight").size(weight="weight")
    budget = round(float(lengths[end]) + budget_fraction * mst, 2)
    label = name or f"roadmap-n{n}-{'tour' if closed else 'path'}-s{seed}"
    metadata = {"generator": "eace_opt.generate_roadmap", "seed": seed, "k": k}
    return OPInstance.from_roadmap(
        g, "reward", start=0, end=end, budget=budget, name=label, metadata=metadata
    )
