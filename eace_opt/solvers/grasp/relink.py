"""Path relinking of the GRASP: walk from one elite route towards another one's node set and
keep the best intermediate (conventions in :mod:`.arrays`)."""

from __future__ import annotations

import numpy as np

from eace_opt.solvers.grasp.arrays import RATIO_EPS, njit, route_length
from eace_opt.solvers.grasp.moves import best_insertion, insert_at, remove_at, shorten, worst_ratio

__all__ = ["relink"]


@njit(cache=True)
def _drop_worst(route, m, length, arrays, visited, guide):
    """Drop initiating-only nodes (not in ``guide``) with the worst reward / saving while the
    route exceeds the budget. Returns ``(m, length)``."""
    d, _, rewards, limit, _ = arrays
    while length > limit:
        wi, s = worst_ratio(route, m, d, rewards, -1, guide)
        if wi < 0:
            break
        v = route[wi]
        m = remove_at(route, m, wi, 1)
        visited[v] = False
        length -= s
    return m, length


@njit(cache=True)
def relink(route, m, arrays, visited, allowed, guide, buf, best_route):
    """Walk from ``route`` towards the node set ``guide``, keep the best intermediate.

    Each step inserts the guiding node with the best ratio at its cheapest position; while
    the budget is exceeded the route is shortened and then the initiating-only node with the
    worst reward / saving is dropped. Returns ``(best_m, best_reward)``; ``best_m`` is 0 when
    no intermediate differs from both ends.
    """
    d, dt, rewards, limit, sym = arrays
    n = rewards.size
    best_m = 0
    best_r = -1.0
    best_len = np.inf
    length = route_length(route, m, d)
    n_add = 0
    for u in range(n):
        if guide[u] and not visited[u] and allowed[u]:
            n_add += 1
    while n_add > 0:
        bu = -1
        bp = -1
        bg = -np.inf
        bcost = 0.0
        for u in range(n):
            if guide[u] and not visited[u] and allowed[u]:
                c, p = best_insertion(route, m, d, dt, u)
                g = rewards[u] / (max(c, 0.0) + RATIO_EPS)
                if g > bg:
                    bg = g
                    bu = u
                    bp = p
                    bcost = c
        m = insert_at(route, m, bp, bu)
        visited[bu] = True
        length += bcost
        n_add -= 1
        if length > limit:
            length = shorten(route, m, d, sym, buf)
        m, length = _drop_worst(route, m, length, arrays, visited, guide)
        if length > limit:
            return best_m, best_r
        if n_add == 0:
            break
        r = 0.0
        for i in range(1, m - 1):
            r += rewards[route[i]]
        if r > best_r or (r == best_r and length < best_len):
            best_r = r
            best_len = length
            best_m = m
            for i in range(m):
                best_route[i] = route[i]
    return best_m, best_r
