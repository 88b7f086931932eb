"""Invariant checks: flight time, swept-box collisions, closed tours."""

import networkx as nx
import numpy as np

from eace_opt.exploration.invariants import (
    check_closed_tour,
    check_edges_collision_free,
    check_time_budget,
)


class WallWorld:
    """Ground truth with one wall at x = 5 (any segment crossing it collides)."""

    def segments_collide(self, a, b, half):
        a, b = np.asarray(a), np.asarray(b)
        lo = np.minimum(a[:, 0], b[:, 0]) - half[0]
        hi = np.maximum(a[:, 0], b[:, 0]) + half[0]
        return (lo <= 5.0) & (hi >= 5.0)


def _graph() -> nx.Graph:
    g = nx.Graph()
    for i, x in enumerate((0.0, 2.0, 4.0, 6.0)):
        g.add_node(i, pos=np.array([x, 0.0, 1.5]))
    for i in range(3):
        g.add_edge(i, i + 1, length=2.0)
    return g


def test_time_budget():
    g = _graph()
    assert check_time_budget("t", g, (0, 1, 2), 0.25, 16.0).ok
    bad = check_time_budget("t", g, (0, 1, 2), 0.25, 15.9)
    assert not bad.ok and "16.000 s > 15.9 s" in bad.detail
    assert not check_time_budget("t", g, (0, 2), 0.25, 100).ok  # not an edge


def test_collision_against_ground_truth():
    g = _graph()
    w = WallWorld()
    assert check_edges_collision_free("e", w, g, (0, 1, 2, 1), (0.2, 0.2, 0.2)).ok
    hit = check_edges_collision_free("e", w, g, (1, 2, 3), (0.2, 0.2, 0.2))
    assert not hit.ok and "(2, 3)" in hit.detail
    # the swept box matters: 4.0 + 1.2 reaches the wall
    assert not check_edges_collision_free("e", w, g, (1, 2), (1.2, 0.2, 0.2)).ok
    assert not check_edges_collision_free("e", w, g, (0, 2), (0.2, 0.2, 0.2)).ok
    assert check_edges_collision_free("e", w, g, (), (0.2,) * 3).ok


def test_closed_tour():
    proj = {0: 10}
    assert check_closed_tour("r", (0, 1, 0), 0, 10, proj).ok
    assert not check_closed_tour("r", (0, 1), 0, 10, proj).ok
    assert not check_closed_tour("r", (0, 1, 0), 0, 11, proj).ok
    assert check_closed_tour("r", (), 0, 10, proj).ok
