"""The lab scenario (the paper's hardware experiment): parameters, planar sensors, world."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.worlds import env_scenario, make_world
from eace_opt.mapping.sensors import LidarModel, Sensors, uav_sensor_model
from eace_opt.robots import LAB, SIMULATION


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


def test_lab_world_is_two_sensed_layers_each_robot_needed() -> None:
    w = make_world("lab")
    r = w.resolution
    zc = w.bounds_min[2] + (np.arange(w.shape[2]) + 0.5) * r
    layers = zc[w.explorable.any(axis=(0, 1))]
    uav_z = (LAB.uav.min_flight_z_m + LAB.uav.max_flight_z_m) / 2
    np.testing.assert_allclose(layers, [LAB.ugv.sensor_z_m, round(uav_z, 2)], atol=1e-9)
    parts = w.explorable_parts
    assert parts is not None
    n = w.explorable.sum()
    assert parts.only_air.sum() / n > 0.3 and parts.only_ground.sum() / n > 0.3
    # Trees occlude: from the start, one planar scan of each robot sees only part of a layer.
    sensors = Sensors(w, LAB.uav, LAB.ugv)
    occ = w.new_map()
    sensors.sense_ugv(occ, [0.0, 0.0, LAB.ugv.sensor_z_m])
    sensors.sense_uav(occ, [0.0, 0.0, uav_z], 0.0)
    assert occ.explored_fraction(w.explorable) < 0.95
