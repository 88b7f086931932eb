"""Algorithm 1 on the hand-made world: validity, rendezvous, layers, increments, export."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from eace_opt.mapping.occupancy import OCCUPIED
from eace_opt.roadmap.prm import DualLayerPRM
from eace_opt.roadmap.projection import project_to_ground

from .helpers import PLATFORM_TOP, TUNNEL_INSIDE, Frontier, in_box, mapped_within

START_AIR = (0.0, -3.0, 1.5)
START_GROUND = (0.0, -3.0, 0.4)


@pytest.fixture(scope="module")
def built(truth):
    """A roadmap grown by two updates on the fully known world."""
    prm = DualLayerPRM(seed=3)
    fr = [Frontier(np.array([6.5, 0.0, 0.5]), 1.5, 2.0)]
    prm.update(truth, START_AIR, START_GROUND, fr)
    prm.update(truth, (4.0, 3.0, 2.0), (4.0, 0.0, 0.4), fr)
    return prm


def _edges(g: nx.Graph) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([g.nodes[u]["pos"] for u, _ in g.edges])
    b = np.array([g.nodes[v]["pos"] for _, v in g.edges])
    return a, b


def test_every_node_and_edge_is_free_in_the_truth(built, truth):
    geom = built.geometry
    _, air = built.positions("uav")
    _, ground = built.positions("ugv")
    assert len(air) > 20 and len(ground) > 20
    assert geom.air_free(truth, air).all()
    assert geom.ground_free(truth, ground).all()
    assert geom.air_segments_free(truth, *_edges(built.uav_graph)).all()
    assert geom.ground_segments_free(truth, *_edges(built.ugv_graph)).all()
    for u, v, d in built.uav_graph.edges(data=True):
        p, q = built.uav_graph.nodes[u]["pos"], built.uav_graph.nodes[v]["pos"]
        assert d["length"] == pytest.approx(np.linalg.norm(p - q))
        assert d["length"] <= built.mission.d_max_m + 1e-9


def test_air_nodes_are_spaced_and_between_flight_heights(built):
    _, air = built.positions("uav")
    d = np.linalg.norm(air[:, None] - air[None], axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() >= built.mission.d_min_m - 1e-9
    assert air[:, 2].min() >= built.uav.min_flight_z_m - 1e-9
    assert air[:, 2].max() <= built.uav.max_flight_z_m + 1e-9
    _, ground = built.positions("ugv")
    assert np.allclose(ground[:, 2], built.ugv.sensor_z_m)


def test_air_node_with_a_valid_projection_has_its_rendezvous_edge(built, truth):
    ids, air = built.positions("uav")
    _, ok = project_to_ground(built.geometry, truth, air, built._rings)
    has = np.array([int(a) in built.projection for a in ids])
    assert ok.any() and (~ok).any()  # nodes over the tunnel roof cannot land
    assert np.array_equal(has, ok)
    for a, g in built.projection.items():
        pa = built.uav_graph.nodes[a]["pos"]
        pg = built.ugv_graph.nodes[g]["pos"]
        # A reused (merged) ground node is within the projection radius too: take-off and
        # landing happen within it of the UGV.
        assert np.linalg.norm(pa[:2] - pg[:2]) <= built.params.projection_radius_m + 1e-9
        assert built.geometry.column_free(truth, pa[None], pg[None]).all()


def test_tunnel_only_ground_and_platform_top_only_air(built):
    _, air = built.positions("uav")
    _, ground = built.positions("ugv")
    assert not in_box(air, TUNNEL_INSIDE).any()
    assert in_box(ground, TUNNEL_INSIDE).sum() >= 2
    assert ground[:, 2].max() <= built.ugv.max_reach_z_m
    above = ((PLATFORM_TOP[0][0], PLATFORM_TOP[0][1], 2.0), (PLATFORM_TOP[1][0], -0.5, 3.0))
    assert in_box(air, above).any()


def test_layers_are_connected(built):
    assert nx.number_connected_components(built.uav_graph) == 1
    assert nx.number_connected_components(built.ugv_graph) == 1


def test_incremental_growth_keeps_nodes(truth, frontiers):
    prm = DualLayerPRM(seed=5)
    small = mapped_within(truth, (-2.0, -4.5, -0.1), (2.0, 0.0, 3.0))
    s1 = prm.update(small, START_AIR, START_GROUND, frontiers)
    air1 = dict(prm.uav_graph.nodes(data="pos"))
    ground1 = set(prm.ugv_graph.nodes)
    edges1 = set(prm.uav_graph.edges)
    assert s1.new_air and s1.new_ground and not s1.removed
    _, air = prm.positions("uav")
    assert in_box(air, ((-2.0, -4.5, 0.0), (2.0, 0.0, 3.0))).all()
    s2 = prm.update(truth, START_AIR, START_GROUND, frontiers)
    assert s2.new_air and not s2.removed
    assert set(air1) <= set(prm.uav_graph.nodes) and ground1 <= set(prm.ugv_graph.nodes)
    assert edges1 <= set(prm.uav_graph.edges)
    assert all(np.array_equal(prm.uav_graph.nodes[u]["pos"], p) for u, p in air1.items())
    # Newly free space lets old nodes reach new ones.
    assert nx.number_connected_components(prm.uav_graph) == 1


def test_nodes_in_newly_occupied_space_are_pruned(truth, frontiers):
    prm = DualLayerPRM(seed=2)
    prm.update(truth, START_AIR, START_GROUND, frontiers)
    a = prm.nearest_air(START_AIR)
    g = prm.ground_of(a)
    p = prm.uav_graph.nodes[a]["pos"]
    changed = truth.copy()
    changed.fill_box(p - 0.05, p + 0.05, OCCUPIED)
    s = prm.update(changed, START_AIR, START_GROUND, [])
    assert a in s.removed and a not in prm.uav_graph and a not in prm.projection
    assert g is None or g in prm.ugv_graph
    geom = prm.geometry
    assert geom.air_free(changed, prm.positions("uav")[1]).all()
    assert geom.air_segments_free(changed, *_edges(prm.uav_graph)).all()


def test_first_update_on_an_empty_map_adds_nothing(truth):
    prm = DualLayerPRM()
    empty = mapped_within(truth, (0, 0, 0), (0, 0, 0))
    s = prm.update(empty, START_AIR, START_GROUND, [])
    assert not s.new_air and not s.new_ground
    assert prm.nearest_air(START_AIR) is None and prm.nearest_ground(START_GROUND) is None


def test_air_above(built, truth):
    g_in_tunnel = built.nearest_ground((4.0, 0.0, 0.4))
    assert built.air_above(g_in_tunnel, truth) is None
    prm = DualLayerPRM(seed=1)
    prm.update(truth, START_AIR, START_GROUND, [])
    g = prm.nearest_ground(START_GROUND)
    a = prm.air_above(g, truth)
    assert a is not None and prm.projection[a] == g
    # Ground nodes sampled on their own get an air node at take-off height when it fits.
    geom = prm.geometry
    lone = [u for u in prm.ugv_graph.nodes if not prm.air_over(u)]
    fits = 0
    for u in lone:
        gp = prm.ugv_graph.nodes[u]["pos"]
        top = np.array([[gp[0], gp[1], geom.takeoff_z]])
        expected = bool(geom.air_free(truth, top)[0] and geom.column_free(truth, top, gp[None])[0])
        a2 = prm.air_above(u, truth)
        if expected:
            fits += 1
            assert a2 is not None and prm.projection[a2] == u
            assert prm.air_above(u, truth) == a2
    assert fits >= 1
    with pytest.raises(KeyError, match="not in the UGV layer"):
        prm.air_above(10**9, truth)


def test_coupled_instance_export(built, truth):
    g = built.nearest_ground(START_GROUND)
    a = built.air_above(g, truth)
    ids, _ = built.positions("uav")
    gains = {int(u): float(i % 7) for i, u in enumerate(ids)}
    yaws = {int(u): 0.5 for u in ids}
    built.set_rewards(uav=gains, ugv={g: 2.0}, best_yaws=yaws)
    inst = built.to_coupled_instance((g, a), name="t0")
    assert inst.release == (g, a)
    assert inst.uav_graph.number_of_nodes() == built.uav_graph.number_of_nodes()
    assert inst.ugv_reward(g) == 2.0 and inst.metadata["best_yaw"][int(ids[0])] == 0.5
    assert set(inst.candidates) == {u for u, r in gains.items() if r > 0 and u in built.projection}
    assert inst.uav_budget_m == pytest.approx(30.0)
    op = inst.uav_op(a)
    assert op.budget == pytest.approx(30.0)
    u, v = next(iter(built.uav_graph.edges))
    assert inst.uav_graph.edges[u, v]["length"] == built.uav_graph.edges[u, v]["length"]


def test_set_rewards_rejects_bad_input(built):
    with pytest.raises(KeyError, match="not in the uav layer"):
        built.set_rewards(uav={10**9: 1.0})
    a = next(iter(built.uav_graph.nodes))
    with pytest.raises(ValueError, match="finite and >= 0"):
        built.set_rewards(uav={a: -1.0})


def test_same_seed_same_roadmap_other_seed_differs(truth, frontiers):
    def build(seed: int) -> DualLayerPRM:
        prm = DualLayerPRM(seed=seed)
        prm.update(truth, START_AIR, START_GROUND, frontiers)
        prm.update(truth, (4.0, 3.0, 2.0), (4.0, 0.0, 0.4), frontiers)
        return prm

    a, b, c = build(11), build(11), build(12)
    assert a.positions("uav")[1].tobytes() == b.positions("uav")[1].tobytes()
    assert a.positions("ugv")[1].tobytes() == b.positions("ugv")[1].tobytes()
    assert set(a.uav_graph.edges) == set(b.uav_graph.edges) and a.projection == b.projection
    assert a.positions("uav")[1].shape != c.positions("uav")[1].shape or not np.array_equal(
        a.positions("uav")[1], c.positions("uav")[1]
    )


def test_bad_positions_raise(truth):
    with pytest.raises(ValueError, match="uav_position"):
        DualLayerPRM().update(truth, (0.0, 1.0), START_GROUND, [])


def test_nodes_near_changed_voxels(built, truth):
    ids, pos = built.positions("uav")
    target = pos[0]
    flat = truth.index_to_flat(truth.world_to_index(target[None]))
    near = built.nodes_near("uav", truth, flat, 1.0)
    exact = ids[np.abs(pos - target).max(axis=1) <= 1.0]
    assert set(exact.tolist()) <= set(near.tolist())
    assert len(near) < len(ids)
    assert len(built.nodes_near("uav", truth, np.zeros(0, np.int64), 1.0)) == 0


def test_air_node_is_projected_again_when_its_ground_node_is_pruned(truth, frontiers):
    prm = DualLayerPRM(seed=2)
    prm.update(truth, START_AIR, START_GROUND, frontiers)
    a = prm.nearest_air(START_AIR)
    g = prm.ground_of(a)
    assert g is not None
    gp = prm.ugv_graph.nodes[g]["pos"]
    changed = truth.copy()
    lo, hi = gp - np.array([0.05, 0.05, 0.25]), gp + np.array([0.05, 0.05, -0.15])
    changed.fill_box(lo, hi, OCCUPIED)
    s = prm.update(changed, START_AIR, START_GROUND, [])
    assert g in s.removed and g not in prm.ugv_graph
    g2 = prm.ground_of(a)
    assert g2 is not None and g2 != g
    assert prm.geometry.ground_free(changed, prm.ugv_graph.nodes[g2]["pos"][None]).all()
