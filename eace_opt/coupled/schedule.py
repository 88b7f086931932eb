"""Take-off times and holds that keep several UAVs apart: a stagger and a repairing post-check.

The timeline of a tour with k UAVs (all times in seconds from the start of the tour):

- UAV ``i`` takes off from the release pair at ``o_i``; the UGV waits at v_rel until the last
  take-off ``D = max o_i`` and then drives its walk, arriving at the collect at
  ``A = D + T_ugv``;
- UAV ``i`` flies its walk at ``v_uav`` (straight segments between the nodes' ``pos``, each
  edge taking ``length / v_uav``) and may hover at its nodes (``dwell_s[i][j]`` seconds at
  the ``j``-th node of its walk); it lands at the collect at
  ``ℓ_i = o_i + f_i + Σ_j dwell_s[i][j]``, which must not be before ``A`` (the UGV is there);
- a UAV is airborne on ``[o_i, ℓ_i]`` (before and after it sits on the UGV): its airborne
  time ``ℓ_i - o_i`` must be at most τ̄, and any two airborne UAVs at least
  ``separation_m`` apart at every instant.

The planner's mechanism is a stagger, landing slots and a repair. UAVs take off
``takeoff_interval_s`` apart (the UGV's budget reserves that window, see
:attr:`~eace_opt.coupled.instance.CoupledInstance.ugv_budget_m`), so on diverging first
edges they are apart from the start. They land in take-off order, one interval apart: the
first at ``max(a_0, A)`` (hovering at the collect if it is early: it is alone there), each
later one no earlier than an interval after the one before. A UAV that would arrive before
its slot holds at one node of its walk (the latest node whose hold keeps every flight clear,
searched backwards from the collect). The post-check computes the exact least distance of
every pair of piecewise-linear flights and, at each take-off and landing, the distance of
every other airborne UAV to the column swept then. The climb and descent are instantaneous
in the cost model and, as executed (:mod:`eace_opt.exploration.execution`), a straight line
between the UAV docked on the UGV (at the ground node: the UGV waits at v_rel for the
take-offs and sits at v_col for the landings) and the air node, which may lie up to the
projection radius aside; so the column counted is the vertical strip between the air node
and the ground node's position, from the air node's height down to the floor, which holds
that line whatever the docking height (and is the vertical column when the two are one
above the other). Two columns swept at one instant must be that far apart, strip from
strip. A UAV that no hold clears is delayed by half an interval at a time, at its take-off
or at its landing (a later slot keeps it farther from the collect while the UAV before
comes down), the fewest delays first; one that no delay within τ̄ clears stays on the UGV
(its walk is dropped, the rewards are recounted). Take-off orders are tried until
one grounds nobody (k <= 3 gives at most 6); otherwise the order keeping the most reward
aloft, then the earliest finish, wins.

The validator (:mod:`eace_opt.coupled.validation`) recomputes the distances on its own.
"""

from __future__ import annotations

import itertools
from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np

from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.result import walk_reward
from eace_opt.tolerance import fits_budget

__all__ = [
    "Flight",
    "Schedule",
    "column_distance",
    "columns_distance",
    "flight",
    "least_distance",
    "schedule_flights",
]

SEPARATION_TOL = 1e-6
"""Distances within this of the separation count as separated (m)."""

HOLD_CANDIDATES = 12
"""Walk nodes (counted back from the collect) tried as a UAV's holding point."""

MAX_DELAYS = 8
"""Half-interval delays (of the take-off and the landing together) tried before a UAV is
grounded."""

Walk = tuple[Hashable, ...]


@dataclass(frozen=True)
class Flight:
    """One UAV's timed trajectory: positions ``points[j]`` at times ``times[j]``, linear in
    between; airborne from ``times[0]`` to ``times[-1]``."""

    times: np.ndarray
    points: np.ndarray

    def at(self, t: np.ndarray) -> np.ndarray:
        """Positions at times ``t`` (clamped to the flight)."""
        return np.stack([np.interp(t, self.times, self.points[:, c]) for c in range(3)], axis=1)


