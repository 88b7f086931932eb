"""Compiled inner loops of the GRASP: construction, local search and path relinking.

Every function works in place on a route buffer ``route`` (int64, capacity ``n + 2``) whose
first ``m`` entries are the route from start to end (a closed tour repeats the depot at both
ends, so tours and paths share one code path with fixed endpoints). ``visited`` flags the
nodes on the route; ``allowed`` flags the nodes that may ever be inserted (positive reward,
not an endpoint). ``limit`` is the budget plus the feasibility tolerance.

Randomness comes in as an array ``rnd`` of uniforms in [0, 1) drawn by the caller's
``numpy.random.Generator`` and read cyclically through ``state[0]``, so the kernels hold no
random state of their own and results are reproducible with and without numba.

The functions are compiled with numba when it is installed (``cache=True``); without numba
they run as plain Python, identical but much slower.
"""

from __future__ import annotations

import numpy as np

try:  # pragma: no cover - exercised by the import itself
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency; keep a pure-Python fallback

    def njit(*args, **kwargs):  # type: ignore[no-redef]
        """Identity decorator used when numba is missing."""
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


EPS = 1e-9
"""Minimum length decrease that counts as an improvement (avoids cycling on round-off)."""

RATIO_EPS = 1e-9
"""Added to insertion detours in the ratio score / detour."""


@njit(cache=True)
def draw(rnd, state):
    """Next uniform from the cyclic random array."""
    k = state[0]
    state[0] = k + 1
    return rnd[k % rnd.size]


@njit(cache=True)
def route_length(route, m, d):
    """Length of the first ``m`` entries of ``route``."""
    s = 0.0
    for i in range(m - 1):
        s += d[route[i], route[i + 1]]
    return s


@njit(cache=True)
def route_reward(route, m, rewards, is_tour):
    """Reward of the route (a tour's depot counted once)."""
    s = 0.0
    last = m - 1 if is_tour and m > 1 else m
    for i in range(last):
        s += rewards[route[i]]
    return s


# --------------------------------------------------------------------------- length reduction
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


# --------------------------------------------------------------------------- insertion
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
def fill(route, m, length, d, dt, rewards, visited, allowed, limit, mode, alpha, rnd, state):
    """Insert nodes until none fits; returns ``(m, length)``.

    ``mode`` 0: RCL on the ratio reward / detour; 1: random-greedy (best ratio among a random
    sample of ``ceil((1 - alpha) |CL|)`` candidates); 2: RCL on the reward alone. ``alpha``
    0 is pure greedy, 1 pure random.
    """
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
    return fill_from(
        route, m, length, d, dt, rewards, visited, limit, mode, alpha, rnd, state, cand, k, bc,
        bnode,
    )  # fmt: skip


@njit(cache=True)
def fill_from(
    route, m, length, d, dt, rewards, visited, limit, mode, alpha, rnd, state, cand, k, bc, bnode
):
    """:func:`fill` from given candidates ``cand[:k]`` with their cheapest detours ``bc`` and
    the node ``bnode`` after which each goes. The detours are updated in O(1) after each
    insertion, unless the candidate's best edge was the one split (then rescanned)."""
    n = rewards.size
    pos = np.empty(n, np.int64)
    for p in range(m - 1, -1, -1):
        pos[route[p]] = p
    g = np.empty(n)
    feas = np.empty(n, np.int64)
    while k > 0:
        nf = 0
        gmax = -np.inf
        gmin = np.inf
        for t in range(k):
            u = cand[t]
            if length + bc[u] <= limit:
                feas[nf] = t
                nf += 1
                val = rewards[u] if mode == 2 else rewards[u] / (max(bc[u], 0.0) + RATIO_EPS)
                g[t] = val
                gmax = max(gmax, val)
                gmin = min(gmin, val)
        if nf == 0:
            break
        if mode == 1:
            size = max(1, int(np.ceil((1.0 - alpha) * nf)))
            chosen = -1
            for s in range(size):
                r = s + int(draw(rnd, state) * (nf - s))
                tmp = feas[s]
                feas[s] = feas[r]
                feas[r] = tmp
                if chosen < 0 or g[feas[s]] > g[chosen]:
                    chosen = feas[s]
        else:
            thr = gmax - alpha * (gmax - gmin)
            nr = 0
            for s in range(nf):
                if g[feas[s]] >= thr:
                    feas[nr] = feas[s]
                    nr += 1
            chosen = feas[min(nr - 1, int(draw(rnd, state) * nr))]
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
def construct(route, m, d, dt, rewards, visited, allowed, limit, sym, mode, alpha, rnd, state, buf):
    """Randomised construction: fill, shorten, fill again while shortening frees budget.

    ``mode`` 0-2 as in :func:`fill`; mode 3 is ratio RCL filling followed by insertions that
    remove a path segment when the budget is exceeded (:func:`segment_insertions`).
    """
    fmode = 0 if mode == 3 else mode
    length = route_length(route, m, d)
    while True:
        m0 = m
        m, length = fill(
            route, m, length, d, dt, rewards, visited, allowed, limit, fmode, alpha, rnd, state
        )
        length = shorten(route, m, d, sym, buf)
        if m == m0:
            break
    if mode == 3:
        m, length = segment_insertions(
            route, m, length, d, dt, rewards, visited, allowed, limit, sym, alpha, rnd, state, buf
        )
    return m, length


