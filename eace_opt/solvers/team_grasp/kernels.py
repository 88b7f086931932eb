"""Compiled kernels of the team GRASP: parallel insertion and the moves between routes.

Routes live in one int64 array ``R`` of shape ``(m, n + 2)``: row ``k`` holds vehicle ``k``'s
route in its first ``ms[k]`` entries, from start to end (a tour's depot at both ends);
``ls[k]`` is its length. ``visited`` flags the nodes on any route, ``allowed`` the nodes that
may be inserted. Conventions of :mod:`eace_opt.solvers.grasp.arrays` otherwise (one random
stream, identical results with and without numba).
"""

from __future__ import annotations

import numpy as np

from eace_opt.solvers.grasp.arrays import EPS, RATIO_EPS, draw, njit

__all__ = ["best_cross", "best_relocation", "best_swap", "parallel_fill"]


@njit(cache=True)
def _cheapest(R, ms, ls, k, u, d, dt, limit):
    """Cheapest feasible detour of inserting ``u`` into route ``k`` and the position after
    which it goes (``-1`` when it does not fit)."""
    r = R[k]
    best = np.inf
    pos = -1
    for j in range(ms[k] - 1):
        a = r[j]
        b = r[j + 1]
        c = d[a, u] + dt[b, u] - d[a, b]
        if c < best and ls[k] + c <= limit:
            best = c
            pos = j
    return best, pos


@njit(cache=True)
def _insert(R, ms, k, pos, u):
    r = R[k]
    for q in range(ms[k], pos + 1, -1):
        r[q] = r[q - 1]
    r[pos + 1] = u
    ms[k] += 1


@njit(cache=True)
def parallel_fill(R, ms, ls, arrays, visited, allowed, alpha, rs, cost, route_of, pos_of):
    """Insert allowed unvisited nodes one at a time, drawn from the restricted candidate list
    of reward / cheapest feasible detour over all routes (threshold ``g_max - alpha (g_max -
    g_min)``), until none fits. ``cost``, ``route_of``, ``pos_of`` are scratch of size n."""
    d, dt, rewards, limit, _ = arrays
    n = rewards.size
    nv = ms.size
    while True:
        gmax = -np.inf
        gmin = np.inf
        nf = 0
        for u in range(n):
            route_of[u] = -1
            if visited[u] or not allowed[u]:
                continue
            bc = np.inf
            for k in range(nv):
                c, p = _cheapest(R, ms, ls, k, u, d, dt, limit)
                if p >= 0 and c < bc:
                    bc = c
                    route_of[u] = k
                    pos_of[u] = p
            if route_of[u] >= 0:
                g = rewards[u] / (max(bc, 0.0) + RATIO_EPS)
                cost[u] = bc
                gmax = max(gmax, g)
                gmin = min(gmin, g)
                nf += 1
        if nf == 0:
            return
        thr = gmax - alpha * (gmax - gmin) - 1e-12
        count = 0
        for u in range(n):
            if route_of[u] >= 0 and rewards[u] / (max(cost[u], 0.0) + RATIO_EPS) >= thr:
                count += 1
        pick = int(draw(rs) * count)
        for u in range(n):
            if route_of[u] >= 0 and rewards[u] / (max(cost[u], 0.0) + RATIO_EPS) >= thr:
                if pick == 0:
                    k = route_of[u]
                    _insert(R, ms, k, pos_of[u], u)
                    ls[k] += cost[u]
                    visited[u] = True
                    break
                pick -= 1


@njit(cache=True)
def best_relocation(R, ms, ls, arrays):
    """Apply the relocation of one node to another route that shortens the pair most, keeping
    the receiving route within the budget; True if one was applied."""
    d, dt, _, limit, _ = arrays
    nv = ms.size
    best_gain = EPS
    ba = -1
    bi = -1
    bb = -1
    bp = -1
    bc = 0.0
    bs = 0.0
    for a in range(nv):
        ra = R[a]
        for i in range(1, ms[a] - 1):
            v = ra[i]
            p = ra[i - 1]
            q = ra[i + 1]
            saving = d[p, v] + d[v, q] - d[p, q]
            if saving <= best_gain:
                continue
            for b in range(nv):
                if b == a:
                    continue
                c, pos = _cheapest(R, ms, ls, b, v, d, dt, limit)
                if pos >= 0 and saving - c > best_gain:
                    best_gain = saving - c
                    ba, bi, bb, bp, bc, bs = a, i, b, pos, c, saving
    if ba < 0:
        return False
    ra = R[ba]
    v = ra[bi]
    for q in range(bi, ms[ba] - 1):
        ra[q] = ra[q + 1]
    ms[ba] -= 1
    ls[ba] -= bs
    _insert(R, ms, bb, bp, v)
    ls[bb] += bc
    return True


