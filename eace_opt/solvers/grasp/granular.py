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
from eace_opt.solvers.grasp.moves import _move_segment, insert_at, remove_at, worst_ratio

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
def _price(u, route, m, pos, d, nb, bc, bnode):
    c, p = insertion_g(u, route, m, pos, d, nb)
    bc[u] = c
    bnode[u] = route[p] if p >= 0 else -1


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
def _rescue(route, m, length, d, limit, visited, allowed, cand, k, bc, bnode, incand):
    """Add to ``cand`` every allowed unvisited node without a route neighbour that fits at its
    cheapest position over the whole route (``O(n m)``); returns the new count ``k``."""
    n = visited.size
    for u in range(n):
        if not allowed[u] or visited[u] or incand[u]:
            continue
        c, p = _dense_insertion(u, route, m, d)
        if p >= 0 and length + c <= limit:
            bc[u] = c
            bnode[u] = route[p]
            cand[k] = u
            incand[u] = True
            k += 1
    return k


@njit(cache=True)
def fill_g(route, m, length, g, visited, allowed, pos, mode, alpha, rs, bufs, rescue):
    """Insert allowed unvisited nodes (granular positions) by rule ``mode`` (the rules of
    :mod:`.construct`) until none fits; returns ``(m, length)``.

    When no node with a route neighbour fits and ``rescue`` is set, the nodes without one are
    priced over the whole route (:func:`_rescue`, ``O(n m)``) so the route can reach another
    cluster; that repeats while it finds a node that fits. ``bufs`` is ``(cand, bc, bnode,
    incand, feas, score)``, all of size ``n``."""
    d, rewards, limit, _, nb, rev_ptr, rev_idx = g
    cand, bc, bnode, incand, feas, score = bufs
    n = rewards.size
    k = 0
    for u in range(n):
        incand[u] = False
        if allowed[u] and not visited[u]:
            _price(u, route, m, pos, d, nb, bc, bnode)
            if bnode[u] >= 0:
                cand[k] = u
                incand[u] = True
                k += 1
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
            k = _rescue(route, m, length, d, limit, visited, allowed, cand, k, bc, bnode, incand)
            if k == k0:
                break
            continue
        chosen = _choose(feas, nf, score, mode, alpha, rs)
        v = cand[chosen]
        a = bnode[v]
        pa = pos[a]
        b = route[pa + 1]
        m = insert_at(route, m, pa, v)
        length += bc[v]
        visited[v] = True
        set_pos(route, m, pos, pa + 1)
        k -= 1
        cand[chosen] = cand[k]
        incand[v] = False
        for t in range(k):
            u = cand[t]
            if bnode[u] == a:
                _price(u, route, m, pos, d, nb, bc, bnode)
        for w in (v, a, b):
            for r in range(rev_ptr[w], rev_ptr[w + 1]):
                u = rev_idx[r]
                if not allowed[u] or visited[u]:
                    continue
                _price(u, route, m, pos, d, nb, bc, bnode)
                if not incand[u] and bnode[u] >= 0:
                    cand[k] = u
                    incand[u] = True
                    k += 1
        j = 0
        for t in range(k):
            u = cand[t]
            if bnode[u] >= 0:
                cand[j] = u
                j += 1
            else:
                incand[u] = False
        k = j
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
def two_opt_g(route, m, d, nb, pos):
    """First-improvement granular 2-opt with fixed endpoints (symmetric ``d``): a move is tried
    only when one of its new edges joins a node to one of its neighbours. True if improved."""
    improved_any = False
    improved = True
    kk = nb.shape[1]
    while improved:
        improved = False
        for t in range(m - 1):
            x = route[t]
            y = route[t + 1]
            for s in range(kk):
                c = nb[x, s]
                q = pos[c]
                if q < 0:
                    continue
                if t + 1 < q <= m - 2:
                    e = route[q + 1]
                    if d[x, c] + d[y, e] - d[x, y] - d[c, e] < -EPS:
                        _reverse(route, t + 1, q, pos)
                        improved = True
                        improved_any = True
                        break
                elif q >= 0 and q + 1 < t <= m - 2:
                    f = route[q + 1]
                    if d[c, x] + d[f, y] - d[c, f] - d[x, y] < -EPS:
                        _reverse(route, q + 1, t, pos)
                        improved = True
                        improved_any = True
                        break
                # the same new edge (x, c) replacing the edges before x and before c
                if t >= 1:
                    w = route[t - 1]
                    if 1 <= q < t - 1:
                        g = route[q - 1]
                        if d[g, w] + d[c, x] - d[g, c] - d[w, x] < -EPS:
                            _reverse(route, q, t - 1, pos)
                            improved = True
                            improved_any = True
                            break
                    elif t + 1 < q <= m - 1:
                        g = route[q - 1]
                        if d[w, g] + d[x, c] - d[w, x] - d[g, c] < -EPS:
                            _reverse(route, t, q - 1, pos)
                            improved = True
                            improved_any = True
                            break
    return improved_any