@njit(cache=True)
def segment_insertions(
    route, m, length, d, dt, rewards, visited, allowed, limit, sym, alpha, rnd, state, buf
):
    """Insert a node at its best position and remove the cheapest path segment that restores
    the budget, choosing among reward-increasing moves with an RCL on the reward gain."""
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
            # route after insertion, in tmp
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
        thr = gmax - alpha * (gmax - gmin)
        nr = 0
        for t in range(k):
            if gains[cand[t]] >= thr:
                cand[nr] = cand[t]
                nr += 1
        u = cand[min(nr - 1, int(draw(rnd, state) * nr))]
        m = insert_at(route, m, ins_p[u], u)
        visited[u] = True
        a = seg_a[u]
        b = seg_b[u]
        for q in range(a, b + 1):
            visited[route[q]] = False
        m = remove_at(route, m, a, b - a + 1)
        length = shorten(route, m, d, sym, buf)
        m, length = fill(
            route, m, length, d, dt, rewards, visited, allowed, limit, 0, 0.0, rnd, state
        )
    return m, length


# --------------------------------------------------------------------------- score moves
@njit(cache=True)
def top3(route, m, d, dt, visited, allowed):
    """The three cheapest insertion detours (and positions) of every insertable node."""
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
    the edge ``(pa, qa)`` appears (lower-bound test from the three cheapest insertions)."""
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
def insert_drop(route, m, length, d, dt, rewards, visited, allowed, limit, top_c, top_p, work):
    """Insert a node that does not fit at its cheapest position, then drop the nodes with the
    worst reward / saving until the budget holds; apply the first move that raises the
    reward. Returns ``(improved, m, length)``."""
    n = rewards.size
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
            wi = -1
            wg = np.inf
            ws = 0.0
            for i in range(1, m2 - 1):
                v = work[i]
                if v == u:
                    continue
                sv = d[work[i - 1], v] + d[v, work[i + 1]] - d[work[i - 1], work[i + 1]]
                g = rewards[v] / (max(sv, 0.0) + RATIO_EPS)
                if g < wg:
                    wg = g
                    wi = i
                    ws = sv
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
def exchange(route, m, length, d, dt, rewards, visited, allowed, limit):
    """Best swap of a visited node for an unvisited one that raises the reward, or keeps it
    and shortens the route. Returns ``(improved, m, length)``."""
    n = rewards.size
    if m <= 2:
        return False, m, length
    top_c, top_p = top3(route, m, d, dt, visited, allowed)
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
def remove_refill(
    route, m, length, d, dt, rewards, visited, allowed, limit, sym, order, rnd, state, buf, work
):
    """Remove 1 or 2 consecutive nodes, shorten the gap by refilling greedily with the removed
    nodes forbidden; accept the first result that is better (reward, then length).

    ``order`` is a random priority per node that fixes the scan order. Returns
    ``(improved, m, length)``.
    """
    n = rewards.size
    reward0 = 0.0
    for i in range(1, m - 1):
        reward0 += rewards[route[i]]
    idx = np.empty(m, np.int64)
    keys = np.empty(m)
    cnt = 0
    for i in range(1, m - 1):
        idx[cnt] = i
        keys[cnt] = order[route[i]]
        cnt += 1
    perm = np.argsort(keys[:cnt])
    top_c, top_p = top3(route, m, d, dt, visited, allowed)
    cand = np.empty(n, np.int64)
    bc = np.empty(n)
    bnode = np.empty(n, np.int64)
    allowed2 = allowed.copy()
    vis2 = visited.copy()
    for seg in range(1, 3):
        for t in range(cnt):
            i = idx[perm[t]]
            if i + seg > m - 1:
                continue
            pa = route[i - 1]
            qa = route[i + seg]
            saving = -d[pa, qa]
            for q in range(i - 1, i + seg):
                saving += d[route[q], route[q + 1]]
            for q in range(i, i + seg):
                allowed2[route[q]] = False
            fits = _any_fits(
                top_c, top_p, d, dt, visited, allowed2, i - 1, i + seg - 1, pa, qa,
                limit - length + saving,
            )  # fmt: skip
            for q in range(i, i + seg):
                allowed2[route[q]] = allowed[route[q]]
            if not fits:
                continue
            for q in range(m):
                work[q] = route[q]
            for q in range(n):
                vis2[q] = visited[q]
            lost = 0.0
            for q in range(i, i + seg):
                u = route[q]
                allowed2[u] = False
                vis2[u] = False
                lost += rewards[u]
            m2 = remove_at(work, m, i, seg)
            len2 = length - saving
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
            m2, len2 = fill_from(
                work, m2, len2, d, dt, rewards, vis2, limit, 0, 0.0, rnd, state, cand, k, bc,
                bnode,
            )  # fmt: skip
            for q in range(i, i + seg):
                allowed2[route[q]] = allowed[route[q]]
            gained = 0.0
            for q in range(1, m2 - 1):
                gained += rewards[work[q]]
            if gained > reward0 + 1e-12 or (gained >= reward0 - 1e-12 and len2 < length - EPS):
                for q in range(m2):
                    route[q] = work[q]
                for q in range(n):
                    visited[q] = vis2[q]
                len2 = shorten(route, m2, d, sym, buf)
                return True, m2, len2
    return False, m, length


@njit(cache=True)
def local_search(
    route, m, d, dt, rewards, visited, allowed, limit, sym, order, rnd, state, buf, work
):
    """Alternate length reduction (2-opt, or-opt) and score moves (insert, exchange,
    remove-and-refill) until none improves. Returns ``(m, length)``."""
    length = shorten(route, m, d, sym, buf)
    while True:
        m0 = m
        m, length = fill(
            route, m, length, d, dt, rewards, visited, allowed, limit, 0, 0.0, rnd, state
        )
        if m != m0:
            length = shorten(route, m, d, sym, buf)
            continue
        ok, m, length = exchange(route, m, length, d, dt, rewards, visited, allowed, limit)
        if ok:
            length = shorten(route, m, d, sym, buf)
            continue
        top_c, top_p = top3(route, m, d, dt, visited, allowed)
        ok, m, length = insert_drop(
            route, m, length, d, dt, rewards, visited, allowed, limit, top_c, top_p, work
        )
        if ok:
            length = shorten(route, m, d, sym, buf)
            continue
        ok, m, length = remove_refill(
            route,
            m,
            length,
            d,
            dt,
            rewards,
            visited,
            allowed,
            limit,
            sym,
            order,
            rnd,
            state,
            buf,
            work,
        )
        if not ok:
            break
    return m, length


# --------------------------------------------------------------------------- path relinking
@njit(cache=True)
def relink(route, m, d, dt, rewards, visited, allowed, limit, sym, guide, buf, best_route):
    """Walk from ``route`` towards the node set ``guide``, keep the best intermediate.

    Each step inserts the guiding node with the best ratio at its cheapest position; while
    the budget is exceeded the route is shortened and then the initiating-only node with the
    worst reward / saving is dropped. Returns ``(best_m, best_reward)``; ``best_m`` is 0 when
    no intermediate differs from both ends.
    """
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
        while length > limit:
            wi = -1
            wg = np.inf
            for i in range(1, m - 1):
                v = route[i]
                if guide[v]:
                    continue
                s = d[route[i - 1], v] + d[v, route[i + 1]] - d[route[i - 1], route[i + 1]]
                g = rewards[v] / (max(s, 0.0) + RATIO_EPS)
                if g < wg:
                    wg = g
                    wi = i
            if wi < 0:
                break
            v = route[wi]
            s = d[route[wi - 1], v] + d[v, route[wi + 1]] - d[route[wi - 1], route[wi + 1]]
            m = remove_at(route, m, wi, 1)
            visited[v] = False
            length -= s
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


@njit(cache=True)
def perturb(
    route, m, d, dt, rewards, visited, allowed, limit, sym, i, seg, mode, alpha, rnd, state, buf
):
    """Remove the ``seg`` nodes from position ``i`` and refill (RCL ``mode``, ``alpha``) with
    them forbidden, then shorten; the local search afterwards may bring them back.
    Returns ``(m, length)``."""
    seg = min(seg, m - 1 - i)
    if seg <= 0:
        return m, route_length(route, m, d)
    allowed2 = allowed.copy()
    for q in range(i, i + seg):
        allowed2[route[q]] = False
        visited[route[q]] = False
    m = remove_at(route, m, i, seg)
    length = shorten(route, m, d, sym, buf)
    m, length = fill(
        route, m, length, d, dt, rewards, visited, allowed2, limit, mode, alpha, rnd, state
    )
    return m, shorten(route, m, d, sym, buf)
