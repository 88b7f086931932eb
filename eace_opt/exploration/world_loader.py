"""Build a :class:`~eace_opt.exploration.worlds.World` from a world file or a mesh file.

:func:`load_world` takes either a world file (``.json``, :mod:`eace_opt.exploration.world_file`)
or a mesh file (any of :data:`~eace_opt.exploration.mesh_world.MESH_SUFFIXES`, read as a world
of that one mesh closed by a floor slab and bounding walls); both go through
:func:`build_world`:

1. the meshes are read and transformed, triangles outside the crop box dropped;
2. bounds, when not given, are the geometry's (snapped outwards to the voxel lattice, from
   ``z = -r``, one voxel of headroom and at least room for the UAV to fly, plus a one-voxel
   frame when ``frame`` is set);
3. the memory of the grids is estimated before any is allocated;
4. occupancy = the boxes' voxels (centre rule) ∪ the voxels the mesh surfaces pass through
   ∪ the inside of the closed mesh parts; the ray-casting mesh is the boxes' mesh plus the
   model's own triangles;
5. the start is checked (inside the bounds, a floor under it, the UGV's body free there),
   or, when not given, chosen as the free place nearest the centre where the UGV fits.

Box-only world files give exactly the world the same boxes give to ``World`` (the export of
a built-in world reads back identical to :func:`~eace_opt.exploration.worlds.make_world`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from eace_opt.errors import InstanceFormatError, InvalidInstanceError
from eace_opt.exploration.layouts import ENVIRONMENTS
from eace_opt.exploration.mesh_world import (
    MESH_SUFFIXES,
    MeshTransform,
    check_memory,
    closed_parts,
    crop_triangles,
    fill_solids,
    frame_boxes,
    read_mesh,
    surface_voxels,
)
from eace_opt.exploration.traversability import floor_map
from eace_opt.exploration.world_builder import boxes_to_mesh, voxelise_boxes
from eace_opt.exploration.world_file import MeshSource, WorldSpec, read_world_file
from eace_opt.exploration.worlds import World, env_name, world_boxes
from eace_opt.mapping.occupancy import FREE, OCCUPIED, OccupancyMap
from eace_opt.robots import SCENARIOS

__all__ = [
    "FLOOR_TOLERANCE_M",
    "build_world",
    "env_spec",
    "load_world",
    "mesh_spec",
    "spec_overrides",
]

_MESH_COLOUR = (0.72, 0.70, 0.66)

FLOOR_TOLERANCE_M = 0.05
"""Without given bounds, geometry lower than this (or one voxel, if coarser) below z = 0 is
dropped; what lies between the map's bottom and that depth stays in the ray-casting mesh."""


def env_spec(env: int | str, resolution: float = 0.1) -> WorldSpec:
    """The world-file description of built-in environment ``env``."""
    name = env_name(env)
    spec = world_boxes(name, resolution)
    return WorldSpec(
        name=name,
        resolution=float(resolution),
        scenario=ENVIRONMENTS[name].scenario,
        bounds_min=tuple(float(v) for v in spec["bounds_min"]),  # type: ignore[arg-type]
        bounds_max=tuple(float(v) for v in spec["bounds_max"]),  # type: ignore[arg-type]
        start_xy=(0.0, 0.0),
        boxes=tuple(spec["boxes"]),
    )


def mesh_spec(path: str | Path, transform: MeshTransform | None = None) -> WorldSpec:
    """A world of one mesh file, closed by a floor slab and bounding walls (``frame``)."""
    p = Path(path)
    return WorldSpec(
        name=p.stem,
        frame=True,
        meshes=(MeshSource(p.name, transform or MeshTransform()),),
        base_dir=p.parent,
    )


def spec_overrides(
    spec: WorldSpec,
    *,
    transform: MeshTransform | None = None,
    crop: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
    start_xy: tuple[float, float] | None = None,
    resolution: float | None = None,
    scenario: str | None = None,
) -> WorldSpec:
    """``spec`` with the command line's geometry options applied (``None`` keeps a field)."""
    changes: dict[str, Any] = {}
    if transform is not None:
        changes["meshes"] = tuple(MeshSource(m.path, transform) for m in spec.meshes)
    if crop is not None:
        changes["crop_min"], changes["crop_max"] = (tuple(crop[0]), tuple(crop[1]))
    if start_xy is not None:
        changes["start_xy"] = tuple(start_xy)
    if resolution is not None:
        changes["resolution"] = float(resolution)
    if scenario is not None:
        if scenario not in SCENARIOS:
            raise InvalidInstanceError(f"unknown scenario {scenario!r}", field="scenario")
        changes["scenario"] = scenario
    return dataclasses.replace(spec, **changes)


