"""The lab scenario (the paper's hardware experiment): parameters, planar sensors, world."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("open3d")

from dataclasses import replace

from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.mission import run_mission
from eace_opt.exploration.records import TourRecord
from eace_opt.exploration.worlds import env_scenario, make_world
from eace_opt.mapping.gain import GainModel
from eace_opt.mapping.occupancy import FREE, OCCUPIED
from eace_opt.mapping.sensors import LidarModel, Sensors, uav_sensor_model
from eace_opt.robots import LAB, SIMULATION, Scenario


def test_lab_parameters_give_the_papers_budgets() -> None:
    uav_m, ugv_m = LAB.budgets_m
    assert uav_m == pytest.approx(3.6) and ugv_m == pytest.approx(3.3)
    assert LAB.uav.max_flight_time_s == 45.0 and LAB.mission.charge_time_s == 15.0
    assert LAB.uav.speed_mps == 0.08 and LAB.ugv.speed_mps == pytest.approx(0.0733, abs=1e-4)
    assert SIMULATION.budgets_m == pytest.approx((30.0, 20.4))
    assert env_scenario("lab") is LAB and env_scenario(1) is SIMULATION
    cfg = MissionConfig(method="ours").with_scenario(LAB)
    assert cfg.uav is LAB.uav and cfg.mission.charge_time_s == 15.0


def test_both_lab_sensors_are_planar() -> None:
    cam = uav_sensor_model(LAB.uav)
    lid = LidarModel.from_params(LAB.ugv)
    assert isinstance(cam, LidarModel)
    for model, rng in ((cam, 4.0), (lid, 6.0)):
        d = model.directions()
        assert model.range_m == rng and len(d) == 360
        np.testing.assert_allclose(d[:, 2], 0.0, atol=1e-12)
    assert not isinstance(uav_sensor_model(SIMULATION.uav), LidarModel)


def _layers(lo: float, hi: float, r: float = 0.1) -> np.ndarray:
    return np.round(np.arange(lo + r / 2, hi, r), 6)


def test_lab_world_is_two_slabs_each_robot_needed() -> None:
    w = make_world("lab")
    r = w.resolution
    zc = np.round(w.bounds_min[2] + (np.arange(w.shape[2]) + 0.5) * r, 6)
    parts = w.explorable_parts
    assert parts is not None
    # The UGV's rays mark 0.0-0.6 m, the UAV's 0.6-1.2 m; nothing else (no floor) counts.
    np.testing.assert_allclose(zc[parts.ground.any(axis=(0, 1))], _layers(0.0, 0.6))
    np.testing.assert_allclose(zc[parts.air.any(axis=(0, 1))], _layers(0.6, 1.2))
    n = w.explorable.sum()
    assert parts.only_air.sum() / n > 0.3 and parts.only_ground.sum() / n > 0.3
    # Trees occlude: from the start, one planar scan of each robot sees only part of a slab.
    sensors = Sensors(w, LAB.uav, LAB.ugv)
    occ = w.new_map()
    uav_z = (LAB.uav.min_flight_z_m + LAB.uav.max_flight_z_m) / 2
    sensors.sense_ugv(occ, [0.0, 0.0, LAB.ugv.sensor_z_m])
    sensors.sense_uav(occ, [0.0, 0.0, uav_z], 0.0)
    assert 0.3 < occ.explored_fraction(w.explorable) < 0.95


def test_lab_obstacles_are_uniform_within_each_slab() -> None:
    """The 2.5-D map fills a slab's column from its scan plane: every lab obstacle that
    meets a slab must span that slab's scan plane, or a free ray would free it."""
    w = make_world("lab", explorable=False)
    uav_z = (LAB.uav.min_flight_z_m, LAB.uav.max_flight_z_m)
    slabs = [
        ((0.0, 0.6), (LAB.ugv.sensor_z_m,)),
        ((0.6, 1.2), uav_z),
    ]
    for box in w.boxes:
        if box.kind == "floor":
            continue
        for (lo, hi), planes in slabs:
            if box.lo[2] < hi and box.hi[2] > lo:
                assert all(box.lo[2] <= z <= box.hi[2] for z in planes), (box, lo, hi)


