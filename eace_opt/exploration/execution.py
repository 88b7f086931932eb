"""Execution model of a tour: robots follow roadmap walks at constant average speed.

A walk on a roadmap layer becomes a list of timed sensing poses: one at every visited node
and one every ``spacing_m`` (about 0.5 m) along each edge. The UAV looks along its direction
of travel between nodes and turns to the node's best yaw (node attribute ``best_yaw``) at a
node; the UGV's LiDAR is omnidirectional, so its yaw is irrelevant. The average speeds of the
paper's Table I already include the slow-downs at viewpoints, so time is length / speed.

With several UAVs (:class:`TeamFlight`) each UAV takes off at its own time, may hold at a node
of its walk and lands at the collect; the UGV leaves the release after the last take-off
(the timeline of :mod:`eace_opt.coupled.schedule`). The first UAV's track is the log's
``uav`` track, the others its ``extra_uavs``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np
from numpy.typing import ArrayLike

from eace_opt.exploration.trajectory import Event, TourLog, Track, sample_segment

__all__ = [
    "Carrier",
    "SensingEvent",
    "TeamFlight",
    "TourMotion",
    "approach_time",
    "merge_events",
    "tour_log",
    "tour_motion",
    "truncate_log",
    "walk_events",
    "walk_length",
]

LENGTH = "length"


@dataclass(frozen=True)
class SensingEvent:
    """One sensor reading of one robot at time ``t_s`` (seconds from the tour start)."""

    t_s: float
    robot: str
    position: tuple[float, float, float]
    yaw: float
    node: Hashable | None = None
    unit: int = 0
    """Which UAV (0 for the first, and for the UGV)."""


def walk_length(graph: nx.Graph, walk: Sequence[Hashable]) -> float:
    """Length of ``walk`` along the edges of ``graph`` (edge attribute ``length``).

    Raises ``KeyError`` naming the pair when two consecutive nodes share no edge.
    """
    total = 0.0
    for u, v in itertools.pairwise(walk):
        if u == v:
            continue
        if not graph.has_edge(u, v):
            raise KeyError(f"no roadmap edge ({u!r}, {v!r})")
        total += float(graph.edges[u, v][LENGTH])
    return total


def _pos(graph: nx.Graph, node: Hashable) -> np.ndarray:
    return np.asarray(graph.nodes[node]["pos"], dtype=float)


def walk_events(
    graph: nx.Graph,
    walk: Sequence[Hashable],
    *,
    robot: str,
    speed_mps: float,
    spacing_m: float = 0.5,
    t0_s: float = 0.0,
) -> list[SensingEvent]:
    """Timed sensing poses of a robot following ``walk`` on ``graph``.

    The first node is sensed at ``t0_s``; intermediate poses are spaced evenly along each edge
    with at most ``spacing_m`` between them; every node of the walk is sensed on arrival.
    Time advances by edge ``length`` / ``speed_mps``.
    """
    if speed_mps <= 0:
        raise ValueError("speed_mps must be > 0")
    if spacing_m <= 0:
        raise ValueError("spacing_m must be > 0")
    if not walk:
        return []

    def node_event(t: float, node: Hashable) -> SensingEvent:
        p = _pos(graph, node)
        yaw = float(graph.nodes[node].get("best_yaw", 0.0) or 0.0)
        return SensingEvent(t, robot, (float(p[0]), float(p[1]), float(p[2])), yaw, node)

    events = [node_event(t0_s, walk[0])]
    t = t0_s
    for u, v in itertools.pairwise(walk):
        if u == v:
            continue
        length = float(graph.edges[u, v][LENGTH])
        a, b = _pos(graph, u), _pos(graph, v)
        heading = math.atan2(b[1] - a[1], b[0] - a[0])
        pieces = max(1, math.ceil(length / spacing_m - 1e-9))
        for j in range(1, pieces):
            f = j / pieces
            p = a + f * (b - a)
            events.append(
                SensingEvent(
                    t + f * length / speed_mps,
                    robot,
                    (float(p[0]), float(p[1]), float(p[2])),
                    heading,
                )
            )
        t += length / speed_mps
        events.append(node_event(t, v))
    return events


def merge_events(*streams: Sequence[SensingEvent]) -> list[SensingEvent]:
    """Events of several robots in time order (stable: equal times keep stream order)."""
    merged = [e for s in streams for e in s]
    order = sorted(range(len(merged)), key=lambda i: merged[i].t_s)
    return [merged[i] for i in order]


@dataclass(frozen=True)
class TeamFlight:
    """One UAV of a team tour: its walk (``()``: stays on the UGV), take-off time and holds
    at each walk node (seconds from the tour start), and the landing time they give."""

    walk: tuple[Hashable, ...]
    takeoff_s: float
    dwell_s: tuple[float, ...]
    length_m: float
    landing_s: float


def team_flights(
    uav_graph: nx.Graph,
    walks: Sequence[Sequence[Hashable]],
    takeoff_s: Sequence[float],
    dwell_s: Sequence[Sequence[float]],
    uav_speed_mps: float,
) -> tuple[TeamFlight, ...]:
    """The :class:`TeamFlight` of every UAV of a planned team tour."""
    out = []
    for w, up, hold in zip(walks, takeoff_s, dwell_s, strict=True):
        w = tuple(w)
        length = walk_length(uav_graph, w) if len(w) > 1 else 0.0
        holds = tuple(float(x) for x in hold) or (0.0,) * len(w)
        down = float(up) + length / uav_speed_mps + sum(holds) if w else 0.0
        out.append(TeamFlight(w, float(up), holds, length, down))
    return tuple(out)


def _held(events: list[SensingEvent], dwell: Sequence[float], unit: int) -> list[SensingEvent]:
    """``events`` of one walk delayed by the holds at its nodes (node events count the walk
    nodes in order), tagged with the UAV's ``unit``."""
    out, shift, j = [], 0.0, 0
    for e in events:
        out.append(SensingEvent(e.t_s + shift, e.robot, e.position, e.yaw, e.node, unit))
        if e.node is not None:
            shift += float(dwell[j]) if j < len(dwell) else 0.0
            j += 1
    return out


