"""Anchored rendezvous pairs: the team's pair at a fixed pose (the UAV-only charger)."""

from __future__ import annotations

import numpy as np
import pytest

from eace_opt.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.roadmap.layers import UAV, RoadmapLayers
from eace_opt.roadmap.prm import DualLayerPRM
from eace_opt.roadmap.rendezvous import (
    anchor_exits,
    clear_rendezvous_volume,
    place_anchor,
    project_air_nodes,
    rendezvous_volume,
)
from eace_opt.robots import UAVParams, UGVParams

ANCHOR = np.array([0.0, -3.0, 1.5])
GEOM = RobotGeometry.from_params(UAVParams(), UGVParams(), 0.1)


def _scanned(truth: OccupancyMap) -> OccupancyMap:
    """The truth as a camera with a 90 deg vertical view sees it from ``ANCHOR``: the cones
    above and below the camera (|z - 1.5| > horizontal distance) and the floor layer stay
    unknown."""
    m = truth.copy()
    idx = np.indices(m.shape).reshape(3, -1).T
    p = m.index_to_world(idx)
    flat = np.hypot(p[:, 0] - ANCHOR[0], p[:, 1] - ANCHOR[1])
    blind = (np.abs(p[:, 2] - ANCHOR[2]) > flat) | (p[:, 2] < 0.1)
    m.set_states(m.index_to_flat(idx[blind]), int(UNKNOWN))
    return m


def _edges_free(layers: RoadmapLayers, occ: OccupancyMap, node: int) -> bool:
    g = layers.uav_graph
    a = np.array([g.nodes[node]["pos"] for _ in g[node]])
    b = np.array([g.nodes[v]["pos"] for v in g[node]])
    return bool(GEOM.air_segments_free(occ, a, b).all())


def test_volume_clearing_frees_only_unknown_voxels(truth):
    m = _scanned(truth)
    ground = np.array([ANCHOR[0], ANCHOR[1], GEOM.ground_z])
    assert not GEOM.ground_free(m, ground[None])[0]
    assert not GEOM.air_free(m, ANCHOR[None])[0]
    # An occupied voxel inside the volume stays occupied.
    lo, hi = rendezvous_volume(GEOM, ANCHOR)
    inside = (lo[1] + hi[1]) / 2
    m.set_states(m.index_to_flat(m.world_to_index(inside)[None]), int(OCCUPIED))
    changed = clear_rendezvous_volume(m, GEOM, ANCHOR)
    assert changed.size > 0
    assert (m.grid.reshape(-1)[changed] == FREE).all()
    assert m.states(inside) == OCCUPIED
    assert not GEOM.air_free(m, inside[None])[0]
    # Without the obstacle the pair and its take-off column are free; a second call is a no-op.
    m.set_states(m.index_to_flat(m.world_to_index(inside)[None]), int(UNKNOWN))
    clear_rendezvous_volume(m, GEOM, ANCHOR)
    assert GEOM.ground_free(m, ground[None])[0] and GEOM.air_free(m, ANCHOR[None])[0]
    assert GEOM.column_free(m, ANCHOR[None], ground[None])[0]
    assert clear_rendezvous_volume(m, GEOM, ANCHOR).size == 0


def test_pair_straight_above_the_anchor(truth):
    m = _scanned(truth)
    clear_rendezvous_volume(m, GEOM, ANCHOR)
    layers = RoadmapLayers()
    g, a = place_anchor(layers, GEOM, m, ANCHOR)
    assert g is not None and a is not None and layers.projection[a] == g
    assert np.array_equal(layers.uav_graph.nodes[a]["pos"], ANCHOR)
    assert np.array_equal(layers.ugv_graph.nodes[g]["pos"], [0.0, -3.0, GEOM.ground_z])
    assert place_anchor(layers, GEOM, m, ANCHOR) == (g, a)
    assert layers.uav_graph.number_of_nodes() == layers.ugv_graph.number_of_nodes() == 1


def test_no_pair_where_the_map_is_not_free(truth):
    m = _scanned(truth)
    assert place_anchor(RoadmapLayers(), GEOM, m, ANCHOR) == (None, None)
    pillar = np.array([0.75, 2.25, 1.5])  # inside the pillar of the hand-made world
    assert place_anchor(RoadmapLayers(), GEOM, truth, pillar) == (None, None)


