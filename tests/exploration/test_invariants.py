"""Trajectory invariants: a clean logged tour passes, and each check fails on its corruption."""

import copy

import networkx as nx
import numpy as np
import pytest

from eace_opt.boxes import Box
from eace_opt.exploration.execution import Carrier, tour_log, tour_motion
from eace_opt.exploration.invariants import (
    TRAJECTORY_CHECKS,
    Limits,
    boxes_overlap,
    check_logs,
    check_tour_log,
)
from eace_opt.exploration.trajectory import TourLog
from eace_opt.robots import UAVParams, UGVParams

UAV = UAVParams()
UGV = UGVParams()
LIMITS = Limits.from_params(UAV, UGV, projection_radius_m=0.6)
LAND_Z = UGV.height_m + UAV.body_half_m
# floor slab and one wall at x in [3.0, 3.2]
BOXES = [
    Box((-5.0, -5.0, -0.1), (5.0, 5.0, 0.0), "floor"),
    Box((3.0, -5.0, 0.0), (3.2, 5.0, 3.0), "wall"),
]


def _graphs() -> tuple[nx.Graph, nx.Graph]:
    air, ground = nx.Graph(), nx.Graph()
    for i, p in enumerate([(0.0, 0.0, 1.5), (1.0, 1.0, 1.5), (2.0, 0.0, 1.5)]):
        air.add_node(i, pos=np.array(p))
    for i, p in enumerate([(0.0, 0.0, 0.4), (1.0, 0.0, 0.4), (2.0, 0.0, 0.4)]):
        ground.add_node(i, pos=np.array(p))
    for g in (air, ground):
        for u, v in ((0, 1), (1, 2), (0, 2)):
            d = float(np.linalg.norm(g.nodes[u]["pos"] - g.nodes[v]["pos"]))
            g.add_edge(u, v, length=d)
    return air, ground


def _log(uav_walk, ugv_walk, *, sequential=False, start_s=100.0, index=0, ugv_xyz=None):
    air, ground = _graphs()
    motion = tour_motion(
        air,
        ground,
        uav_walk,
        ugv_walk,
        uav_speed_mps=UAV.speed_mps,
        ugv_speed_mps=UGV.speed_mps,
        spacing_m=0.5,
        sequential=sequential,
    )
    start = ground.nodes[ugv_walk[0]]["pos"] if ugv_xyz is None else ugv_xyz
    return tour_log(
        air,
        ground,
        motion,
        index=index,
        start_s=start_s,
        ugv_xyz=start,
        ugv_speed_mps=UGV.speed_mps,
        carrier=Carrier(LAND_Z),
        sequential=sequential,
    )


@pytest.fixture
def coupled() -> TourLog:
    """Both robots leave node 0 together and meet over node 2."""
    return _log((0, 1, 2), (0, 1, 2))


def _failed(log, previous=None) -> set[str]:
    return {c.name for c in check_tour_log(log, BOXES, LIMITS, previous) if not c.ok}


def _air_index(log: TourLog, which: int) -> int:
    return [k for k, m in enumerate(log.uav.mode) if m == "air"][which]


def test_clean_tours_pass(coupled):
    checks = check_tour_log(coupled, BOXES, LIMITS)
    assert all(c.ok for c in checks), [c for c in checks if not c.ok]
    assert {c.name for c in checks} <= set(TRAJECTORY_CHECKS)
    # the UAV (11.3 s) waits over the collect node for the UGV (11.8 s), then lands
    assert coupled.events[1].t_s == pytest.approx(100.0 + 2.0 / UGV.speed_mps)
    terra = _log((0, 1, 0), (2, 0), sequential=True, start_s=coupled.end_s, index=1)
    after = _log((), (0, 1), start_s=terra.end_s, index=2)
    checks = check_logs([coupled, terra, after], BOXES, LIMITS)
    assert len(checks) > 20 and all(c.ok for c in checks), [c for c in checks if not c.ok]


def test_round_trip_keeps_the_verdicts(coupled):
    again = TourLog.from_dict(copy.deepcopy(coupled.to_dict()))
    assert [c.ok for c in check_tour_log(again, BOXES, LIMITS)] == [
        c.ok for c in check_tour_log(coupled, BOXES, LIMITS)
    ]


def test_stretched_airborne_time_fails(coupled):
    k = _air_index(coupled, -1)
    coupled.uav.t[k:] += 150.0
    coupled.ugv.t[-1] += 150.0
    coupled.end_s += 150.0
    assert "uav_airborne_time" in _failed(coupled)


def test_ugv_driving_too_long_during_the_flight_fails(coupled):
    t0 = coupled.start_s
    coupled.ugv.t[:] = t0 + (coupled.ugv.t - t0) * 20.0
    k = _air_index(coupled, -1)
    coupled.uav.t[k:] = coupled.ugv.t[-1]
    coupled.end_s = float(coupled.ugv.t[-1])
    assert "ugv_time_in_flight" in _failed(coupled)


def test_uav_pose_in_a_wall_fails(coupled):
    coupled.uav.xyz[_air_index(coupled, 3)] = (3.1, 0.0, 1.5)
    assert "uav_collision_free" in _failed(coupled)
    # a body half-extent away from the wall is still a collision, touching is not
    assert boxes_overlap(np.array([2.85, 0, 1.3]), np.array([3.05, 0, 1.7]), BOXES)[0]
    assert not boxes_overlap(np.array([2.6, 0, 1.3]), np.array([3.0, 0, 1.7]), BOXES)[0]


