"""Algorithm 1 on Env 1: collision-free in the ground truth, tunnel and scaffolding layers."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("open3d", reason="Env 1 is an Open3D mesh world")
worlds = pytest.importorskip("eace_opt.exploration.worlds")

from eace_opt.roadmap.prm import DualLayerPRM  # noqa: E402

from .helpers import in_box  # noqa: E402


def env1_regions(boxes) -> dict[str, tuple[tuple[float, ...], tuple[float, ...]]]:
    """Tunnel passage (below the roof) and the space above each slab (footprint + 0.5 m)."""
    roof = next(b for b in boxes if b.kind == "tunnel" and b.lo[2] > 0)
    out = {"tunnel": ((roof.lo[0], roof.lo[1], 0.0), (roof.hi[0], roof.hi[1], roof.lo[2]))}
    slabs = [b for b in boxes if b.kind == "scaffold" and b.lo[2] > 0]
    m = 0.5
    for i, s in enumerate(slabs):
        out[f"scaffold top {i + 1}"] = (
            (s.lo[0] - m, s.lo[1] - m, s.hi[2]),
            (s.hi[0] + m, s.hi[1] + m, s.hi[2] + 1.0),
        )
    return out


@pytest.fixture(scope="module")
def env1():
    world = worlds.make_world(1, explorable=False)
    truth = world.ground_truth_map()
    prm = DualLayerPRM(seed=0)
    regions = env1_regions(world.boxes)
    tunnel_lo, tunnel_hi = (np.asarray(v) for v in regions["tunnel"])
    entrance = np.array([tunnel_lo[0] - 0.5, 0.5 * (tunnel_lo[1] + tunnel_hi[1]), 0.4])
    prm.update(truth, (-6.0, 6.0, 3.0), entrance, [])
    prm.update(truth, (0.0, 0.0, 1.5), entrance + np.array([3.0, 0.0, 0.0]), [])
    return world, prm, regions


def test_nodes_edges_and_rendezvous_are_free_in_the_ground_truth(env1):
    world, prm, _ = env1
    g = prm.geometry
    _, air = prm.positions("uav")
    _, ground = prm.positions("ugv")
    assert len(air) > 50 and len(ground) > 50
    assert not world.boxes_collide(air, g.uav_half).any()
    body = ground.copy()
    body[:, 2] = g.ugv_body_z
    assert not world.boxes_collide(body, g.ugv_half).any()
    for graph, half, dz in (
        (prm.uav_graph, g.uav_half, 0.0),
        (prm.ugv_graph, g.ugv_half, g.ugv_body_z - g.ground_z),
    ):
        lift = np.array([0.0, 0.0, dz])
        a = np.array([graph.nodes[u]["pos"] for u, _ in graph.edges]) + lift
        b = np.array([graph.nodes[v]["pos"] for _, v in graph.edges]) + lift
        assert not world.segments_collide(a, b, half).any()
    pairs = list(prm.projection.items())
    assert len(pairs) > 50
    pa = np.array([prm.uav_graph.nodes[u]["pos"] for u, _ in pairs])
    pg = g.landing_pose(np.array([prm.ugv_graph.nodes[v]["pos"] for _, v in pairs]))
    assert not world.segments_collide(pg, pa, g.uav_half).any()


def test_tunnel_is_ground_only_and_scaffolding_air_only(env1):
    _, prm, regions = env1
    _, air = prm.positions("uav")
    _, ground = prm.positions("ugv")
    assert not in_box(air, regions["tunnel"]).any()
    assert in_box(ground, regions["tunnel"]).sum() >= 3
    assert ground[:, 2].max() <= prm.ugv.max_reach_z_m
    tops = [k for k in regions if k.startswith("scaffold top")]
    assert len(tops) == 2
    for k in tops:
        assert in_box(air, regions[k]).any(), k
        assert not in_box(ground, regions[k]).any(), k


def test_roadmap_on_a_sensed_map_is_free_in_the_ground_truth(env1):
    sensors_mod = pytest.importorskip("eace_opt.mapping.sensors")
    world, _, _ = env1
    occ = world.new_map()
    sensors = sensors_mod.Sensors(world)
    for x, y in ((0.0, 0.0), (0.0, -4.0)):
        for k in range(8):
            sensors.sense_uav(occ, (x, y, 1.5), 2 * np.pi * k / 8)
        sensors.sense_ugv(occ, (x, y, 0.4))
    prm = DualLayerPRM(seed=4)
    prm.update(occ, (0.0, 0.0, 1.5), (0.0, -4.0, 0.4), [])
    prm.update(occ, (0.0, -4.0, 1.5), (0.0, 0.0, 0.4), [])
    g = prm.geometry
    _, air = prm.positions("uav")
    _, ground = prm.positions("ugv")
    assert len(air) >= 10 and len(ground) >= 10 and prm.projection
    assert not world.boxes_collide(air, g.uav_half).any()
    body = ground.copy()
    body[:, 2] = g.ugv_body_z
    assert not world.boxes_collide(body, g.ugv_half).any()
    for graph, half, dz in (
        (prm.uav_graph, g.uav_half, 0.0),
        (prm.ugv_graph, g.ugv_half, g.ugv_body_z - g.ground_z),
    ):
        lift = np.array([0.0, 0.0, dz])
        a = np.array([graph.nodes[u]["pos"] for u, _ in graph.edges]) + lift
        b = np.array([graph.nodes[v]["pos"] for _, v in graph.edges]) + lift
        assert not world.segments_collide(a, b, half).any()
