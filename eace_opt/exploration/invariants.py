"""Invariants of the executed motion, checked against the ground truth.

The checker reads only the trajectory log (:mod:`eace_opt.exploration.trajectory`), the
ground-truth world's boxes and the robot parameters; it imports no planner, roadmap, map or
solver module (an import-linter contract keeps it so). Per tour it checks:

- ``uav_airborne_time``: each flight, from the first pose off the carrier to the last
  (hovering while waiting included), lasts at most τ̄ (a flight cut by the mission's
  cut-off counts up to the cut-off);
- ``ugv_time_in_flight``: while the UAV is airborne the UGV drives at most τ̄ (the coupled
  tour's rendezvous; 0 for TERRA, whose UGV waits);
- ``uav_collision_free`` / ``ugv_collision_free``: the UAV body (cube of half-extent
  ``body_half_m``) at every airborne pose, and the UGV body (footprint box from the floor to
  ``height_m``) at every pose, overlap no ground-truth box and, in a mesh world, no triangle
  of the model (exact separating-axis test, :mod:`eace_opt.exploration.box_triangle`);
- ``ugv_on_floor``: under the centre of every UGV pose the highest box top or model triangle
  below the body's top lies within ``max_step_m`` of the body's bottom (no driving over a
  hole, a pit or a step beyond the limit; :mod:`eace_opt.exploration.floor_support`);
- ``takeoff_on_carrier`` / ``landing_on_carrier``: the first and last airborne pose of each
  flight lies above the carrier's logged pose at that time, within the projection radius
  horizontally; every docked pose rides on the carrier;
- ``speed_limits``: between consecutive samples no robot moves faster than its speed (a
  jump is a teleport); the vertical take-off/landing column is instantaneous in the paper's
  cost model and exempt;
- ``clock_monotone``: sample times never decrease and stay within the tour, which starts
  no earlier than the previous one ended;
- ``tour_continuity``: each robot starts the tour where it ended the previous one.

With several UAVs (the log's ``extra_uavs``) every UAV check runs on each UAV's track (a
check passes when it passes for all of them; the detail names the first UAV that fails) and
one more is added when a separation is given:

- ``uav_separation``: while two UAVs are both off the carrier, their logged poses (linear
  between samples) stay at least the separation apart. The least distance is exact: on
  every common time piece of the two tracks both move linearly, and at an instant logged
  several times (a take-off or landing column) the whole polyline of that instant counts;
  docked poses never do.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from eace_opt.boxes import Box
from eace_opt.exploration.box_triangle import boxes_hit_triangles
from eace_opt.exploration.floor_support import floor_heights
from eace_opt.exploration.trajectory import TourLog, Track
from eace_opt.robots import UAVParams, UGVParams

__all__ = [
    "TRAJECTORY_CHECKS",
    "Check",
    "Limits",
    "boxes_overlap",
    "check_logs",
    "check_tour_log",
]

Tris = NDArray[np.float64] | None
"""A mesh world's triangles ``(m, 3, 3)``, or None for a box world."""

TIME_TOL = 1e-6
POS_TOL = 1e-3
TRAJECTORY_CHECKS = (
    "uav_airborne_time",
    "ugv_time_in_flight",
    "uav_collision_free",
    "ugv_collision_free",
    "ugv_on_floor",
    "takeoff_on_carrier",
    "landing_on_carrier",
    "speed_limits",
    "clock_monotone",
    "tour_continuity",
)
"""Names of the checks :func:`check_tour_log` evaluates (those that apply to a tour)."""


@dataclass(frozen=True)
class Check:
    """One invariant on one tour: ``ok`` and a human-readable ``detail``; ``scope`` is
    ``trajectory`` (executed motion vs ground truth) or ``plan`` (a planner's claim)."""

    name: str
    ok: bool
    detail: str = ""
    scope: str = "trajectory"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return asdict(self)


@dataclass(frozen=True)
class Limits:
    """What the checker needs to know of the robots (Table I) and the rendezvous radius."""

    max_flight_time_s: float
    uav_speed_mps: float
    ugv_speed_mps: float
    uav_half_m: float
    ugv_footprint_half_m: float
    ugv_height_m: float
    ugv_sensor_z_m: float
    projection_radius_m: float
    ugv_max_step_m: float = 0.05

    @classmethod
    def from_params(cls, uav: UAVParams, ugv: UGVParams, projection_radius_m: float) -> Limits:
        """Limits of the Table I robots with rendezvous radius ``projection_radius_m``."""
        return cls(
            float(uav.max_flight_time_s),
            float(uav.speed_mps),
            float(ugv.speed_mps),
            float(uav.body_half_m),
            float(ugv.footprint_half_m),
            float(ugv.height_m),
            float(ugv.sensor_z_m),
            float(projection_radius_m),
            float(ugv.max_step_m),
        )