def load_world(
    path: str | Path,
    *,
    transform: MeshTransform | None = None,
    crop: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
    start_xy: tuple[float, float] | None = None,
    resolution: float | None = None,
    scenario: str | None = None,
    memory_limit: int | None = None,
) -> World:
    """The world of a world file or a mesh file, with the given options applied.

    ``transform`` replaces the transform of every mesh (for a world file too).
    """
    p = Path(path)
    if p.suffix.lower() == ".json":
        if not p.is_file():
            raise InstanceFormatError("no such world file", path=str(p))
        spec = read_world_file(p)
        where = str(p)
    elif p.suffix.lower() in MESH_SUFFIXES:
        spec = mesh_spec(p)
        where = str(p)
    else:
        known = ", ".join(("json", *(s[1:] for s in MESH_SUFFIXES)))
        raise InstanceFormatError(
            f"unknown world format {p.suffix or '(no suffix)'!r} (a world file .json or a mesh: "
            f"{known})",
            path=str(p),
        )
    spec = spec_overrides(
        spec,
        transform=transform,
        crop=crop,
        start_xy=start_xy,
        resolution=resolution,
        scenario=scenario,
    )
    return build_world(spec, where=where, memory_limit=memory_limit)


def _snap_down(x: NDArray[np.float64], r: float) -> NDArray[np.float64]:
    return np.floor(x / r + 1e-9) * r


def _snap_up(x: NDArray[np.float64], r: float) -> NDArray[np.float64]:
    return np.ceil(x / r - 1e-9) * r


