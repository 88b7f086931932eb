"""TSPLIB distances computed in row blocks equal the one-block matrix, and a matrix that
cannot fit in memory is refused before it is allocated."""

from __future__ import annotations

import numpy as np
import pytest

import eace_opt.io.tsplib as tsplib
import eace_opt.memory as memory
from eace_opt.io.tsplib import COORD_TYPES, coord_distances, matrix_from_weights
from eace_opt.memory import InsufficientMemoryError


@pytest.mark.parametrize("kind", COORD_TYPES)
def test_row_blocks_give_the_same_matrix(kind: str) -> None:
    rng = np.random.default_rng(0)
    pts = rng.uniform(0, 90, size=(57, 2))
    whole = coord_distances(pts, kind, chunk_bytes=2**30)
    blocks = coord_distances(pts, kind, chunk_bytes=1)
    assert np.array_equal(whole, blocks)
    assert np.all(np.diag(blocks) == 0.0)
    assert np.array_equal(blocks, np.round(blocks))


@pytest.mark.parametrize("kind", ["EUC_2D", "CEIL_2D"])
@pytest.mark.parametrize("threaded", [False, True])
def test_planar_blocks_match_the_textbook_expression(
    kind: str, threaded: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(tsplib, "THREADED_FROM", 2 if threaded else 10**9)
    rng = np.random.default_rng(3)
    pts = np.vstack([rng.uniform(-1e4, 1e4, size=(120, 2)), [[0, 0], [3, 4], [6, 8]]])
    diff = pts[:, None, :] - pts[None, :, :]
    exact = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
    want = np.ceil(exact) if kind == "CEIL_2D" else np.floor(exact + 0.5)
    np.fill_diagonal(want, 0.0)
    for chunk in (1, 8 * 123 * 7, 2**30):
        assert np.array_equal(coord_distances(pts, kind, chunk_bytes=chunk), want)


def test_ceil_2d_rounds_up() -> None:
    d = coord_distances(np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 4.0]]), "CEIL_2D", chunk_bytes=1)
    assert d[0, 1] == 2.0 and d[0, 2] == 5.0 and d[1, 2] == 4.0


def test_a_matrix_too_large_for_memory_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(memory, "available_bytes", lambda: 1000)
    with pytest.raises(InsufficientMemoryError, match="50 x 50 EUC_2D distance matrix"):
        coord_distances(np.zeros((50, 2)), "EUC_2D")
    with pytest.raises(InsufficientMemoryError, match="explicit distance matrix"):
        matrix_from_weights(np.zeros(50 * 51 // 2), 50, "LOWER_DIAG_ROW")


def test_unknown_distance_type_is_still_refused() -> None:
    with pytest.raises(ValueError, match="unsupported"):
        coord_distances(np.zeros((2, 2)), "MAN_2D", chunk_bytes=1)
