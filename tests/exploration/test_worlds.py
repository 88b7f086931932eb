"""Worlds: determinism, Env 1 features, collisions, explorable set, save/load."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

pytest.importorskip("open3d")

from eace_opt.boxes import Box
from eace_opt.errors import InstanceFormatError, InvalidInstanceError
from eace_opt.exploration.explorable import (
    cache_path,
    explorable_set,
    feasible_uav_poses,
    feasible_ugv_poses,
)
from eace_opt.exploration.worlds import ENV_NAMES, World, env_name, make_world, world_boxes
from eace_opt.robots import UAVParams, UGVParams


def tiny_world() -> World:
    """4 × 3 × 1.5 m room with a solid crate and a sealed hollow box (walls 0.1 m)."""
    r = 0.1
    boxes = [
        Box((-1.0, -1.0, -r), (3.0, 2.0, 0.0), "floor"),
        Box((-1.0, -1.0, 0.0), (3.0, -0.9, 1.5), "wall"),
        Box((-1.0, 1.9, 0.0), (3.0, 2.0, 1.5), "wall"),
        Box((-1.0, -0.9, 0.0), (-0.9, 1.9, 1.5), "wall"),
        Box((2.9, -0.9, 0.0), (3.0, 1.9, 1.5), "wall"),
        Box((1.0, -0.5, 0.0), (1.4, 0.5, 0.6)),  # solid crate
        # sealed hollow box [2.0, 2.6] x [1.0, 1.6] x [0, 0.6], walls one voxel thick
        Box((2.0, 1.0, 0.0), (2.6, 1.1, 0.6)),
        Box((2.0, 1.5, 0.0), (2.6, 1.6, 0.6)),
        Box((2.0, 1.1, 0.0), (2.1, 1.5, 0.6)),
        Box((2.5, 1.1, 0.0), (2.6, 1.5, 0.6)),
        Box((2.1, 1.1, 0.5), (2.5, 1.5, 0.6)),
    ]
    return World("tiny", boxes, (-1.0, -1.0, -r), (3.0, 2.0, 1.5), r, (0.0, 0.0))


def test_worlds_are_deterministic_and_start_free() -> None:
    for env in ENV_NAMES:
        a = make_world(env, explorable=False)
        b = make_world(env, explorable=False)
        assert a.key() == b.key()
        np.testing.assert_array_equal(a.occupied, b.occupied)
        assert len(a.mesh.triangles) == 12 * len(a.boxes)
        assert not a.boxes_collide([0.0, 0.0, 0.05], (0.3, 0.3, 0.0))[0]
    sizes = {env: make_world(env, explorable=False) for env in ENV_NAMES}
    extent = {k: np.round(w.bounds_max - w.bounds_min, 6)[:2].tolist() for k, w in sizes.items()}
    assert extent == {
        "env1": [14, 14],
        "env2": [14, 11.2],
        "env3": [12, 12],
        "env1-large": [20, 20],
        "env2-large": [30, 25],
        "lab": [6, 6],
    }
    assert all(sizes[k].bounds_max[2] == 3.0 for k in ("env1", "env2", "env3", "lab"))
    assert sizes["lab"].scenario.name == "lab" and sizes["env1"].scenario.name == "simulation"
    with pytest.raises(InvalidInstanceError, match="env"):
        world_boxes(4)


def test_env_names_accept_numbers_and_names() -> None:
    assert [env_name(e) for e in (1, "2", "env3", "ENV1-large", " lab")] == [
        "env1",
        "env2",
        "env3",
        "env1-large",
        "lab",
    ]
    with pytest.raises(InvalidInstanceError, match="env"):
        env_name("env4")


def test_ground_truth_voxels_match_boxes_and_floor_layer() -> None:
    w = make_world(3, explorable=False)
    assert w.occupied[:, :, 0].all()  # floor slab is the bottom layer
    assert not w.occupied[60, 60, 1:].any()  # above the origin: free
    # A crate of Env 3 spans x in [2.1, 3.1], y in [2.1, 3.1], z in [0, 1].
    i = w.ground_truth_map().world_to_index([[2.15, 2.15, 0.05], [3.05, 3.05, 0.95]])
    assert w.occupied[tuple(i[0])] and w.occupied[tuple(i[1])]
    j = w.ground_truth_map().world_to_index([[3.15, 2.5, 0.5], [2.5, 2.5, 1.05]])
    assert not w.occupied[tuple(j[0])] and not w.occupied[tuple(j[1])]


def _tunnel_interior(w: World) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)`` of the inside of Env 1's tunnel hall (between its walls)."""
    roof = next(b for b in w.boxes if b.kind == "tunnel" and b.lo[2] > 0)
    return roof.lo[0] + 0.2, roof.hi[0] - 0.2, roof.lo[1], roof.hi[1] - 0.2