def build_world(
    spec: WorldSpec, *, where: str | None = None, memory_limit: int | None = None
) -> World:
    """The :class:`World` a spec describes (see the module docstring for the steps)."""
    where = where or spec.name
    r = spec.resolution
    crop_lo = None if spec.crop_min is None else np.asarray(spec.crop_min, dtype=np.float64)
    crop_hi = None if spec.crop_max is None else np.asarray(spec.crop_max, dtype=np.float64)
    if spec.bounds_min is not None and spec.bounds_max is not None:
        b_lo = np.asarray(spec.bounds_min, dtype=np.float64)
        b_hi = np.asarray(spec.bounds_max, dtype=np.float64)
        crop_lo = b_lo if crop_lo is None else np.maximum(crop_lo, b_lo)
        crop_hi = b_hi if crop_hi is None else np.minimum(crop_hi, b_hi)
    else:
        # geometry down to 5 cm (or a voxel) below the floor is kept, whatever the resolution:
        # a ground plane a little below z = 0 does not come and go with r (nor the bounds)
        floor = np.array([-np.inf, -np.inf, -max(r, FLOOR_TOLERANCE_M)])
        crop_lo = floor if crop_lo is None else np.maximum(crop_lo, floor)
    parts: list[tuple[NDArray[np.float64], NDArray[np.int64]]] = []
    n_read = 0
    for src, path in zip(spec.meshes, spec.mesh_paths(), strict=True):
        V, T = read_mesh(path, src.transform)
        n_read += len(T)
        if crop_hi is not None:
            T = crop_triangles(V, T, crop_lo, crop_hi)
        else:
            T = crop_triangles(V, T, crop_lo, np.full(3, np.inf))
        if len(T):
            used = np.unique(T)
            remap = np.full(len(V), -1, dtype=np.int64)
            remap[used] = np.arange(len(used))
            parts.append((V[used], remap[T]))
    if spec.meshes and not parts:
        what = "crop box" if spec.crop_min is not None else "bounds (the floor is at z = 0)"
        raise InstanceFormatError(
            f"crop: no triangle of the {n_read} read lies in the {what}", path=where
        )
    if parts:
        offsets = np.cumsum([0] + [len(v) for v, _ in parts])
        V_all = np.concatenate([v for v, _ in parts])
        T_all = np.concatenate([t + o for (_, t), o in zip(parts, offsets, strict=False)])
    else:
        V_all, T_all = np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    # bounds
    if spec.bounds_min is not None and spec.bounds_max is not None:
        lo, hi = np.asarray(spec.bounds_min, float), np.asarray(spec.bounds_max, float)
    else:
        pts = [V_all[np.unique(T_all)]] if len(T_all) else []
        pts += [np.array([b.lo, b.hi]) for b in spec.boxes]
        P = np.concatenate(pts)
        g_lo, g_hi = P.min(axis=0), P.max(axis=0)
        if crop_hi is not None:
            g_hi = np.minimum(g_hi, crop_hi)
        g_lo = np.maximum(g_lo, crop_lo)
        pad = r if spec.frame else 0.0
        lo = np.r_[_snap_down(g_lo[:2] - pad, r), -r]
        sc = SCENARIOS[spec.scenario]
        room = max(sc.uav.min_flight_z_m + 2 * sc.uav.body_half_m, sc.ugv.height_m)
        top = _snap_up(np.array([max(g_hi[2], room)]), r) + r
        hi = np.r_[_snap_up(g_hi[:2] + pad, r), top]
    hint = ""
    if spec.meshes and spec.bounds_min is None:
        ext = " x ".join(f"{v:g}" for v in np.round(hi - lo, 1))
        hint = f" (the world spans {ext} m: crop it to the part to explore?)"
    check_memory(lo, hi, r, memory_limit, where=where, hint=hint)
    template = OccupancyMap(lo, hi, r)
    lo, hi, shape = template.bounds_min, template.bounds_max, template.shape
    boxes = list(spec.boxes) + (frame_boxes(lo, hi, r) if spec.frame else [])
    occupied = voxelise_boxes(boxes, lo, shape, r)
    solid_parts: list[NDArray[np.int64]] = []
    if len(T_all):
        solid_parts = closed_parts(V_all, T_all)
        closed = np.zeros(len(T_all), dtype=bool)
        for tris in solid_parts:
            closed[tris] = True
        occupied |= surface_voxels(V_all, T_all, lo, shape, r, closed)
        occupied |= fill_solids(V_all, T_all, lo, shape, r, solid_parts)
    mesh = _combined_mesh(boxes, V_all, T_all)
    meta: dict[str, Any] = {"scenario": spec.scenario}
    if spec.meshes:
        meta["meshes"] = [m.path for m in spec.meshes]
        meta["mesh_triangles"] = len(T_all)
        meta["closed_parts"] = len(solid_parts)
        meta["closed_part_triangles"] = int(sum(len(p) for p in solid_parts))
    if spec.metadata:
        meta["file_metadata"] = spec.metadata
    start = _start(spec, occupied, lo, hi, r, where)

    def make(at: tuple[float, float]) -> World:
        try:
            return World(
                spec.name,
                boxes,
                lo,
                hi,
                r,
                at,
                mesh=mesh,
                metadata=meta,
                occupied=occupied if spec.meshes else None,
                collision_triangles=V_all[T_all] if spec.meshes else None,
            )
        except InvalidInstanceError as exc:
            raise InstanceFormatError(str(exc), path=where) from None

    world = make(start)
    return world if not spec.meshes else _on_drivable_floor(world, spec, make, where)


def _on_drivable_floor(world: World, spec: WorldSpec, make: Any, where: str) -> World:
    """The world with its start on floor the UGV can drive (traversability map): a given start
    elsewhere is refused, saying why; a derived one moves to the nearest drivable cell."""
    fm = floor_map(world)
    r = fm.resolution
    x, y = (float(v) for v in world.start_xy)
    i, j = (int((v - o) / r) for v, o in zip((x, y), fm.origin_xy, strict=True))
    if fm.traversable[i, j]:
        return world
    if spec.start_xy is not None:
        z = fm.floor_z[i, j]
        if not np.isfinite(z):
            why = "there is no floor under it"
        elif abs(z) > fm.max_step_m:
            why = f"its floor is {abs(z):.2f} m {'above' if z > 0 else 'below'} z = 0"
        elif not fm.supported[i, j]:
            why = "the floor under the UGV's footprint is not level"
        else:
            why = "the UGV's body does not fit there"
        raise InstanceFormatError(
            f"start: ({x:g}, {y:g}) is not floor the UGV can drive ({why}; step limit "
            f"{fm.max_step_m:g} m, slope {fm.max_slope_deg:g}°)",
            path=where,
        )
    cells = np.argwhere(fm.traversable)
    if len(cells) == 0:
        raise InstanceFormatError("start: no floor anywhere that the UGV can drive", path=where)
    xy = np.asarray(fm.origin_xy) + (cells + 0.5) * r
    centre = (world.bounds_min[:2] + world.bounds_max[:2]) / 2
    best = xy[int(np.argmin(np.linalg.norm(xy - centre, axis=1)))]
    return make((round(float(best[0]), 6), round(float(best[1]), 6)))


