"""Coverage sets: each node's set of visible unknown voxels, its size the node's gain."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.mapping.coverage import CoverageCache, visible_sets
from eace_opt.mapping.gain import GainModel
from eace_opt.mapping.gain_cache import GainCache
from eace_opt.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

CAM = np.array([0.05, 0.05, 1.05])
LID = np.array([0.05, 0.05, 0.45])


def free_map() -> OccupancyMap:
    m = OccupancyMap((-6.0, -6.0, -0.1), (6.0, 6.0, 2.4), 0.1)
    m.fill_box(m.bounds_min, m.bounds_max, FREE)
    return m


def cluttered_map(seed: int) -> OccupancyMap:
    """Random unknown blobs and walls, so views overlap and are partly blocked."""
    rng = np.random.default_rng(seed)
    m = free_map()
    for _ in range(12):
        lo = rng.uniform((-5.0, -5.0, -0.1), (4.0, 4.0, 1.8))
        m.fill_box(lo, lo + rng.uniform(0.3, 1.5, 3), UNKNOWN)
    for _ in range(4):
        lo = rng.uniform((-5.0, -5.0, -0.1), (4.0, 4.0, 1.0))
        m.fill_box(lo, lo + rng.uniform((0.1, 0.1, 0.5), (0.2, 2.0, 1.5)), OCCUPIED)
    return m


def nodes(rng: np.random.Generator, z: float, n: int) -> np.ndarray:
    xy = np.floor(rng.uniform(-4.0, 4.0, (n, 2)) * 10) / 10 + 0.05
    return np.column_stack([xy, np.full(n, z)])


def test_box_in_front_is_the_set() -> None:
    m = free_map()
    m.fill_box((0.5, -0.15, 0.85), (0.79, 0.24, 1.24), UNKNOWN)  # 3 x 4 x 4 in front
    expected = np.flatnonzero(m.grid_view.reshape(-1) == UNKNOWN)
    gains, yaws, sets = visible_sets(GainModel(), m, [CAM], "uav")
    assert gains[0] == 48 and yaws[0] == 0.0
    assert np.array_equal(sets[0], expected)
    m2 = free_map()
    m2.fill_box((2.0, -0.15, 0.35), (2.29, 0.24, 0.54), UNKNOWN)
    expected2 = np.flatnonzero(m2.grid_view.reshape(-1) == UNKNOWN)
    for coarsen in (1, 2):
        g, _, s = visible_sets(GainModel(ugv_coarsen=coarsen), m2, [LID], "ugv")
        assert g[0] == 24 and np.array_equal(s[0], expected2)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sizes_equal_the_gain_model_counts(seed: int) -> None:
    m = cluttered_map(seed)
    rng = np.random.default_rng(seed)
    air, ground = nodes(rng, 1.05, 25), nodes(rng, 0.45, 25)
    model = GainModel()
    g_uav, y_uav = model.uav_gain(m, air)
    gains, yaws, sets = visible_sets(model, m, air, "uav")
    assert np.array_equal(gains, g_uav) and np.array_equal(yaws, y_uav)
    assert [len(s) for s in sets] == list(g_uav)
    unknown = m.grid_view.reshape(-1) == UNKNOWN
    assert all(unknown[s].all() and np.all(np.diff(s) > 0) for s in sets)
    assert g_uav.sum() > 0
    for coarsen in (1, 2):
        mod = GainModel(ugv_coarsen=coarsen)
        g, _, s = visible_sets(mod, m, ground, "ugv")
        assert np.array_equal(g, mod.ugv_gain(m, ground))
        assert [len(x) for x in s] == list(g) and all(unknown[x].all() for x in s)


def test_sets_of_a_blocked_view_are_empty() -> None:
    m = free_map()
    m.fill_box((1.0, -0.5, 0.5), (1.29, 0.5, 1.6), UNKNOWN)
    m.fill_box((0.6, -6.0, -0.1), (0.69, 6.0, 2.4), OCCUPIED)
    m.fill_box((-0.69, -6.0, -0.1), (-0.6, 6.0, 2.4), OCCUPIED)
    gains, _, sets = visible_sets(GainModel(), m, [CAM], "uav")
    assert gains[0] == 0 and len(sets[0]) == 0


def test_cache_keeps_gains_of_the_plain_cache_and_updates_sets() -> None:
    m = cluttered_map(4)
    rng = np.random.default_rng(4)
    pos = {i: p for i, p in enumerate(nodes(rng, 1.05, 15))}
    model = GainModel()
    plain: GainCache[int] = GainCache(model, "uav")
    cov: CoverageCache[int] = CoverageCache(model, "uav")
    plain.update(m, pos)
    cov.update(m, pos)
    assert cov.gains() == plain.gains() and cov.yaws() == plain.yaws()
    before = m.grid_view.reshape(-1).copy()
    m.fill_box((-5.0, -5.0, -0.1), (5.0, 0.0, 2.4), FREE)
    changed = np.flatnonzero(m.grid_view.reshape(-1) != before)
    plain.update(m, pos, changed)
    up = cov.update(m, pos, changed)
    assert up.recomputed and cov.gains() == plain.gains()
    _, _, sets = visible_sets(model, m, np.array(list(pos.values())), "uav")
    assert all(np.array_equal(cov.voxels(i), sets[i]) for i in pos)
    cov.invalidate([0])
    with pytest.raises(KeyError):
        cov.voxels(0)