def test_exits_join_an_isolated_anchor_through_known_free_space(truth):
    m = _scanned(truth)
    clear_rendezvous_volume(m, GEOM, ANCHOR)
    layers = RoadmapLayers()
    _, a = place_anchor(layers, GEOM, m, ANCHOR)
    assert a is not None
    # A node above a ring position: its edge to the anchor would cross the blind cone, and
    # the ring position below it is too close to it.
    (far,) = layers.add_nodes(UAV, np.array([[1.2, -3.0, 1.9]]))
    assert not GEOM.air_segments_free(m, ANCHOR[None], np.array([[1.2, -3.0, 1.9]]))[0]
    # A small obstacle halfway to the ring position on +y: that position is free, its
    # segment from the anchor is not.
    m.fill_box((-0.05, -2.45, 1.45), (0.05, -2.35, 1.55), int(OCCUPIED))
    assert GEOM.air_free(m, np.array([[0.0, -1.8, 1.5]]))[0]
    exits = anchor_exits(layers, GEOM, m, a, radius_m=1.2)
    assert 4 <= len(exits) <= 6
    pos = np.array([layers.uav_graph.nodes[u]["pos"] for u in exits])
    assert np.allclose(pos[:, 2], ANCHOR[2])
    assert np.allclose(np.linalg.norm(pos - ANCHOR, axis=1), 1.2)
    assert np.linalg.norm(pos - [1.2, -3.0, 1.9], axis=1).min() >= 0.6
    assert np.linalg.norm(pos - [0.0, -1.8, 1.5], axis=1).min() > 0.5
    assert GEOM.air_free(m, pos).all() and _edges_free(layers, m, a)
    assert far not in layers.uav_graph[a]
    # An anchor with an edge gets none.
    assert anchor_exits(layers, GEOM, m, a, radius_m=1.2) == []


def test_anchored_roadmap_on_a_scanned_map(truth):
    m = _scanned(truth)
    clear_rendezvous_volume(m, GEOM, ANCHOR)
    prm = DualLayerPRM(seed=0, anchors=[ANCHOR])
    stats = prm.update(m, ANCHOR, (0.0, -3.0, 0.4), [])
    g, a = prm.anchor_pair()
    assert g is not None and a is not None and prm.ground_of(a) == g
    assert a in stats.new_air and g in stats.new_ground and (a, g) in stats.new_rendezvous
    assert prm.uav_graph.degree(a) >= 1 and _edges_free(prm, m, a)
    # Every node and edge is free in the ground truth too.
    _, air = prm.positions("uav")
    assert GEOM.air_free(truth, air).all()
    for u, v in prm.uav_graph.edges:
        p, q = prm.uav_graph.nodes[u]["pos"], prm.uav_graph.nodes[v]["pos"]
        assert GEOM.air_segments_free(truth, p[None], q[None])[0]
    # The pair is kept by later updates and survives a save and load.
    prm.update(truth, ANCHOR, (0.0, -3.0, 0.4), [])
    assert prm.anchor_pair() == (g, a)
    again = DualLayerPRM.from_state(prm.to_state())
    assert np.array_equal(again.anchors[0], ANCHOR) and again.anchor_pair() == (g, a)


def test_pruned_anchor_pair_comes_back(truth):
    prm = DualLayerPRM(seed=0)
    prm.add_anchor(ANCHOR)
    prm.update(truth, ANCHOR, (0.0, -3.0, 0.4), [])
    g, a = prm.anchor_pair()
    assert g is not None and a is not None
    prm.remove_nodes("ugv", [g])
    prm.remove_nodes("uav", [a])
    assert prm.anchor_pair() == (None, None)
    prm.update(truth, ANCHOR, (0.0, -3.0, 0.4), [])
    g2, a2 = prm.anchor_pair()
    assert g2 is not None and a2 is not None and prm.ground_of(a2) == g2


def test_bad_anchor_raises():
    with pytest.raises(ValueError, match="anchor"):
        DualLayerPRM(anchors=[(0.0, 1.0)])


def test_merged_projection_stays_within_the_projection_radius(truth):
    """A projection 0.5 m off reuses a ground node 0.25 m beyond it only when that node is
    within the projection radius of the air node (0.75 m here)."""
    for radius, reused in ((0.6, False), (0.8, True)):
        layers = RoadmapLayers()
        (a,) = layers.add_nodes(UAV, ANCHOR[None])
        (g,) = layers.add_nodes("ugv", np.array([[0.75, -3.0, GEOM.ground_z]]))
        rings = [np.array([[0.5, 0.0]])]
        pairs, new = project_air_nodes(layers, GEOM, truth, [a], rings, 0.3, radius)
        assert pairs == [(a, layers.projection[a])]
        assert (layers.projection[a] == g) is reused and (new == []) is reused
        pg = layers.ugv_graph.nodes[layers.projection[a]]["pos"]
        assert np.hypot(*(pg[:2] - ANCHOR[:2])) <= radius