@dataclass(frozen=True)
class TourMotion:
    """Both walks of a planned tour turned into lengths, travel times and sensing events.

    ``sequential`` tours (TERRA) start the UAV when the UGV arrives; otherwise both robots
    start together. ``duration_s`` is the active time the tour adds to the mission.
    """

    uav_walk: tuple[Hashable, ...]
    ugv_walk: tuple[Hashable, ...]
    uav_length_m: float
    ugv_length_m: float
    uav_time_s: float
    ugv_time_s: float
    uav_events: list[SensingEvent]
    ugv_events: list[SensingEvent]
    duration_s: float
    flights: tuple[TeamFlight, ...] = ()
    """Several UAVs: every UAV's flight (then ``uav_walk`` is the first one's, the lengths
    and times the sum and the longest); empty for one UAV."""
    depart_s: float = 0.0
    """When the UGV leaves the release (the last take-off of a team; 0 otherwise)."""

    @property
    def moved(self) -> bool:
        """True when either robot travelled."""
        return self.uav_length_m > 0 or self.ugv_length_m > 0

    def events(self) -> list[SensingEvent]:
        """Every sensing event of the tour, in time order (UGV first on equal times)."""
        return merge_events(self.ugv_events, self.uav_events)


def tour_motion(
    uav_graph: nx.Graph,
    ugv_graph: nx.Graph,
    uav_walk: Sequence[Hashable],
    ugv_walk: Sequence[Hashable],
    *,
    uav_speed_mps: float,
    ugv_speed_mps: float,
    spacing_m: float,
    sequential: bool,
    flights: Sequence[TeamFlight] = (),
) -> TourMotion:
    """Lengths, times and sensing events of one tour (see :class:`TourMotion`); with
    ``flights`` (several UAVs) ``uav_walk`` is ignored."""
    if flights:
        return _team_motion(
            uav_graph, ugv_graph, tuple(flights), tuple(ugv_walk),
            uav_speed_mps=uav_speed_mps, ugv_speed_mps=ugv_speed_mps, spacing_m=spacing_m,
        )  # fmt: skip
    uav_walk, ugv_walk = tuple(uav_walk), tuple(ugv_walk)
    uav_len = walk_length(uav_graph, uav_walk) if len(uav_walk) > 1 else 0.0
    ugv_len = walk_length(ugv_graph, ugv_walk) if len(ugv_walk) > 1 else 0.0
    t_ugv = ugv_len / ugv_speed_mps
    t_uav = uav_len / uav_speed_mps
    ugv_events = walk_events(
        ugv_graph, ugv_walk, robot="ugv", speed_mps=ugv_speed_mps, spacing_m=spacing_m
    )
    uav_events = walk_events(
        uav_graph,
        uav_walk,
        robot="uav",
        speed_mps=uav_speed_mps,
        spacing_m=spacing_m,
        t0_s=t_ugv if sequential else 0.0,
    )
    duration = max(t_ugv + t_uav, 0.0) if sequential else max(t_ugv, t_uav)
    return TourMotion(
        uav_walk, ugv_walk, uav_len, ugv_len, t_uav, t_ugv, uav_events, ugv_events, duration
    )


