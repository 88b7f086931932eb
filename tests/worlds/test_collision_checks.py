"""The trajectory checks of a mesh world test bodies against the model's triangles exactly."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.exploration.box_triangle import boxes_hit_triangles
from eace_opt.exploration.invariants import Limits, check_tour_log
from eace_opt.exploration.trajectory import TourLog, Track
from eace_opt.exploration.world_loader import load_world
from eace_opt.robots import UAVParams, UGVParams
from worlds.meshes import room, write_mesh


def _sampled_overlap(lo, hi, tri, n=120) -> bool:
    """Oracle: some point of a fine lattice on the triangle lies strictly inside the box."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    w = np.column_stack([i[keep], j[keep]]) / n
    P = tri[0] + w[:, :1] * (tri[1] - tri[0]) + w[:, 1:] * (tri[2] - tri[0])
    return bool(np.any(np.all((lo < P) & (hi > P), axis=1)))


def test_separating_axis_test_agrees_with_dense_sampling():
    rng = np.random.default_rng(3)
    agree = hits = 0
    for _ in range(400):
        tri = rng.uniform(-1.0, 1.0, size=(3, 3))
        c = rng.uniform(-0.8, 0.8, size=3)
        h = rng.uniform(0.05, 0.5, size=3)
        exact = bool(boxes_hit_triangles([c - h], [c + h], tri[None], tol=0.0)[0])
        sampled = _sampled_overlap(c - h, c + h, tri)
        if sampled:  # a sample inside proves the overlap
            assert exact
        agree += exact == sampled
        hits += exact
    assert hits > 50 and agree >= 390  # misses only on slivers thinner than the lattice


def test_touching_is_not_a_collision_cutting_a_thin_wall_is():
    wall = np.array([[[0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]])
    touch = boxes_hit_triangles([[-0.5, -0.2, 0.2]], [[0.0, 0.2, 0.6]], wall)
    cut = boxes_hit_triangles([[-0.5, -0.2, 0.2]], [[0.01, 0.2, 0.6]], wall)
    far = boxes_hit_triangles([[-0.5, -0.2, 0.2]], [[-0.06, 0.2, 0.6]], wall)
    assert not touch[0] and cut[0] and not far[0]
    assert boxes_hit_triangles(np.zeros((0, 3)), np.zeros((0, 3)), wall).shape == (0,)


def _ugv_log(xy) -> TourLog:
    xyz = np.array([[x, y, 0.4] for x, y in xy])
    t = np.arange(len(xyz), dtype=float) * 10.0
    uav = Track(t, xyz + np.array([0.0, 0.0, 0.2]), ["docked"] * len(xyz))
    return TourLog(0, 0.0, float(t[-1]), uav=uav, ugv=Track(t, xyz, ["drive"] * len(xyz)))


def test_mesh_world_checks_use_the_mesh_not_its_voxels(tmp_path):
    w = load_world(write_mesh(tmp_path / "room.ply", *room()))
    tris = w.collision_triangles
    assert tris is not None and tris.shape == (len(room()[1]), 3, 3)
    lim = Limits.from_params(UAVParams(), UGVParams(), 0.5)
    # the thin wall is at x = 0.33, its voxel spans x in [0.3, 0.4]: a body reaching
    # x = 0.31 enters that voxel but stays 2 cm clear of the wall
    clear = _ugv_log([(-1.0, -1.0), (0.01, -1.0)])
    cut = _ugv_log([(-1.0, -1.0), (0.1, -1.0)])
    by_name = {c.name: c for c in check_tour_log(clear, w.boxes, lim, triangles=tris)}
    assert by_name["ugv_collision_free"].ok
    assert w.boxes_collide([0.01, -1.0, 0.25], [0.3, 0.3, 0.25])[0]  # voxel-level: blocked
    bad = {c.name: c for c in check_tour_log(cut, w.boxes, lim, triangles=tris)}
    assert (
        not bad["ugv_collision_free"].ok
        and "1 of 2 poses collide" in bad["ugv_collision_free"].detail
    )
