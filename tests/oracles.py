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

__all__ = ["MAX_ORACLE_NODES", "brute_force_optimum", "op_instances"]

MAX_ORACLE_NODES = 15
"""Largest instance the oracle accepts (``2^(n-2)`` subsets)."""


def brute_force_optimum(inst: OPInstance) -> float | None:
    """The optimal objective of ``inst``, or ``None`` when no route fits the budget.

    Start and end rewards always count (once for a tour). ``dp[S, j]`` is the shortest path
    from the start through exactly the interior nodes ``S`` ending at ``j``; a subset is
    feasible when some ``j`` closes it to the end within the shared budget tolerance.
    """
    if inst.num_nodes > MAX_ORACLE_NODES:
        raise ValueError(f"the oracle takes at most {MAX_ORACLE_NODES} nodes")
    s, t = inst.start, inst.end
    inner = [k for k in range(inst.num_nodes) if k not in (s, t)]
    m = len(inner)
    slack = budget_slack(inst.budget)
    base = float(inst.rewards[s] + (inst.rewards[t] if s != t else 0.0))
    best = base if float(inst.dist[s, t]) <= slack else None
    if m == 0:
        return best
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
    lengths = (dp + inst.dist[inner, t][None, :]).min(axis=1)
    bits = (np.arange(1 << m)[:, None] >> np.arange(m)) & 1
    gains = bits @ inst.rewards[inner]
    ok = lengths <= slack
    ok[0] = False
    if ok.any():
        sub = base + float(gains[ok].max())
        best = sub if best is None else max(best, sub)
    return best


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