def test_env1_tunnel_is_for_the_ugv_only() -> None:
    w = make_world(1, explorable=False)
    uav, ugv = UAVParams(), UGVParams()
    roof = min(b.lo[2] for b in w.boxes if b.kind == "tunnel" and b.lo[2] > 0)
    assert ugv.height_m < roof < uav.min_flight_z_m + uav.body_half_m
    x0, x1, y0, y1 = _tunnel_interior(w)
    assert 5.0 <= x1 - x0 <= 7.0 and roof == pytest.approx(0.8)
    roof_top = max(b.hi[2] for b in w.boxes if b.kind == "tunnel")
    air = feasible_uav_poses(w, uav)
    ground = feasible_ugv_poses(w, ugv)
    m = w.ground_truth_map()
    i0 = m.world_to_index([x0, y0, 0.0])
    i1 = m.world_to_index([x1, y1, roof_top])
    assert not air[i0[0] : i1[0], i0[1] : i1[1], : i1[2]].any()  # none in or on the hall
    # The UGV reaches both halves of the hall (either side of the baffle).
    for x in (x0 + 0.8, x1 - 0.8):
        gi = m.world_to_index([x, (y0 + y1) / 2, 0.05])
        assert ground[gi[0], gi[1]], x


def test_env1_scaffolding_is_for_the_uav_only() -> None:
    w = make_world(1, explorable=False)
    uav, ugv = UAVParams(), UGVParams()
    lidar_top = ugv.top_seen_z_m
    assert lidar_top == pytest.approx(1.74, abs=0.01)
    decks = [b for b in w.boxes if b.kind == "scaffold" and b.hi[2] - b.lo[2] <= 0.1 + 1e-9]
    assert sorted(round(b.lo[2], 1) for b in decks) == [1.9, 2.2]
    tops = [b for b in w.boxes if b.kind == "object" and b.lo[2] > 1.0]
    assert len(tops) >= 3
    for b in tops:
        assert 2.0 <= b.lo[2] <= 3.0
        assert b.lo[2] > max(lidar_top, ugv.max_reach_z_m)
    air = feasible_uav_poses(w, uav)
    m = w.ground_truth_map()
    ceiling = float(w.bounds_max[2]) - uav.body_half_m
    for b in tops:  # the UAV can hover right above every object, below the world's top
        c = np.array([(b.lo[0] + b.hi[0]) / 2, (b.lo[1] + b.hi[1]) / 2, b.hi[2] + 0.25])
        assert c[2] <= ceiling, b
        i = m.world_to_index(c)
        assert air[i[0], i[1], i[2]], b


def test_env1_each_robot_alone_misses_a_real_share() -> None:
    """Claim (d): the tunnel is for the UGV only, the high air and scaffolding for the UAV."""
    w = make_world(1)
    parts = w.explorable_parts
    assert parts is not None
    n = w.explorable.sum()
    assert parts.only_ground.sum() / n > 0.02
    assert parts.only_air.sum() / n > 0.3
    x0, x1, y0, y1 = _tunnel_interior(w)
    m = w.ground_truth_map()
    mid = m.world_to_index([(x0 + x1) / 2 + 0.6, (y0 + y1) / 2, 0.4])
    assert parts.only_ground[tuple(mid)]
    deck = next(b for b in w.boxes if b.kind == "object" and b.lo[2] > 2.2)
    top = m.world_to_index(
        [(deck.lo[0] + deck.hi[0]) / 2, (deck.lo[1] + deck.hi[1]) / 2, deck.hi[2] - 0.05]
    )
    assert parts.only_air[tuple(top)]


def test_explorable_counts_the_top_uav_level() -> None:
    """The top of a 1.1 m block is seen only from the highest pose level (1.25 m, under the
    1.5 m top minus the 0.2 m body); a lattice that drops that level misses it."""
    r = 0.1
    boxes = [
        Box((-1.0, -1.0, -r), (3.0, 2.0, 0.0), "floor"),
        Box((-1.0, -1.0, 0.0), (3.0, -0.9, 1.5), "wall"),
        Box((-1.0, 1.9, 0.0), (3.0, 2.0, 1.5), "wall"),
        Box((-1.0, -0.9, 0.0), (-0.9, 1.9, 1.5), "wall"),
        Box((2.9, -0.9, 0.0), (3.0, 1.9, 1.5), "wall"),
        Box((1.0, -0.5, 0.0), (2.0, 0.5, 1.1)),
    ]
    w = World("block", boxes, (-1.0, -1.0, -r), (3.0, 2.0, 1.5), r, (0.0, 0.0))
    uav = UAVParams(min_flight_z_m=0.5, max_flight_z_m=3.4, body_half_m=0.2)
    air = feasible_uav_poses(w, uav)
    zc = w.bounds_min[2] + (np.arange(w.shape[2]) + 0.5) * r
    assert zc[air.any(axis=(0, 1))].max() == pytest.approx(1.25)
    seen = explorable_set(w, uav, stride_xy=0.4, stride_z=0.7, robots=("uav",))
    top_centre = w.ground_truth_map().world_to_index([1.55, 0.05, 1.05])
    assert seen[tuple(top_centre)]


