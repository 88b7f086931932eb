"""Randomised constructions of the GRASP: greedy filling with a restricted candidate list,
segment insertions, and the perturbation of an elite route (conventions in :mod:`.arrays`).

``mode`` selects the rule: 0 RCL on the ratio reward / detour; 1 random-greedy (best ratio
among a random sample of ``ceil((1 - alpha) |CL|)`` candidates); 2 RCL on the reward alone;
3 (constructions only) ratio RCL filling followed by :func:`segment_insertions`. ``alpha`` 0
is pure greedy, 1 pure random.
"""

from __future__ import annotations

import numpy as np

from eace_opt.solvers.grasp.arrays import RATIO_EPS, draw, njit, route_length
from eace_opt.solvers.grasp.moves import best_insertion, insert_at, remove_at, shorten

__all__ = ["construct", "fill", "fill_from", "perturb", "segment_insertions"]


@njit(cache=True)
def fill(route, m, length, arrays, visited, allowed, mode, alpha, rs):
    """Insert allowed unvisited nodes by rule ``mode`` until none fits; returns ``(m, length)``."""
    d, dt, rewards, _, _ = arrays
    n = rewards.size
    cand = np.empty(n, np.int64)
    k = 0
    for u in range(n):
        if allowed[u] and not visited[u]:
            cand[k] = u
            k += 1
    bc = np.empty(n)
    bnode = np.empty(n, np.int64)
    for t in range(k):
        u = cand[t]
        c, p = best_insertion(route, m, d, dt, u)
        bc[u] = c
        bnode[u] = route[p]
    return fill_from(route, m, length, arrays, visited, mode, alpha, rs, cand[:k], bc, bnode)


@njit(cache=True)
def _rcl_draw(g, cand, k, gmax, gmin, alpha, rs):
    """A uniform draw from the restricted candidate list: the first ``k`` of ``cand`` whose
    score ``g`` is at least ``gmax - alpha (gmax - gmin)`` (``cand`` is compacted to them)."""
    thr = gmax - alpha * (gmax - gmin)
    nr = 0
    for t in range(k):
        if g[cand[t]] >= thr:
            cand[nr] = cand[t]
            nr += 1
    return cand[min(nr - 1, int(draw(rs) * nr))]


@njit(cache=True)
def _choose(feas, nf, g, mode, alpha, rs):
    """Candidate index picked by rule ``mode`` among the ``nf`` feasible ones ``feas`` (scores
    ``g``)."""
    if mode == 1:
        size = max(1, int(np.ceil((1.0 - alpha) * nf)))
        chosen = -1
        for s in range(size):
            r = s + int(draw(rs) * (nf - s))
            tmp = feas[s]
            feas[s] = feas[r]
            feas[r] = tmp
            if chosen < 0 or g[feas[s]] > g[chosen]:
                chosen = feas[s]
        return chosen
    gmax = -np.inf
    gmin = np.inf
    for s in range(nf):
        gmax = max(gmax, g[feas[s]])
        gmin = min(gmin, g[feas[s]])
    return _rcl_draw(g, feas, nf, gmax, gmin, alpha, rs)


@njit(cache=True)
def fill_from(route, m, length, arrays, visited, mode, alpha, rs, cand, bc, bnode):
    """:func:`fill` from the candidates ``cand`` with their cheapest detours ``bc`` and the
    node ``bnode`` after which each goes (``cand`` is reordered). The detours are updated in
    O(1) after each insertion, unless the candidate's best edge was the one split (then
    rescanned)."""
    d, dt, rewards, limit, _ = arrays
    n = rewards.size
    k = cand.size
    pos = np.empty(n, np.int64)
    for p in range(m - 1, -1, -1):
        pos[route[p]] = p
    g = np.empty(n)
    feas = np.empty(n, np.int64)
    while k > 0:
        nf = 0
        for t in range(k):
            u = cand[t]
            if length + bc[u] <= limit:
                feas[nf] = t
                nf += 1
                g[t] = rewards[u] if mode == 2 else rewards[u] / (max(bc[u], 0.0) + RATIO_EPS)
        if nf == 0:
            break
        chosen = _choose(feas, nf, g, mode, alpha, rs)
        v = cand[chosen]
        a = bnode[v]
        pa = pos[a]
        b = route[pa + 1]
        m = insert_at(route, m, pa, v)
        length += bc[v]
        visited[v] = True
        for p in range(pa + 1, m):
            pos[route[p]] = p
        pos[route[0]] = 0
        k -= 1
        cand[chosen] = cand[k]
        for t in range(k):
            u = cand[t]
            if bnode[u] == a:
                c, p = best_insertion(route, m, d, dt, u)
                bc[u] = c
                bnode[u] = route[p]
            else:
                c = dt[u, a] + d[u, v] - d[a, v]
                if c < bc[u]:
                    bc[u] = c
                    bnode[u] = a
                c = dt[u, v] + d[u, b] - d[v, b]
                if c < bc[u]:
                    bc[u] = c
                    bnode[u] = v
    return m, route_length(route, m, d)


