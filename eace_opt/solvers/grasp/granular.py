"""Granular GRASP kernels for large instances: every move looks at candidate neighbour lists.

On ``n`` nodes the kernels of :mod:`.construct` and :mod:`.improve` scan every node against
every route position, ``O(n m)`` per insertion sweep and ``O(m^2)`` per 2-opt pass. Here each
node ``u`` keeps its ``k`` nearest nodes ``nb[u]`` (by ``d(u, v) + d(v, u)``) and a move is
only tried when it creates an edge between a node and one of its neighbours (granular
neighbourhoods, Toth & Vigo 2003):

* **insertion** of ``u``: only next to a route node of ``nb[u]`` (``O(k)`` per node, with the
  position of every route node in ``pos``); after an insertion only the nodes whose best edge
  was split, or that have the new node or its two route neighbours among their neighbours (the
  reverse lists ``rev``), are re-priced;
* **2-opt**: only moves whose new edge joins a route node to one of its neighbours (``O(m k)``
  per pass);
* **or-opt** of 1-3 nodes: only to an edge next to a neighbour of one of the segment's ends;
* **swap** (:func:`swap_g`): an unvisited node in at its granular position for the route node
  of least reward whose removal saves enough length, by binary search over sorted savings.

Every move is priced with the true distances, so feasibility is exact; the neighbourhood is
smaller, not approximated. Distances are read straight from the instance's read-only matrix
(no copy). Route conventions are those of :mod:`.arrays`; ``pos[v]`` is the position of ``v``
on the route (-1 when off it; a tour's depot has position 0).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from eace_opt.solvers.grasp.arrays import EPS, RATIO_EPS, njit, route_length
from eace_opt.solvers.grasp.construct import _choose
from eace_opt.solvers.grasp.moves import (
    _move_segment,
    insert_at,
    remove_at,
    segment_target,
    worst_ratio,
)

__all__ = [
    "Granular",
    "construct_g",
    "fill_g",
    "insertion_g",
    "local_search_g",
    "neighbour_lists",
    "perturb_g",
    "reverse_lists",
    "set_pos",
    "shorten_g",
    "swap_g",
    "tour_drop_g",
]


class Granular(NamedTuple):
    """The read-only inputs of the granular kernels of one run."""

    d: np.ndarray
    """Distances ``(n, n)`` float64, C-contiguous (the instance's own read-only matrix)."""
    rewards: np.ndarray
    """Node rewards ``(n,)``."""
    limit: float
    """The budget plus the feasibility tolerance used inside the search."""
    sym: bool
    """Whether ``d`` is symmetric (2-opt and reversed or-opt only then)."""
    nb: np.ndarray
    """``(n, k)`` int64: the ``k`` nearest nodes of each node, nearest first."""
    rev_ptr: np.ndarray
    """CSR pointers ``(n + 1,)`` of the reverse lists: ``rev_idx[rev_ptr[v]:rev_ptr[v + 1]]``
    are the nodes ``u`` with ``v`` in ``nb[u]``."""
    rev_idx: np.ndarray
    """CSR indices of the reverse lists."""


@njit(cache=True)
def neighbour_lists(d, k, sym):
    """The ``k`` nearest other nodes of every node by ``d(u, v) + d(v, u)`` (``d(u, v)`` when
    symmetric), nearest first, ties by index; ``O(n^2 k)`` time, ``O(n k)`` memory."""
    n = d.shape[0]
    k = min(k, n - 1)
    nb = np.empty((n, k), np.int64)
    key = np.empty(k)
    for u in range(n):
        cnt = 0
        for v in range(n):
            if v == u:
                continue
            c = d[u, v] if sym else d[u, v] + d[v, u]
            if cnt < k:
                j = cnt
                cnt += 1
            elif c < key[k - 1]:
                j = k - 1
            else:
                continue
            while j > 0 and key[j - 1] > c:
                key[j] = key[j - 1]
                nb[u, j] = nb[u, j - 1]
                j -= 1
            key[j] = c
            nb[u, j] = v
    return nb


def reverse_lists(nb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CSR ``(rev_ptr, rev_idx)`` of the reverse neighbour lists of ``nb`` (``(n, k)``)."""
    n, k = nb.shape
    owners = np.repeat(np.arange(n, dtype=np.int64), k)
    targets = nb.reshape(-1)
    order = np.argsort(targets, kind="stable")
    counts = np.bincount(targets, minlength=n)
    ptr = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=ptr[1:])
    return ptr, np.ascontiguousarray(owners[order])


@njit(cache=True)
def set_pos(route, m, pos, lo):
    """Record the positions of ``route[lo:m]`` in ``pos`` (a tour's depot keeps position 0)."""
    for p in range(lo, m):
        pos[route[p]] = p
    pos[route[0]] = 0


@njit(cache=True)
def reset_track(bufs):
    """Forget every price and mark every node for the shortening moves (a new route)."""
    tc = bufs[8]
    tc[0] = -1
    tc[1] = 0
    bufs[9][:] = True
    bufs[10][:] = True


@njit(cache=True)
def touch(bufs, v):
    """Record that an edge at route node ``v`` changed, or that ``v`` joined or left the route:
    the next fill re-prices the nodes next to ``v`` and the shortening moves look at ``v``
    again. An overflowing record falls back to pricing every node."""
    bufs[9][v] = True
    bufs[10][v] = True
    tl = bufs[7]
    tc = bufs[8]
    c = tc[0]
    if c < 0:
        return
    if c >= tl.size:
        tc[0] = -1
        return
    tl[c] = v
    tc[0] = c + 1


@njit(cache=True)
def edge_pos(a, b, route, m, pos):
    """The position ``p`` with ``{route[p], route[p + 1]} == {a, b}``, or -1 when the route has
    no such edge (a tour's closing edge to the depot included)."""
    pa = pos[a]
    if 0 <= pa < m - 1 and route[pa + 1] == b:
        return pa
    pb = pos[b]
    if 0 <= pb < m - 1 and route[pb + 1] == a:
        return pb
    if route[m - 1] == route[0] and m >= 2:
        x = route[m - 2]
        if (a == route[0] and x == b) or (b == route[0] and x == a):
            return m - 2
    return -1


@njit(cache=True)
def insertion_g(u, route, m, pos, d, nb):
    """Cheapest detour of inserting ``u`` on an edge next to one of its route neighbours and
    the position after which it goes; ``(inf, -1)`` when no neighbour is on the route."""
    best = np.inf
    bp = -1
    closed = route[m - 1] == route[0]
    for t in range(nb.shape[1]):
        a = nb[u, t]
        p = pos[a]
        if p < 0:
            continue
        if p < m - 1:
            b = route[p + 1]
            c = d[a, u] + d[u, b] - d[a, b]
            if c < best:
                best = c
                bp = p
        q = p - 1
        if p == 0 and closed:
            q = m - 2
        if q >= 0:
            x = route[q]
            y = route[q + 1]
            c = d[x, u] + d[u, y] - d[x, y]
            if c < best:
                best = c
                bp = q
    return best, bp


@njit(cache=True)
def _price(u, route, m, pos, d, nb, bufs):
    """Price ``u`` at its granular position: cost in ``bc``, edge ends in ``bnode``/``bnext``."""
    c, p = insertion_g(u, route, m, pos, d, nb)
    bufs[1][u] = c
    if p >= 0:
        bufs[2][u] = route[p]
        bufs[6][u] = route[p + 1]
    else:
        bufs[2][u] = -1
        bufs[6][u] = -1


@njit(cache=True)
def _dense_insertion(u, route, m, d):
    """Cheapest detour of ``u`` over every edge of the route, and the position after which it
    goes (the fallback for nodes without a neighbour on the route)."""
    best = np.inf
    bp = -1
    for p in range(m - 1):
        a = route[p]
        b = route[p + 1]
        c = d[a, u] + d[u, b] - d[a, b]
        if c < best:
            best = c
            bp = p
    return best, bp


@njit(cache=True)
def _rescue(route, m, length, g, visited, allowed, bufs, k):
    """Add to the candidates every allowed unvisited node without a route neighbour that fits
    at its cheapest position over the whole route; returns the new count ``k``.

    With symmetric distances a node ``u`` without a route neighbour is at least
    ``r = d(u, nb[u, -1])`` from every route node, so inserting it on an edge ``(a, b)``
    costs at least ``2 r - d(a, b)``: only edges of length ``>= 2 r - slack`` can take it,
    and those are found by binary search over the edges sorted by length. The answer is the
    one of the full ``O(n m)`` scan, which asymmetric distances still run."""
    d, _, limit, sym, nb, _, _ = g
    cand, bc, bnode, incand = bufs[0], bufs[1], bufs[2], bufs[3]
    bnext = bufs[6]
    n = visited.size
    slack = limit - length
    if slack < 0.0:
        return k
    ne = m - 1
    el = np.empty(ne)
    for p in range(ne):
        el[p] = d[route[p], route[p + 1]]
    order = np.argsort(-el, kind="mergesort")
    neg = np.empty(ne)
    for j in range(ne):
        neg[j] = -el[order[j]]
    last = nb.shape[1] - 1
    for u in range(n):
        if not allowed[u] or visited[u] or incand[u]:
            continue
        if sym and last >= 0:
            need = 2.0 * d[u, nb[u, last]] - slack
            cnt = np.searchsorted(neg, -need + 1e-9 * (1.0 + abs(need)), side="right")
            best = np.inf
            p = -1
            for j in range(cnt):
                q = order[j]
                c = d[route[q], u] + d[u, route[q + 1]] - el[q]
                if c < best or (c == best and q < p):
                    best = c
                    p = q
            c = best
        else:
            c, p = _dense_insertion(u, route, m, d)
        if p >= 0 and length + c <= limit:
            bc[u] = c
            bnode[u] = route[p]
            bnext[u] = route[p + 1]
            cand[k] = u
            incand[u] = True
            k += 1
    return k


@njit(cache=True)
def _reprice_one(u, route, m, pos, d, nb, visited, allowed, bufs, k):
    """Re-price ``u`` once per round (``mark``) and add it to the candidates when it now has a
    granular position; returns the new count ``k``."""
    mark = bufs[11]
    if mark[u]:
        return k
    mark[u] = True
    if allowed[u] and not visited[u]:
        _price(u, route, m, pos, d, nb, bufs)
        if not bufs[3][u] and bufs[2][u] >= 0:
            bufs[0][k] = u
            bufs[3][u] = True
            k += 1
    return k


@njit(cache=True)
def _reprice_touched(route, m, g, visited, allowed, pos, bufs):
    """Bring the prices up to date after the recorded changes: a node's granular position only
    involves edges at its neighbours, so re-pricing the touched nodes and the nodes that list
    them (the reverse lists) suffices. Returns the candidate count."""
    d, _, _, _, nb, rev_ptr, rev_idx = g
    tl, tc, mark = bufs[7], bufs[8], bufs[11]
    k = tc[1]
    for j in range(tc[0]):
        w = tl[j]
        k = _reprice_one(w, route, m, pos, d, nb, visited, allowed, bufs, k)
        for r in range(rev_ptr[w], rev_ptr[w + 1]):
            k = _reprice_one(rev_idx[r], route, m, pos, d, nb, visited, allowed, bufs, k)
    for j in range(tc[0]):
        w = tl[j]
        mark[w] = False
        for r in range(rev_ptr[w], rev_ptr[w + 1]):
            mark[rev_idx[r]] = False
    return _compact(k, route, m, pos, d, nb, visited, bufs, False)


@njit(cache=True)
def _compact(k, route, m, pos, d, nb, visited, bufs, reprice):
    """Keep the candidates that are unvisited and have a granular position (re-priced first
    when ``reprice``: a rescued node's whole-route price is dropped); returns their count."""
    cand, incand = bufs[0], bufs[3]
    j = 0
    for t in range(k):
        u = cand[t]
        if reprice:
            _price(u, route, m, pos, d, nb, bufs)
        if not visited[u] and bufs[2][u] >= 0:
            cand[j] = u
            j += 1
        else:
            incand[u] = False
    return j


@njit(cache=True)
def fill_g(route, m, length, g, visited, allowed, pos, mode, alpha, rs, bufs, rescue):
    """Insert allowed unvisited nodes (granular positions) by rule ``mode`` (the rules of
    :mod:`.construct`) until none fits; returns ``(m, length)``.

    Prices are kept between calls: after the first call on a route only the nodes next to the
    changes recorded by :func:`touch` are re-priced, so a call after a small change costs
    ``O(changes x k^2)``, not ``O(n k)``. When no node with a route neighbour fits and
    ``rescue`` is set, the nodes without one are priced over the whole route
    (:func:`_rescue`) so the route can reach another cluster; that repeats while it finds a
    node that fits. ``bufs`` are the buffers of :class:`GranularWorkspace`."""
    d, rewards, limit, _, nb, rev_ptr, rev_idx = g
    cand, bc, bnode, incand, feas, score, bnext, _, tc = bufs[:9]
    n = rewards.size
    if tc[0] < 0:
        k = 0
        for u in range(n):
            incand[u] = False
            if allowed[u] and not visited[u]:
                _price(u, route, m, pos, d, nb, bufs)
                if bnode[u] >= 0:
                    cand[k] = u
                    incand[u] = True
                    k += 1
    else:
        k = _reprice_touched(route, m, g, visited, allowed, pos, bufs)
    rescued = False
    while True:
        nf = 0
        for t in range(k):
            u = cand[t]
            if length + bc[u] <= limit:
                feas[nf] = t
                nf += 1
                score[t] = rewards[u] if mode == 2 else rewards[u] / (max(bc[u], 0.0) + RATIO_EPS)
        if nf == 0:
            if not rescue:
                break
            k0 = k
            k = _rescue(route, m, length, g, visited, allowed, bufs, k)
            if k == k0:
                break
            rescued = True
            continue
        chosen = _choose(feas, nf, score, mode, alpha, rs)
        v = cand[chosen]
        pa = edge_pos(bnode[v], bnext[v], route, m, pos)
        if pa < 0:
            _price(v, route, m, pos, d, nb, bufs)
            if bnode[v] < 0:
                k -= 1
                cand[chosen] = cand[k]
                incand[v] = False
            continue
        a = route[pa]
        b = route[pa + 1]
        m = insert_at(route, m, pa, v)
        length += bc[v]
        visited[v] = True
        set_pos(route, m, pos, pa + 1)
        bufs[9][a] = bufs[9][b] = bufs[9][v] = True
        bufs[10][a] = bufs[10][b] = bufs[10][v] = True
        k -= 1
        cand[chosen] = cand[k]
        incand[v] = False
        for t in range(k):
            u = cand[t]
            if (bnode[u] == a and bnext[u] == b) or (bnode[u] == b and bnext[u] == a):
                _price(u, route, m, pos, d, nb, bufs)
        for w in (v, a, b):
            for r in range(rev_ptr[w], rev_ptr[w + 1]):
                u = rev_idx[r]
                if not allowed[u] or visited[u]:
                    continue
                _price(u, route, m, pos, d, nb, bufs)
                if not incand[u] and bnode[u] >= 0:
                    cand[k] = u
                    incand[u] = True
                    k += 1
        k = _compact(k, route, m, pos, d, nb, visited, bufs, False)
    if rescued:
        k = _compact(k, route, m, pos, d, nb, visited, bufs, True)
    tc[0] = 0
    tc[1] = k
    return m, route_length(route, m, d)


@njit(cache=True)
def _reverse(route, lo, hi, pos):
    while lo < hi:
        t = route[lo]
        route[lo] = route[hi]
        route[hi] = t
        pos[route[lo]] = lo
        pos[route[hi]] = hi
        lo += 1
        hi -= 1
    if lo == hi:
        pos[route[lo]] = lo


@njit(cache=True)
def _two_opt_at(t, route, m, d, nb, pos, bufs):
    """The first improving granular 2-opt move with a new edge at ``route[t]``, applied and
    its four ends recorded; True if one was found."""
    x = route[t]
    y = route[t + 1]
    for s in range(nb.shape[1]):
        c = nb[x, s]
        q = pos[c]
        if q < 0:
            continue
        # edges (x, y), (c, e) become (x, c), (y, e); or (c, f), (x, y) become (c, x), (f, y)
        if t + 1 < q <= m - 2 and _try_reverse(
            route, pos, bufs, d, x, y, c, route[q + 1], t + 1, q
        ):
            return True
        if q + 1 < t <= m - 2 and _try_reverse(
            route, pos, bufs, d, c, route[q + 1], x, y, q + 1, t
        ):
            return True
        # the same new edge (x, c) replacing the edges before x and before c
        if t >= 1:
            w = route[t - 1]
            if 1 <= q < t - 1 and _try_reverse(
                route, pos, bufs, d, route[q - 1], c, w, x, q, t - 1
            ):
                return True
            if t + 1 < q <= m - 1 and _try_reverse(
                route, pos, bufs, d, w, x, route[q - 1], c, t, q - 1
            ):
                return True
    return False


@njit(cache=True)
def _try_reverse(route, pos, bufs, d, a, b, c, e, lo, hi):
    """Replace the edges ``(a, b)`` and ``(c, e)`` by ``(a, c)`` and ``(b, e)`` (reversing
    ``route[lo:hi + 1]``, from ``b`` to ``c``) when that shortens the route, recording the
    four ends; True if done."""
    if d[a, c] + d[b, e] - d[a, b] - d[c, e] < -EPS:
        _reverse(route, lo, hi, pos)
        for v in (a, b, c, e):
            touch(bufs, v)
        return True
    return False


@njit(cache=True)
def two_opt_g(route, m, d, nb, pos, bufs):
    """First-improvement granular 2-opt with fixed endpoints (symmetric ``d``): a move is tried
    only when one of its new edges joins a node to one of its neighbours, and only from nodes
    whose flag is set (don't-look bits, Bentley 1992: a node without an improving move is
    skipped until an edge at it changes). True if improved."""
    act = bufs[9]
    improved_any = False
    improved = True
    while improved:
        improved = False
        for t in range(m - 1):
            x = route[t]
            if not act[x]:
                continue
            if _two_opt_at(t, route, m, d, nb, pos, bufs):
                improved = True
                improved_any = True
            else:
                act[x] = False
    return improved_any


@njit(cache=True)
def _or_opt_at(i, seg, route, m, d, sym, nb, pos):
    """The best granular target for moving ``route[i:i + seg]``: ``(gain, j, reversed)`` with
    ``j = -1`` when no move shortens the route."""
    p = route[i - 1]
    s0 = route[i]
    s1 = route[i + seg - 1]
    q = route[i + seg]
    gain = d[p, s0] + d[s1, q] - d[p, q]
    best = EPS
    bj = -1
    brev = False
    if gain <= EPS:
        return best, bj, brev
    ends = 1 if seg == 1 else 2
    for e in range(ends):
        end = s0 if e == 0 else s1
        for s in range(nb.shape[1]):
            pc = pos[nb[end, s]]
            if pc < 0:
                continue
            for j in (pc - 1, pc):
                if j < 0 or j >= m - 1 or i - 1 <= j <= i + seg - 1:
                    continue
                best, bj, brev = segment_target(route, j, s0, s1, gain, d, sym and seg > 1,
                                                best, bj, brev)  # fmt: skip
    return best, bj, brev


@njit(cache=True)
def or_opt_g(route, m, d, sym, nb, pos, buf, bufs):
    """First-improvement granular or-opt: move 1-3 consecutive nodes (reversed too when
    symmetric) to an edge next to a neighbour of the segment's first or last node. A start
    position is tried only when a flag is set at the segment's ends or the nodes around them
    (don't-look bits); its flag clears when no length of segment from it improves."""
    act = bufs[10]
    improved_any = False
    improved = True
    while improved:
        improved = False
        i = 1
        while i < m - 1:
            s0 = route[i]
            hi = min(i + 3, m - 1)
            look = False
            for r in range(i - 1, hi + 1):
                if act[route[r]]:
                    look = True
                    break
            if not look:
                i += 1
                continue
            moved = False
            for seg in range(1, 4):
                if i + seg > m - 1:
                    break
                _, bj, brev = _or_opt_at(i, seg, route, m, d, sym, nb, pos)
                if bj >= 0:
                    for v in (route[i - 1], s0, route[i + seg - 1], route[i + seg], route[bj],
                              route[bj + 1]):  # fmt: skip
                        touch(bufs, v)
                    _move_segment(route, m, i, seg, bj, brev, buf)
                    set_pos(route, m, pos, min(i, bj))
                    moved = True
                    break
            if moved:
                improved = True
                improved_any = True
            else:
                act[s0] = False
            i += 1
    return improved_any


@njit(cache=True)
def shorten_g(route, m, d, sym, nb, pos, buf, bufs):
    """Alternate granular 2-opt and or-opt until neither shortens the route; returns the
    length."""
    while True:
        if sym:
            two_opt_g(route, m, d, nb, pos, bufs)
        if not or_opt_g(route, m, d, sym, nb, pos, buf, bufs):
            break
    return route_length(route, m, d)


@njit(cache=True)
def construct_g(route, m, g, visited, allowed, pos, mode, alpha, rs, buf, bufs):
    """Randomised granular construction: fill, shorten, fill again while shortening frees
    budget. Returns ``(m, length)``."""
    d, _, _, sym, nb, _, _ = g
    reset_track(bufs)
    set_pos(route, m, pos, 0)
    length = route_length(route, m, d)
    while True:
        m0 = m
        m, length = fill_g(route, m, length, g, visited, allowed, pos, mode, alpha, rs, bufs, True)
        length = shorten_g(route, m, d, sym, nb, pos, buf, bufs)
        if m == m0:
            break
    return m, length


@njit(cache=True)
def tour_drop_g(route, m, g, visited, allowed, pos, mode, alpha, rs, buf, bufs):
    """Construction from a tour of every allowed node: fill with no budget (rule ``mode``),
    shorten, then drop the node of least reward / saving until the budget holds, and shorten
    again. Unlike growing a route from the depot, this lets the route settle where nodes are
    dense and rewards high, anywhere in the instance. Returns ``(m, length)``."""
    d, rewards, limit, sym, nb, rev_ptr, rev_idx = g
    reset_track(bufs)
    set_pos(route, m, pos, 0)
    length = route_length(route, m, d)
    unbounded = (d, rewards, np.inf, sym, nb, rev_ptr, rev_idx)
    m, length = fill_g(
        route, m, length, unbounded, visited, allowed, pos, mode, alpha, rs, bufs, True
    )
    length = shorten_g(route, m, d, sym, nb, pos, buf, bufs)
    keep = np.zeros(rewards.size, np.bool_)
    drops = 0
    while length > limit:
        wi, ws = worst_ratio(route, m, d, rewards, -1, keep)
        if wi < 0:
            break
        v = route[wi]
        touch(bufs, route[wi - 1])
        touch(bufs, route[wi + 1])
        m = remove_at(route, m, wi, 1)
        visited[v] = False
        pos[v] = -1
        length -= ws
        drops += 1
        if drops % 256 == 0:
            set_pos(route, m, pos, 0)
            length = shorten_g(route, m, d, sym, nb, pos, buf, bufs)
    set_pos(route, m, pos, 0)
    return m, shorten_g(route, m, d, sym, nb, pos, buf, bufs)


@njit(cache=True)
def perturb_g(route, m, g, visited, allowed, pos, i, seg, mode, alpha, rs, buf, bufs):
    """Remove the ``seg`` nodes from position ``i``, shorten and refill with them forbidden
    (rule ``mode``); returns ``(m, length)``."""
    d, _, _, sym, nb, _, _ = g
    reset_track(bufs)
    set_pos(route, m, pos, 0)
    seg = min(seg, m - 1 - i)
    if seg <= 0:
        return m, route_length(route, m, d)
    allowed2 = allowed.copy()
    for q in range(i, i + seg):
        allowed2[route[q]] = False
        visited[route[q]] = False
        pos[route[q]] = -1
    m = remove_at(route, m, i, seg)
    set_pos(route, m, pos, 0)
    length = shorten_g(route, m, d, sym, nb, pos, buf, bufs)
    m, length = fill_g(route, m, length, g, visited, allowed2, pos, mode, alpha, rs, bufs, False)
    return m, shorten_g(route, m, d, sym, nb, pos, buf, bufs)


@njit(cache=True)
def swap_g(route, m, length, g, visited, allowed, pos, bufs):
    """Best swap of a route node ``v`` (anywhere) for an unvisited node ``u`` (at its granular
    position) that raises the reward: for each ``u`` the route node of least reward whose
    removal saves enough, found by binary search over the savings sorted once per call
    (``O(m log m)`` plus ``O(1)`` per candidate when the prices of the last fill are current,
    ``O(n k)`` otherwise). Returns ``(improved, m, length)``."""
    d, rewards, limit, _, nb, _, _ = g
    cand, bc, bnode, bnext, tc = bufs[0], bufs[1], bufs[2], bufs[6], bufs[8]
    n = rewards.size
    ns = m - 2
    if ns <= 0:
        return False, m, length
    sav = np.empty(ns)
    for i in range(1, m - 1):
        v = route[i]
        sav[i - 1] = d[route[i - 1], v] + d[v, route[i + 1]] - d[route[i - 1], route[i + 1]]
    order = np.argsort(-sav, kind="mergesort")
    neg = np.empty(ns)
    top = np.full((ns, 3), -1, np.int64)
    for j in range(ns):
        i = order[j] + 1
        neg[j] = -sav[order[j]]
        if j > 0:
            for t in range(3):
                top[j, t] = top[j - 1, t]
        x = i
        for t in range(3):
            y = top[j, t]
            if y < 0:
                top[j, t] = x
                break
            if rewards[route[x]] < rewards[route[y]]:
                top[j, t] = x
                x = y
    current = tc[0] == 0
    count = tc[1] if current else n
    best = 0.0
    bu = -1
    bp = -1
    bi = -1
    for r in range(count):
        if current:
            u = cand[r]
            c = bc[u]
            p = edge_pos(bnode[u], bnext[u], route, m, pos)
        else:
            u = r
            if not allowed[u] or visited[u]:
                continue
            c, p = insertion_g(u, route, m, pos, d, nb)
        if p < 0:
            continue
        excess = length + c - limit
        if excess <= 0.0:
            excess = 0.0
        cnt = np.searchsorted(neg, -excess, side="right")
        if cnt == 0:
            continue
        for t in range(3):
            i = top[cnt - 1, t]
            if i < 0:
                break
            if i == p or i == p + 1:
                continue
            gain = rewards[u] - rewards[route[i]]
            if gain > best or (gain == best and bu >= 0 and u < bu):
                best = gain
                bu = u
                bp = p
                bi = i
            break
    if bu < 0:
        return False, m, length
    v = route[bi]
    for w in (route[bi - 1], v, route[bi + 1], route[bp], route[bp + 1], bu):
        touch(bufs, w)
    visited[v] = False
    pos[v] = -1
    m = remove_at(route, m, bi, 1)
    p = bp if bp < bi else bp - 1
    m = insert_at(route, m, p, bu)
    visited[bu] = True
    set_pos(route, m, pos, 0)
    return True, m, route_length(route, m, d)


@njit(cache=True)
def local_search_g(route, m, g, visited, allowed, pos, rs, buf, bufs):
    """Alternate granular shortening, greedy insertion and :func:`swap_g` until none improves
    (the whole-route rescue of :func:`fill_g` only before giving up); returns
    ``(m, length)``. Prices and don't-look bits carry over between the steps, so a step
    after a small change costs about as much as the change."""
    d, _, _, sym, nb, _, _ = g
    reset_track(bufs)
    set_pos(route, m, pos, 0)
    length = shorten_g(route, m, d, sym, nb, pos, buf, bufs)
    rescue = False
    while True:
        m0 = m
        m, length = fill_g(route, m, length, g, visited, allowed, pos, 0, 0.0, rs, bufs, rescue)
        rescue = False
        if m != m0:
            length = shorten_g(route, m, d, sym, nb, pos, buf, bufs)
            continue
        ok, m, length = swap_g(route, m, length, g, visited, allowed, pos, bufs)
        if ok:
            length = shorten_g(route, m, d, sym, nb, pos, buf, bufs)
            continue
        m1 = m
        m, length = fill_g(route, m, length, g, visited, allowed, pos, 0, 0.0, rs, bufs, True)
        if m == m1:
            break
        length = shorten_g(route, m, d, sym, nb, pos, buf, bufs)
    return m, length
