"""TSPLIB distance conventions, checked against formulas written out here."""

from __future__ import annotations

import math

import numpy as np
import pytest

from eace_opt.io.tsplib import coord_distances, expected_weight_count, matrix_from_weights


def test_euc_2d_rounds_half_up_and_ceil_2d_rounds_up() -> None:
    pts = np.array([[0, 0], [2.5, 0], [2.4, 0], [3, 4]])
    euc = coord_distances(pts, "EUC_2D")
    ceil = coord_distances(pts, "CEIL_2D")
    assert euc[0, 1] == 3 and ceil[0, 1] == 3  # 2.5: half up
    assert euc[0, 2] == 2 and ceil[0, 2] == 3  # 2.4
    assert euc[0, 3] == 5 and ceil[0, 3] == 5  # exact
    assert np.all(np.diag(euc) == 0)


def test_att_is_pseudo_euclidean_rounded_up() -> None:
    pts = np.array([[0, 0], [30, 10], [32.26, 0], [30, 40]])
    d = coord_distances(pts, "ATT")
    assert d[0, 1] == 10  # r = 10 exactly
    assert d[0, 2] == 11  # r = 10.2: nint 10 < r, so 11
    assert d[0, 3] == 16  # r = 15.81: nint 16


def _geo_reference(a: tuple[float, float], b: tuple[float, float]) -> int:
    def rad(x: float) -> float:
        deg = int(x)
        return 3.141592 * (deg + 5.0 * (x - deg) / 3.0) / 180.0

    lat1, lon1, lat2, lon2 = rad(a[0]), rad(a[1]), rad(b[0]), rad(b[1])
    q1 = math.cos(lon1 - lon2)
    q2 = math.cos(lat1 - lat2)
    q3 = math.cos(lat1 + lat2)
    return int(6378.388 * math.acos(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3)) + 1.0)


def test_geo_matches_the_tsplib_reference_formula() -> None:
    pts = [(14.55, -23.31), (28.06, -15.24), (32.38, -16.54), (-33.55, 18.25)]
    d = coord_distances(np.array(pts), "GEO")
    for i in range(len(pts)):
        assert d[i, i] == 0
        for j in range(len(pts)):
            if i != j:
                assert d[i, j] == _geo_reference(pts[i], pts[j])


@pytest.mark.parametrize(
    "fmt", ["FULL_MATRIX", "LOWER_DIAG_ROW", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW"]
)
def test_explicit_formats_rebuild_the_matrix(fmt: str) -> None:
    rng = np.random.default_rng(3)
    n = 5
    a = rng.integers(1, 50, size=(n, n)).astype(float)
    m = np.triu(a, 1) + np.triu(a, 1).T
    rows = {
        "FULL_MATRIX": [m[i, j] for i in range(n) for j in range(n)],
        "LOWER_DIAG_ROW": [m[i, j] for i in range(n) for j in range(i + 1)],
        "LOWER_ROW": [m[i, j] for i in range(n) for j in range(i)],
        "UPPER_ROW": [m[i, j] for i in range(n) for j in range(i + 1, n)],
        "UPPER_DIAG_ROW": [m[i, j] for i in range(n) for j in range(i, n)],
    }[fmt]
    assert len(rows) == expected_weight_count(n, fmt)
    assert np.array_equal(matrix_from_weights(np.array(rows), n, fmt), m)


def test_unknown_type_is_rejected() -> None:
    with pytest.raises(ValueError, match="MAN_2D"):
        coord_distances(np.zeros((2, 2)), "MAN_2D")
