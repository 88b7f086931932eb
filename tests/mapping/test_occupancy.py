"""Occupancy map: conversions, queries, ray integration and save/load."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.errors import InstanceFormatError, InvalidInstanceError
from eace_opt.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap


def small_map() -> OccupancyMap:
    return OccupancyMap((0.0, 0.0, 0.0), (2.0, 1.0, 0.5), 0.1)


def test_shape_bounds_and_conversions() -> None:
    m = OccupancyMap((-1.0, -1.0, -0.1), (1.0, 0.95, 1.0), 0.1)
    assert m.shape == (20, 20, 11)
    np.testing.assert_allclose(m.bounds_max, [1.0, 1.0, 1.0])
    assert m.grid_view.dtype == np.int8 and not m.grid_view.any()
    idx = m.world_to_index([[-1.0, -1.0, -0.1], [0.05, 0.0, 0.0], [0.999, 0.999, 0.999]])
    np.testing.assert_array_equal(idx, [[0, 0, 0], [10, 10, 1], [19, 19, 10]])
    np.testing.assert_allclose(m.index_to_world([10, 10, 1]), [0.05, 0.05, 0.05])
    assert m.contains([0.0, 0.0, 0.0]) and not m.contains([1.0, 0.0, 0.0])
    flat = m.index_to_flat([[3, 4, 5]])
    np.testing.assert_array_equal(m.flat_to_index(flat), [[3, 4, 5]])


def test_bad_input_names_the_field() -> None:
    with pytest.raises(InvalidInstanceError, match="bounds_max"):
        OccupancyMap((0, 0, 0), (1, 0, 1))
    with pytest.raises(InvalidInstanceError, match="resolution"):
        OccupancyMap((0, 0, 0), (1, 1, 1), 0.0)
    with pytest.raises(InvalidInstanceError, match="P"):
        small_map().states([1.0, 2.0])


def test_states_outside_read_occupied() -> None:
    m = small_map()
    m.fill_box((0.0, 0.0, 0.0), (0.5, 0.5, 0.5), FREE)
    st = m.states([[0.25, 0.25, 0.25], [1.5, 0.5, 0.25], [-0.1, 0.2, 0.2], [0.2, 0.2, 9.0]])
    np.testing.assert_array_equal(st, [FREE, UNKNOWN, OCCUPIED, OCCUPIED])


def test_box_queries_see_unknown_and_occupied() -> None:
    m = small_map()
    m.fill_box((0.0, 0.0, 0.0), (2.0, 1.0, 0.5), FREE)
    m.fill_box((1.0, 0.0, 0.0), (1.09, 1.0, 0.5), OCCUPIED)  # one-voxel wall at x in [1.0, 1.1)
    h = (0.15, 0.15, 0.1)
    ok = m.boxes_are_free([[0.5, 0.5, 0.25], [0.9, 0.5, 0.25], [1.5, 0.5, 0.25]], h)
    np.testing.assert_array_equal(ok, [True, False, True])
    # A box sticking out of the map is never free.
    assert not m.boxes_are_free([0.05, 0.5, 0.25], h)
    m.set_states(m.index_to_flat([[5, 5, 2]]), UNKNOWN)
    assert not m.boxes_are_free([0.5, 0.5, 0.25], h)


def test_segments_blocked_by_wall_and_unknown() -> None:
    m = small_map()
    m.fill_box((0.0, 0.0, 0.0), (2.0, 1.0, 0.5), FREE)
    A = np.array([[0.2, 0.5, 0.25], [0.2, 0.5, 0.25], [1.3, 0.2, 0.25]])
    B = np.array([[0.8, 0.5, 0.25], [1.8, 0.5, 0.25], [1.8, 0.8, 0.25]])
    np.testing.assert_array_equal(m.segments_are_free(A, B), [True, True, True])
    m.fill_box((1.0, 0.0, 0.0), (1.09, 1.0, 0.5), OCCUPIED)
    np.testing.assert_array_equal(m.segments_are_free(A, B), [True, False, True])
    # Swept box: a segment passing 0.15 m beside an unknown voxel is blocked by a 0.2 m body.
    m.set_states(m.index_to_flat([[15, 6, 2]]), UNKNOWN)
    assert m.segments_are_free([1.3, 0.45, 0.25], [1.8, 0.45, 0.25])
    assert not m.segments_are_free([1.3, 0.45, 0.25], [1.8, 0.45, 0.25], (0.2, 0.2, 0.05))


def test_grid_access_invalidates_query_cache() -> None:
    m = small_map()
    m.fill_box((0.0, 0.0, 0.0), (2.0, 1.0, 0.5), FREE)
    assert m.boxes_are_free([0.55, 0.55, 0.25], (0.0, 0.0, 0.0))
    m.grid[5, 5, 2] = OCCUPIED
    assert not m.boxes_are_free([0.55, 0.55, 0.25], (0.0, 0.0, 0.0))


def test_integrate_marks_free_along_ray_and_hit_occupied() -> None:
    m = small_map()
    origin = np.array([0.05, 0.55, 0.25])
    ends = np.array([[1.0, 0.55, 0.25], [0.05, 0.55, 0.45]])
    changed = m.integrate(origin, ends, [True, False])
    g = m.grid_view
    np.testing.assert_array_equal(g[0:10, 5, 2], FREE)
    assert g[10, 5, 2] == OCCUPIED  # the hit point lies on the face x = 1.0 of voxel 10
    np.testing.assert_array_equal(g[0, 5, 2:5], FREE)  # the miss ray: free up to its end
    assert g[11, 5, 2] == UNKNOWN and g[5, 6, 2] == UNKNOWN
    expected = np.flatnonzero(m.grid_view.reshape(-1) != UNKNOWN)
    np.testing.assert_array_equal(np.sort(changed), expected)
    # A second identical scan changes nothing; a ray through the hit voxel does not free it.
    assert len(m.integrate(origin, ends, [True, False])) == 0
    m.integrate(origin, [[1.6, 0.55, 0.25]], [False])
    assert m.grid_view[10, 5, 2] == OCCUPIED and m.grid_view[12, 5, 2] == FREE


def test_integrate_many_rays_vectorised() -> None:
    m = OccupancyMap((-3.0, -3.0, -0.1), (3.0, 3.0, 2.0), 0.1)
    rng = np.random.default_rng(0)
    d = rng.normal(size=(5000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.array([0.0, 0.0, 1.0])
    # Rays to the sphere of radius 1.5 that "hit" it: the shell is occupied, inside free.
    m.integrate(o, o + 1.5 * d, np.ones(len(d), dtype=bool))
    occ = m.flat_to_world(np.flatnonzero(m.grid_view.reshape(-1) == OCCUPIED))
    free = m.flat_to_world(np.flatnonzero(m.grid_view.reshape(-1) == FREE))
    dist_occ = np.linalg.norm(occ - o, axis=1)
    assert np.all(np.abs(dist_occ - 1.5) < 0.1)
    assert np.all(np.linalg.norm(free - o, axis=1) < 1.5 + 0.09)
    assert len(free) > 0.8 * (4 / 3 * np.pi * 1.4**3) / 0.1**3


def test_explored_fraction() -> None:
    m = small_map()
    mask = np.zeros(m.shape, dtype=bool)
    mask[:10] = True
    m.fill_box((0.0, 0.0, 0.0), (0.49, 1.0, 0.5), FREE)
    assert m.explored_fraction(mask) == pytest.approx(0.5)
    with pytest.raises(InvalidInstanceError, match="mask"):
        m.explored_fraction(np.ones((2, 2, 2), bool))


def test_save_load_round_trip(tmp_path) -> None:
    m = small_map()
    m.fill_box((0.0, 0.0, 0.0), (0.49, 1.0, 0.5), FREE)
    m.fill_box((0.6, 0.0, 0.0), (0.79, 1.0, 0.5), OCCUPIED)
    p = m.save(tmp_path / "map")
    assert p.suffix == ".npz"
    back = OccupancyMap.load(p)
    assert back == m and back.resolution == m.resolution
    np.testing.assert_allclose(back.bounds_max, m.bounds_max)
    c = m.copy()
    c.set_states([0], OCCUPIED)
    assert c != m
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(InstanceFormatError, match=r"bad\.npz"):
        OccupancyMap.load(tmp_path / "bad.npz")


def test_to_voxel_grid_matches_indices() -> None:
    pytest.importorskip("open3d")
    m = small_map()
    m.fill_box((0.6, 0.0, 0.0), (0.79, 0.29, 0.19), OCCUPIED)
    vg = m.to_voxel_grid(OCCUPIED)
    idx = np.array(sorted(tuple(v.grid_index) for v in vg.get_voxels()))
    expected = np.array(sorted(map(tuple, np.argwhere(m.grid_view == OCCUPIED))))
    np.testing.assert_array_equal(idx, expected)
    both = m.to_voxel_grid((OCCUPIED, UNKNOWN))
    assert len(both.get_voxels()) == m.counts()[0] + m.counts()[2]


def test_uid_and_version_track_changes() -> None:
    a, b = small_map(), small_map()
    assert a.uid != b.uid and a.copy().uid != a.uid
    v = a.version
    a.integrate((0.05, 0.05, 0.05), [[0.5, 0.05, 0.05]], [True])
    assert a.version > v
    v = a.version
    _ = a.grid_view
    assert a.version == v
    _ = a.grid  # writable access: caches must assume a change
    assert a.version > v


def test_segments_through_unknown_space_may_count_as_free_but_never_through_an_obstacle():
    m = OccupancyMap((0.0, 0.0, 0.0), (2.0, 1.0, 0.5), 0.1)  # all unknown
    a, b = np.array([[0.15, 0.25, 0.25]]), np.array([[1.85, 0.25, 0.25]])
    half = np.array([0.1, 0.1, 0.1])
    assert not m.segments_are_free(a, b, half)[0]  # unknown blocks by default
    assert m.segments_are_free(a, b, half, unknown_free=True)[0]
    m.set_states(m.index_to_flat(m.world_to_index([[1.05, 0.35, 0.25]])), int(OCCUPIED))
    assert not m.segments_are_free(a, b, half, unknown_free=True)[0]  # the body touches it
    far = np.array([[0.15, 0.75, 0.25]]), np.array([[1.85, 0.75, 0.25]])
    assert m.segments_are_free(*far, half, unknown_free=True)[0]
    m.set_states(m.index_to_flat(m.world_to_index([[1.05, 0.35, 0.25]])), int(FREE))
    assert m.segments_are_free(a, b, half, unknown_free=True)[0]  # the table follows the map