@njit(cache=True)
def best_swap(R, ms, ls, arrays):
    """Apply the swap of two nodes of two routes (each in the other's place) that shortens
    the pair most with both routes within the budget; True if one was applied."""
    d, _, _, limit, _ = arrays
    nv = ms.size
    best_gain = EPS
    ba = -1
    bi = -1
    bb = -1
    bj = -1
    bda = 0.0
    bdb = 0.0
    for a in range(nv):
        ra = R[a]
        for i in range(1, ms[a] - 1):
            pa = ra[i - 1]
            v = ra[i]
            qa = ra[i + 1]
            out_a = d[pa, v] + d[v, qa]
            for b in range(a + 1, nv):
                rb = R[b]
                for j in range(1, ms[b] - 1):
                    pb = rb[j - 1]
                    w = rb[j]
                    qb = rb[j + 1]
                    da = d[pa, w] + d[w, qa] - out_a
                    db = d[pb, v] + d[v, qb] - d[pb, w] - d[w, qb]
                    gain = -(da + db)
                    if gain > best_gain and ls[a] + da <= limit and ls[b] + db <= limit:
                        best_gain = gain
                        ba, bi, bb, bj, bda, bdb = a, i, b, j, da, db
    if ba < 0:
        return False
    v = R[ba, bi]
    R[ba, bi] = R[bb, bj]
    R[bb, bj] = v
    ls[ba] += bda
    ls[bb] += bdb
    return True


@njit(cache=True)
def best_cross(R, ms, ls, arrays, buf):
    """Apply the tail exchange (2-opt*) of two routes, ``a[:i+1] + b[j+1:]`` and ``b[:j+1] +
    a[i+1:]``, that shortens the pair most with both within the budget; True if applied.
    ``buf`` is scratch of the routes' capacity."""
    d, _, _, limit, _ = arrays
    nv = ms.size
    best_gain = EPS
    ba = -1
    bi = -1
    bb = -1
    bj = -1
    bla = 0.0
    blb = 0.0
    for a in range(nv):
        ra = R[a]
        ma = ms[a]
        pre_a = 0.0
        for i in range(ma - 1):
            if i > 0:
                pre_a += d[ra[i - 1], ra[i]]
            x = ra[i]
            y = ra[i + 1]
            suf_a = ls[a] - pre_a - d[x, y]
            for b in range(a + 1, nv):
                rb = R[b]
                mb = ms[b]
                pre_b = 0.0
                for j in range(mb - 1):
                    if j > 0:
                        pre_b += d[rb[j - 1], rb[j]]
                    if (i == 0 and j == 0) or (i == ma - 2 and j == mb - 2):
                        continue
                    u = rb[j]
                    w = rb[j + 1]
                    suf_b = ls[b] - pre_b - d[u, w]
                    la = pre_a + d[x, w] + suf_b
                    lb = pre_b + d[u, y] + suf_a
                    gain = ls[a] + ls[b] - la - lb
                    if gain > best_gain and la <= limit and lb <= limit:
                        best_gain = gain
                        ba, bi, bb, bj, bla, blb = a, i, b, j, la, lb
    if ba < 0:
        return False
    ra = R[ba]
    rb = R[bb]
    ma = ms[ba]
    mb = ms[bb]
    tail_a = ma - bi - 1
    for q in range(tail_a):
        buf[q] = ra[bi + 1 + q]
    tail_b = mb - bj - 1
    for q in range(tail_b):
        ra[bi + 1 + q] = rb[bj + 1 + q]
    for q in range(tail_a):
        rb[bj + 1 + q] = buf[q]
    ms[ba] = bi + 1 + tail_b
    ms[bb] = bj + 1 + tail_a
    ls[ba] = bla
    ls[bb] = blb
    return True