def _combined_mesh(boxes: list[Any], V: NDArray[np.float64], T: NDArray[np.int64]) -> Any:
    """The boxes' mesh with the model's triangles appended (what the sensors ray cast)."""
    import open3d as o3d

    mesh = boxes_to_mesh(boxes)
    if len(T) == 0:
        return mesh
    V0 = np.asarray(mesh.vertices).reshape(-1, 3)
    T0 = np.asarray(mesh.triangles).reshape(-1, 3)
    C0 = np.asarray(mesh.vertex_colors).reshape(-1, 3)
    out = o3d.geometry.TriangleMesh()
    out.vertices = o3d.utility.Vector3dVector(np.concatenate([V0, V]))
    out.triangles = o3d.utility.Vector3iVector(np.concatenate([T0, T + len(V0)]).astype(np.int32))
    out.vertex_colors = o3d.utility.Vector3dVector(
        np.concatenate([C0, np.tile(_MESH_COLOUR, (len(V), 1))])
    )
    out.compute_triangle_normals()
    return out


def _start(
    spec: WorldSpec,
    occupied: NDArray[np.bool_],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    r: float,
    where: str,
) -> tuple[float, float]:
    """The checked start: inside the bounds, on the floor, the UGV's body free there."""
    ugv = SCENARIOS[spec.scenario].ugv
    truth = OccupancyMap(lo, hi, r)
    truth.grid = np.where(occupied, OCCUPIED, FREE).astype(np.int8)
    f, h = ugv.footprint_half_m, ugv.height_m
    half = np.array([f, f, h / 2])
    body = f"the UGV's {2 * f:g} x {2 * f:g} x {h:g} m body"
    if spec.start_xy is not None:
        x, y = (float(v) for v in spec.start_xy)
        if not (lo[0] < x < hi[0] and lo[1] < y < hi[1]):
            raise InstanceFormatError(
                f"start: ({x:g}, {y:g}) is outside the bounds x [{lo[0]:g}, {hi[0]:g}], "
                f"y [{lo[1]:g}, {hi[1]:g}]",
                path=where,
            )
        i, j = (int(v) for v in truth.world_to_index([x, y, 0.5 * r])[:2])
        if not occupied[i, j, 0]:
            raise InstanceFormatError(f"start: no floor under ({x:g}, {y:g})", path=where)
        if not truth.boxes_are_free(np.array([x, y, h / 2]), half):
            raise InstanceFormatError(
                f"start: ({x:g}, {y:g}) is inside an obstacle ({body} does not fit there)",
                path=where,
            )
        return x, y
    nx, ny = occupied.shape[:2]
    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    cand = np.column_stack([ii.ravel(), jj.ravel()])
    cand = cand[occupied[cand[:, 0], cand[:, 1], 0]]
    xy = lo[:2] + (cand + 0.5) * r
    centre = (lo[:2] + hi[:2]) / 2
    xy = xy[np.argsort(np.linalg.norm(xy - centre, axis=1), kind="stable")]
    for s in range(0, len(xy), 4096):
        chunk = xy[s : s + 4096]
        c = np.column_stack([chunk, np.full(len(chunk), h / 2)])
        ok = np.flatnonzero(np.asarray(truth.boxes_are_free(c, half)))
        if len(ok):
            x, y = chunk[ok[0]]
            return round(float(x), 6), round(float(y), 6)
    raise InstanceFormatError(f"start: no place on the floor where {body} fits", path=where)
