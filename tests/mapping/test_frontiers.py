"""Heuristic frontiers: unknown blobs per slice, area filter, border handling, weights."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.errors import InvalidParameterError
from eace_opt.mapping.frontiers import default_heights, heuristic_frontiers
from eace_opt.mapping.occupancy import FREE, OCCUPIED, OccupancyMap


def known_map() -> OccupancyMap:
    m = OccupancyMap((0.0, 0.0, -0.1), (6.0, 4.0, 2.0), 0.1)
    m.fill_box((0.0, 0.0, -0.1), (6.0, 4.0, 2.0), FREE)
    return m


def test_one_unknown_square_gives_one_circle() -> None:
    m = known_map()
    m.fill_box((1.0, 1.0, 0.0), (2.99, 2.99, 2.0), 0)  # 2 x 2 m unknown column
    m.fill_box((4.0, 1.0, 0.0), (4.49, 1.49, 2.0), 0)  # 0.5 x 0.5 m: below min area
    fr = heuristic_frontiers(m, heights=[0.5, 1.5])
    assert len(fr) == 2
    for f, z in zip(sorted(fr, key=lambda f: f.center[2]), (0.5, 1.5), strict=True):
        np.testing.assert_allclose(f.center, [2.0, 2.0, z], atol=1e-9)
        assert f.area_m2 == pytest.approx(4.0)
        assert f.radius_m == pytest.approx(np.sqrt(4.0 / np.pi))
        assert f.weight == pytest.approx((2 * f.radius_m) ** 2)
    assert len(heuristic_frontiers(m, heights=[0.5], min_area_m2=0.2)) == 2


def test_weights_order_and_occupied_is_background() -> None:
    m = known_map()
    m.fill_box((0.5, 0.5, 0.0), (1.49, 1.49, 2.0), 0)  # 1 m²
    m.fill_box((3.0, 0.5, 0.0), (4.99, 2.49, 2.0), 0)  # 4 m²
    m.fill_box((3.0, 3.0, 0.0), (5.0, 3.5, 2.0), OCCUPIED)
    fr = heuristic_frontiers(m, heights=[1.0])
    assert [round(f.area_m2, 6) for f in fr] == [4.0, 1.0]
    assert fr[0].weight > fr[1].weight


def test_border_regions_are_clipped_or_dropped() -> None:
    m = OccupancyMap((0.0, 0.0, -0.1), (6.0, 4.0, 2.0), 0.1)  # all unknown
    m.fill_box((0.0, 0.0, -0.1), (2.99, 4.0, 2.0), FREE)
    clipped = heuristic_frontiers(m, heights=[1.0])
    assert len(clipped) == 1
    # The cleared 3-pixel frame leaves x in [3.0, 5.7) and y in [0.3, 3.7).
    assert clipped[0].area_m2 == pytest.approx(2.7 * 3.4)
    assert heuristic_frontiers(m, heights=[1.0], drop_border=True) == []


def test_default_heights_and_errors() -> None:
    m = known_map()
    np.testing.assert_allclose(default_heights(m), [0.3, 0.6, 0.9, 1.2, 1.5, 1.8])
    assert heuristic_frontiers(m) == []
    with pytest.raises(InvalidParameterError, match="heights"):
        heuristic_frontiers(m, heights=[5.0])
    with pytest.raises(InvalidParameterError, match="min_area_m2"):
        heuristic_frontiers(m, min_area_m2=-1)
