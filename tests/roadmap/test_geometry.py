"""Validity checks of the two robots on the hand-made world."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.mapping.occupancy import FREE, UNKNOWN
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.robots import UAVParams, UGVParams

GEOM = RobotGeometry.from_params(UAVParams(), UGVParams(), 0.1)


def test_tunnel_admits_the_ugv_but_not_the_uav(truth):
    inside = np.array([[4.0, 0.0, GEOM.ground_z]])
    assert GEOM.ground_free(truth, inside).all()
    for z in np.linspace(GEOM.air_z_min, 0.9, 3):
        assert not GEOM.air_free(truth, np.array([[4.0, 0.0, z]])).any()
    # The UAV flies over the tunnel roof.
    assert GEOM.air_free(truth, np.array([[4.0, 0.0, 1.5]])).all()


def test_air_nodes_respect_flight_heights(truth):
    pts = np.array([[0.0, -3.0, z] for z in (0.5, 1.0, 2.0, 3.4, 3.5)])
    assert GEOM.air_free(truth, pts).tolist() == [False, True, True, False, False]


def test_unknown_blocks_and_obstacles_block(truth):
    m = truth.copy()
    m.fill_box((-1.0, -1.0, 0.0), (1.0, 1.0, 3.0), UNKNOWN)
    p = np.array([[0.0, 0.0, 1.5]])
    assert GEOM.air_free(truth, p).all() and not GEOM.air_free(m, p).any()
    g = np.array([[0.0, 0.0, GEOM.ground_z]])
    assert GEOM.ground_free(truth, g).all() and not GEOM.ground_free(m, g).any()
    # A post of the platform blocks both robots.
    post = np.array([[-4.45, -3.45, GEOM.ground_z]])
    assert not GEOM.ground_free(truth, post).any()


def test_hole_in_the_floor_is_not_traversable(truth):
    m = truth.copy()
    m.fill_box((-5.0, 3.0, -0.1), (-4.0, 4.0, -0.01), FREE)
    assert not GEOM.ground_free(m, np.array([[-4.5, 3.5, GEOM.ground_z]])).any()
    a = np.array([[-5.5, 3.5, GEOM.ground_z]])
    b = np.array([[-3.5, 3.5, GEOM.ground_z]])
    assert GEOM.ground_segments_free(truth, a, b).all()
    assert not GEOM.ground_segments_free(m, a, b).any()


def test_segments_and_take_off_column(truth):
    a = np.array([[0.0, 2.25, 1.5]])
    b = np.array([[1.5, 2.25, 1.5]])
    assert not GEOM.air_segments_free(truth, a, b).any()  # through the pillar
    g = np.array([[4.0, 0.0, GEOM.ground_z]])
    assert not GEOM.column_free(truth, np.array([[4.0, 0.0, 1.5]]), g).any()  # roof
    g = np.array([[0.0, -3.0, GEOM.ground_z]])
    assert GEOM.column_free(truth, np.array([[0.0, -3.0, 2.0]]), g).all()


def test_bad_shapes_and_parameters():
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        GEOM.air_free(None, np.zeros((2, 2)))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="resolution"):
        RobotGeometry.from_params(UAVParams(), UGVParams(), 0.0)