def boxes_overlap(
    lo: NDArray[np.float64], hi: NDArray[np.float64], boxes: Sequence[Box], tol: float = 1e-6
) -> NDArray[np.bool_]:
    """``(n,)`` bool: body box ``[lo[i], hi[i]]`` overlaps some box by more than ``tol``
    on every axis (touching is not a collision)."""
    lo, hi = np.atleast_2d(lo), np.atleast_2d(hi)
    out = np.zeros(len(lo), dtype=bool)
    for b in boxes:
        blo, bhi = np.asarray(b.lo), np.asarray(b.hi)
        out |= np.all((lo < bhi - tol) & (hi > blo + tol), axis=1)
    return out


def _flights(track: Track) -> list[tuple[int, int]]:
    """Index ranges ``[i, j]`` of consecutive samples off the carrier (not ``docked``)."""
    off = np.array([m != "docked" for m in track.mode], dtype=bool)
    runs, i = [], 0
    while i < len(off):
        if off[i]:
            j = i
            while j + 1 < len(off) and off[j + 1]:
                j += 1
            runs.append((i, j))
            i = j + 1
        else:
            i += 1
    return runs


def _airborne(log: TourLog, lim: Limits) -> Check:
    worst = 0.0
    for i, j in _flights(log.uav):
        worst = max(worst, float(log.uav.t[j] - log.uav.t[i]))
    ok = worst <= lim.max_flight_time_s + TIME_TOL
    sign = "<=" if ok else ">"
    detail = f"longest {worst:.3f} s {sign} {lim.max_flight_time_s:g} s"
    return Check("uav_airborne_time", ok, detail)


def _ugv_in_flight(log: TourLog, lim: Limits) -> Check | None:
    if log.ugv is None or len(log.ugv) < 2:
        return None
    g, worst = log.ugv, 0.0
    step = np.linalg.norm(np.diff(g.xyz, axis=0), axis=1) > POS_TOL
    for i, j in _flights(log.uav):
        t0, t1 = log.uav.t[i], log.uav.t[j]
        moving = [float(g.t[k + 1]) for k in np.flatnonzero(step) if t0 - TIME_TOL <= g.t[k] < t1]
        if moving:
            worst = max(worst, max(moving) - float(t0))
    ok = worst <= lim.max_flight_time_s + TIME_TOL
    sign = "<=" if ok else ">"
    return Check("ugv_time_in_flight", ok, f"{worst:.3f} s {sign} {lim.max_flight_time_s:g} s")


def _collisions(
    name: str, xyz: NDArray[np.float64], lo_off, hi_off, boxes, triangles=None
) -> Check:
    if len(xyz) == 0:
        return Check(name, True, "no pose")
    hit = boxes_overlap(xyz + lo_off, xyz + hi_off, boxes)
    if triangles is not None:
        hit |= boxes_hit_triangles(xyz + lo_off, xyz + hi_off, triangles)
    if hit.any():
        first = np.round(xyz[np.flatnonzero(hit)[0]], 3).tolist()
        return Check(name, False, f"{int(hit.sum())} of {len(xyz)} poses collide, first at {first}")
    return Check(name, True, f"{len(xyz)} poses free")


def _uav_collisions(
    log: TourLog, boxes: Sequence[Box], lim: Limits, triangles: Tris = None
) -> Check:
    airborne = np.array([m != "docked" for m in log.uav.mode], dtype=bool)
    h = np.full(3, lim.uav_half_m)
    return _collisions("uav_collision_free", log.uav.xyz[airborne], -h, h, boxes, triangles)


def _ugv_collisions(
    log: TourLog, boxes: Sequence[Box], lim: Limits, triangles: Tris = None
) -> Check | None:
    if log.ugv is None:
        return None
    f = lim.ugv_footprint_half_m
    lo = np.array([-f, -f, -lim.ugv_sensor_z_m])
    hi = np.array([f, f, lim.ugv_height_m - lim.ugv_sensor_z_m])
    return _collisions("ugv_collision_free", log.ugv.xyz, lo, hi, boxes, triangles)


