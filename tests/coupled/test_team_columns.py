"""Take-off and landing columns of a team, planned and executed alike.

The executed climb and descent are instantaneous straight lines between the UAV docked on
the UGV (at the ground node) and the air node, which may lie up to the projection radius
aside. The schedule must keep every other airborne UAV clear of exactly that line (not
only of the vertical column under the air node), the executed air legs must be the planned
flights, and ``uav_separation`` must measure the columns exactly (never a docked pose).
"""

from __future__ import annotations

import hashlib
import json

import networkx as nx
import numpy as np
import pytest

from eace_opt.boxes import Box
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.schedule import (
    Schedule,
    column_distance,
    columns_distance,
    flight,
    schedule_flights,
)
from eace_opt.exploration.execution import Carrier, team_flights, tour_log, tour_motion
from eace_opt.exploration.invariants import Limits, check_tour_log
from eace_opt.exploration.trajectory import TourLog, Track
from eace_opt.robots import UAVParams, UGVParams

UAV, UGV = UAVParams(), UGVParams()
LIMITS = Limits.from_params(UAV, UGV, projection_radius_m=0.6)
LAND_Z = UGV.height_m + UAV.body_half_m
BOXES = [Box((-9.0, -9.0, -0.1), (9.0, 9.0, 0.0), "floor")]
SEP = 2 * UAV.body_half_m + 0.2
START_S = 10.0
WALKS = [(0, 1, 3), (0, 2, 3)]
UGV_WALK = (0, 1, 2)


def _instance(release_xy: tuple[float, float], collect_xy: tuple[float, float]) -> CoupledInstance:
    """Two ways from air node 0 to air node 3 (one by (2, 2), one coming up the y axis from
    (4, -2)); the ground nodes under the release and the collect are at ``release_xy`` and
    ``collect_xy``, less than the projection radius aside. Take-offs 2.5 s apart: the first
    UAV is 0.625 m out when the second leaves, clear of a vertical column but not of one
    leaning its way."""
    air, ground = nx.Graph(), nx.Graph()
    for i, p in enumerate([(0.0, 0.0, 1.5), (2.0, 2.0, 1.5), (4.0, -2.0, 1.5), (4.0, 0.0, 1.5)]):
        air.add_node(i, pos=p, reward=1.0 if i in (1, 2) else 0.0)
    for i, p in enumerate([(*release_xy, 0.4), (2.0, 0.0, 0.4), (*collect_xy, 0.4)]):
        ground.add_node(i, pos=p, reward=0.0)
    for g, edges in ((air, ((0, 1), (0, 2), (1, 3), (2, 3))), (ground, ((0, 1), (1, 2)))):
        for u, v in edges:
            d = float(np.linalg.norm(np.subtract(g.nodes[u]["pos"], g.nodes[v]["pos"])))
            g.add_edge(u, v, length=d)
    return CoupledInstance(
        air, ground, {0: 0, 3: 2}, (0, 0), uavs=2, separation_m=SEP, takeoff_interval_s=2.5
    )


LEANS = {
    "upright": ((0.0, 0.0), (4.0, 0.0)),
    "collect leaning towards the second UAV's approach": ((0.0, 0.0), (4.0, -0.5)),
    "release leaning along the first UAV's first edge": ((0.4, 0.4), (4.0, 0.0)),
}


def _executed(inst: CoupledInstance) -> tuple[Schedule, TourLog]:
    """The schedule of the two walks and the log of the tour executed from it."""
    sched = schedule_flights(inst, WALKS, inst.path_length("ugv", UGV_WALK) / inst.v_ugv)
    air, ground = inst.uav_graph, inst.ugv_graph
    flights = team_flights(air, sched.walks, sched.takeoff_s, sched.dwell_s, UAV.speed_mps)
    motion = tour_motion(
        air, ground, (), UGV_WALK, uav_speed_mps=UAV.speed_mps, ugv_speed_mps=UGV.speed_mps,
        spacing_m=0.5, sequential=False, flights=flights,
    )  # fmt: skip
    log = tour_log(
        air, ground, motion, index=0, start_s=START_S, ugv_xyz=ground.nodes[0]["pos"],
        ugv_speed_mps=UGV.speed_mps, carrier=Carrier(LAND_Z), sequential=False,
    )  # fmt: skip
    return sched, log