def flight(
    instance: CoupledInstance,
    walk: Sequence[Hashable],
    takeoff_s: float,
    dwell_s: Sequence[float] | None = None,
) -> Flight:
    """The flight of ``walk`` taking off at ``takeoff_s``, hovering ``dwell_s[j]`` at node j."""
    g = instance.uav_graph
    dwell = [0.0] * len(walk) if dwell_s is None else [float(x) for x in dwell_s]
    times, pts = [], []
    t = float(takeoff_s)
    for j, u in enumerate(walk):
        if j:
            t += float(g.edges[walk[j - 1], u]["length"]) / instance.v_uav
        p = np.asarray(g.nodes[u]["pos"], dtype=float)[:3]
        times.append(t)
        pts.append(p)
        if dwell[j] > 0:
            t += dwell[j]
            times.append(t)
            pts.append(p)
    return Flight(np.asarray(times), np.asarray(pts))


def least_distance(a: Flight, b: Flight) -> tuple[float, float]:
    """The least distance between two flights while both are airborne and when it occurs
    (``(inf, nan)`` when they are never airborne together); exact on linear pieces."""
    lo, hi = max(a.times[0], b.times[0]), min(a.times[-1], b.times[-1])
    if lo > hi:
        return float("inf"), float("nan")
    ts = np.concatenate([a.times, b.times, [lo, hi]])
    ts = np.unique(ts[(ts >= lo) & (ts <= hi)])
    d = a.at(ts) - b.at(ts)
    dt = np.diff(ts)
    w = np.zeros((len(dt), 3))
    moving = dt > 0
    w[moving] = (d[1:][moving] - d[:-1][moving]) / dt[moving, None]
    ww = np.einsum("ij,ij->i", w, w)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ww > 0, -np.einsum("ij,ij->i", d[:-1], w) / ww, 0.0)
    s = np.clip(s, 0.0, np.where(moving, dt, 0.0))
    inner = np.linalg.norm(d[:-1] + s[:, None] * w, axis=1)
    ends = np.linalg.norm(d, axis=1)
    cand_t = np.concatenate([ts, ts[:-1] + s])
    cand_d = np.concatenate([ends, inner])
    j = int(np.argmin(cand_d))
    return float(cand_d[j]), float(cand_t[j])


