"""Exploration with several UAVs: a scheduled team tour becomes one track per UAV, passes
every trajectory check (separation included), and each corrupted copy fails; one UAV keeps
its logs, configurations and charging unchanged."""

from __future__ import annotations

import dataclasses

import networkx as nx
import numpy as np
import pytest

from eace_opt.boxes import Box
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.schedule import schedule_flights
from eace_opt.exploration.config import TEAM_AIR_FAILURES, MissionConfig
from eace_opt.exploration.execution import Carrier, team_flights, tour_log, tour_motion
from eace_opt.exploration.invariants import Limits, check_tour_log
from eace_opt.exploration.trajectory import TourLog, Track
from eace_opt.robots import UAVParams, UGVParams

UAV, UGV = UAVParams(), UGVParams()
LIMITS = Limits.from_params(UAV, UGV, projection_radius_m=0.6)
LAND_Z = UGV.height_m + UAV.body_half_m
BOXES = [Box((-9.0, -9.0, -0.1), (9.0, 9.0, 0.0), "floor")]
SEP = 2 * UAV.body_half_m + 0.2


def _instance() -> CoupledInstance:
    """A diamond in the air (two ways from node 0 to node 3) above a straight ground line."""
    air, ground = nx.Graph(), nx.Graph()
    for i, p in enumerate([(0.0, 0.0, 1.5), (2.0, 2.0, 1.5), (2.0, -2.0, 1.5), (4.0, 0.0, 1.5)]):
        air.add_node(i, pos=np.array(p), reward=1.0 if i in (1, 2) else 0.0)
    for i, p in enumerate([(0.0, 0.0, 0.4), (2.0, 0.0, 0.4), (4.0, 0.0, 0.4)]):
        ground.add_node(i, pos=np.array(p), reward=0.0)
    for u, v in ((0, 1), (0, 2), (1, 3), (2, 3)):
        air.add_edge(u, v, length=float(np.linalg.norm(air.nodes[u]["pos"] - air.nodes[v]["pos"])))
    for u, v in ((0, 1), (1, 2)):
        ground.add_edge(u, v, length=2.0)
    return CoupledInstance(air, ground, {0: 0, 3: 2}, (0, 0), uavs=2, separation_m=SEP)


def _team_log() -> TourLog:
    inst = _instance()
    walks = [(0, 1, 3), (0, 2, 3)]
    ugv_walk = (0, 1, 2)
    sched = schedule_flights(inst, walks, inst.path_length("ugv", ugv_walk) / inst.v_ugv)
    assert sched.grounded == 0
    air, ground = inst.uav_graph, inst.ugv_graph
    flights = team_flights(air, sched.walks, sched.takeoff_s, sched.dwell_s, UAV.speed_mps)
    motion = tour_motion(
        air,
        ground,
        (),
        ugv_walk,
        uav_speed_mps=UAV.speed_mps,
        ugv_speed_mps=UGV.speed_mps,
        spacing_m=0.5,
        sequential=False,
        flights=flights,
    )
    return tour_log(
        air,
        ground,
        motion,
        index=0,
        start_s=10.0,
        ugv_xyz=ground.nodes[0]["pos"],
        ugv_speed_mps=UGV.speed_mps,
        carrier=Carrier(LAND_Z),
        sequential=False,
    )


def _failed(log: TourLog) -> set[str]:
    return {c.name for c in check_tour_log(log, BOXES, LIMITS, separation_m=SEP) if not c.ok}


def test_a_scheduled_team_tour_passes_every_check() -> None:
    log = _team_log()
    assert len(log.extra_uavs) == 1
    checks = check_tour_log(log, BOXES, LIMITS, separation_m=SEP)
    assert "uav_separation" in {c.name for c in checks}
    assert all(c.ok for c in checks), [c for c in checks if not c.ok]
    back = TourLog.from_dict(log.to_dict())
    assert len(back.extra_uavs) == 1 and not _failed(back)


def test_one_uav_moved_onto_the_others_track_at_the_same_time_fails_separation() -> None:
    log = _team_log()
    bad = dataclasses.replace(log, extra_uavs=[Track(log.uav.t, log.uav.xyz, log.uav.mode)])
    assert "uav_separation" in _failed(bad)


def test_a_second_uav_flying_too_long_fails_the_airborne_check() -> None:
    log = _team_log()
    tr = log.extra_uavs[0]
    t = tr.t.copy()
    last_air = max(k for k, m in enumerate(tr.mode) if m == "air")
    t[last_air:] += UAV.max_flight_time_s  # hover far longer before landing
    bad = dataclasses.replace(
        log, end_s=log.end_s + UAV.max_flight_time_s, extra_uavs=[Track(t, tr.xyz, tr.mode)]
    )
    failed = _failed(bad)
    assert "uav_airborne_time" in failed


def test_a_second_uav_landing_off_the_carrier_fails() -> None:
    log = _team_log()
    tr = log.extra_uavs[0]
    xyz = tr.xyz.copy()
    last_air = max(k for k, m in enumerate(tr.mode) if m == "air")
    xyz[last_air:, 0] += 3.0  # it comes down 3 m beside the UGV
    bad = dataclasses.replace(log, extra_uavs=[Track(tr.t, xyz, tr.mode)])
    assert {"landing_on_carrier"} <= _failed(bad)


def test_one_uav_logs_and_configs_are_unchanged() -> None:
    cfg = MissionConfig()
    assert "uavs" not in cfg.to_dict() and cfg.charge_cycle_s == cfg.mission.charge_time_s
    team = MissionConfig(uavs=3)
    assert team.to_dict()["uavs"] == 3
    assert team.charge_cycle_s == pytest.approx(3 * cfg.mission.charge_time_s)
    assert MissionConfig(uavs=3, charging="parallel").charge_cycle_s == cfg.charge_cycle_s
    terra = MissionConfig(method="terra", uavs=3)
    assert terra.team_uavs == 1 and terra.charge_cycle_s == cfg.charge_cycle_s
    params = team.team_params()
    assert params["takeoff_interval_s"] * UAV.speed_mps > params["separation_m"]
    log = _team_log()
    assert "extra_uavs" not in dataclasses.replace(log, extra_uavs=[]).to_dict()
    with pytest.raises(ValueError):
        MissionConfig(uavs=0)
    with pytest.raises(ValueError):
        MissionConfig(uavs=2, rewards="coverage")


def test_an_experiment_hands_the_uav_count_to_its_missions() -> None:
    from eace_opt.cli.experiment import mission_overrides

    team = MissionConfig(uavs=3, charging="parallel")
    over = mission_overrides(team)
    assert over["uavs"] == 3 and over["charging"] == "parallel"
    assert MissionConfig(method="terra", **over).team_uavs == 1
    assert "uavs" not in mission_overrides(MissionConfig())
    assert "uavs" not in MissionConfig(method="terra", uavs=3).to_dict()


def test_a_team_samples_a_denser_air_layer_and_one_uav_the_papers() -> None:
    one = MissionConfig()
    assert one.roadmap_mission() == one.mission
    assert MissionConfig(method="terra", uavs=3).roadmap_mission() == one.mission
    assert TEAM_AIR_FAILURES > 1
    for k in (2, 3):
        team = MissionConfig(uavs=k).roadmap_mission()
        assert team.max_failures_uav == TEAM_AIR_FAILURES * one.mission.max_failures_uav
        assert team.max_failures_ugv == one.mission.max_failures_ugv
        assert dataclasses.replace(team, max_failures_uav=one.mission.max_failures_uav) == (
            one.mission
        )