def test_ugv_pose_in_a_wall_fails(coupled):
    coupled.ugv.xyz[3] = (2.8, 0.0, 0.4)  # footprint reaches x = 3.1
    assert "ugv_collision_free" in _failed(coupled)


def test_ugv_footprint_on_the_floor_is_free():
    log = _log((), (0, 1))
    assert "ugv_collision_free" not in _failed(log)
    log.ugv.xyz[:, 2] -= 0.05  # sink the body into the floor slab
    assert "ugv_collision_free" in _failed(log)


def test_takeoff_off_the_ugv_fails(coupled):
    k = _air_index(coupled, 0)
    coupled.uav.xyz[k, 1] += 0.8
    assert "takeoff_on_carrier" in _failed(coupled)


def test_landing_off_the_ugv_fails(coupled):
    coupled.ugv.xyz[-2:, 1] += 0.8  # the UGV waits 0.8 m beside the collect point
    assert "landing_on_carrier" in _failed(coupled)


def test_docked_uav_off_the_ugv_fails(coupled):
    docked = [k for k, m in enumerate(coupled.uav.mode) if m == "docked"]
    coupled.uav.xyz[docked[-1], 0] += 1.0
    assert "takeoff_on_carrier" in _failed(coupled)


def test_teleport_fails(coupled):
    coupled.ugv.xyz[4, 1] += 0.5
    assert "speed_limits" in _failed(coupled)


def test_time_going_back_fails(coupled):
    coupled.ugv.t[3], coupled.ugv.t[4] = coupled.ugv.t[4], coupled.ugv.t[3]
    assert "clock_monotone" in _failed(coupled)


def test_tour_starting_before_the_previous_end_fails(coupled):
    nxt = _log((), (2, 1), start_s=coupled.end_s - 5.0, index=1)
    assert "clock_monotone" in _failed(nxt, coupled)
    ok = _log((), (2, 1), start_s=coupled.end_s, index=1)
    assert "clock_monotone" not in _failed(ok, coupled)


def test_broken_continuity_fails(coupled):
    nxt = _log((), (1, 2), start_s=coupled.end_s, index=1)  # starts at node 1, ended at 2
    assert "tour_continuity" in _failed(nxt, coupled)
    ok = _log((), (2, 1), start_s=coupled.end_s, index=1)
    assert "tour_continuity" not in _failed(ok, coupled)


def test_approach_leg_is_driven_and_logged():
    log = _log((), (1, 2), ugv_xyz=(0.0, 0.0, 0.4))
    assert log.ugv.xyz[0].tolist() == [0.0, 0.0, 0.4]
    assert log.end_s - log.start_s == pytest.approx(2.0 / UGV.speed_mps)
    assert not _failed(log)


def test_cut_off_truncates_and_allows_the_open_flight():
    air, ground = _graphs()
    motion = tour_motion(
        air,
        ground,
        (0, 1, 2),
        (0, 1, 2),
        uav_speed_mps=UAV.speed_mps,
        ugv_speed_mps=UGV.speed_mps,
        spacing_m=0.5,
        sequential=False,
    )
    log = tour_log(
        air,
        ground,
        motion,
        index=0,
        start_s=0.0,
        ugv_xyz=(0.0, 0.0, 0.4),
        ugv_speed_mps=UGV.speed_mps,
        carrier=Carrier(LAND_Z),
        sequential=False,
        stop_s=5.0,
    )
    assert log.truncated and log.end_s == 5.0
    assert log.uav.t.max() <= 5.0 and log.ugv.t.max() <= 5.0
    assert [e.kind for e in log.events] == ["takeoff"]
    assert not _failed(log)


def test_ugv_over_a_hole_or_off_the_floor_fails(coupled):
    assert "ugv_on_floor" not in _failed(coupled)
    gap = [
        Box((-5.0, -5.0, -0.1), (1.2, 5.0, 0.0), "floor"),
        Box((1.7, -5.0, -0.1), (5.0, 5.0, 0.0), "floor"),
        BOXES[1],
    ]
    failed = {c.name: c for c in check_tour_log(coupled, gap, LIMITS) if not c.ok}
    assert set(failed) == {"ugv_on_floor"} and "over no floor" in failed["ugv_on_floor"].detail
    sunk = [Box((-5.0, -5.0, -0.1), (5.0, 5.0, -0.08), "floor"), BOXES[1]]  # 8 cm below
    assert "ugv_on_floor" in {c.name for c in check_tour_log(coupled, sunk, LIMITS) if not c.ok}
    level = [Box((-5.0, -5.0, -0.1), (5.0, 5.0, -0.03), "floor"), BOXES[1]]  # within the step
    assert "ugv_on_floor" not in {c.name for c in check_tour_log(coupled, level, LIMITS)
                                  if not c.ok}  # fmt: skip
    tris = np.array([[[-5, -5, 0.0], [5, -5, 0.0], [-5, 5, 0.0]]])  # half the floor as a mesh
    half = [BOXES[1]]
    checks = {c.name: c.ok for c in check_tour_log(coupled, half, LIMITS, triangles=tris)}
    assert checks["ugv_on_floor"] is False  # poses beyond the diagonal stand on nothing
