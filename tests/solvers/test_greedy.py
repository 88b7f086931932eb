"""Greedy insertion's 2-opt on asymmetric matrices, and its start route on non-metric ones."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from eace_opt.instance import OPInstance
from eace_opt.solvers.greedy import greedy_route, two_opt


def _length(dist: np.ndarray, route: list[int]) -> float:
    return float(sum(dist[a, b] for a, b in itertools.pairwise(route)))


@pytest.mark.parametrize("seed", range(20))
def test_two_opt_never_lengthens_an_asymmetric_route(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 7
    dist = rng.integers(1, 20, size=(n, n)).astype(float)
    np.fill_diagonal(dist, 0.0)
    route = [0, *rng.permutation(np.arange(1, n)).tolist(), 0]
    assert _length(dist, two_opt(dist, route)) <= _length(dist, route) + 1e-9


def test_two_opt_counts_the_reversed_segment_on_asymmetric_distances() -> None:
    dist = np.array(
        [
            [0, 10, 7, 5, 8],
            [14, 0, 13, 2, 18],
            [4, 1, 0, 16, 14],
            [10, 17, 9, 0, 10],
            [14, 3, 3, 2, 0],
        ],
        dtype=float,
    )
    route = [0, 4, 1, 3, 2, 0]
    assert _length(dist, route) == 26.0
    assert _length(dist, two_opt(dist, route)) <= 26.0


def test_greedy_starts_from_the_shortest_path_when_the_direct_move_is_too_long() -> None:
    inst = OPInstance.from_matrix([[0, 3, 1], [3, 0, 1], [1, 1, 0]], [0, 0, 4], end=1, budget=2)
    assert greedy_route(inst) == [0, 2, 1]
