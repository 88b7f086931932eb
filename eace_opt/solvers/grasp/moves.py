"""Route edits and the length moves of the GRASP: insertion, removal, 2-opt and or-opt.

The length moves keep the node set and the endpoints and never lengthen the route; they are
the "shorten" step used after every change of the node set (conventions in :mod:`.arrays`).
"""

from __future__ import annotations

import numpy as np

from eace_opt.solvers.grasp.arrays import EPS, RATIO_EPS, njit, route_length

__all__ = [
    "best_insertion",
    "insert_at",
    "or_opt",
    "remove_at",
    "shorten",
    "two_opt",
    "worst_ratio",
]


@njit(cache=True)
def best_insertion(route, m, d, dt, u):
    """Cheapest detour of inserting ``u`` and the position after which to insert it."""
    best = np.inf
    bp = -1
    for p in range(m - 1):
        a = route[p]
        b = route[p + 1]
        c = dt[u, a] + d[u, b] - d[a, b]
        if c < best:
            best = c
            bp = p
    return best, bp


@njit(cache=True)
def insert_at(route, m, p, u):
    """Insert ``u`` after position ``p``; returns the new length ``m + 1``."""
    for k in range(m, p + 1, -1):
        route[k] = route[k - 1]
    route[p + 1] = u
    return m + 1


@njit(cache=True)
def remove_at(route, m, i, count):
    """Remove ``count`` entries starting at position ``i``; returns the new length."""
    for k in range(i, m - count):
        route[k] = route[k + count]
    return m - count


@njit(cache=True)
def worst_ratio(route, m, d, rewards, skip, keep):
    """Interior position whose node has the smallest reward / saving, and that saving, never
    picking the node ``skip`` or a node marked in ``keep``; position -1 when none is left."""
    wi = -1
    wg = np.inf
    ws = 0.0
    for i in range(1, m - 1):
        v = route[i]
        if v == skip or keep[v]:
            continue
        s = d[route[i - 1], v] + d[v, route[i + 1]] - d[route[i - 1], route[i + 1]]
        g = rewards[v] / (max(s, 0.0) + RATIO_EPS)
        if g < wg:
            wg = g
            wi = i
            ws = s
    return wi, ws


@njit(cache=True)
def two_opt(route, m, d):
    """First-improvement 2-opt with fixed endpoints (symmetric ``d``); True if it improved."""
    improved_any = False
    improved = True
    while improved:
        improved = False
        for i in range(1, m - 2):
            a = route[i - 1]
            b = route[i]
            dab = d[a, b]
            for j in range(i + 1, m - 1):
                c = route[j]
                e = route[j + 1]
                if d[a, c] + d[b, e] - dab - d[c, e] < -EPS:
                    lo = i
                    hi = j
                    while lo < hi:
                        t = route[lo]
                        route[lo] = route[hi]
                        route[hi] = t
                        lo += 1
                        hi -= 1
                    b = route[i]
                    dab = d[a, b]
                    improved = True
                    improved_any = True
    return improved_any


@njit(cache=True)
def _move_segment(route, m, i, seg, j, rev, buf):
    """Move ``route[i:i+seg]`` to after position ``j`` (``j`` outside the segment)."""
    k = 0
    for p in range(m):
        if i <= p < i + seg:
            continue
        buf[k] = route[p]
        k += 1
        if p == j:
            for q in range(seg):
                buf[k] = route[i + seg - 1 - q] if rev else route[i + q]
                k += 1
    for p in range(m):
        route[p] = buf[p]


@njit(cache=True)
def segment_target(route, j, s0, s1, gain, d, both, best, bj, brev):
    """The better of ``(best, bj, brev)`` and moving the segment ``s0 .. s1`` (whose removal
    saves ``gain``) onto the edge after position ``j``, reversed too when ``both``."""
    x = route[j]
    y = route[j + 1]
    dxy = d[x, y]
    delta = gain - (d[x, s0] + d[s1, y] - dxy)
    if delta > best:
        best = delta
        bj = j
        brev = False
    if both:
        delta = gain - (d[x, s1] + d[s0, y] - dxy)
        if delta > best:
            best = delta
            bj = j
            brev = True
    return best, bj, brev


@njit(cache=True)
def or_opt(route, m, d, sym, buf):
    """First-improvement or-opt: move 1-3 consecutive nodes (reversed too if symmetric)."""
    improved_any = False
    improved = True
    while improved:
        improved = False
        for seg in range(1, 4):
            i = 1
            while i + seg <= m - 1:
                p = route[i - 1]
                s0 = route[i]
                s1 = route[i + seg - 1]
                q = route[i + seg]
                gain = d[p, s0] + d[s1, q] - d[p, q]
                if gain <= EPS:
                    i += 1
                    continue
                best = EPS
                bj = -1
                brev = False
                for j in range(m - 1):
                    if i - 1 <= j <= i + seg - 1:
                        continue
                    best, bj, brev = segment_target(route, j, s0, s1, gain, d, sym and seg > 1,
                                                    best, bj, brev)  # fmt: skip
                if bj >= 0:
                    _move_segment(route, m, i, seg, bj, brev, buf)
                    improved = True
                    improved_any = True
                i += 1
    return improved_any


@njit(cache=True)
def shorten(route, m, d, sym, buf):
    """Alternate 2-opt and or-opt until neither shortens the route; returns the new length."""
    while True:
        if sym:
            two_opt(route, m, d)
        if not or_opt(route, m, d, sym, buf):
            break
    return route_length(route, m, d)