def _ugv_on_floor(
    log: TourLog, boxes: Sequence[Box], lim: Limits, triangles: Tris = None
) -> Check | None:
    """Every UGV pose stands on a floor: the highest box top or triangle under its centre,
    below the body's top, lies within the step limit of the body's bottom."""
    if log.ugv is None or len(log.ugv.xyz) == 0:
        return None
    xyz = log.ugv.xyz
    bottom = xyz[:, 2] - lim.ugv_sensor_z_m
    top = float(bottom.max()) + lim.ugv_height_m
    floor = floor_heights(xyz[:, :2], boxes, triangles, top)
    off = np.abs(floor - bottom) > lim.ugv_max_step_m + POS_TOL
    if off.any():
        k = int(np.flatnonzero(off)[0])
        where = np.round(xyz[k], 3).tolist()
        under = "no floor" if np.isinf(floor[k]) else f"the floor at z = {floor[k]:.3f} m"
        return Check(
            "ugv_on_floor", False, f"{int(off.sum())} of {len(xyz)} poses off the floor, first "
            f"at {where} over {under}",
        )  # fmt: skip
    return Check("ugv_on_floor", True, f"{len(xyz)} poses on the floor")


def _on_carrier(log: TourLog, lim: Limits, k: int) -> str:
    """Why UAV sample ``k`` is not over the carrier ("" when it is)."""
    base = log.carrier_at(float(log.uav.t[k]))
    p = log.uav.xyz[k]
    d = float(np.hypot(*(p[:2] - base[:2])))
    if d > lim.projection_radius_m + POS_TOL:
        return f"{d:.3f} m from the carrier at t={log.uav.t[k]:.2f} s"
    if p[2] < base[2] - POS_TOL:
        return f"below the carrier at t={log.uav.t[k]:.2f} s"
    return ""


def _takeoff_landing(log: TourLog, lim: Limits) -> list[Check]:
    first_air, last_air = [], []
    for i, j in _flights(log.uav):
        air = [k for k in range(i, j + 1) if log.uav.mode[k] == "air"]
        if not air:
            continue
        first_air.append(air[0])
        if j + 1 < len(log.uav) or not log.truncated:
            last_air.append(air[-1])
    docked = [k for k, m in enumerate(log.uav.mode) if m == "docked"]
    out = []
    for name, ks in (
        ("takeoff_on_carrier", first_air + docked),
        ("landing_on_carrier", last_air),
    ):
        bad = [r for k in ks if (r := _on_carrier(log, lim, k))]
        if first_air or name == "takeoff_on_carrier":
            out.append(Check(name, not bad, bad[0] if bad else f"{len(ks)} poses on the carrier"))
    return out


def _speeds(log: TourLog, lim: Limits) -> Check:
    bad = []
    tracks: list[tuple[str, Track, float]] = [("uav", log.uav, lim.uav_speed_mps)]
    if log.ugv is not None:
        tracks.append(("ugv", log.ugv, lim.ugv_speed_mps))
    for robot, tr, v in tracks:
        for k in range(len(tr) - 1):
            if robot == "uav" and "column" in (tr.mode[k], tr.mode[k + 1]):
                continue
            if robot == "uav" and tr.mode[k] == "docked" and tr.mode[k + 1] == "docked":
                v_k = lim.ugv_speed_mps if log.carrier == "ugv" else 0.0
            else:
                v_k = v
            d = float(np.linalg.norm(tr.xyz[k + 1] - tr.xyz[k]))
            dt = float(tr.t[k + 1] - tr.t[k])
            if d > v_k * max(dt, 0.0) * (1 + 1e-6) + POS_TOL:
                bad.append(f"{robot} moved {d:.3f} m in {dt:.3f} s at t={tr.t[k]:.2f} s")
    return Check("speed_limits", not bad, bad[0] if bad else "within both speeds")


def _clock(log: TourLog, previous: TourLog | None) -> Check:
    msgs = []
    if previous is not None and log.start_s < previous.end_s - TIME_TOL:
        msgs.append(f"starts at {log.start_s:.3f} s before the previous end {previous.end_s:.3f} s")
    for robot, tr in (("uav", log.uav), ("ugv", log.ugv)):
        if tr is None or len(tr) == 0:
            continue
        if np.any(np.diff(tr.t) < -TIME_TOL):
            msgs.append(f"{robot} time goes back")
        if tr.t[0] < log.start_s - TIME_TOL or tr.t[-1] > log.end_s + TIME_TOL:
            msgs.append(f"{robot} samples outside [{log.start_s:.3f}, {log.end_s:.3f}] s")
    return Check("clock_monotone", not msgs, "; ".join(msgs) or "monotone")


def _continuity(log: TourLog, previous: TourLog) -> Check:
    msgs = []
    for robot, a, b in (("uav", previous.uav, log.uav), ("ugv", previous.ugv, log.ugv)):
        if a is None or b is None or len(a) == 0 or len(b) == 0:
            if (a is None) != (b is None):
                msgs.append(f"{robot} appears or disappears")
            continue
        gap = float(np.linalg.norm(b.xyz[0] - a.xyz[-1]))
        if gap > POS_TOL:
            msgs.append(f"{robot} starts {gap:.3f} m from where it stopped")
    return Check("tour_continuity", not msgs, "; ".join(msgs) or "continuous")