def _point_segment_2d(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance in the plane from ``p`` to the segment ``a``-``b`` (all ``(x, y)``)."""
    ab = b - a
    n = float(ab @ ab)
    s = 0.0 if n <= 0 else min(max(float((p - a) @ ab) / n, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + s * ab)))


def _segments_2d(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> float:
    """Distance in the plane between the segments ``a``-``b`` and ``c``-``d``."""

    def side(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    if side(a, b, c) * side(a, b, d) < 0 and side(c, d, a) * side(c, d, b) < 0:
        return 0.0
    return min(
        _point_segment_2d(a, c, d),
        _point_segment_2d(b, c, d),
        _point_segment_2d(c, a, b),
        _point_segment_2d(d, a, b),
    )


def column_distance(p: np.ndarray, top: np.ndarray, base: np.ndarray | None = None) -> float:
    """Distance from ``p`` to the column between the carrier and the air node ``top``.

    The column is the vertical strip between the vertical line under ``top`` and the one
    through ``base`` (the carrier's position; only its ``x, y`` count), from ``top``'s
    height down to the floor: it holds the straight climb or descent from a UAV docked at
    ``base`` to ``top`` at any docking height below ``top``. Without ``base`` (or with
    ``base`` right under ``top``) it is the vertical column under ``top``.
    """
    p, top = np.asarray(p, dtype=float), np.asarray(top, dtype=float)
    foot = top[:2] if base is None else np.asarray(base, dtype=float)[:2]
    above = max(0.0, float(p[2]) - float(top[2]))
    return float(np.hypot(_point_segment_2d(p[:2], top[:2], foot), above))


def columns_distance(
    top_a: np.ndarray, base_a: np.ndarray, top_b: np.ndarray, base_b: np.ndarray
) -> float:
    """Distance between two columns (see :func:`column_distance`) swept at one instant:
    both reach down to the floor, so it is the plane distance of their footprints."""
    a, b = np.asarray(top_a, dtype=float)[:2], np.asarray(base_a, dtype=float)[:2]
    c, d = np.asarray(top_b, dtype=float)[:2], np.asarray(base_b, dtype=float)[:2]
    return _segments_2d(a, b, c, d)


@dataclass(frozen=True)
class Schedule:
    """The repaired team: walks (``()`` for a grounded UAV), take-off and landing times and
    per-node holds, ordered by take-off (grounded UAVs last), and what the repair did."""

    walks: tuple[Walk, ...]
    takeoff_s: tuple[float, ...]
    landing_s: tuple[float, ...]
    dwell_s: tuple[tuple[float, ...], ...]
    grounded: int
    delays: int


@dataclass
class _Plan:
    """UAVs placed so far: take-off order, offsets, holding node and landing delay (beyond
    its slot) per UAV."""

    order: list[int]
    offsets: dict[int, float]
    hold: dict[int, int]
    late: dict[int, float]


class _Planner:
    """Landing slots, holds and the separation check for one set of walks."""

    def __init__(self, instance: CoupledInstance, walks: Sequence[Walk], ugv_time_s: float) -> None:
        self.instance, self.walks, self.ugv_time_s = instance, walks, ugv_time_s
        self.flight_s = [
            instance.path_length("uav", w) / instance.v_uav if w else 0.0 for w in walks
        ]
        self.gap = instance.takeoff_interval_s
        self.bases = [self._bases(w) for w in walks]

    def _bases(self, walk: Walk) -> tuple[np.ndarray, np.ndarray]:
        """Where the carrier is at the take-off and at the landing of ``walk``: the release
        ground node and the collect's ground node (the air node itself when unknown)."""
        inst = self.instance
        if not walk:
            return np.zeros(3), np.zeros(3)

        def ground(g: Hashable | None, air: Hashable) -> np.ndarray:
            node = inst.ugv_graph.nodes[g] if g in inst.ugv_graph else inst.uav_graph.nodes[air]
            return np.asarray(node["pos"], dtype=float)[:3]

        return ground(inst.release[0], walk[0]), ground(inst.projection.get(walk[-1]), walk[-1])

    def columns(self, i: int, fl: Flight) -> tuple[tuple[float, np.ndarray, np.ndarray], ...]:
        """The take-off and landing columns of UAV ``i`` flying ``fl``: (time, air node,
        carrier position) each."""
        up, down = self.bases[i]
        return (fl.times[0], fl.points[0], up), (fl.times[-1], fl.points[-1], down)

    def timing(self, plan: _Plan) -> tuple[dict[int, float], dict[int, list[float]]]:
        """Landing times and per-node holds of the placed UAVs (landing slots in order)."""
        arrive = max(plan.offsets.values()) + self.ugv_time_s
        land: dict[int, float] = {}
        dwell: dict[int, list[float]] = {}
        prev: float | None = None
        for i in plan.order:
            a = plan.offsets[i] + self.flight_s[i]
            slot = max(a, arrive) if prev is None else max(a, arrive, prev + self.gap)
            slot += plan.late.get(i, 0.0)
            hold = [0.0] * len(self.walks[i])
            if slot > a:
                hold[plan.hold.get(i, len(hold) - 1)] = slot - a
            land[i], dwell[i], prev = slot, hold, slot
        return land, dwell

    def ok(self, plan: _Plan) -> tuple[bool, dict[int, float], dict[int, list[float]]]:
        """Whether every airborne time fits τ̄ and every pair keeps the separation."""
        inst = self.instance
        land, dwell = self.timing(plan)
        for i, o in plan.offsets.items():
            if not fits_budget(land[i] - o, inst.max_flight_time_s):
                return False, land, dwell
        fl = {i: flight(inst, self.walks[i], plan.offsets[i], dwell[i]) for i in plan.order}
        for i, j in itertools.combinations(plan.order, 2):
            if least_distance(fl[i], fl[j])[0] < inst.separation_m - SEPARATION_TOL:
                return False, land, dwell
        cols = {i: self.columns(i, fl[i]) for i in plan.order}
        for i in plan.order:  # the take-off and landing columns, swept at one instant
            for t, top, base in cols[i]:
                for j in plan.order:
                    if j == i or not fl[j].times[0] <= t <= fl[j].times[-1]:
                        continue
                    same = [c for c in cols[j] if abs(c[0] - t) <= SEPARATION_TOL]
                    if same:
                        gap = columns_distance(top, base, same[0][1], same[0][2])
                    else:
                        gap = column_distance(fl[j].at(np.array([t]))[0], top, base)
                    if gap < inst.separation_m - SEPARATION_TOL:
                        return False, land, dwell
        return True, land, dwell

    def place(self, plan: _Plan, i: int) -> tuple[_Plan | None, int]:
        """``plan`` with UAV ``i`` added, or None; the half-interval delays used.

        The fewest delays first, each split every way between the take-off (clearing the
        release's column and the first edges) and the landing (clearing the collect's column
        when the UAV before lands), then every holding node.
        """
        n = len(self.walks[i])
        holds = list(range(n - 1, max(n - 1 - HOLD_CANDIDATES, 0) - 1, -1))
        base = 0.0 if not plan.offsets else max(plan.offsets.values()) + self.gap
        step = max(self.gap / 2, 1e-3)
        for m in range(MAX_DELAYS + 1):
            for up in range(m, -1, -1):
                offsets = {**plan.offsets, i: base + up * step}
                late = {**plan.late, i: (m - up) * step}
                for h in holds:
                    trial = _Plan([*plan.order, i], offsets, {**plan.hold, i: h}, late)
                    if self.ok(trial)[0]:
                        return trial, m
        return None, MAX_DELAYS


def schedule_flights(
    instance: CoupledInstance, walks: Sequence[Sequence[Hashable]], ugv_time_s: float
) -> Schedule:
    """Take-off times, holds and landings for ``walks`` (one per UAV; ``()``: on the UGV).

    Staggered take-offs, landing slots, holds and delays where two flights come closer than
    ``instance.separation_m``, and grounding of a UAV nothing clears (module docstring).
    """
    k = len(walks)
    ws = [tuple(w) for w in walks]
    planner = _Planner(instance, ws, ugv_time_s)
    flying = [i for i, w in enumerate(ws) if w]
    best: tuple[tuple[float, float], _Plan, int] | None = None
    for order in itertools.permutations(flying):
        plan, delays = _Plan([], {}, {}, {}), 0
        for i in order:
            placed, m = planner.place(plan, i)
            delays += m
            if placed is not None:
                plan = placed
        land = planner.timing(plan)[0] if plan.order else {}
        kept = [u for i in plan.order for u in ws[i]]
        key = (walk_reward(instance.uav_graph, kept), -max(land.values(), default=0.0))
        if best is None or key > best[0]:
            best = (key, plan, delays)
        if len(plan.order) == len(flying):
            break
    if best is None or not best[1].order:
        return Schedule(tuple(() for _ in ws), (0.0,) * k, (0.0,) * k, ((),) * k, 0, 0)
    _, plan, delays = best
    land, dwell = planner.timing(plan)
    down = [i for i in range(k) if i not in plan.offsets]
    return Schedule(
        tuple(ws[i] for i in plan.order) + tuple(() for _ in down),
        tuple(plan.offsets[i] for i in plan.order) + (0.0,) * len(down),
        tuple(land[i] for i in plan.order) + (0.0,) * len(down),
        tuple(tuple(dwell[i]) for i in plan.order) + ((),) * len(down),
        grounded=len(flying) - len(plan.order),
        delays=delays,
    )
