"""Execution model: timed sensing poses along roadmap walks."""

import itertools
import math

import networkx as nx
import pytest

from eace_opt.exploration.execution import merge_events, walk_events, walk_length


def _line_graph() -> nx.Graph:
    g = nx.Graph()
    g.add_node(0, pos=(0.0, 0.0, 1.5), best_yaw=0.3)
    g.add_node(1, pos=(2.0, 0.0, 1.5), best_yaw=1.0)
    g.add_node(2, pos=(2.0, 1.2, 1.5), best_yaw=-2.0)
    g.add_edge(0, 1, length=2.0)
    g.add_edge(1, 2, length=1.2)
    return g


def test_events_at_nodes_and_every_half_metre():
    g = _line_graph()
    ev = walk_events(g, (0, 1, 2), robot="uav", speed_mps=0.25, spacing_m=0.5)
    nodes = [e for e in ev if e.node is not None]
    assert [e.node for e in nodes] == [0, 1, 2]
    # 2.0 m edge -> 3 interior poses, 1.2 m edge -> ceil(2.4) = 3 pieces -> 2 interior poses
    assert len(ev) == 3 + 3 + 2
    assert nodes[-1].t_s == pytest.approx(3.2 / 0.25)
    gaps = [math.dist(a.position, b.position) for a, b in itertools.pairwise(ev)]
    assert max(gaps) <= 0.5 + 1e-9
    # the UAV looks at the node's best yaw at a node, along the edge between nodes
    assert nodes[1].yaw == pytest.approx(1.0)
    assert ev[1].yaw == pytest.approx(0.0)
    assert ev[-2].yaw == pytest.approx(math.pi / 2)
    assert all(b.t_s >= a.t_s for a, b in itertools.pairwise(ev))


def test_walk_length_and_missing_edge():
    g = _line_graph()
    assert walk_length(g, (0, 1, 2, 1)) == pytest.approx(4.4)
    with pytest.raises(KeyError, match="no roadmap edge"):
        walk_length(g, (0, 2))


def test_single_node_walk_and_merge_order():
    g = _line_graph()
    one = walk_events(g, (1,), robot="ugv", speed_mps=0.17, t0_s=4.0)
    assert len(one) == 1 and one[0].t_s == 4.0
    uav = walk_events(g, (0, 1), robot="uav", speed_mps=0.25)
    merged = merge_events(uav, one)
    assert [e.t_s for e in merged] == sorted(e.t_s for e in merged)
    assert len(merged) == len(uav) + 1


def test_bad_speed():
    with pytest.raises(ValueError, match="speed"):
        walk_events(_line_graph(), (0, 1), robot="uav", speed_mps=0.0)