def test_collision_queries() -> None:
    w = tiny_world()
    assert w.boxes_collide([[1.2, 0.0, 0.3], [0.0, 0.0, 0.5]], (0.1, 0.1, 0.1)).tolist() == [
        True,
        False,
    ]
    hit = w.segments_collide([[0.0, 0.0, 0.3], [0.0, 0.0, 1.0]], [[2.0, 0.0, 0.3], [2.0, 0.0, 1.0]])
    assert hit.tolist() == [True, False]


def test_explorable_excludes_solids_and_sealed_rooms(tmp_path) -> None:
    w = tiny_world()
    e = w.compute_explorable(cache_dir=tmp_path, stride_xy=0.4, stride_z=0.3)
    m = w.ground_truth_map()
    inside_crate = m.world_to_index([1.2, 0.0, 0.3])
    inside_sealed = m.world_to_index([2.3, 1.3, 0.25])
    crate_face = m.world_to_index([1.05, 0.0, 0.3])
    near_start = m.world_to_index([0.0, 0.0, 0.5])
    assert not e[tuple(inside_crate)] and not e[tuple(inside_sealed)]
    assert e[tuple(crate_face)] and e[tuple(near_start)]
    assert not (e & w.occupied & ~_surface(w.occupied)).any()  # only surfaces of solids
    assert 0.8 < (e & ~w.occupied).sum() / (~w.occupied).sum() < 1.0
    path = cache_path(w, cache_dir=tmp_path, stride_xy=0.4, stride_z=0.3)
    assert path.exists()
    again = World("tiny", w.boxes, w.bounds_min, w.bounds_max, w.resolution)
    np.testing.assert_array_equal(
        again.compute_explorable(cache_dir=tmp_path, stride_xy=0.4, stride_z=0.3), e
    )


def test_each_robot_alone_sees_less() -> None:
    w = tiny_world()
    opts = {"stride_xy": 0.4, "stride_z": 0.3}
    both = explorable_set(w, **opts)
    air = explorable_set(w, robots=("uav",), **opts)
    ground = explorable_set(w, robots=("ugv",), **opts)
    np.testing.assert_array_equal(both, air | ground)
    assert (both & ~air).any() and (both & ~ground).any()
    # The LiDAR (0.4 m, ±15°) cannot see the top of the sealed box at 0.6 m from up close,
    # the UAV's camera can.
    top = w.ground_truth_map().world_to_index([2.3, 1.3, 0.55])
    assert air[tuple(top)]
    with pytest.raises(InvalidInstanceError, match="robots"):
        explorable_set(w, robots=("boat",))


def _surface(occ: np.ndarray) -> np.ndarray:
    """Occupied voxels with a free face neighbour (or on the map border)."""
    p = np.pad(occ, 1, constant_values=False)
    inner = p[1:-1, 1:-1, 1:-1]
    solid = inner.copy()
    for ax in range(3):
        for s in (-1, 1):
            solid &= np.roll(p, s, axis=ax)[1:-1, 1:-1, 1:-1]
    return inner & ~solid


def test_save_load_round_trip(tmp_path) -> None:
    w = tiny_world()
    w.compute_explorable(cache_dir=tmp_path / "cache", stride_xy=0.6, stride_z=0.6)
    w.save(tmp_path / "w")
    back = World.load(tmp_path / "w")
    assert back.key() == w.key() and back.has_explorable()
    np.testing.assert_array_equal(back.occupied, w.occupied)
    np.testing.assert_array_equal(back.explorable, w.explorable)
    assert len(back.mesh.triangles) == len(w.mesh.triangles)
    (tmp_path / "w" / "world.json").write_text("{}")
    with pytest.raises(InstanceFormatError, match=r"world\.json"):
        World.load(tmp_path / "w")


