"""The floor under a body from boxes and triangles, against the ray-cast traversability map."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.boxes import Box
from eace_opt.exploration.floor_support import floor_heights
from eace_opt.exploration.worlds import make_world
from worlds.test_traversability import storeys, sunken  # noqa: F401  (fixtures)


def _centres(fm):
    nx, ny = fm.floor_z.shape
    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return np.asarray(fm.origin_xy) + (np.stack([ii.ravel(), jj.ravel()], axis=1) + 0.5) * 0.1


@pytest.mark.parametrize("fixture", ["sunken", "storeys"])
def test_two_independent_floors_agree(fixture, request):
    world, fm = request.getfixturevalue(fixture)
    ugv = world.scenario.ugv
    z = floor_heights(_centres(fm), world.boxes, world.collision_triangles, ugv.height_m)
    z = z.reshape(fm.floor_z.shape)
    ray = np.where(np.isfinite(fm.floor_z), fm.floor_z, -np.inf)
    # where the body fits (a ray starting inside a wall box sees the box's bottom instead)
    agree = np.isclose(z, ray, atol=1e-4) | (np.isinf(z) & np.isinf(ray))
    assert fm.body_free.sum() > 1000 and agree[fm.body_free].all()


def test_boxes_only():
    world = make_world("env3")
    xy = np.array([world.start_xy, [-100.0, 0.0]])
    z = floor_heights(xy, world.boxes, None, 0.5)
    assert z[0] == pytest.approx(0.0) and z[1] == -np.inf
    box = [Box((0.0, 0.0, 0.0), (1.0, 1.0, 2.0))]
    assert floor_heights(np.array([[0.5, 0.5]]), box, None, 0.5)[0] == pytest.approx(0.5)


def test_vertical_and_high_triangles_hold_nothing():
    wall = np.array([[[0, 0, 0], [1, 0, 0], [1, 0, 1.0]]], float)  # in the plane y = 0
    roof = np.array([[[-1, -1, 2.0], [2, -1, 2.0], [-1, 2, 2.0]]], float)
    ramp = np.array([[[-1, -1, 0.0], [2, -1, 0.3], [-1, 2, 0.0]]], float)
    xy = np.array([[0.5, 0.0], [0.0, 0.0]])
    assert np.isinf(floor_heights(xy, [], np.concatenate([wall, roof]), 0.5)).all()
    z = floor_heights(xy, [], ramp, 0.5)
    assert z == pytest.approx([0.15, 0.1])
