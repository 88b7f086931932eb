"""A greedy insertion heuristic: repeatedly insert the node with the best reward per detour.

Fast and deterministic; a baseline and a warm start, not a strong solver (use ``grasp``).
Each step evaluates every unvisited node at its cheapest insertion position in one numpy pass,
then 2-opt shortens the path to free budget for further insertions.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from eace_opt.deadline import WRITE_RESERVE_S, Deadline
from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.solvers.registry import register
from eace_opt.tolerance import budget_slack

__all__ = [
    "CLOSURE_MAX_NODES",
    "LARGE_INSTANCE_NODES",
    "closure_route",
    "fast_insertion_route",
    "greedy_route",
    "insert_greedily",
    "solve_greedy",
    "two_opt",
]


def two_opt(dist: np.ndarray, route: list[int], deadline: Deadline | None = None) -> list[int]:
    """First-improvement 2-opt with both endpoints fixed; returns a route no longer than before.
    With a ``deadline`` it stops when the deadline has passed (every route on the way is valid).

    On an asymmetric ``dist`` the change of a move includes the reversed segment's own edges
    (without it the moves need not shorten the route and the loop could cycle for minutes).
    """
    r = list(route)
    symmetric = bool(np.array_equal(dist, dist.T))
    improved = True
    while improved and len(r) > 3:
        improved = False
        for i in range(1, len(r) - 2):
            if deadline is not None and deadline.expired():
                return r
            a, b = r[i - 1], r[i]
            arr = np.asarray(r)
            js = np.arange(i + 1, len(r) - 1)
            c = arr[js]
            d = arr[js + 1]
            delta = dist[a, c] + dist[b, d] - dist[a, b] - dist[c, d]
            if not symmetric:
                delta = delta + _reversal_change(dist, arr, i, js)
            k = int(np.argmin(delta))
            if delta[k] < -1e-10:
                j = int(js[k])
                r[i : j + 1] = r[i : j + 1][::-1]
                improved = True
    return r


def _reversal_change(dist: np.ndarray, route: np.ndarray, i: int, js: np.ndarray) -> np.ndarray:
    """Length change of the edges inside ``route[i..j]`` when the segment is reversed, for
    each ``j`` of ``js``."""
    fwd = np.concatenate(([0.0], np.cumsum(dist[route[:-1], route[1:]])))
    bwd = np.concatenate(([0.0], np.cumsum(dist[route[1:], route[:-1]])))
    return (bwd[js] - bwd[i]) - (fwd[js] - fwd[i])


def greedy_route(instance: OPInstance, deadline: Deadline | None = None) -> list[int]:
    """The greedy ratio-insertion route of ``instance`` (start and end included), grown from
    :meth:`OPInstance.base_route` (a shortest start→end path when the direct move is too long).
    With a ``deadline``, the route grown so far when it passes (see :func:`insert_greedily`).
    """
    return insert_greedily(instance, list(instance.base_route()), deadline)


CLOSURE_MAX_NODES = 500
"""Largest instance :func:`closure_route` works on: the metric closure costs ``O(n^3)`` (about
0.2 s at 500 nodes)."""


def closure_route(instance: OPInstance) -> list[int] | None:
    """On a non-metric instance of at most :data:`CLOSURE_MAX_NODES` nodes, the greedy route
    of the metric closure expanded along shortest paths, when that expansion visits no node
    twice and fits the budget; else None.

    Insertion moves on a non-metric ``dist`` can miss routes that only a detour through
    several nodes at once reaches (``0-1-2-3-0`` when ``d(0, 2)`` is long); on the closure
    such a detour is a single insertion. None on metric instances, where the closure is
    ``dist`` itself.
    """
    if instance.num_nodes > CLOSURE_MAX_NODES or instance.is_metric:
        return None
    closure = instance.replace(dist=instance.shortest)
    route = greedy_route(closure)
    walk = [route[0]]
    for a, b in itertools.pairwise(route):
        walk.extend(instance.shortest_path(a, b)[1:])
    inner = walk[1:-1] if instance.is_tour else walk
    if len(set(inner)) != len(inner) or (instance.is_tour and instance.start in inner):
        return None
    return walk if instance.fits(instance.route_length(walk)) else None


def insert_greedily(
    instance: OPInstance, route: Sequence[int], deadline: Deadline | None = None
) -> list[int]:
    """Extend a feasible ``route`` by greedy ratio insertion of unvisited nodes, with 2-opt.

    Each step inserts the unvisited rewarded node with the best reward per detour at its
    cheapest position; when nothing fits, 2-opt shortens the route and the loop goes on.
    With a ``deadline`` the loop stops when it has passed and returns the route so far
    (feasible after every step); without one, or before it passes, the steps are the same.
    """
    dist, rewards, budget = instance.dist, instance.rewards, instance.budget
    route = [int(v) for v in route]
    if instance.is_tour and len(route) == 1:
        route = [route[0], route[0]]
    length = instance.route_length(route)
    free = np.ones(instance.num_nodes, dtype=bool)
    free[route] = False
    free[[instance.start, instance.end]] = False
    free &= rewards > 0
    while free.any():
        if deadline is not None and deadline.expired():
            break
        cand = np.flatnonzero(free)
        r = np.asarray(route)
        a, b = r[:-1], r[1:]
        detour = dist[np.ix_(a, cand)] + dist[np.ix_(cand, b)].T - dist[a, b][:, None]
        pos = np.argmin(detour, axis=0)
        best = detour[pos, np.arange(cand.size)]
        ok = length + best <= budget_slack(budget)
        if not ok.any():
            shorter = two_opt(dist, route, deadline)
            new_len = instance.route_length(shorter)
            if new_len < length - 1e-9:
                route, length = shorter, new_len
                continue
            break
        ratio = np.where(ok, rewards[cand] / (best + 1e-9), -np.inf)
        k = int(np.argmax(ratio))
        route.insert(int(pos[k]) + 1, int(cand[k]))
        length += float(best[k])
        free[cand[k]] = False
    return route


@register(
    "greedy",
    exact=False,
    description="greedy ratio insertion with 2-opt (baseline)",
    deadline=True,
)
def solve_greedy(
    instance: OPInstance,
    *,
    time_limit: float | None = None,
    seed: int | None = None,
    deadline: Deadline | None = None,
    **options: Any,
) -> Result:
    """Solve ``instance`` with greedy insertion; deterministic, ignores ``seed``.

    Honours ``time_limit`` (or ``deadline``, which then wins): when the limit passes before
    the insertions end, the route built so far is returned with status ``time_limit``.
    Without a limit, or when it does not bind, the route is the same as without one.
    """
    t0 = time.perf_counter()
    clock = Deadline.of(deadline, time_limit)
    inner = None if clock.unlimited else clock.early(WRITE_RESERVE_S)
    route = greedy_route(instance, inner)
    stopped = inner is not None and inner.expired()
    return Result.from_route(
        instance,
        route,
        status=Status.TIME_LIMIT if stopped else Status.FEASIBLE,
        solver="greedy",
        runtime_s=time.perf_counter() - t0 if deadline is None else clock.elapsed(),
        stats={"message": "stopped at the time limit; the route grown so far"} if stopped else {},
    )


LARGE_INSTANCE_NODES = 1000
"""From this many nodes the fallback of the exact solvers grows its route with
:func:`fast_insertion_route` rather than :func:`greedy_route`."""


def fast_insertion_route(instance: OPInstance, deadline: Deadline | None = None) -> list[int]:
    """Greedy ratio insertion for large instances: the rule of :func:`insert_greedily` (the
    unvisited rewarded node with the best reward per detour, at its cheapest position) with
    each node's cheapest position kept up to date after an insertion instead of recomputed,
    so a step costs ``O(n)`` plus the nodes whose cheapest edge was split. When nothing fits,
    2-opt shortens the route and the insertions go on. Stops at ``deadline`` with the route
    so far (feasible after every step). Ties may be broken differently from
    :func:`greedy_route`, so the routes can differ."""
    dist, rewards = instance.dist, instance.rewards
    slack = budget_slack(instance.budget)
    route = [int(v) for v in instance.base_route()]
    if instance.is_tour and len(route) == 1:
        route = [route[0], route[0]]
    free = np.ones(instance.num_nodes, dtype=bool)
    free[route] = False
    free[[instance.start, instance.end]] = False
    free &= rewards > 0
    while True:
        route, stuck = _insert_incrementally(instance, route, free, slack, deadline)
        if not stuck or not free.any():
            return route
        shorter = two_opt(dist, route, deadline)
        if instance.route_length(shorter) >= instance.route_length(route) - 1e-9:
            return route
        route = shorter


def _insert_incrementally(
    instance: OPInstance,
    route: list[int],
    free: np.ndarray,
    slack: float,
    deadline: Deadline | None,
) -> tuple[list[int], bool]:
    """Insert free nodes into ``route`` (``free`` is updated) until none fits (returns the
    route and True) or the deadline passes (False)."""
    dist, rewards = instance.dist, instance.rewards
    size = len(route) + int(free.sum())
    node = np.full(size, -1, dtype=np.int64)  # the node of each route slot
    nxt = np.full(size, -1, dtype=np.int64)  # the next slot (-1 for the last one)
    node[: len(route)] = route
    nxt[: len(route) - 1] = np.arange(1, len(route))
    slots = len(route)
    length = instance.route_length(route)
    best = np.full(instance.num_nodes, np.inf)
    tail = np.full(instance.num_nodes, -1, dtype=np.int64)

    def evaluate(cands: np.ndarray) -> bool:
        """Cheapest position of each of ``cands`` over every edge of the route, in chunks;
        False when the deadline passed first."""
        tails = np.flatnonzero(nxt[:slots] >= 0)
        a, b = node[tails], node[nxt[tails]]
        step = max(1, 2_000_000 // max(1, tails.size))
        for lo in range(0, cands.size, step):
            if deadline is not None and deadline.expired():
                return False
            part = cands[lo : lo + step]
            cost = dist[np.ix_(part, a)] + dist[np.ix_(part, b)] - dist[a, b][None, :]
            pos = np.argmin(cost, axis=1)
            best[part] = cost[np.arange(part.size), pos]
            tail[part] = tails[pos]
        return True

    if not evaluate(np.flatnonzero(free)):
        return route, False
    stuck = False
    while True:
        if deadline is not None and deadline.expired():
            break
        cand = np.flatnonzero(free)
        ok = length + best[cand] <= slack
        if not ok.any():
            stuck = True
            break
        ratio = np.where(ok, rewards[cand] / (best[cand] + 1e-9), -np.inf)
        v = int(cand[int(np.argmax(ratio))])
        a = int(tail[v])
        b = int(nxt[a])
        k = slots
        slots += 1
        node[k], nxt[k], nxt[a] = v, b, k
        length += float(best[v])
        free[v] = False
        cand = np.flatnonzero(free)
        if not cand.size:
            break
        u, w = int(node[a]), int(node[b])
        stale = tail[cand] == a
        d1 = dist[u, cand] + dist[cand, v] - dist[u, v]
        d2 = dist[v, cand] + dist[cand, w] - dist[v, w]
        fresh = cand[~stale]
        f1, f2 = d1[~stale], d2[~stale]
        take1 = f1 < best[fresh]
        best[fresh[take1]], tail[fresh[take1]] = f1[take1], a
        take2 = f2 < best[fresh]
        best[fresh[take2]], tail[fresh[take2]] = f2[take2], k
        if not evaluate(cand[stale]):
            break
    order = [0]
    while nxt[order[-1]] >= 0:
        order.append(int(nxt[order[-1]]))
    return [int(node[s]) for s in order], stuck
