"""Meshes as worlds: every format, transforms, crop, thin walls, closed solids, frame, start."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.boxes import Box
from eace_opt.errors import InstanceFormatError, InvalidInstanceError, InvalidParameterError
from eace_opt.exploration.mesh_world import (
    MeshTransform,
    check_memory,
    closed_parts,
    fill_solids,
    grid_shape,
    read_mesh,
    surface_voxels,
)
from eace_opt.exploration.voxel_boxes import voxel_runs, voxels_to_boxes
from eace_opt.exploration.world_file import MeshSource, WorldSpec, write_world_file
from eace_opt.exploration.world_loader import build_world, load_world
from eace_opt.exploration.worlds import World, make_world
from eace_opt.mapping.occupancy import FREE, OCCUPIED, UNKNOWN
from eace_opt.robots import UAVParams, UGVParams
from worlds.meshes import FORMATS, cube, join, quad, room, write_mesh

R = 0.1


@pytest.fixture(scope="module")
def room_world(tmp_path_factory):
    path = write_mesh(tmp_path_factory.mktemp("room") / "room.ply", *room())
    return load_world(path)


def test_every_format_gives_the_same_world(tmp_path, room_world):
    V, T = room()
    for ext in FORMATS:
        path = write_mesh(tmp_path / f"room.{ext}", V, T)
        w = load_world(path)
        assert w.metadata["mesh_triangles"] == len(T), ext
        assert np.array_equal(w.occupied, room_world.occupied), ext
        assert np.array_equal(w.bounds_min, room_world.bounds_min), ext


def test_room_world_conventions(room_world):
    w = room_world
    # bounds: geometry snapped to the lattice, one frame voxel each side, z from -r to top + r
    assert np.allclose(w.bounds_min, [-2.1, -2.1, -R])
    assert np.allclose(w.bounds_max, [2.1, 2.1, 1.6])
    assert w.occupied[:, :, 0].all()  # floor slab (the floor quad at z = 0 and the frame)
    assert w.occupied[0].all() and w.occupied[-1].all()  # bounding walls
    assert w.occupied[:, 0].all() and w.occupied[:, -1].all()
    inner = w.occupied[1:-1, 1:-1, 1:]
    assert not inner[:, :, -1].any()  # headroom above the highest point
    assert w.mesh is not None and len(w.mesh.triangles) == 5 * 12 + len(room()[1])
    # the start is free for the UGV
    assert not w.boxes_collide([*w.start_xy, 0.25], [0.3, 0.3, 0.25])[0]


def test_zero_thickness_wall_occupies_every_voxel_it_passes(room_world):
    w = room_world
    i = int(np.floor((0.33 - w.bounds_min[0]) / R))
    # z voxel layers 1..15 are z in [0, 1.5]; the wall spans y in [-2, -0.5] and [0.5, 2]
    for y in np.arange(-1.95, -0.5, R):
        j = int(np.floor((y - w.bounds_min[1]) / R))
        assert w.occupied[i, j, 1:16].all(), y
    j_door = int(np.floor((0.0 - w.bounds_min[1]) / R))
    assert not w.occupied[i, j_door, 1:16].any()  # the door is open
    assert not w.occupied[i - 1, 3:-3, 1:].any() and not w.occupied[i + 1, 3:8, 1:].any()
    # robots cannot pass through it; the door lets them
    half = (0.3, 0.3, 0.25)
    blocked = w.segments_collide([[-1.0, -1.2, 0.3]], [[1.0, -1.2, 0.3]], half)
    door = w.segments_collide([[-1.0, 0.0, 0.3]], [[1.0, 0.0, 0.3]], half)
    assert blocked[0] and not door[0]


def test_slanted_thin_wall_leaves_no_gap():
    # a diagonal zero-thickness wall x = y through the cell lattice: no 6-connected leak
    V, T = quad((-1, -1, 0), (1, 1, 0), (1, 1, 1), (-1, -1, 1))
    shape = (20, 20, 10)
    occ = surface_voxels(V, T.astype(np.int64), (-1.0, -1.0, 0.0), shape, R)
    for k in range(shape[2]):
        for i in range(shape[0]):
            assert occ[i, i, k]
    # flood the side below the diagonal from a corner: it never reaches the other side
    from scipy.ndimage import label

    lab, _ = label(~occ[:, :, 5])
    assert lab[19, 0] != lab[0, 19]


def test_faces_on_the_lattice_follow_the_box_rule(tmp_path):
    # a closed crate with every face on a voxel face: exactly the box world's voxels
    floor = quad((-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0))
    wall = quad((-0.4, -2, 0), (-0.4, -1, 0), (-0.4, -1, 1), (-0.4, -2, 1))  # open, x = -0.4
    V, T = join(floor, wall, cube((0.6, 0.6, 0.0), (1.0, 1.2, 0.8)))
    w = load_world(write_mesh(tmp_path / "lattice.ply", V, T), resolution=0.2)
    boxes = World("b", [Box((0.6, 0.6, 0.0), (1.0, 1.2, 0.8))], w.bounds_min, w.bounds_max, 0.2)
    crate = w.occupied.copy()
    crate[:, :, 0] = False
    crate[[0, -1]] = False
    crate[:, [0, -1]] = False
    i = round(float(-0.4 - w.bounds_min[0]) / 0.2)
    assert crate[i - 1 : i + 1, 1:6, 1:6].all()  # the open wall on x = -0.4: both sides
    crate[i - 1 : i + 1] = False
    assert np.array_equal(crate, boxes.occupied)


def test_sensors_ray_cast_against_the_mesh_not_the_voxels(room_world):
    import open3d as o3d

    rays = np.array([[-1.0, -1.0, 0.5, 1.0, 0.0, 0.0]], dtype=np.float32)
    hit = room_world.scene().cast_rays(o3d.core.Tensor(rays))
    assert float(hit["t_hit"].numpy()[0]) == pytest.approx(1.33, abs=1e-5)


def test_closed_solid_is_filled_open_shell_is_not(tmp_path):
    solid = cube((-0.5, -0.5, 0.0), (0.5, 0.5, 1.0))
    V, T = solid
    shell = (V + np.array([2.0, 0.0, 0.0]), T[2:])  # bottom face removed: open
    V, T = join(solid, shell)
    assert [len(p) for p in closed_parts(V, T)] == [12]
    origin, shape = (-1.0, -1.0, -R), (40, 20, 12)
    inside = fill_solids(V, T, origin, shape, R)
    assert inside.sum() == 10 * 10 * 10
    assert inside[5:15, 5:15, 1:11].all()
    surf = surface_voxels(V, T, origin, shape, R)
    assert not surf[30, 10, 5]  # inside the open shell: empty
    assert surf[25:35, 5:15, 10].all()  # its top face


def test_transforms_y_up_and_centimetres(tmp_path, room_world):
    V, T = room()
    turned = V[:, [0, 2, 1]] * [1.0, 1.0, -1.0]  # (x, y, z) -> (x, z, -y): a Y-up model
    w_y = load_world(write_mesh(tmp_path / "y.obj", turned, T), transform=MeshTransform(up="y"))
    assert np.array_equal(w_y.occupied, room_world.occupied)
    w_cm = load_world(
        write_mesh(tmp_path / "cm.ply", V * 100.0, T), transform=MeshTransform(scale=0.01)
    )
    assert np.array_equal(w_cm.occupied, room_world.occupied)
    shifted = load_world(
        write_mesh(tmp_path / "s.ply", V, T),
        transform=MeshTransform(translation=(3.0, 0.0, 0.0)),
    )
    assert np.allclose(shifted.bounds_min, room_world.bounds_min + np.array([3.0, 0.0, 0.0]))
    rot = MeshTransform(rotation=((0, -1, 0), (1, 0, 0), (0, 0, 1)))
    assert np.allclose(rot.apply(np.array([[1.0, 0.0, 0.0]])), [[0.0, 1.0, 0.0]])


def test_crop_drops_stray_geometry(tmp_path, room_world):
    V, T = join(room(), cube((50.0, 50.0, 0.0), (51.0, 51.0, 1.0)))
    path = write_mesh(tmp_path / "stray.ply", V, T)
    wide = load_world(path)
    assert wide.bounds_max[0] > 50
    cropped = load_world(path, crop=((-2.0, -2.0, -1.0), (2.0, 2.0, 3.0)))
    assert np.array_equal(cropped.occupied, room_world.occupied)
    assert cropped.metadata["mesh_triangles"] == len(room()[1])


def test_world_file_with_meshes_and_boxes(tmp_path, room_world):
    (tmp_path / "models").mkdir()
    write_mesh(tmp_path / "models" / "room.ply", *room())
    spec = WorldSpec(
        name="<b>room</b>",
        bounds_min=(-2.1, -2.1, -R),
        bounds_max=(2.1, 2.1, 1.6),
        start_xy=(-1.0, 0.0),
        frame=True,
        boxes=(Box((-1.8, 1.2, 0.0), (-1.4, 1.6, 0.8)),),
        meshes=(MeshSource("models/room.ply"),),
    )
    path = write_world_file(spec, tmp_path / "w.json")
    w = load_world(path)
    assert w.name == "<b>room</b>"
    assert tuple(w.start_xy) == (-1.0, 0.0)
    extra = w.occupied & ~room_world.occupied
    assert extra.sum() == 4 * 4 * 8
    # the trajectory checks see the same solid space as the occupancy
    boxes = w.occupied_boxes
    assert len(boxes) < int(w.occupied.sum()) // 10
    regrid = World("again", boxes, w.bounds_min, w.bounds_max, R)
    assert np.array_equal(regrid.occupied, w.occupied)


def test_voxel_runs_cover_exactly_the_occupied_voxels():
    rng = np.random.default_rng(0)
    for _ in range(20):
        occ = rng.random((6, 5, 7)) < 0.35
        cover = np.zeros_like(occ)
        for i0, j0, k0, i1, j1, k1 in voxel_runs(occ):
            assert not cover[i0:i1, j0:j1, k0:k1].any()
            cover[i0:i1, j0:j1, k0:k1] = True
        assert np.array_equal(cover, occ)
    boxes = voxels_to_boxes(np.ones((2, 3, 4), bool), (1.0, 2.0, 3.0), 0.5)
    assert len(boxes) == 1 and boxes[0].lo == (1.0, 2.0, 3.0) and boxes[0].hi == (2.0, 3.5, 5.0)


def test_world_with_given_occupancy_keeps_the_box_path(tmp_path):
    w = make_world("lab", explorable=False)
    again = World("lab", w.boxes, w.bounds_min, w.bounds_max, w.resolution, metadata=w.metadata)
    assert again.key() == w.key() and again.occupied_boxes == w.boxes
    given = World(
        "lab", w.boxes, w.bounds_min, w.bounds_max, w.resolution,
        metadata=w.metadata, occupied=w.occupied.copy(),
    )  # fmt: skip
    assert np.array_equal(given.occupied, w.occupied) and given.key() != w.key()
    with pytest.raises(InvalidInstanceError, match="occupied"):
        World("x", w.boxes, w.bounds_min, w.bounds_max, w.resolution, occupied=w.occupied[1:])


def test_mesh_world_saves_and_loads_its_occupancy(tmp_path, room_world):
    d = room_world.save(tmp_path / "saved")
    back = World.load(d)
    assert np.array_equal(back.occupied, room_world.occupied)
    assert back.key() == room_world.key()


def test_memory_estimate_names_a_resolution_that_fits():
    lo, hi = (0.0, 0.0, -0.1), (40.0, 40.0, 10.0)
    limit = 64 << 20
    with pytest.raises(InvalidInstanceError) as err:
        check_memory(lo, hi, 0.05, limit)
    text = str(err.value)
    fit = float(text.rsplit("resolution ", 1)[1].split(" m")[0])
    assert check_memory(lo, hi, fit, limit) <= limit
    assert fit > 0.05 and check_memory(lo, hi, 0.5, limit) > 0
    assert grid_shape(lo, hi, 0.1) == (400, 400, 101)


def test_spec_without_start_picks_a_place_the_ugv_fits(tmp_path):
    # a crate right at the centre: the chosen start is next to it, not in it
    floor = quad((-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0))
    write_mesh(tmp_path / "c.off", *join(floor, cube((-0.5, -0.5, 0), (0.5, 0.5, 1))))
    spec = WorldSpec(name="c", frame=True, meshes=(MeshSource("c.off"),), base_dir=tmp_path)
    w = build_world(spec)
    x, y = w.start_xy
    assert max(abs(x), abs(y)) >= 0.8 - 1e-9 and max(abs(x), abs(y)) < 1.2
    assert not w.boxes_collide([x, y, 0.25], [0.3, 0.3, 0.25])[0]


def test_read_mesh_merges_the_vertices_of_stl(tmp_path):
    V, T = cube((0, 0, 0), (1, 1, 1))
    v, t = read_mesh(write_mesh(tmp_path / "c.stl", V, T))
    assert len(v) == 8 and len(t) == 12 and len(closed_parts(v, t)) == 1


def test_read_mesh_refuses_bad_files(tmp_path):
    with pytest.raises(InstanceFormatError, match="no such mesh file"):
        read_mesh(tmp_path / "none.ply")


def test_a_ground_plane_just_below_the_floor_is_kept_at_any_resolution(tmp_path):
    crate = join(cube((-1.5, -1.5, 0.0), (-1.0, -1.0, 0.5)), cube((1.0, 1.0, 0.0), (1.5, 1.5, 0.5)))
    for depth, kept in ((-0.04, True), (-0.2, False)):
        plane = quad((-2, -2, depth), (2, -2, depth), (2, 2, depth), (-2, 2, depth))
        path = write_mesh(tmp_path / f"g{kept}.ply", *join(plane, crate))
        for r in (0.03, 0.1):
            w = load_world(path, resolution=r)
            wide = w.bounds_max[0] - w.bounds_min[0] > 4.0
            assert wide == kept, (depth, r)
            assert w.metadata["mesh_triangles"] == 24 + (2 if kept else 0)


def _map_free_but_solid(world, occ) -> int:
    """Voxels the map calls free that a surface crosses in the ground truth."""
    return int(((occ.grid == FREE) & world.occupied).sum())


def test_a_ray_grazing_a_thin_wall_reveals_its_voxels_as_occupied(room_world):
    # a ray along the wall x = 0.33, 2 cm from it, never hits it but runs through its voxels
    w = room_world
    origin = np.array([0.31, -1.9, 0.75])
    end = np.array([[0.31, -0.6, 0.75]])
    plain, revealed = w.new_map(), w.new_map()
    plain.integrate(origin, end, np.array([False]))
    revealed.integrate(origin, end, np.array([False]), truth=w.occupied)
    assert _map_free_but_solid(w, plain) > 0  # what marking the ray's voxels free would do
    assert _map_free_but_solid(w, revealed) == 0
    i = int(np.floor((0.33 - w.bounds_min[0]) / R))
    j = int(np.floor((-1.2 - w.bounds_min[1]) / R))
    assert revealed.grid[i, j, int(np.floor((0.75 - w.bounds_min[2]) / R))] == OCCUPIED
    seen = (revealed.grid != UNKNOWN).sum()
    assert seen == (plain.grid != UNKNOWN).sum()  # the same voxels seen, states differ


def test_the_sensors_never_free_a_voxel_a_surface_crosses(room_world):
    from eace_opt.mapping.sensors import Sensors

    w = room_world
    sensors = Sensors(w, UAVParams(), UGVParams())
    occ = w.new_map()
    for x, yaw in ((0.2, np.pi / 2), (0.45, np.pi / 2), (-1.0, 0.0), (1.8, np.pi)):
        sensors.sense_uav(occ, (x, -1.9, 0.8), yaw)
        sensors.sense_ugv(occ, (x, -1.5, 0.3))
    assert _map_free_but_solid(w, occ) == 0
    assert (occ.grid != UNKNOWN).sum() > 1000


def test_truth_of_another_grid_is_refused(room_world):
    occ = room_world.new_map()
    with pytest.raises(InvalidParameterError, match="truth"):
        occ.integrate([0.0, 0.0, 0.5], [[0.5, 0.0, 0.5]], [False], truth=np.zeros(7, dtype=bool))