def _dense(track: Track, t: float) -> np.ndarray:
    """Poses of ``track`` at time ``t`` for the brute-force oracle: every sample logged at
    ``t`` with each segment between two of them cut in 50, else the interpolated pose."""
    at = np.flatnonzero(track.t == t)
    if len(at) == 0:
        return track.position_at(t)[None]
    pts = [track.xyz[at[0]]]
    for k in at[1:]:
        f = np.linspace(0.0, 1.0, 51)[1:, None]
        pts += list(track.xyz[k - 1] + f * (track.xyz[k] - track.xyz[k - 1]))
    return np.array(pts)


def _brute_least(a: Track, b: Track, step_s: float = 0.01) -> float:
    """Closest approach of two tracks while both are off the carrier, by brute force on a
    fine time grid plus every logged time (an upper bound converging to the exact one)."""
    best = float("inf")
    for ra in _runs(a):
        for rb in _runs(b):
            lo, hi = max(ra.t[0], rb.t[0]), min(ra.t[-1], rb.t[-1])
            if lo > hi:
                continue
            grid = np.arange(lo, hi, step_s)
            both = np.concatenate([ra.t, rb.t])
            logged = both[(both >= lo) & (both <= hi)]
            for t in np.unique(np.concatenate([grid, logged, [hi]])):
                pa, pb = _dense(ra, t), _dense(rb, t)
                d = np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2).min()
                best = min(best, float(d))
    return best


def _runs(track: Track) -> list[Track]:
    """The airborne pieces of ``track`` (samples not ``docked``), one track each."""
    off = [m != "docked" for m in track.mode]
    out, k = [], 0
    while k < len(off):
        if not off[k]:
            k += 1
            continue
        j = k
        while j + 1 < len(off) and off[j + 1]:
            j += 1
        out.append(Track(track.t[k : j + 1], track.xyz[k : j + 1], track.mode[k : j + 1]))
        k = j + 1
    return out


def _separation(log: TourLog) -> tuple[bool, float]:
    (check,) = [
        c
        for c in check_tour_log(log, BOXES, LIMITS, separation_m=SEP)
        if c.name == "uav_separation"
    ]
    return check.ok, float(check.detail.split()[1])


def test_column_distance_holds_the_leaning_climb() -> None:
    top, base = np.array([4.0, 0.0, 1.5]), np.array([4.0, -0.5, 0.4])
    beside = np.array([4.0, -0.625, 1.5])  # where the next UAV waits for its landing slot
    assert column_distance(beside, top) == pytest.approx(0.625)  # clear of the vertical line
    assert column_distance(beside, top, base) == pytest.approx(0.125)  # not of the lean
    rng = np.random.default_rng(0)
    for _ in range(200):
        top = rng.uniform([-2, -2, 1.0], [2, 2, 3.0])
        base = top + np.append(rng.uniform(-0.6, 0.6, 2), 0.0)
        low = np.array([base[0], base[1], rng.uniform(0.3, top[2])])  # any docking height
        p = rng.uniform([-3, -3, 0.5], [3, 3, 3.5])
        f = np.linspace(0.0, 1.0, 2001)[:, None]
        line = np.linalg.norm(top + f * (low - top) - p, axis=1).min()
        assert column_distance(p, top, base) <= line + 1e-9


def test_columns_distance_is_the_distance_of_the_footprints() -> None:
    top, base = np.array([0.0, 0.0, 1.5]), np.array([0.5, 0.0, 0.4])
    crossing = (np.array([0.2, -0.5, 2.0]), np.array([0.2, 0.5, 0.4]))
    assert columns_distance(top, base, *crossing) == 0.0
    aside = (np.array([0.0, 1.0, 1.0]), np.array([0.5, 1.0, 0.4]))
    assert columns_distance(top, base, *aside) == pytest.approx(1.0)


