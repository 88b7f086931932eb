"""Roadmap layers: integer node ids at the Hashable boundary, π lookups, id hand-out."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.roadmap.layers import UAV, UGV, RoadmapLayers, as_node_id


def test_as_node_id_accepts_integers_only() -> None:
    assert as_node_id(3) == 3
    assert as_node_id(np.int64(7)) == 7 and type(as_node_id(np.int64(7))) is int
    for bad in ("3", 3.0, None, True):
        with pytest.raises(TypeError):
            as_node_id(bad)


def test_ids_are_unique_across_layers_and_pi_follows_removals() -> None:
    lay = RoadmapLayers()
    (a,) = lay.add_nodes(UAV, np.array([[0.0, 0.0, 1.0]]))
    g1, g2 = lay.add_nodes(UGV, np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    assert (a, g1, g2) == (0, 1, 2)
    lay.projection[a] = g1
    assert lay.ground_of(a) == g1 and lay.ground_of(np.int64(a)) == g1
    assert lay.ground_of("a") is None and lay.ground_of(g2) is None
    assert lay.nearest_ground([0.9, 0.1, 0.0]) == g2
    lay.remove_nodes(UGV, [g1])
    assert lay.ground_of(a) is None
    assert lay.take_reproject() == {a}
    assert lay.take_reproject() == set()
    assert lay.nearest_ground([0.0, 0.0, 0.0]) == g2  # the nearest-node tree was rebuilt
