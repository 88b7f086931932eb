"""The one brute-force OP oracle of the test suite and the one strategy for tiny OP instances.

:func:`brute_force_optimum` is exact by construction: a Held-Karp dynamic programme over
subsets of interior nodes gives the shortest start -> end path through every subset, and the
best subset whose path fits the budget is the optimum. It is independent of every solver and
formulation, so solver tests compare against it.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from eace_opt.instance import OPInstance
from eace_opt.tolerance import budget_slack

__all__ = [
    "MAX_ORACLE_NODES",
    "MAX_TEAM_ORACLE_NODES",
    "brute_force_optimum",
    "brute_force_team_optimum",
    "op_instances",
    "team_instances",
]

MAX_ORACLE_NODES = 15
"""Largest instance the oracle accepts (``2^(n-2)`` subsets)."""


def _subset_paths(inst: OPInstance) -> tuple[list[int], np.ndarray, np.ndarray]:
    """Interior nodes, the shortest start -> end length through exactly each subset of them
    (bit k = interior node k), and each subset's reward (Held-Karp, ``2^m · m^2``)."""
    s, t = inst.start, inst.end
    inner = [k for k in range(inst.num_nodes) if k not in (s, t)]
    m = len(inner)
    lengths = np.full(1 << m, np.inf)
    lengths[0] = float(inst.dist[s, t])
    if m:
        d = inst.dist[np.ix_(inner, inner)]
        dp = np.full((1 << m, m), np.inf)
        for j in range(m):
            dp[1 << j, j] = inst.dist[s, inner[j]]
        for mask in range(1, 1 << m):
            cand = (dp[mask][:, None] + d).min(axis=0)
            for k in range(m):
                if not mask >> k & 1:
                    nxt = mask | 1 << k
                    dp[nxt, k] = min(dp[nxt, k], cand[k])
        lengths[1:] = (dp + inst.dist[inner, t][None, :]).min(axis=1)[1:]
    bits = (np.arange(1 << m)[:, None] >> np.arange(m)) & 1
    gains = bits @ inst.rewards[inner] if m else np.zeros(1)
    return inner, lengths, np.asarray(gains, dtype=float)


def brute_force_optimum(inst: OPInstance) -> float | None:
    """The optimal objective of ``inst``, or ``None`` when no route fits the budget.

    Start and end rewards always count (once for a tour). ``dp[S, j]`` is the shortest path
    from the start through exactly the interior nodes ``S`` ending at ``j``; a subset is
    feasible when some ``j`` closes it to the end within the shared budget tolerance.
    """
    if inst.num_nodes > MAX_ORACLE_NODES:
        raise ValueError(f"the oracle takes at most {MAX_ORACLE_NODES} nodes")
    s, t = inst.start, inst.end
    base = float(inst.rewards[s] + (inst.rewards[t] if s != t else 0.0))
    _, lengths, gains = _subset_paths(inst)
    ok = lengths <= budget_slack(inst.budget)
    return base + float(gains[ok].max()) if ok.any() else None


MAX_TEAM_ORACLE_NODES = 12
"""Largest team instance :func:`brute_force_team_optimum` accepts (``3^(n-2)`` pairs)."""


def brute_force_team_optimum(inst: OPInstance) -> float | None:
    """The optimal objective of a team instance (``inst.vehicles`` routes, disjoint but for
    start and end), or ``None`` when no route fits the budget.

    A set of interior nodes is one vehicle's when its shortest start -> end path through
    exactly it fits the budget; ``best[k][S]`` is the most reward ``k`` vehicles collect from
    disjoint feasible sets within ``S``, by submask enumeration.
    """
    if inst.num_nodes > MAX_TEAM_ORACLE_NODES:
        raise ValueError(f"the team oracle takes at most {MAX_TEAM_ORACLE_NODES} nodes")
    s, t = inst.start, inst.end
    base = float(inst.rewards[s] + (inst.rewards[t] if s != t else 0.0))
    inner, lengths, gains = _subset_paths(inst)
    ok = lengths <= budget_slack(inst.budget)
    if not ok.any():
        return None
    full = (1 << len(inner)) - 1
    one = np.where(ok, gains, -np.inf)
    best = one.copy()  # at most one vehicle: the best feasible set inside each mask
    for mask in range(full + 1):
        sub = mask
        while sub:
            best[mask] = max(best[mask], one[sub])
            sub = (sub - 1) & mask
        best[mask] = max(best[mask], one[0])
    for _ in range(inst.vehicles - 1):
        # the next vehicle stays on the direct move, when it fits, or takes a set of its own
        nxt = best.copy() if ok[0] else np.full_like(best, -np.inf)
        for mask in range(full + 1):
            sub = mask
            while sub:
                if ok[sub]:
                    nxt[mask] = max(nxt[mask], gains[sub] + best[mask & ~sub])
                sub = (sub - 1) & mask
        best = nxt
    return None if not np.isfinite(best[full]) else base + float(best[full])


@st.composite
def op_instances(
    draw: st.DrawFn, max_n: int = 10, min_n: int = 2, allow_infeasible: bool = False
) -> OPInstance:
    """Tiny Euclidean OP instances: integer coordinates and rewards, open or closed.

    The budget is the direct start -> end distance plus a share of the tour through all
    nodes; with ``allow_infeasible`` a negative share makes open instances infeasible.
    """
    closed = draw(st.booleans())
    n = draw(st.integers(max(min_n, 1 if closed else 2), max_n))
    seed = draw(st.integers(0, 2**31 - 1))
    shares = [0.15, 0.3, 0.5, 0.8] + ([-0.5] if allow_infeasible else [])
    share = draw(st.sampled_from(shares))
    rng = np.random.default_rng(seed)
    coords = rng.integers(0, 20, size=(n, 2)).astype(float)
    rewards = rng.integers(0, 10, size=n).astype(float)
    start, end = 0, (0 if closed else n - 1)
    tour = float(np.linalg.norm(np.diff(coords[[*range(n), 0]], axis=0), axis=1).sum())
    direct = float(np.linalg.norm(coords[start] - coords[end]))
    budget = max(0.0, direct + share * tour)
    return OPInstance.from_coords(
        coords, rewards, start=start, end=end, budget=budget, name=f"rand{seed}"
    )


@st.composite
def team_instances(draw: st.DrawFn, max_n: int = 9, max_vehicles: int = 3) -> OPInstance:
    """Tiny Euclidean team instances: 2..``max_vehicles`` vehicles, open paths or tours,
    budgets from tight to loose (some with no route at all)."""
    inst = draw(op_instances(max_n=max_n, min_n=3, allow_infeasible=True))
    return inst.replace(vehicles=draw(st.integers(2, max_vehicles)))