def _team_motion(
    uav_graph: nx.Graph,
    ugv_graph: nx.Graph,
    flights: tuple[TeamFlight, ...],
    ugv_walk: tuple[Hashable, ...],
    *,
    uav_speed_mps: float,
    ugv_speed_mps: float,
    spacing_m: float,
) -> TourMotion:
    """The motion of a team tour: the UGV leaves after the last take-off."""
    flying = [f for f in flights if f.walk]
    depart = max((f.takeoff_s for f in flying), default=0.0)
    ugv_len = walk_length(ugv_graph, ugv_walk) if len(ugv_walk) > 1 else 0.0
    t_ugv = ugv_len / ugv_speed_mps
    ugv_events = walk_events(
        ugv_graph, ugv_walk, robot="ugv", speed_mps=ugv_speed_mps, spacing_m=spacing_m,
        t0_s=depart,
    )  # fmt: skip
    streams = [
        _held(
            walk_events(
                uav_graph,
                f.walk,
                robot="uav",
                speed_mps=uav_speed_mps,
                spacing_m=spacing_m,
                t0_s=f.takeoff_s,
            ),
            f.dwell_s,
            unit,
        )
        for unit, f in enumerate(flights)
        if f.walk
    ]
    uav_events = merge_events(*streams)
    duration = max([depart + t_ugv, *(f.landing_s for f in flying)])
    return TourMotion(
        flights[0].walk,
        ugv_walk,
        float(sum(f.length_m for f in flights)),
        ugv_len,
        max((f.length_m / uav_speed_mps for f in flying), default=0.0),
        t_ugv,
        uav_events,
        ugv_events,
        duration,
        flights=flights,
        depart_s=depart,
    )


@dataclass(frozen=True)
class Carrier:
    """Where the UAV takes off and lands: on the UGV (``charger_xyz`` None) or on a static
    charger at ``charger_xyz``; ``land_z`` is the height of the docked UAV's centre."""

    land_z: float
    charger_xyz: tuple[float, float, float] | None = None


def _walk_samples(
    graph: nx.Graph, walk: Sequence[Hashable], speed_mps: float, t0_s: float, spacing_m: float
) -> list[tuple[float, tuple[float, float, float]]]:
    """Poses along ``walk`` every ``spacing_m`` and at each node, timed at ``speed_mps``."""
    if not walk:
        return []
    p0 = _pos(graph, walk[0])
    out = [(t0_s, (float(p0[0]), float(p0[1]), float(p0[2])))]
    t = t0_s
    for u, v in itertools.pairwise(walk):
        if u == v:
            continue
        dt = float(graph.edges[u, v][LENGTH]) / speed_mps
        out += sample_segment(_pos(graph, u), _pos(graph, v), t, t + dt, spacing_m)
        t += dt
    return out


def _docked(track: Track | None, carrier: Carrier, t0: float, t1: float) -> list[tuple]:
    """Docked UAV samples riding the carrier between ``t0`` and ``t1`` (both included)."""
    if carrier.charger_xyz is not None or track is None:
        base = np.asarray(carrier.charger_xyz, float)
        times = [t0, t1]
    else:
        inside = [float(t) for t in track.t if t0 < t < t1]
        times = [t0, *inside, t1]
        base = None
    out = []
    for t in times:
        p = base if base is not None else track.position_at(t)  # type: ignore[union-attr]
        out.append((t, (float(p[0]), float(p[1]), carrier.land_z), "docked"))
    return out


