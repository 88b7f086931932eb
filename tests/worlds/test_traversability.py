"""The UGV's traversability map: floors, steps, slopes, holes, platforms, stairs, storeys."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("open3d")

from eace_opt.errors import InstanceFormatError
from eace_opt.exploration.explorable import feasible_ugv_poses
from eace_opt.exploration.traversability import FloorMap, floor_map, footprint_cells
from eace_opt.exploration.world_file import MeshSource, WorldSpec
from eace_opt.exploration.world_loader import build_world
from eace_opt.exploration.worlds import make_world
from eace_opt.robots import UGVParams
from worlds.meshes import cube, join, quad, write_mesh

R = 0.1


def _tile(x0, y0, x1, y1, z=0.0):
    return quad((x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z))


def _sawtooth(x0, x1, y0, y1, depth, teeth):
    """A corrugated strip: ``teeth`` V-grooves ``depth`` deep along x, below z = 0."""
    parts, w = [], (x1 - x0) / teeth
    for k in range(teeth):
        a, m, b = x0 + k * w, x0 + (k + 0.5) * w, x0 + (k + 1) * w
        parts.append(quad((a, y0, 0), (m, y0, -depth), (m, y1, -depth), (a, y1, 0)))
        parts.append(quad((m, y0, -depth), (b, y0, 0), (b, y1, 0), (m, y1, -depth)))
    return join(*parts)


def _pit(x0, y0, x1, y1, depth):
    """A pit bottom at ``-depth`` with its four vertical sides."""
    z = -depth
    return join(
        _tile(x0, y0, x1, y1, z),
        quad((x0, y0, z), (x1, y0, z), (x1, y0, 0), (x0, y0, 0)),
        quad((x0, y1, z), (x1, y1, z), (x1, y1, 0), (x0, y1, 0)),
        quad((x0, y0, z), (x0, y1, z), (x0, y1, 0), (x0, y0, 0)),
        quad((x1, y0, z), (x1, y1, z), (x1, y1, 0), (x1, y0, 0)),
    )


# x in [-3, 3], y in [-2, 2] in 0.5 m tiles; the floor has cut-outs for:
DEEP = (-1.5, 1.0, -0.5, 2.0)  # a pit 8 cm deep (beyond the 5 cm step)
SHALLOW = (-1.5, -2.0, -0.5, -1.0)  # a pit 3 cm deep (within the step)
RIBS = (-0.5, -0.5, 0.0, 0.5)  # corrugated, 39° flanks 4 cm deep
GAP_X = (0.5, 1.0)  # no floor across the whole width


def _in(box, x, y):
    return box[0] <= x < box[2] and box[1] <= y < box[3]


@pytest.fixture(scope="module")
def sunken(tmp_path_factory):
    """An unframed floor of tiles with a deep pit, a shallow pit, a ribbed patch and a gap."""
    parts = []
    for x in np.arange(-3.0, 3.0, 0.5):
        for y in np.arange(-2.0, 2.0, 0.5):
            cx, cy = x + 0.25, y + 0.25
            if any(_in(b, cx, cy) for b in (DEEP, SHALLOW, RIBS)) or GAP_X[0] <= cx < GAP_X[1]:
                continue
            parts.append(_tile(x, y, x + 0.5, y + 0.5))
    parts.append(_pit(*DEEP, 0.08))
    parts.append(_pit(*SHALLOW, 0.03))
    parts.append(_sawtooth(RIBS[0], RIBS[2], RIBS[1], RIBS[3], 0.04, 5))
    folder = tmp_path_factory.mktemp("sunken")
    write_mesh(folder / "floor.ply", *join(*parts))
    spec = WorldSpec(
        name="sunken",
        bounds_min=(-3.0, -2.0, -R),
        bounds_max=(3.0, 2.0, 2.6),
        start_xy=(-2.45, 0.05),
        meshes=(MeshSource("floor.ply"),),
        base_dir=folder,
    )
    world = build_world(spec)
    return world, floor_map(world)


def _cell(fm: FloorMap, x: float, y: float) -> tuple[int, int]:
    return (
        int((x - fm.origin_xy[0]) / fm.resolution),
        int((y - fm.origin_xy[1]) / fm.resolution),
    )


def test_floor_heights_come_from_the_surface(sunken):
    _, fm = sunken
    assert fm.floor_z[_cell(fm, -2.0, 0.0)] == pytest.approx(0.0, abs=1e-5)
    assert fm.floor_z[_cell(fm, -1.0, 1.5)] == pytest.approx(-0.08, abs=1e-5)
    assert fm.floor_z[_cell(fm, -1.0, -1.5)] == pytest.approx(-0.03, abs=1e-5)
    assert np.isnan(fm.floor_z[_cell(fm, 0.75, 0.0)])  # the gap: nothing under the body
    assert fm.slope_deg[_cell(fm, -0.27, 0.0)] == pytest.approx(38.66, abs=0.1)
    assert fm.slope_deg[_cell(fm, -2.0, 0.0)] == pytest.approx(0.0, abs=1e-3)


def test_steps_slopes_and_holes_limit_the_drivable_floor(sunken):
    world, fm = sunken
    assert fm.reachable[_cell(fm, -2.0, 0.0)]
    # the shallow pit is within the step limit, the deep one is not
    assert fm.reachable[_cell(fm, -1.0, -1.5)]
    assert not fm.supported[_cell(fm, -1.0, 1.5)]
    # the ribs are too steep, and the footprint keeps the body off their edge
    assert not fm.supported[_cell(fm, -0.25, 0.0)]
    k = footprint_cells(world.scenario.ugv.footprint_half_m, R)
    i, j = _cell(fm, -0.55, 0.0)
    assert k == 3 and not fm.supported[i - 2, j] and fm.supported[i - 4, j]
    # across the gap: floor, but not connected to the start
    far = _cell(fm, 2.0, 0.0)
    assert fm.supported[far] and fm.body_free[far] and not fm.reachable[far]
    assert fm.reachable.sum() < fm.traversable.sum()
    # the explorable set's UGV poses are the reachable cells
    assert np.array_equal(feasible_ugv_poses(world, world.scenario.ugv), fm.reachable)


def test_limits_come_from_the_scenario(sunken):
    world, _ = sunken
    deeper = dataclasses.replace(world.scenario.ugv, max_step_m=0.1, max_slope_deg=45.0)
    fm = floor_map(world, deeper)
    assert fm.reachable[_cell(fm, -1.0, 1.5)]  # the 8 cm pit is now a step
    assert fm.supported[_cell(fm, -0.25, 0.0)]  # 39° flanks are now drivable
    strict = dataclasses.replace(world.scenario.ugv, max_step_m=0.01)
    assert not floor_map(world, strict).reachable[_cell(fm, -1.0, -1.5)]
    with pytest.raises(ValueError, match="max_step_m"):
        UGVParams(max_step_m=-0.1)
    with pytest.raises(ValueError, match="max_slope_deg"):
        UGVParams(max_slope_deg=90.0)


@pytest.fixture(scope="module")
def storeys(tmp_path_factory):
    """A framed floor with a 30 cm platform, a stair of 17 cm steps and a floating storey."""
    floor = _tile(-3, -2, 3, 2)
    platform = cube((-2.5, 0.5, 0.0), (-1.0, 1.8, 0.3))
    stairs = [cube((0.0 + 0.3 * k, -1.8, 0.0), (1.5, -0.8, 0.17 * (k + 1))) for k in range(5)]
    storey = _tile(1.0, 0.0, 2.8, 1.8, 2.3)
    folder = tmp_path_factory.mktemp("storeys")
    write_mesh(folder / "house.obj", *join(floor, platform, *stairs, storey))
    spec = WorldSpec(
        name="house", frame=True, start_xy=(-2.0, -1.0), meshes=(MeshSource("house.obj"),),
        base_dir=folder,
    )  # fmt: skip
    world = build_world(spec)
    return world, floor_map(world)


def test_platforms_and_stairs_are_out_of_reach_storeys_do_not_block(storeys):
    _, fm = storeys
    assert fm.reachable[_cell(fm, -2.0, -1.0)]
    assert not fm.reachable[_cell(fm, -1.75, 1.2)]  # on the platform
    assert fm.floor_z[_cell(fm, -1.75, 1.2)] == pytest.approx(0.3, abs=1e-5)
    for x in (0.15, 0.45, 0.75, 1.2):  # every step of the stair
        assert not fm.reachable[_cell(fm, x, -1.3)], x
    assert fm.reachable[_cell(fm, 1.9, 0.9)]  # under the upper storey: the ground floor
    s = fm.summary()
    assert s["reachable_m2"] <= s["traversable_m2"] <= s["supported_m2"] <= s["floor_m2"]
    assert s["reachable_m2"] == pytest.approx(fm.reachable.sum() * R * R)


def test_box_worlds_keep_their_ugv_poses():
    world = make_world("lab")
    fm = floor_map(world)
    assert np.isfinite(fm.floor_z).all() and np.allclose(fm.floor_z, 0.0, atol=1e-5)
    assert fm.reachable.sum() == 2220  # the count before the traversability map existed


def test_a_start_off_the_drivable_floor_is_refused_in_one_line(tmp_path):
    folder = tmp_path
    tiles = [
        _tile(x, y, x + 0.5, y + 0.5)
        for x in np.arange(-3.0, 3.0, 0.5)
        for y in np.arange(-2.0, 2.0, 0.5)
        if not _in(DEEP, x + 0.25, y + 0.25)
    ]
    write_mesh(folder / "floor.ply", *join(*tiles, _pit(*DEEP, 0.08)))
    spec = WorldSpec(
        name="pit", bounds_min=(-3.0, -2.0, -R), bounds_max=(3.0, 2.0, 2.6),
        meshes=(MeshSource("floor.ply"),), base_dir=folder,
    )  # fmt: skip
    with pytest.raises(InstanceFormatError, match=r"start: \(-1, 1.5\) is not floor the UGV can "
                       r"drive \(its floor is 0.08 m below z = 0; step limit 0.05 m"):  # fmt: skip
        build_world(dataclasses.replace(spec, start_xy=(-1.0, 1.5)))
    with pytest.raises(InstanceFormatError, match="level"):  # beside the pit: footprint over it
        build_world(dataclasses.replace(spec, start_xy=(-1.0, 0.85)))
    # a derived start moves off the pit's floor to the nearest drivable cell
    w = build_world(
        dataclasses.replace(spec, bounds_min=(-3.0, 0.0, -R), bounds_max=(0.0, 1.8, 2.6))
    )
    fm = floor_map(w)
    assert fm.reachable[_cell(fm, *w.start_xy)]