@pytest.mark.parametrize("lean", list(LEANS))
def test_executed_columns_keep_the_separation(lean: str) -> None:
    sched, log = _executed(_instance(*LEANS[lean]))
    assert sched.grounded == 0 and len(log.extra_uavs) == 1
    ok, closest = _separation(log)
    assert ok and closest >= SEP - 1e-6
    assert _brute_least(log.uav, log.extra_uavs[0]) >= SEP - 1e-6


def test_a_late_landing_slot_clears_the_leaning_descent() -> None:
    """The second UAV cannot be kept farther from the collect by a hold or an earlier
    take-off: its landing slot moves instead."""
    inst = _instance(*LEANS["collect leaning towards the second UAV's approach"])
    sched, _ = _executed(inst)
    assert sched.takeoff_s == (0.0, inst.takeoff_interval_s)
    assert sched.landing_s[1] > sched.landing_s[0] + inst.takeoff_interval_s + 1e-6
    assert sched.delays > 0


@pytest.mark.parametrize("lean", list(LEANS))
def test_executed_flights_are_the_planned_ones(lean: str) -> None:
    inst = _instance(*LEANS[lean])
    sched, log = _executed(inst)
    ground = inst.ugv_graph.nodes
    bases = (ground[inst.release[0]]["pos"], ground[inst.projection[3]]["pos"])
    for track, w, up, dwell in zip(
        log.uav_tracks, sched.walks, sched.takeoff_s, sched.dwell_s, strict=True
    ):
        planned = flight(inst, w, up, dwell)
        air = np.array([m == "air" for m in track.mode])
        assert track.t[air][0] == pytest.approx(START_S + planned.times[0])
        assert track.t[air][-1] == pytest.approx(START_S + planned.times[-1])
        assert np.allclose(track.xyz[air], planned.at(track.t[air] - START_S), atol=1e-4)
        for t, top, base in zip(
            (planned.times[0], planned.times[-1]), planned.points[[0, -1]], bases, strict=True
        ):
            col = [k for k, m in enumerate(track.mode) if m == "column"]
            here = [k for k in col if abs(track.t[k] - START_S - t) < 1e-9]
            assert here, "each take-off and landing logs its column"
            for k in here:
                assert column_distance(track.xyz[k], top, base) < 1e-4


def _two_hovering(column_at: str) -> TourLog:
    """UAV 1 hovers 0.45 m beside the middle of UAV 0's leaning column at its take-off or
    landing (its top is 0.7 m away): a corrupted log."""
    top, low = np.array([0.0, 0.0, 1.5]), np.array([0.3, 0.0, LAND_Z])
    f = np.linspace(0.0, 1.0, 9)[1:-1, None]
    column = [tuple(p) for p in low + f * (top - low)]
    t_col = 20.0 if column_at == "take-off" else 30.0
    up = column if column_at == "take-off" else column[::-1]
    a = [(0.0, tuple(low), "docked")]
    if column_at == "take-off":
        a += [(t_col, tuple(low), "docked"), *((t_col, p, "column") for p in up)]
        a += [(t_col, tuple(top), "air"), (40.0, tuple(top), "air"), (40.0, tuple(low), "docked")]
    else:
        a += [(5.0, tuple(low), "docked"), (5.0, tuple(top), "air"), (t_col, tuple(top), "air")]
        a += [*((t_col, p, "column") for p in up), (t_col, tuple(low), "docked")]
        a += [(40.0, tuple(low), "docked")]
    mid = low + 0.5 * (top - low)
    side = np.array([mid[0] + 0.45, 0.0, mid[2]])
    hover = (float(side[0]), 0.0, 1.5)
    b = [(0.0, (9.0, 0.0, LAND_Z), "docked"), (1.0, hover, "air"), (39.0, hover, "air")]
    ugv = Track.of([(0.0, (0.0, 0.0, 0.4), "ground"), (40.0, (0.0, 0.0, 0.4), "ground")])
    return TourLog(0, 0.0, 40.0, Track.of(a), ugv, extra_uavs=[Track.of(b)])


