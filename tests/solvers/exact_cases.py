"""Random small OP instances and an exact dynamic-programming optimum for the exact tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from eace_opt.instance import OPInstance


def brute_force_optimum(inst: OPInstance) -> float:
    """The optimum by dynamic programming over (visited subset, last node), ``n <= 13``.

    ``best[S][v]`` is the shortest path from the start through exactly the interior nodes
    ``S`` ending at ``v ∈ S``; a subset is feasible when some ``v`` closes it to the end
    within the budget. Start and end rewards always count.
    """
    s, t = inst.start, inst.end
    inner = [k for k in range(inst.num_nodes) if k not in (s, t)]
    m = len(inner)
    d = inst.dist
    base = float(inst.rewards[s] + (0.0 if s == t else inst.rewards[t]))
    if not inst.fits(float(d[s, t])):
        raise ValueError("no feasible route")
    full = 1 << m
    best = np.full((full, max(m, 1)), np.inf)
    for i, v in enumerate(inner):
        best[1 << i, i] = d[s, v]
    value = np.zeros(full)
    for mask in range(1, full):
        value[mask] = sum(inst.rewards[inner[i]] for i in range(m) if mask >> i & 1)
    opt = base
    for mask in range(1, full):
        for i in range(m):
            cur = best[mask, i]
            if not np.isfinite(cur):
                continue
            if inst.fits(cur + d[inner[i], t]):
                opt = max(opt, base + value[mask])
            for j in range(m):
                if mask >> j & 1:
                    continue
                nxt = cur + d[inner[i], inner[j]]
                if nxt < best[mask | 1 << j, j]:
                    best[mask | 1 << j, j] = nxt
    return float(opt)


@st.composite
def instances(draw: st.DrawFn, max_n: int = 10, min_n: int = 3) -> OPInstance:
    """Random Euclidean instances with integer rewards, open or closed, tight or loose budget."""
    n = draw(st.integers(min_n, max_n))
    seed = draw(st.integers(0, 2**31 - 1))
    closed = draw(st.booleans())
    rng = np.random.default_rng(seed)
    coords = rng.integers(0, 20, size=(n, 2)).astype(float)
    rewards = rng.integers(0, 10, size=n).astype(float)
    start, end = 0, (0 if closed else n - 1)
    tour = float(np.linalg.norm(np.diff(coords[[*range(n), 0]], axis=0), axis=1).sum())
    direct = float(np.linalg.norm(coords[start] - coords[end]))
    share = draw(st.sampled_from([0.15, 0.3, 0.5, 0.8]))
    budget = direct + share * tour
    return OPInstance.from_coords(
        coords, rewards, start=start, end=end, budget=budget, name=f"rand{seed}"
    )
