"""Sensors: ray counts, what a camera and a LiDAR see in a tiny box world."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.boxes import Box
from eace_opt.errors import InvalidParameterError
from eace_opt.exploration.worlds import World
from eace_opt.mapping.occupancy import FREE, OCCUPIED, UNKNOWN
from eace_opt.mapping.sensors import CameraModel, LidarModel, Sensors, thinning_starts
from eace_opt.robots import UAVParams, UGVParams


def wall_world() -> World:
    """Floor, and a 0.2 m wall at x in [1.0, 1.2] across the whole map (y, z)."""
    return World(
        "wall",
        [Box((-1.0, -3.0, -0.1), (3.0, 3.0, 0.0), "floor"), Box((1.0, -3.0, 0.0), (1.2, 3.0, 3.0))],
        (-1.0, -3.0, -0.1),
        (3.0, 3.0, 3.0),
        0.1,
    )


def test_models_from_table_one() -> None:
    cam = CameraModel.from_params(UAVParams())
    lid = LidarModel.from_params(UGVParams())
    assert (cam.range_m, cam.hfov_deg, cam.vfov_deg) == (2.0, 90.0, 90.0)
    assert (lid.range_m, lid.vfov_deg) == (5.0, 30.0)
    d = cam.directions(math.pi / 2)
    assert d.shape == (cam.num_rays, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    assert d[:, 1].min() > 0  # facing +y
    assert np.degrees(np.abs(np.arctan2(d[:, 0], d[:, 1]))).max() < 45.0 + 1e-9
    el = np.degrees(np.arcsin(lid.directions()[:, 2]))
    assert el.min() == pytest.approx(-15.0) and el.max() == pytest.approx(15.0)
    with pytest.raises(InvalidParameterError, match="hfov_deg"):
        CameraModel(hfov_deg=180.0)


def test_thinning_keeps_a_dense_subset_near_the_origin() -> None:
    st = thinning_starts(8, 16, 0.02, 0.1, levels=3).reshape(8, 16)
    assert st[0, 0] == 0.0 and st[0, 8] == 0.0
    assert st[1, 1] == pytest.approx(0.1 / (2 * 0.02))
    assert st[2, 2] == pytest.approx(0.1 / (4 * 0.02))


def test_camera_sees_the_wall_face_and_nothing_behind_it() -> None:
    w = wall_world()
    s = Sensors(w)
    m = w.new_map()
    _, _, hit = s.scan_camera([0.05, 0.05, 1.05], 0.0)
    assert hit.mean() > 0.5
    changed = s.sense_uav(m, [0.05, 0.05, 1.05], 0.0)
    g = m.grid_view
    ix_face = m.world_to_index([1.05, 0.0, 0.0])[0]
    occ = np.argwhere(g == OCCUPIED)
    assert set(occ[:, 0]) == {ix_face}  # only the wall face layer (the floor is out of view)
    assert not (g[ix_face + 1 :] != UNKNOWN).any()  # nothing behind the wall
    # Expected face voxels: centre in the frustum of the camera and within range.
    ys = m.origin[1] + (np.arange(g.shape[1]) + 0.5) * m.resolution
    zs = m.origin[2] + (np.arange(g.shape[2]) + 0.5) * m.resolution
    Y, Z = np.meshgrid(ys, zs, indexing="ij")
    centers = np.column_stack([np.full(Y.size, 1.0), Y.ravel(), Z.ravel()])  # the face plane
    expected = s.camera.in_view(centers - [0.05, 0.05, 1.05], 0.0)
    n_exp = int(expected.sum())
    assert 0.95 * n_exp <= len(occ) <= 1.1 * n_exp
    # Free space in front of the wall, up to the face.
    assert g[m.world_to_index([0.55, 0.05, 1.05])[0], 30, 11] == FREE
    assert len(changed) == int((g != UNKNOWN).sum())


def test_lidar_sees_within_its_vertical_field_of_view() -> None:
    w = wall_world()
    s = Sensors(w)
    m = w.new_map()
    p = np.array([0.05, 0.05, 0.45])
    s.sense_ugv(m, p)
    g = m.grid_view
    occ = m.index_to_world(np.argwhere(g == OCCUPIED))
    wall = occ[occ[:, 2] > 0]
    dist = np.linalg.norm(wall - p, axis=1)
    assert dist.max() <= 5.0 + 0.1
    top = p[2] + np.hypot(wall[:, 0] - p[0], wall[:, 1] - p[1]) * math.tan(math.radians(15)) + 0.1
    assert np.all(wall[:, 2] <= top)
    assert (occ[:, 2] < 0).any()  # floor hit beyond 0.4 / tan 15° = 1.5 m
    assert not (g[m.world_to_index([1.25, 0.0, 0.0])[0] :] != UNKNOWN).any()


def test_scan_positions_are_validated() -> None:
    s = Sensors(wall_world())
    with pytest.raises(InvalidParameterError, match="position"):
        s.scan_lidar([0.0, 0.0])