def _column(
    bottom_xy: np.ndarray, top: tuple[float, float, float], t: float, land_z: float, up: bool
) -> list[tuple]:
    """The instantaneous climb (``up``) or descent between the carrier and ``top``, both
    ends excluded (the docked pose and ``top`` are logged by the caller)."""
    low = (float(bottom_xy[0]), float(bottom_xy[1]), land_z)
    pts = [p for _, p in sample_segment(low, top, t, t, 0.1)][:-1]
    return [(t, p, "column") for p in (pts if up else pts[::-1])]


def tour_log(
    uav_graph: nx.Graph,
    ugv_graph: nx.Graph,
    motion: TourMotion,
    *,
    index: int,
    start_s: float,
    ugv_xyz: ArrayLike,
    ugv_speed_mps: float,
    carrier: Carrier,
    sequential: bool,
    spacing_m: float = 0.1,
    stop_s: float = math.inf,
) -> TourLog:
    """The trajectory log of an executed tour starting at mission time ``start_s``.

    The UGV first drives in a straight line from where it is (``ugv_xyz``) to its walk's
    first node when the two differ (the roadmap's nearest node at the first tour, or after a
    re-anchoring; :func:`approach_time` is that leg's duration), then follows its walk (or
    stays at ``ugv_xyz`` when it has none); the UAV rides the
    carrier until take-off (at the start, or when the UGV arrives for ``sequential`` tours),
    flies its walk, hovers at the last air node until the UGV is there and lands. Samples
    after mission time ``stop_s`` (the cut-off) are dropped and the log marked truncated.
    """
    ugv: Track | None = None
    approach = 0.0
    if carrier.charger_xyz is None:
        approach = approach_time(ugv_graph, motion.ugv_walk, ugv_xyz, ugv_speed_mps)
        ugv = _ugv_track(ugv_graph, motion, ugv_xyz, ugv_speed_mps, start_s, approach, spacing_m)
    kind = "ugv" if carrier.charger_xyz is None else "charger"
    log = TourLog(index, start_s, start_s + approach + motion.duration_s, Track(), ugv, [], kind)
    log.charger_xyz = carrier.charger_xyz
    if motion.flights:
        tracks = []
        for unit, f in enumerate(motion.flights):
            if not f.walk or f.length_m <= 0:
                tracks.append(Track.of(_docked(ugv, carrier, start_s, log.end_s)))
                continue
            t0 = start_s + approach
            track, events = _team_flight(uav_graph, f, log, carrier, t0, motion, spacing_m)
            tracks.append(track)
            if unit == 0:
                log.events = events
        log.uav, log.extra_uavs = tracks[0], tracks[1:]
    elif len(motion.uav_walk) > 1 and motion.uav_length_m > 0:
        t_off = start_s + approach + (motion.ugv_time_s if sequential else 0.0)
        log.uav, log.events = _flight(
            uav_graph,
            motion,
            log,
            carrier,
            t_off,
            start_s + approach + motion.ugv_time_s,
            spacing_m,
        )
    else:
        log.uav = Track.of(_docked(ugv, carrier, start_s, log.end_s))
    return truncate_log(log, stop_s) if log.end_s > stop_s else log


def _ugv_track(
    ugv_graph: nx.Graph,
    motion: TourMotion,
    ugv_xyz: ArrayLike,
    speed_mps: float,
    start_s: float,
    approach_s: float,
    spacing_m: float,
) -> Track:
    """The UGV's poses: the approach leg, its walk, then waiting until the tour ends."""
    x, y, z = (float(v) for v in np.asarray(ugv_xyz, dtype=float))
    pts: list[tuple[float, tuple[float, float, float]]] = [(start_s, (x, y, z))]
    t0 = start_s + approach_s
    if motion.ugv_walk and approach_s > 0:
        first = _pos(ugv_graph, motion.ugv_walk[0])
        pts += sample_segment((x, y, z), first, start_s, t0, spacing_m)
    if motion.depart_s > 0 and motion.ugv_walk:
        pts.append((t0 + motion.depart_s, pts[-1][1]))
    walk_pts = _walk_samples(ugv_graph, motion.ugv_walk, speed_mps, t0 + motion.depart_s, spacing_m)
    pts += walk_pts[1:]
    end = t0 + motion.duration_s
    if pts[-1][0] < end:
        pts.append((end, pts[-1][1]))
    return Track.of([(t, p, "ground") for t, p in pts])