def _separation(log: TourLog, separation_m: float) -> Check:
    """Least distance between any two UAVs while both are off the carrier."""
    worst, where = float("inf"), ""
    tracks = log.uav_tracks
    for a, b in itertools.combinations(range(len(tracks)), 2):
        d, t = _least(tracks[a], tracks[b])
        if d < worst:
            worst, where = d, f"UAVs {a} and {b} at t={t:.2f} s"
    if worst == float("inf"):
        return Check("uav_separation", True, "never two UAVs airborne together")
    ok = worst >= separation_m - POS_TOL
    sign = ">=" if ok else "<"
    return Check("uav_separation", ok, f"closest {worst:.3f} m {sign} {separation_m:g} m ({where})")


def _least(a: Track, b: Track) -> tuple[float, float]:
    """Least distance of two tracks on the pieces where both are off the carrier."""
    best, when = float("inf"), float("nan")
    for i, j in _flights(a):
        for k, m in _flights(b):
            d, t = _least_runs(a.t[i : j + 1], a.xyz[i : j + 1], b.t[k : m + 1], b.xyz[k : m + 1])
            if d < best:
                best, when = d, t
    return best, when


def _least_runs(
    ta: NDArray[np.float64],
    xa: NDArray[np.float64],
    tb: NDArray[np.float64],
    xb: NDArray[np.float64],
) -> tuple[float, float]:
    """Least distance of two airborne runs (times non-decreasing, poses linear in between,
    several samples at one time forming that instant's polyline) and when it occurs."""
    lo, hi = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    if lo > hi:
        return float("inf"), float("nan")
    both = np.concatenate([ta, tb, [lo, hi]])
    ts = np.unique(both[(both >= lo) & (both <= hi)])
    a_in, a_out = _limits(ta, xa, ts)
    b_in, b_out = _limits(tb, xb, ts)
    best, when = float("inf"), float("nan")
    if len(ts) > 1:  # each piece between two times: both linear, out of one into the next
        d0, d1 = a_out[:-1] - b_out[:-1], a_in[1:] - b_in[1:]
        w = d1 - d0
        ww = np.einsum("ij,ij->i", w, w)
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.where(ww > 0, -np.einsum("ij,ij->i", d0, w) / ww, 0.0)
        f = np.clip(f, 0.0, 1.0)
        dist = np.linalg.norm(d0 + f[:, None] * w, axis=1)
        q = int(np.argmin(dist))
        best, when = float(dist[q]), float(ts[q] + f[q] * (ts[q + 1] - ts[q]))
    for q, t in enumerate(ts):  # an instant logged several times (a column): its polyline
        pa, pb = _instant(ta, xa, t, a_in[q]), _instant(tb, xb, t, b_in[q])
        if len(ts) > 1 and len(pa) == 1 and len(pb) == 1:
            continue  # a single pose each: an end of the pieces above
        d = _polylines(pa, pb)
        if d < best:
            best, when = d, float(t)
    return best, when


