"""Gaze control: the camera turns to the unknown side within the UAV's turn rate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eace_opt.exploration.gaze import choose_yaw, turn_limit
from eace_opt.mapping.gain import GainModel
from eace_opt.mapping.occupancy import FREE, UNKNOWN, OccupancyMap

CAM = (0.05, 0.05, 1.05)


@pytest.fixture(scope="module")
def model() -> GainModel:
    return GainModel()


def _map(unknown_side: str) -> OccupancyMap:
    """Free space with an unknown block 1 m to the +y (left) or -y (right) of the camera."""
    m = OccupancyMap((-6.0, -6.0, -0.1), (6.0, 6.0, 2.4), 0.1)
    m.fill_box(m.bounds_min, m.bounds_max, FREE)
    y = (0.8, 1.4) if unknown_side == "left" else (-1.4, -0.8)
    m.fill_box((-0.3, y[0], 0.8), (0.3, y[1], 1.3), UNKNOWN)
    return m


def _angle(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


@pytest.mark.parametrize(("side", "target"), [("left", math.pi / 2), ("right", -math.pi / 2)])
def test_turns_to_the_unknown_side(model: GainModel, side: str, target: float) -> None:
    m = _map(side)
    yaw = choose_yaw(model, m, CAM, previous_yaw=0.0, max_turn=math.pi, heading=0.0)
    gains = model.uav_gain_bins(m, np.asarray([CAM]))[0]
    chosen = int(np.argmin([_angle(float(y), yaw) for y in model.yaws]))
    assert _angle(float(model.yaws[chosen]), yaw) < 1e-9 and gains[chosen] == gains.max()
    assert _angle(yaw, target) <= math.pi / 4
    assert gains.max() > 0 and gains[0] < gains.max()  # travelling ahead would see less


def test_never_turns_faster_than_the_rate(model: GainModel) -> None:
    m = _map("left")
    limit = turn_limit(2.0, 30.0)  # one reading 0.5 m on at 0.25 m/s
    assert limit == pytest.approx(math.radians(60.0))
    yaw = choose_yaw(model, m, CAM, previous_yaw=0.0, max_turn=limit, heading=0.0)
    assert yaw == pytest.approx(math.pi / 4)  # part of the way: the best bin within 60 degrees
    assert choose_yaw(model, m, CAM, previous_yaw=0.3, max_turn=0.0, heading=0.0) == 0.3


def test_nothing_new_keeps_the_heading(model: GainModel) -> None:
    m = OccupancyMap((-6.0, -6.0, -0.1), (6.0, 6.0, 2.4), 0.1)
    m.fill_box(m.bounds_min, m.bounds_max, FREE)
    assert choose_yaw(model, m, CAM, previous_yaw=0.2, max_turn=math.pi, heading=1.0) == 1.0
    assert choose_yaw(model, m, CAM, previous_yaw=0.2, max_turn=0.1, heading=1.0) == pytest.approx(
        0.3
    )
    assert choose_yaw(model, m, CAM, previous_yaw=0.2, max_turn=0.0, heading=1.0) == 0.2


def test_config_and_cli_take_the_gaze(mission_parser) -> None:
    from eace_opt.cli.explore import config_from_args
    from eace_opt.exploration.config import MissionConfig

    with pytest.raises(ValueError, match="uav_gaze"):
        MissionConfig(uav_gaze="around")
    assert MissionConfig(uav_gaze="gain").to_dict()["uav_gaze"] == "gain"
    parser = mission_parser
    for cmd in (["explore", "--env", "3"], ["experiment"]):
        cfg = config_from_args(parser.parse_args([*cmd, "--uav-gaze", "gain", "--out", "x"]))
        assert cfg.uav_gaze == "gain"
        assert config_from_args(parser.parse_args([*cmd, "--out", "x"])).uav_gaze == "heading"


def test_a_short_mission_with_gaze_keeps_every_invariant() -> None:
    pytest.importorskip("open3d")
    from eace_opt.exploration.config import MissionConfig
    from eace_opt.exploration.mission import Mission
    from eace_opt.exploration.worlds import make_world
    from eace_opt.robots import MissionParams

    cfg = MissionConfig(
        coupling="value",
        uav_gaze="gain",
        mission=MissionParams(max_mission_time_s=1800.0),
        max_tours=3,
    )  # no cut-off: it would move with the CPU time charged
    runs = [Mission(make_world(3), cfg).run() for _ in range(2)]
    for res in runs:
        assert res.violations == 0, [c for t in res.tours for c in t.violations]
        assert "gaze" not in res.tours[0].comp_breakdown_s  # the UGV has not moved yet
        for before, t in zip(res.tours, res.tours[1:], strict=False):
            assert ("gaze" in t.comp_breakdown_s) == (before.ugv_length_m > 0)
        assert any("gaze" in t.comp_breakdown_s for t in res.tours)
    assert [t.new_voxels for t in runs[0].tours] == [t.new_voxels for t in runs[1].tours]
