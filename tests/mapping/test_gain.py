"""Information gain: known visible voxels, blocking, best yaw, drop after sensing, cache."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eace_opt.errors import InvalidParameterError
from eace_opt.mapping.gain import GainModel
from eace_opt.mapping.gain_cache import GainCache
from eace_opt.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

CAM = np.array([0.05, 0.05, 1.05])  # a voxel centre
LID = np.array([0.05, 0.05, 0.45])


@pytest.fixture(scope="module")
def model() -> GainModel:
    return GainModel()


@pytest.fixture(scope="module")
def exact() -> GainModel:
    return GainModel(ugv_coarsen=1)


def free_map() -> OccupancyMap:
    m = OccupancyMap((-6.0, -6.0, -0.1), (6.0, 6.0, 2.4), 0.1)
    m.fill_box(m.bounds_min, m.bounds_max, FREE)
    return m


def test_counts_exactly_the_unknown_voxels_in_view(model: GainModel, exact: GainModel) -> None:
    m = free_map()
    m.fill_box((0.5, -0.15, 0.85), (0.79, 0.24, 1.24), UNKNOWN)  # 3 x 4 x 4 in front
    m.fill_box((1.5, -6.0, -0.1), (1.59, 6.0, 2.4), OCCUPIED)  # wall behind it
    m.fill_box((1.6, -6.0, -0.1), (6.0, 6.0, 2.4), UNKNOWN)  # unknown behind the wall
    bins = model.uav_gain_bins(m, [CAM])[0]
    assert bins[0] == 48
    assert bins[8] == 0  # looking away
    m2 = free_map()
    m2.fill_box((2.0, -0.15, 0.35), (2.29, 0.24, 0.54), UNKNOWN)  # 3 x 4 x 2 at 2 m
    assert exact.ugv_gain(m2, [LID])[0] == 24
    assert model.ugv_gain(m2, [LID])[0] == 24


def test_occupied_voxels_block_and_unknown_does_not(model: GainModel) -> None:
    m = free_map()
    m.fill_box((1.0, -0.5, 0.5), (1.29, 0.5, 1.6), UNKNOWN)
    g_open = model.uav_gain_bins(m, [CAM])[0, 0]
    m.fill_box((0.6, -1.0, 0.0), (0.69, 1.0, 2.0), OCCUPIED)  # screen in front
    assert model.uav_gain_bins(m, [CAM])[0, 0] == 0
    m.fill_box((0.6, -1.0, 0.0), (0.69, 1.0, 2.0), UNKNOWN)  # unknown screen: optimistic
    assert model.uav_gain_bins(m, [CAM])[0, 0] > g_open


def test_best_yaw_points_at_the_unknown(model: GainModel) -> None:
    m = free_map()
    m.fill_box((-0.5, 0.8, 0.5), (0.5, 1.5, 1.5), UNKNOWN)  # towards +y
    gains, yaws = model.uav_gain(m, [CAM, [4.05, 4.05, 1.05]])
    assert gains[0] > 0 and yaws[0] == pytest.approx(math.pi / 2)
    assert gains[1] == 0
    assert len(model.yaws) == 16


def test_outside_or_empty_input(model: GainModel) -> None:
    m = free_map()
    m.fill_box((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), UNKNOWN)
    assert model.ugv_gain(m, [[50.0, 0.0, 0.4]])[0] == 0
    g, y = model.uav_gain(m, np.zeros((0, 3)))
    assert g.shape == (0,) and y.shape == (0,)
    with pytest.raises(InvalidParameterError, match="positions"):
        model.ugv_gain(m, [[0.0, 0.0]])


def test_gain_drops_to_zero_once_the_view_is_mapped(model: GainModel) -> None:
    pytest.importorskip("open3d")
    from eace_opt.boxes import Box
    from eace_opt.exploration.worlds import World
    from eace_opt.mapping.sensors import Sensors

    boxes = [
        Box((-4.0, -4.0, -0.1), (4.0, 4.0, 0.0), "floor"),
        Box((1.5, -1.0, 0.0), (1.9, 1.0, 1.6)),
        Box((-2.0, 1.2, 0.0), (-1.0, 1.6, 0.9)),
    ]
    w = World("gain", boxes, (-4.0, -4.0, -0.1), (4.0, 4.0, 2.5), 0.1)
    s = Sensors(w)
    m = w.new_map()
    _, y0 = model.uav_gain(m, [CAM])
    bins0 = model.uav_gain_bins(m, [CAM])[0]
    s.sense_uav(m, CAM, float(y0[0]))
    bins1 = model.uav_gain_bins(m, [CAM])[0]
    k = int(np.argmax(bins0))
    assert bins0[k] > 1000 and bins1[k] == 0  # the sensed view: nothing left
    assert bins1[(k + 8) % 16] >= 0.99 * bins0[(k + 8) % 16]  # the opposite view: kept
    u0 = model.ugv_gain(m, [LID])[0]
    s.sense_ugv(m, LID)
    u1 = model.ugv_gain(m, [LID])[0]
    assert u0 > 10000 and u1 <= 0.01 * u0


def test_cache_recomputes_only_near_changes(model: GainModel) -> None:
    m = free_map()
    m.fill_box((-6.0, -6.0, 0.0), (6.0, 6.0, 2.4), UNKNOWN)
    nodes = {1: [-4.0, -4.0, 1.0], 2: [4.0, 4.0, 1.0], 3: [0.0, 0.0, 1.0]}
    cache = GainCache(model, "uav")
    up = cache.update(m, nodes)
    assert sorted(up.recomputed) == [1, 2, 3] and len(cache) == 3
    g_direct, y_direct = model.uav_gain(m, np.array(list(nodes.values())))
    assert [cache.gain(n) for n in nodes] == list(g_direct)
    assert [cache.best_yaw(n) for n in nodes] == list(y_direct)
    assert cache.update(m, nodes).recomputed == []
    # Map the neighbourhood of node 1 only.
    before = m.grid_view.copy()
    m.fill_box((-5.0, -5.0, 0.5), (-3.0, -3.0, 1.5), FREE)
    changed = np.flatnonzero(m.grid_view.reshape(-1) != before.reshape(-1))
    cache.mark_changed(changed)
    up = cache.update(m, {**nodes, 4: [0.0, -4.0, 1.0]})
    assert sorted(up.recomputed) == [1, 4]
    assert cache.gain(1) < g_direct[0]
    up = cache.update(m, {1: nodes[1], 2: [4.5, 4.0, 1.0]})
    assert up.recomputed == [2] and sorted(up.dropped) == [3, 4]
    assert 3 not in cache
    # A node whose view is fully known keeps gain 0 without recomputation.
    before = m.grid_view.copy()
    m.fill_box((2.0, 2.0, -0.1), (6.0, 6.0, 2.4), FREE)
    changed = np.flatnonzero(m.grid_view.reshape(-1) != before.reshape(-1))
    up = cache.update(m, {1: nodes[1], 2: [4.5, 4.0, 1.0]}, changed)
    assert up.recomputed == [2] and cache.gain(2) == 0
    before = m.grid_view.copy()
    m.fill_box((2.5, 2.5, 0.5), (3.0, 3.0, 1.0), OCCUPIED)
    changed = np.flatnonzero(m.grid_view.reshape(-1) != before.reshape(-1))
    assert cache.update(m, {1: nodes[1], 2: [4.5, 4.0, 1.0]}, changed).recomputed == []
    ugv = GainCache(model, "ugv")
    ugv.update(m, {7: LID})
    assert ugv.gain(7) > 0 and ugv.best_yaw(7) == 0.0
    with pytest.raises(InvalidParameterError, match="layer"):
        GainCache(model, "air")  # type: ignore[arg-type]