def test_start_must_be_free() -> None:
    with pytest.raises(InvalidInstanceError, match="start_xy"):
        World(
            "bad",
            [Box((-1, -1, -0.1), (1, 1, 0.0), "floor"), Box((-0.5, -0.5, 0), (0.5, 0.5, 1))],
            (-1, -1, -0.1),
            (1, 1, 1),
        )


def test_env2_stage_crawl_space_is_for_the_ugv_only() -> None:
    w = make_world(2, explorable=False)
    uav, ugv = UAVParams(), UGVParams()
    tops = [b for b in w.boxes if b.kind == "clutter" and b.hi[2] == pytest.approx(0.8)]
    top = max(tops, key=lambda b: (b.hi[0] - b.lo[0]) * (b.hi[1] - b.lo[1]))  # the stage
    assert ugv.height_m < top.lo[2] < uav.min_flight_z_m + uav.body_half_m
    m = w.ground_truth_map()
    i0 = m.world_to_index([top.lo[0] + 0.1, top.lo[1] + 0.1, 0.0])
    i1 = m.world_to_index([top.hi[0] - 0.1, top.hi[1] - 0.1, top.hi[2]])
    assert feasible_ugv_poses(w, ugv)[i0[0] : i1[0], i0[1] : i1[1]].any()
    assert not feasible_uav_poses(w, uav)[i0[0] : i1[0], i0[1] : i1[1], : i1[2] + 1].any()


ENV2_ROOMS = {  # room -> a point inside it (x, y)
    "1 (start)": (-1.0, 1.0),
    "2 (stage)": (4.5, 2.8),
    "3 (shelves)": (10.0, 0.8),
    "4 (partition)": (0.0, 6.6),
    "5 (mezzanine)": (5.8, 6.4),
    "6 (crates)": (9.0, 6.2),
}


def _corridor_doors(w: World) -> list[tuple[float, float, float]]:
    """(x0, x1, lintel z) of every door in the two corridor walls (y = 3.5 and 5.5)."""
    return sorted(
        (b.lo[0], b.hi[0], b.lo[2])
        for b in w.boxes
        if b.kind == "wall"
        and b.lo[2] > 0
        and b.hi[1] - b.lo[1] == pytest.approx(0.2)
        and any(b.lo[1] == pytest.approx(y - 0.1) for y in (3.5, 5.5))
    )


def test_env2_six_rooms_open_onto_the_corridor_under_low_lintels() -> None:
    w = make_world(2, explorable=False)
    doors = _corridor_doors(w)
    assert len(doors) == 6  # one door from the corridor into each room
    for x0, x1, lintel in doors:
        assert 2.0 <= lintel <= 2.2 and x1 - x0 >= 1.4
    uav = UAVParams()
    assert all(uav.min_flight_z_m + uav.body_half_m < d[2] for d in doors)  # the UAV fits
    for name, (x, y) in ENV2_ROOMS.items():  # every room has a corridor door in its x range
        south = y < 3.5
        xs = (-3.0, 2.0) if x < 2.0 else (2.0, 7.0) if x < 7.0 else (7.0, 11.0)
        same_side = [d for d in doors if (d[2] == pytest.approx(2.2)) == south]
        assert any(xs[0] < (d[0] + d[1]) / 2 < xs[1] for d in same_side), name
    divider_lintels = [  # a door through each of the four room dividers (x = 2 and x = 7)
        b
        for b in w.boxes
        if b.kind == "wall" and 0 < b.lo[2] < b.hi[2] <= 2.4 and b.hi[0] - b.lo[0] < 0.3
    ]
    assert sorted(round(b.lo[0] + 0.1, 1) for b in divider_lintels) == [2.0, 2.0, 7.0, 7.0]


def test_env2_ugv_drives_the_corridor_end_to_end_and_into_every_room() -> None:
    """No obstacle pinches the corridor below the UGV's footprint (it is the way between
    rooms), and the UGV reaches a point inside every room from the start."""
    w = make_world(2, explorable=False)
    ground = feasible_ugv_poses(w, UGVParams())
    m = w.ground_truth_map()
    for name, (x, y) in ENV2_ROOMS.items():
        i = m.world_to_index([x, y, 0.05])
        assert ground[i[0], i[1]], name
    j0 = m.world_to_index([0.0, 3.6, 0.0])[1]
    j1 = m.world_to_index([0.0, 5.4, 0.0])[1]
    strip = np.zeros_like(ground)
    strip[:, j0:j1] = ground[:, j0:j1]
    labels, _ = ndimage.label(strip)
    west = m.world_to_index([-2.0, 4.5, 0.0])
    east = m.world_to_index([10.0, 4.5, 0.0])
    assert labels[west[0], west[1]] > 0
    assert labels[west[0], west[1]] == labels[east[0], east[1]]