def test_planar_ray_marks_its_slab_column() -> None:
    w = make_world("lab", explorable=False)
    sensors = Sensors(w, LAB.uav, LAB.ugv)
    occ = w.new_map()
    changed = sensors.sense_ugv(occ, [0.0, 0.0, LAB.ugv.sensor_z_m])
    free = occ.grid == FREE
    zc = np.round(occ.origin[2] + (np.arange(occ.shape[2]) + 0.5) * occ.resolution, 6)
    np.testing.assert_allclose(zc[free.any(axis=(0, 1))], _layers(0.0, 0.6))
    # Columns are uniform: each slab layer holds the same free and occupied cells.
    k = np.flatnonzero(np.isin(zc, _layers(0.0, 0.6)))
    for state in (FREE, OCCUPIED):
        layer = occ.grid[:, :, k] == state
        assert layer.any() and (layer == layer[:, :, :1]).all()
    # The gain model counts the same columns: on an unknown map (which does not block) the
    # whole slab of the room is in range, six layers of 60 x 60 cells; after the scan
    # next to nothing is left.
    for coarsen in (1, 2):
        gains = GainModel(LAB.uav, LAB.ugv, ugv_coarsen=coarsen)
        pose = [[0.0, 0.0, LAB.ugv.sensor_z_m]]
        assert gains.ugv_gain(w.new_map(), pose)[0] == 60 * 60 * 6
        assert gains.ugv_gain(occ, pose)[0] < 0.01 * len(changed)
    # The UAV's slab, six layers too; its 4 m range misses only the room's corners.
    uav_gain = GainModel(LAB.uav, LAB.ugv).uav_gain(w.new_map(), [[0.0, 0.0, 1.05]])[0][0]
    assert 0.99 * 60 * 60 * 6 < uav_gain < 60 * 60 * 6


def _longest_flight(record: TourRecord) -> float:
    assert record.trajectory is not None
    track = record.trajectory.uav
    off = np.array([m != "docked" for m in track.mode], dtype=bool)
    t = np.asarray(track.t, dtype=float)
    longest, start = 0.0, None
    for i, airborne in enumerate(off):
        if airborne and start is None:
            start = i
        if start is not None and (not airborne or i == len(off) - 1):
            end = i if airborne else i - 1
            longest = max(longest, float(t[end] - t[start]))
            start = None
    return longest


def test_lab_mission_of_two_tours_keeps_flights_within_45_s() -> None:
    w = make_world("lab")
    cfg = MissionConfig(method="ours", seed=0, max_tours=2).with_scenario(LAB)
    result = run_mission(w, cfg)
    assert len(result.tours) == 2 and result.stop_reason == "max tours"
    assert all(t.kind == "coupled" for t in result.tours)
    assert result.trace[-1].explored > result.initial_explored
    flights = [_longest_flight(t) for t in result.tours]
    assert all(0 < f <= LAB.uav.max_flight_time_s + 1e-6 for f in flights), flights
    assert result.violations == 0


def test_no_feasible_ground_node_stops_with_a_reason() -> None:
    """Planar rays that mark only their own layer leave the UGV's body box unknown: no
    ground node is ever feasible, and the mission stops as stalled (no exception)."""
    w = make_world("lab", explorable=False)
    flat = Scenario(
        "flat",
        uav=replace(LAB.uav, slab_m=(0.0, 0.0)),
        ugv=replace(LAB.ugv, slab_m=(0.0, 0.0)),
        mission=LAB.mission,
    )
    cfg = MissionConfig(method="ours", seed=0, max_tours=10).with_scenario(flat)
    result = run_mission(w, cfg)
    assert result.stop_reason == "stalled"
    assert all(t.kind == "idle" for t in result.tours)