def _limits(
    t: NDArray[np.float64], xyz: NDArray[np.float64], ts: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Poses of one run arriving at and leaving each time of ``ts`` (inside the run): the
    first and the last sample at a logged time, the linear interpolation otherwise."""
    n = len(t)
    first = np.minimum(np.searchsorted(t, ts, side="left"), n - 1)
    last = np.maximum(np.searchsorted(t, ts, side="right") - 1, 0)
    arrive = _between(t, xyz, ts, np.maximum(np.where(t[first] > ts, first - 1, first), 0), first)
    leave = _between(t, xyz, ts, last, np.minimum(np.where(t[last] < ts, last + 1, last), n - 1))
    return arrive, leave


def _between(
    t: NDArray[np.float64],
    xyz: NDArray[np.float64],
    ts: NDArray[np.float64],
    lo: NDArray[np.intp],
    hi: NDArray[np.intp],
) -> NDArray[np.float64]:
    """Poses at ``ts`` interpolated between samples ``lo`` and ``hi`` (one when equal)."""
    span = t[hi] - t[lo]
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(span > 0, (ts - t[lo]) / span, 0.0)
    return xyz[lo] + f[:, None] * (xyz[hi] - xyz[lo])


def _instant(
    t: NDArray[np.float64], xyz: NDArray[np.float64], at: float, pose: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The poses of one run at time ``at``: its samples at that time in order, or the one
    interpolated ``pose``."""
    lo, hi = np.searchsorted(t, at, side="left"), np.searchsorted(t, at, side="right")
    return xyz[lo:hi] if hi > lo else pose[None]


def _polylines(p: NDArray[np.float64], q: NDArray[np.float64]) -> float:
    """Least distance between two polylines (a single pose is a point)."""
    pa, pb = (p, p) if len(p) == 1 else (p[:-1], p[1:])
    qa, qb = (q, q) if len(q) == 1 else (q[:-1], q[1:])
    return min(_segments(a0, a1, qa, qb) for a0, a1 in zip(pa, pb, strict=True))


def _segments(
    p0: NDArray[np.float64],
    p1: NDArray[np.float64],
    q0: NDArray[np.float64],
    q1: NDArray[np.float64],
) -> float:
    """Least distance between the segment ``p0``-``p1`` and each segment ``q0[i]``-``q1[i]``
    (the minimum over them; exact, degenerate segments included)."""
    u, v, r = p1 - p0, q1 - q0, p0 - q0
    a = float(u @ u)
    b, c, e, f = v @ u, r @ u, np.einsum("ij,ij->i", v, v), np.einsum("ij,ij->i", v, r)
    den = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(den > 1e-18, (b * f - c * e) / den, 0.0)
        s = np.clip(s, 0.0, 1.0)
        t = np.where(e > 1e-18, (b * s + f) / e, 0.0)
        t = np.clip(t, 0.0, 1.0)
        s = np.clip(np.where(a > 1e-18, (b * t - c) / a, 0.0), 0.0, 1.0)
        t = np.clip(np.where(e > 1e-18, (b * s + f) / e, 0.0), 0.0, 1.0)
    gap = r + s[:, None] * u - t[:, None] * v
    return float(np.min(np.linalg.norm(gap, axis=1)))


def _merge(name: str, checks: list[Check]) -> Check:
    """One check from the same check on every UAV's track."""
    bad = [(u, c) for u, c in enumerate(checks) if not c.ok]
    if not bad:
        return checks[0]
    u, c = bad[0]
    return Check(name, False, f"uav {u}: {c.detail}")


def check_tour_log(
    log: TourLog,
    boxes: Sequence[Box],
    limits: Limits,
    previous: TourLog | None = None,
    triangles: Tris = None,
    *,
    separation_m: float | None = None,
) -> list[Check]:
    """Every trajectory invariant of one tour (``previous``: the log before it, if any;
    ``triangles`` ``(m, 3, 3)``: a mesh world's model, tested besides ``boxes``). With
    several UAVs each UAV's track is checked, and ``separation_m`` adds ``uav_separation``."""
    if not log.extra_uavs:
        return _checks(log, boxes, limits, previous, triangles)
    per_uav = []
    for u, track in enumerate(log.uav_tracks):
        view = dataclasses.replace(log, uav=track, extra_uavs=[])
        prev = None
        if previous is not None:
            before = previous.uav_tracks
            prev = dataclasses.replace(
                previous, uav=before[u] if u < len(before) else previous.uav, extra_uavs=[]
            )
        per_uav.append(_checks(view, boxes, limits, prev, triangles))
    names = [c.name for c in per_uav[0]]
    out = []
    for name in names:
        same = [c for checks in per_uav for c in checks if c.name == name]
        out.append(_merge(name, same))
    if separation_m is not None:
        out.append(_separation(log, separation_m))
    return out


def _checks(
    log: TourLog,
    boxes: Sequence[Box],
    limits: Limits,
    previous: TourLog | None,
    triangles: Tris,
) -> list[Check]:
    """The checks of a log with one UAV track."""
    checks: list[Check | None] = [
        _airborne(log, limits),
        _ugv_in_flight(log, limits),
        _uav_collisions(log, boxes, limits, triangles),
        _ugv_collisions(log, boxes, limits, triangles),
        _ugv_on_floor(log, boxes, limits, triangles),
        *_takeoff_landing(log, limits),
        _speeds(log, limits),
        _clock(log, previous),
        None if previous is None else _continuity(log, previous),
    ]
    return [c for c in checks if c is not None]


def check_logs(
    logs: Sequence[TourLog],
    boxes: Sequence[Box],
    limits: Limits,
    triangles: Tris = None,
    *,
    separation_m: float | None = None,
) -> list[Check]:
    """The checks of a whole mission's logs in order (each tour against the one before)."""
    out: list[Check] = []
    prev: TourLog | None = None
    for log in logs:
        out += check_tour_log(log, boxes, limits, prev, triangles, separation_m=separation_m)
        prev = log
    return out
