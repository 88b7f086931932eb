"""The local search of the GRASP: length moves alternated with the reward moves insert,
exchange, insert-and-drop and remove-and-refill until none improves (conventions in
:mod:`.arrays`).

``top`` is the pair ``(top_c, top_p)`` of :func:`top3`: the three cheapest insertion detours
of every insertable node and the positions after which they go, enough to bound a node's
detour once one or two edges of the route disappear.
"""

from __future__ import annotations

import numpy as np

from eace_opt.solvers.grasp.arrays import EPS, njit, route_length
from eace_opt.solvers.grasp.construct import fill, fill_from
from eace_opt.solvers.grasp.moves import best_insertion, insert_at, remove_at, shorten, worst_ratio

__all__ = ["exchange", "insert_drop", "local_search", "remove_refill", "top3"]


@njit(cache=True)
def top3(route, m, arrays, visited, allowed):
    """The three cheapest insertion detours (and positions) of every insertable node."""
    d, dt, _, _, _ = arrays
    n = visited.size
    top_c = np.full((n, 3), np.inf)
    top_p = np.full((n, 3), -1, np.int64)
    for u in range(n):
        if not allowed[u] or visited[u]:
            continue
        for p in range(m - 1):
            a = route[p]
            b = route[p + 1]
            c = dt[u, a] + d[u, b] - d[a, b]
            if c < top_c[u, 2]:
                if c < top_c[u, 1]:
                    top_c[u, 2] = top_c[u, 1]
                    top_p[u, 2] = top_p[u, 1]
                    if c < top_c[u, 0]:
                        top_c[u, 1] = top_c[u, 0]
                        top_p[u, 1] = top_p[u, 0]
                        top_c[u, 0] = c
                        top_p[u, 0] = p
                    else:
                        top_c[u, 1] = c
                        top_p[u, 1] = p
                else:
                    top_c[u, 2] = c
                    top_p[u, 2] = p
    return top_c, top_p


@njit(cache=True)
def _any_fits(top_c, top_p, d, dt, visited, allowed, lo, hi, pa, qa, slack):
    """Whether some node fits in ``slack`` once positions ``lo..hi`` lose their edges and
    the edge ``(pa, qa)`` appears (lower-bound test from the three cheapest insertions).
    Called once per gap in the hot loop of :func:`remove_refill`, so it takes the arrays
    themselves rather than the bundles (unpacking a bundle costs a reference count per array
    per call)."""
    n = visited.size
    for u in range(n):
        if not allowed[u] or visited[u]:
            continue
        c = dt[u, pa] + d[u, qa] - d[pa, qa]
        for t in range(3):
            pp = top_p[u, t]
            if pp < 0:
                break
            if lo <= pp <= hi:
                continue
            c = min(c, top_c[u, t])
            break
        if c <= slack:
            return True
    return False


@njit(cache=True)
def insert_drop(route, m, length, arrays, visited, allowed, top, work):
    """Insert a node that does not fit at its cheapest position, then drop the nodes with the
    worst reward / saving until the budget holds; apply the first move that raises the
    reward. Returns ``(improved, m, length)``."""
    d, _, rewards, limit, _ = arrays
    top_c, top_p = top
    n = rewards.size
    no_keep = np.zeros(n, dtype=np.bool_)
    for u in range(n):
        if not allowed[u] or visited[u] or top_p[u, 0] < 0:
            continue
        if length + top_c[u, 0] <= limit:
            continue
        for q in range(m):
            work[q] = route[q]
        m2 = insert_at(work, m, top_p[u, 0], u)
        len2 = length + top_c[u, 0]
        lost = 0.0
        while len2 > limit and lost < rewards[u]:
            wi, ws = worst_ratio(work, m2, d, rewards, u, no_keep)
            if wi < 0:
                break
            lost += rewards[work[wi]]
            m2 = remove_at(work, m2, wi, 1)
            len2 -= ws
        if len2 <= limit and lost < rewards[u]:
            visited[u] = True
            for q in range(m):
                visited[route[q]] = False
            for q in range(m2):
                route[q] = work[q]
                visited[work[q]] = True
            return True, m2, route_length(route, m2, d)
    return False, m, length


@njit(cache=True)
def exchange(route, m, length, arrays, visited, allowed):
    """Best swap of a visited node for an unvisited one that raises the reward, or keeps it
    and shortens the route. Returns ``(improved, m, length)``."""
    d, dt, rewards, limit, _ = arrays
    n = rewards.size
    if m <= 2:
        return False, m, length
    top_c, top_p = top3(route, m, arrays, visited, allowed)
    best_dr = 0.0
    best_dl = 0.0
    bi = -1
    bu = -1
    bpos = -1
    for i in range(1, m - 1):
        v = route[i]
        pv = route[i - 1]
        qv = route[i + 1]
        saving = d[pv, v] + d[v, qv] - d[pv, qv]
        base = length - saving
        for u in range(n):
            if not allowed[u] or visited[u]:
                continue
            dr = rewards[u] - rewards[v]
            if dr < best_dr:
                continue
            c = dt[u, pv] + d[u, qv] - d[pv, qv]
            p = -2
            for t in range(3):
                pp = top_p[u, t]
                if pp < 0:
                    break
                if pp == i - 1 or pp == i:
                    continue
                if top_c[u, t] < c:
                    c = top_c[u, t]
                    p = pp
                break
            new_len = base + c
            if new_len > limit:
                continue
            dl = new_len - length
            better = dr > best_dr or (dr == best_dr and dl < best_dl - EPS)
            if better and (dr > 0 or dl < -EPS):
                best_dr = dr
                best_dl = dl
                bi = i
                bu = u
                bpos = p
    if bi < 0:
        return False, m, length
    v = route[bi]
    visited[v] = False
    visited[bu] = True
    if bpos == -2:
        route[bi] = bu
    else:
        m = remove_at(route, m, bi, 1)
        p = bpos if bpos < bi else bpos - 1
        m = insert_at(route, m, p, bu)
    return True, m, route_length(route, m, d)