@njit(cache=True)
def or_opt_g(route, m, d, sym, nb, pos, buf):
    """First-improvement granular or-opt: move 1-3 consecutive nodes (reversed too when
    symmetric) to an edge next to a neighbour of the segment's first or last node."""
    improved_any = False
    improved = True
    kk = nb.shape[1]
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
                ends = 1 if seg == 1 else 2
                for e in range(ends):
                    end = s0 if e == 0 else s1
                    for s in range(kk):
                        pc = pos[nb[end, s]]
                        if pc < 0:
                            continue
                        for j in (pc - 1, pc):
                            if j < 0 or j >= m - 1 or i - 1 <= j <= i + seg - 1:
                                continue
                            x = route[j]
                            y = route[j + 1]
                            dxy = d[x, y]
                            delta = gain - (d[x, s0] + d[s1, y] - dxy)
                            if delta > best:
                                best = delta
                                bj = j
                                brev = False
                            if sym and seg > 1:
                                delta = gain - (d[x, s1] + d[s0, y] - dxy)
                                if delta > best:
                                    best = delta
                                    bj = j
                                    brev = True
                if bj >= 0:
                    _move_segment(route, m, i, seg, bj, brev, buf)
                    set_pos(route, m, pos, 0)
                    improved = True
                    improved_any = True
                i += 1
    return improved_any


@njit(cache=True)
def shorten_g(route, m, d, sym, nb, pos, buf):
    """Alternate granular 2-opt and or-opt until neither shortens the route; returns the
    length."""
    while True:
        if sym:
            two_opt_g(route, m, d, nb, pos)
        if not or_opt_g(route, m, d, sym, nb, pos, buf):
            break
    return route_length(route, m, d)


@njit(cache=True)
def construct_g(route, m, g, visited, allowed, pos, mode, alpha, rs, buf, bufs):
    """Randomised granular construction: fill, shorten, fill again while shortening frees
    budget. Returns ``(m, length)``."""
    d, _, _, sym, nb, _, _ = g
    set_pos(route, m, pos, 0)
    length = route_length(route, m, d)
    while True:
        m0 = m
        m, length = fill_g(route, m, length, g, visited, allowed, pos, mode, alpha, rs, bufs, True)
        length = shorten_g(route, m, d, sym, nb, pos, buf)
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
    set_pos(route, m, pos, 0)
    length = route_length(route, m, d)
    unbounded = (d, rewards, np.inf, sym, nb, rev_ptr, rev_idx)
    m, length = fill_g(
        route, m, length, unbounded, visited, allowed, pos, mode, alpha, rs, bufs, True
    )
    length = shorten_g(route, m, d, sym, nb, pos, buf)
    keep = np.zeros(rewards.size, np.bool_)
    drops = 0
    while length > limit:
        wi, ws = worst_ratio(route, m, d, rewards, -1, keep)
        if wi < 0:
            break
        v = route[wi]
        m = remove_at(route, m, wi, 1)
        visited[v] = False
        pos[v] = -1
        length -= ws
        drops += 1
        if drops % 256 == 0:
            set_pos(route, m, pos, 0)
            length = shorten_g(route, m, d, sym, nb, pos, buf)
    set_pos(route, m, pos, 0)
    return m, shorten_g(route, m, d, sym, nb, pos, buf)


@njit(cache=True)
def perturb_g(route, m, g, visited, allowed, pos, i, seg, mode, alpha, rs, buf, bufs):
    """Remove the ``seg`` nodes from position ``i``, shorten and refill with them forbidden
    (rule ``mode``); returns ``(m, length)``."""
    d, _, _, sym, nb, _, _ = g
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
    length = shorten_g(route, m, d, sym, nb, pos, buf)
    m, length = fill_g(route, m, length, g, visited, allowed2, pos, mode, alpha, rs, bufs, False)
    return m, shorten_g(route, m, d, sym, nb, pos, buf)


@njit(cache=True)
def swap_g(route, m, length, g, visited, allowed, pos):
    """Best swap of a route node ``v`` (anywhere) for an unvisited node ``u`` (at its granular
    position) that raises the reward: for each ``u`` the route node of least reward whose
    removal saves enough, found by binary search over the savings sorted once per call
    (``O(m log m + n k)``). Returns ``(improved, m, length)``."""
    d, rewards, limit, _, nb, _, _ = g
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
    best = 0.0
    bu = -1
    bp = -1
    bi = -1
    for u in range(n):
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
            if gain > best:
                best = gain
                bu = u
                bp = p
                bi = i
            break
    if bu < 0:
        return False, m, length
    v = route[bi]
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
    ``(m, length)``."""
    d, _, _, sym, nb, _, _ = g
    set_pos(route, m, pos, 0)
    length = shorten_g(route, m, d, sym, nb, pos, buf)
    rescue = False
    while True:
        m0 = m
        m, length = fill_g(route, m, length, g, visited, allowed, pos, 0, 0.0, rs, bufs, rescue)
        rescue = False
        if m != m0:
            length = shorten_g(route, m, d, sym, nb, pos, buf)
            continue
        ok, m, length = swap_g(route, m, length, g, visited, allowed, pos)
        if ok:
            length = shorten_g(route, m, d, sym, nb, pos, buf)
            continue
        m1 = m
        m, length = fill_g(route, m, length, g, visited, allowed, pos, 0, 0.0, rs, bufs, True)
        if m == m1:
            break
        length = shorten_g(route, m, d, sym, nb, pos, buf)
    return m, length
