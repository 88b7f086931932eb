"""Fixtures of the roadmap tests (the hand-made world lives in ``helpers``)."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.mapping.occupancy import OccupancyMap

from .helpers import Frontier, make_truth


@pytest.fixture(scope="session")
def truth() -> OccupancyMap:
    """The fully known hand-made world."""
    return make_truth()


@pytest.fixture()
def frontiers() -> list[Frontier]:
    """Frontiers towards the tunnel exit and above the platform."""
    return [
        Frontier(np.array([6.5, 0.0, 0.5]), 1.5, 2.0),
        Frontier(np.array([-3.0, -2.0, 2.6]), 1.5, 1.0),
    ]