@pytest.mark.parametrize("column_at", ["take-off", "landing"])
def test_a_uav_beside_another_ones_column_fails_separation(column_at: str) -> None:
    log = _two_hovering(column_at)
    truth = _brute_least(log.uav, log.extra_uavs[0])
    assert truth < SEP  # the column passes within 0.45 m of UAV 1
    ok, closest = _separation(log)
    assert not ok and closest == pytest.approx(truth, abs=1e-3)


def test_uav_separation_is_exact_and_ignores_docked_poses() -> None:
    """Random flights with take-off and landing columns: the check's least distance equals
    the brute-force one (never less: no chord to a docked pose, no skipped column)."""
    rng = np.random.default_rng(3)
    for _ in range(6):
        tracks = []
        for _u in range(2):
            up, down = rng.uniform(1.0, 4.0), rng.uniform(8.0, 11.0)
            deck = np.append(rng.uniform(-0.6, 0.6, 2), LAND_Z)
            pts = rng.uniform([-1.0, -1.0, 1.0], [1.0, 1.0, 2.0], size=(4, 3))
            times = np.sort(rng.uniform(up, down, size=2))
            s = [(0.0, tuple(deck), "docked"), (up, tuple(deck), "docked")]
            s += [(up, tuple(deck + f * (pts[0] - deck)), "column") for f in (0.3, 0.7)]
            s += [(up, tuple(pts[0]), "air"), (times[0], tuple(pts[1]), "air")]
            s += [(times[1], tuple(pts[2]), "air"), (down, tuple(pts[3]), "air")]
            s += [(down, tuple(deck + f * (pts[3] - deck)), "column") for f in (0.7, 0.3)]
            s += [(down, tuple(deck), "docked"), (12.0, tuple(deck), "docked")]
            tracks.append(Track.of(s))
        ugv = Track.of([(0.0, (0.0, 0.0, 0.4), "ground"), (12.0, (0.0, 0.0, 0.4), "ground")])
        log = TourLog(0, 0.0, 12.0, tracks[0], ugv, extra_uavs=[tracks[1]])
        sep = next(
            c
            for c in check_tour_log(log, BOXES, LIMITS, separation_m=0.0)
            if c.name == "uav_separation"
        )
        closest = float(sep.detail.split()[1])
        assert closest == pytest.approx(_brute_least(*tracks, step_s=0.002), abs=2e-3)


ONE_UAV_LOG_SHA256 = "9afe402baaf4b10c9820cc1b78c03fa0294265da321512f1eb9d0a13786fd158"
"""SHA-256 of the one-UAV log below as the code before team columns wrote it."""


def test_one_uav_tour_log_is_unchanged() -> None:
    """The one-UAV execution path (no team flights) logs exactly what it always did, and its
    checks have no separation."""
    inst = _instance(*LEANS["release leaning along the first UAV's first edge"])
    air, ground = inst.uav_graph, inst.ugv_graph
    motion = tour_motion(
        air, ground, WALKS[0], UGV_WALK, uav_speed_mps=UAV.speed_mps,
        ugv_speed_mps=UGV.speed_mps, spacing_m=0.5, sequential=False,
    )  # fmt: skip
    assert not motion.flights
    log = tour_log(
        air, ground, motion, index=0, start_s=START_S, ugv_xyz=(-1.0, 0.0, 0.4),
        ugv_speed_mps=UGV.speed_mps, carrier=Carrier(LAND_Z), sequential=False,
    )  # fmt: skip
    d = log.to_dict()
    assert "extra_uavs" not in d
    text = json.dumps(d, sort_keys=True)
    assert hashlib.sha256(text.encode()).hexdigest() == ONE_UAV_LOG_SHA256
    names = {c.name for c in check_tour_log(log, BOXES, LIMITS, separation_m=SEP)}
    assert "uav_separation" not in names