@njit(cache=True)
def construct(route, m, arrays, visited, allowed, mode, alpha, rs, buf):
    """Randomised construction: fill, shorten, fill again while shortening frees budget;
    ``mode`` 3 ends with :func:`segment_insertions`. Returns ``(m, length)``."""
    d, _, _, _, sym = arrays
    fmode = 0 if mode == 3 else mode
    length = route_length(route, m, d)
    while True:
        m0 = m
        m, length = fill(route, m, length, arrays, visited, allowed, fmode, alpha, rs)
        length = shorten(route, m, d, sym, buf)
        if m == m0:
            break
    if mode == 3:
        m, length = segment_insertions(route, m, length, arrays, visited, allowed, alpha, rs, buf)
    return m, length


@njit(cache=True)
def _cheapest_cut(route, m, p, u, d, rewards, limit, tmp, prefix):
    """After inserting ``u`` after position ``p`` (built in ``tmp``), the removable segment
    ``tmp[a..b]`` that restores the budget at the least reward; ``(gain, a, b)``, ``a = -1``
    when there is none. Called per candidate, so it takes arrays rather than the bundle."""
    mm = 0
    for q in range(m):
        tmp[mm] = route[q]
        mm += 1
        if q == p:
            tmp[mm] = u
            mm += 1
    prefix[0] = 0.0
    for q in range(1, mm):
        prefix[q] = prefix[q - 1] + d[tmp[q - 1], tmp[q]]
    total = prefix[mm - 1]
    best_gain = -np.inf
    ba = -1
    bb = -1
    for a in range(1, mm - 1):
        if a == p + 1:
            continue
        lost = 0.0
        for b in range(a, mm - 1):
            if b == p + 1:
                break
            lost += rewards[tmp[b]]
            if rewards[u] - lost <= best_gain:
                break
            new_len = total - (prefix[b + 1] - prefix[a - 1]) + d[tmp[a - 1], tmp[b + 1]]
            if new_len <= limit:
                best_gain = rewards[u] - lost
                ba = a
                bb = b
                break
    return best_gain, ba, bb


@njit(cache=True)
def segment_insertions(route, m, length, arrays, visited, allowed, alpha, rs, buf):
    """Insert a node at its best position and remove the cheapest path segment that restores
    the budget, choosing among reward-increasing moves with an RCL on the reward gain.
    Returns ``(m, length)``."""
    d, dt, rewards, limit, sym = arrays
    n = rewards.size
    gains = np.empty(n)
    seg_a = np.empty(n, np.int64)
    seg_b = np.empty(n, np.int64)
    ins_p = np.empty(n, np.int64)
    cand = np.empty(n, np.int64)
    tmp = np.empty(n + 2, np.int64)
    prefix = np.empty(n + 2)
    for _ in range(n):
        k = 0
        gmax = -np.inf
        gmin = np.inf
        for u in range(n):
            if not allowed[u] or visited[u]:
                continue
            c, p = best_insertion(route, m, d, dt, u)
            if length + c <= limit:
                continue  # plain insertions are done by fill
            best_gain, ba, bb = _cheapest_cut(route, m, p, u, d, rewards, limit, tmp, prefix)
            if ba >= 0 and best_gain > 0:
                gains[u] = best_gain
                seg_a[u] = ba
                seg_b[u] = bb
                ins_p[u] = p
                cand[k] = u
                k += 1
                gmax = max(gmax, best_gain)
                gmin = min(gmin, best_gain)
        if k == 0:
            break
        u = _rcl_draw(gains, cand, k, gmax, gmin, alpha, rs)
        m = insert_at(route, m, ins_p[u], u)
        visited[u] = True
        a = seg_a[u]
        b = seg_b[u]
        for q in range(a, b + 1):
            visited[route[q]] = False
        m = remove_at(route, m, a, b - a + 1)
        length = shorten(route, m, d, sym, buf)
        m, length = fill(route, m, length, arrays, visited, allowed, 0, 0.0, rs)
    return m, length


@njit(cache=True)
def perturb(route, m, arrays, visited, allowed, i, seg, mode, alpha, rs, buf):
    """Remove the ``seg`` nodes from position ``i`` and refill (rule ``mode``, ``alpha``) with
    them forbidden, then shorten; the local search afterwards may bring them back.
    Returns ``(m, length)``."""
    d, _, _, _, sym = arrays
    seg = min(seg, m - 1 - i)
    if seg <= 0:
        return m, route_length(route, m, d)
    allowed2 = allowed.copy()
    for q in range(i, i + seg):
        allowed2[route[q]] = False
        visited[route[q]] = False
    m = remove_at(route, m, i, seg)
    length = shorten(route, m, d, sym, buf)
    m, length = fill(route, m, length, arrays, visited, allowed2, mode, alpha, rs)
    return m, shorten(route, m, d, sym, buf)