@njit(cache=True)
def _refill_gap(route, m, i, seg, length, arrays, visited, allowed, top, rs, scratch):
    """Copy ``route`` into ``work`` without ``route[i:i+seg]`` (of new length ``length``) and
    refill it greedily with the removed nodes forbidden (a node's detour comes from ``top``
    where its cheapest edge survives, else from a scan). ``scratch`` is ``(work, vis2,
    allowed2, cand, bc, bnode)``; ``vis2`` ends as the node set of ``work``, ``allowed2`` as
    ``allowed``. Returns ``(m2, len2)``."""
    d, dt, _, _, _ = arrays
    top_c, top_p = top
    work, vis2, allowed2, cand, bc, bnode = scratch
    n = visited.size
    pa = route[i - 1]
    qa = route[i + seg]
    for q in range(m):
        work[q] = route[q]
    for q in range(n):
        vis2[q] = visited[q]
    for q in range(i, i + seg):
        allowed2[route[q]] = False
        vis2[route[q]] = False
    m2 = remove_at(work, m, i, seg)
    k = 0
    for u in range(n):
        if not allowed2[u] or vis2[u]:
            continue
        c = dt[u, pa] + d[u, qa] - d[pa, qa]
        b = pa
        found = False
        for t3 in range(3):
            pp = top_p[u, t3]
            if pp < 0:
                break
            if i - 1 <= pp <= i + seg - 1:
                continue
            found = True
            if top_c[u, t3] < c:
                c = top_c[u, t3]
                b = route[pp]
            break
        if not found and top_p[u, 0] >= 0:
            c2, p2 = best_insertion(work, m2, d, dt, u)
            if c2 < c:
                c = c2
                b = work[p2]
        cand[k] = u
        bc[u] = c
        bnode[u] = b
        k += 1
    m2, len2 = fill_from(work, m2, length, arrays, vis2, 0, 0.0, rs, cand[:k], bc, bnode)
    for q in range(i, i + seg):
        allowed2[route[q]] = allowed[route[q]]
    return m2, len2


@njit(cache=True)
def remove_refill(route, m, length, arrays, visited, allowed, order, rs, buf, work):
    """Remove 1 or 2 consecutive nodes, shorten the gap by refilling greedily with the removed
    nodes forbidden; accept the first result that is better (reward, then length).

    ``order`` is a random priority per node that fixes the scan order. Returns
    ``(improved, m, length)``.
    """
    d, dt, rewards, limit, sym = arrays
    n = rewards.size
    reward0 = 0.0
    for i in range(1, m - 1):
        reward0 += rewards[route[i]]
    keys = np.empty(m)
    for i in range(1, m - 1):
        keys[i - 1] = order[route[i]]
    perm = np.argsort(keys[: m - 2])
    top = top3(route, m, arrays, visited, allowed)
    top_c, top_p = top
    allowed2 = allowed.copy()
    vis2 = visited.copy()
    scratch = (work, vis2, allowed2, np.empty(n, np.int64), np.empty(n), np.empty(n, np.int64))
    for seg in range(1, 3):
        for t in range(m - 2):
            i = 1 + perm[t]
            if i + seg > m - 1:
                continue
            saving = -d[route[i - 1], route[i + seg]]
            for q in range(i - 1, i + seg):
                saving += d[route[q], route[q + 1]]
            for q in range(i, i + seg):
                allowed2[route[q]] = False
            fits = _any_fits(
                top_c, top_p, d, dt, visited, allowed2, i - 1, i + seg - 1, route[i - 1],
                route[i + seg], limit - length + saving,
            )  # fmt: skip
            for q in range(i, i + seg):
                allowed2[route[q]] = allowed[route[q]]
            if not fits:
                continue
            m2, len2 = _refill_gap(
                route, m, i, seg, length - saving, arrays, visited, allowed, top, rs, scratch
            )
            gained = 0.0
            for q in range(1, m2 - 1):
                gained += rewards[work[q]]
            if gained > reward0 + 1e-12 or (gained >= reward0 - 1e-12 and len2 < length - EPS):
                for q in range(m2):
                    route[q] = work[q]
                for q in range(n):
                    visited[q] = vis2[q]
                return True, m2, shorten(route, m2, d, sym, buf)
    return False, m, length


@njit(cache=True)
def local_search(route, m, arrays, visited, allowed, order, rs, buf, work):
    """Alternate length reduction (2-opt, or-opt) and score moves (insert, exchange,
    insert-and-drop, remove-and-refill) until none improves. Returns ``(m, length)``."""
    d, _, _, _, sym = arrays
    length = shorten(route, m, d, sym, buf)
    while True:
        m0 = m
        m, length = fill(route, m, length, arrays, visited, allowed, 0, 0.0, rs)
        if m != m0:
            length = shorten(route, m, d, sym, buf)
            continue
        ok, m, length = exchange(route, m, length, arrays, visited, allowed)
        if ok:
            length = shorten(route, m, d, sym, buf)
            continue
        top = top3(route, m, arrays, visited, allowed)
        ok, m, length = insert_drop(route, m, length, arrays, visited, allowed, top, work)
        if ok:
            length = shorten(route, m, d, sym, buf)
            continue
        ok, m, length = remove_refill(
            route, m, length, arrays, visited, allowed, order, rs, buf, work
        )
        if not ok:
            break
    return m, length