def _flight(
    uav_graph: nx.Graph,
    motion: TourMotion,
    log: TourLog,
    carrier: Carrier,
    t_off: float,
    t_ugv_there: float,
    spacing_m: float,
) -> tuple[Track, list[Event]]:
    """Docked until ``t_off``, climb, fly the walk, hover until the UGV is there
    (``t_ugv_there``), descend, docked until the tour ends."""
    speed = motion.uav_length_m / motion.uav_time_s
    air = _walk_samples(uav_graph, motion.uav_walk, speed, t_off, spacing_m)
    t_land = max(air[-1][0], t_ugv_there)
    if t_land > air[-1][0]:
        air.append((t_land, air[-1][1]))
    samples = _docked(log.ugv, carrier, log.start_s, t_off)
    samples += _column(log.carrier_at(t_off), air[0][1], t_off, carrier.land_z, up=True)
    samples += [(t, p, "air") for t, p in air]
    samples += _column(log.carrier_at(t_land), air[-1][1], t_land, carrier.land_z, up=False)
    samples += _docked(log.ugv, carrier, t_land, log.end_s)
    events = [Event("takeoff", t_off, air[0][1]), Event("landing", t_land, air[-1][1])]
    return Track.of(samples), events


def _team_flight(
    uav_graph: nx.Graph,
    f: TeamFlight,
    log: TourLog,
    carrier: Carrier,
    t0: float,
    motion: TourMotion,
    spacing_m: float,
) -> tuple[Track, list[Event]]:
    """One UAV of a team: docked until its take-off, climb, fly with its holds, descend at
    its landing time, docked until the tour ends."""
    speed = f.length_m / max(f.landing_s - f.takeoff_s - sum(f.dwell_s), 1e-12)
    t_off = t0 + f.takeoff_s
    air: list[tuple[float, tuple[float, float, float]]] = []
    t = t_off
    for j, u in enumerate(f.walk):
        p = _pos(uav_graph, u)
        here = (float(p[0]), float(p[1]), float(p[2]))
        if j == 0:
            air.append((t, here))
        else:
            prev = f.walk[j - 1]
            if prev != u:
                dt = float(uav_graph.edges[prev, u][LENGTH]) / speed
                air += sample_segment(_pos(uav_graph, prev), p, t, t + dt, spacing_m)
                t += dt
        if f.dwell_s[j] > 0:
            t += f.dwell_s[j]
            air.append((t, here))
    t_land = t0 + f.landing_s
    if t_land > air[-1][0] + 1e-9:
        air.append((t_land, air[-1][1]))
    samples = _docked(log.ugv, carrier, log.start_s, t_off)
    samples += _column(log.carrier_at(t_off), air[0][1], t_off, carrier.land_z, up=True)
    samples += [(tt, pp, "air") for tt, pp in air]
    t_down = air[-1][0]
    samples += _column(log.carrier_at(t_down), air[-1][1], t_down, carrier.land_z, up=False)
    samples += _docked(log.ugv, carrier, t_down, log.end_s)
    events = [Event("takeoff", t_off, air[0][1]), Event("landing", t_down, air[-1][1])]
    return Track.of(samples), events


def approach_time(
    ugv_graph: nx.Graph, ugv_walk: Sequence[Hashable], ugv_xyz: ArrayLike, ugv_speed_mps: float
) -> float:
    """Seconds the UGV needs to drive straight from ``ugv_xyz`` to the walk's first node."""
    if not ugv_walk:
        return 0.0
    d = float(np.linalg.norm(_pos(ugv_graph, ugv_walk[0]) - np.asarray(ugv_xyz, dtype=float)))
    return d / ugv_speed_mps if d > 1e-9 else 0.0


def _cut(track: Track, stop_s: float) -> Track:
    keep = track.t <= stop_s + 1e-9
    modes = [m for m, k in zip(track.mode, keep, strict=True) if k]
    return Track(track.t[keep], track.xyz[keep], modes)


def truncate_log(log: TourLog, stop_s: float) -> TourLog:
    """The part of ``log`` up to mission time ``stop_s`` (the cut-off)."""
    return TourLog(
        log.index,
        log.start_s,
        min(log.end_s, stop_s),
        _cut(log.uav, stop_s),
        None if log.ugv is None else _cut(log.ugv, stop_s),
        [e for e in log.events if e.t_s <= stop_s + 1e-9],
        log.carrier,
        log.charger_xyz,
        truncated=True,
        extra_uavs=[_cut(t, stop_s) for t in log.extra_uavs],
    )
