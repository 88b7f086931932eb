"""``eace world export|info|check``: world files and mesh worlds.

* ``eace world export ENV -o FILE.json`` writes a built-in world as a world file
  (``docs/world-format.md``);
* ``eace world info FILE`` loads a world file or a mesh and prints what was loaded: bounds,
  triangles, voxel counts, free and occupied volume, start, memory estimate (``--json`` for
  scripts);
* ``eace world check FILE`` loads it and exits 0 when it is usable, 2 (one line naming the
  file and the field) when it is not;
* ``eace world view FILE`` draws it before any mission: a top-view PNG (``-o``, default
  ``STEM-topview.png`` here) of the occupied voxels by height, the bounds and the start, and
  with ``--html`` the offline 3-D page; ``eace world info --png OUT`` writes the same PNG.

The geometry options (:func:`add_world_arguments`: ``--up``, ``--scale``, ``--translate``,
``--crop``, ``--start``, ``--resolution``, ``--scenario``, ``--max-memory-gb``) are the same
here and for ``eace explore --world``, and go to the same loader
(:func:`eace_opt.exploration.world_loader.load_world`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from eace_opt.cli import EXIT_OK, CLIError
from eace_opt.cli._common import positive_float

__all__ = [
    "GEOMETRY_OPTIONS",
    "add_parser",
    "add_world_arguments",
    "run",
    "world_from_args",
    "world_summary",
]


GEOMETRY_OPTIONS = (
    "up",
    "scale",
    "translate",
    "crop",
    "start",
    "resolution",
    "scenario",
    "max_memory_gb",
)
"""Destinations of the options :func:`add_world_arguments` adds."""


def _numbers(n: int, what: str) -> Any:
    def parse(text: str) -> tuple[float, ...]:
        parts = [s.strip() for s in text.split(",")]
        try:
            values = tuple(float(s) for s in parts)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{what}: expected {n} numbers, got {text!r}"
            ) from None
        if len(values) != n or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"{what}: expected {n} finite numbers, got {text!r}")
        return values

    return parse


def _crop(text: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    v = _numbers(6, "--crop xmin,ymin,zmin,xmax,ymax,zmax")(text)
    lo, hi = v[:3], v[3:]
    if not all(b > a for a, b in zip(lo, hi, strict=True)):
        raise argparse.ArgumentTypeError(f"--crop: each max must exceed its min, got {text!r}")
    return lo, hi


def add_world_arguments(p: argparse.ArgumentParser) -> None:
    """The geometry options of a world file or mesh path (shared by every ``--world`` command)."""
    g = p.add_argument_group("world geometry (a mesh path, or overriding a world file)")
    g.add_argument("--up", choices=("z", "y"), default=None, help="the model's up axis")
    g.add_argument("--scale", type=positive_float, default=None, help="metres per model unit")
    g.add_argument(
        "--translate", type=_numbers(3, "--translate x,y,z"), default=None, metavar="X,Y,Z",
        help="shift after scaling and turning (m); the floor belongs at z = 0",
    )  # fmt: skip
    g.add_argument(
        "--crop", type=_crop, default=None, metavar="XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
        help="drop geometry outside this box (m, after the transform); write --crop=-5,... "
        "when xmin is negative",
    )  # fmt: skip
    g.add_argument(
        "--start", type=_numbers(2, "--start x,y"), default=None, metavar="X,Y",
        help="start of both robots (default: the free place nearest the centre where the UGV "
        "fits); write --start=-1,2 when x is negative",
    )  # fmt: skip
    g.add_argument(
        "--resolution", type=positive_float, default=None, help="voxel size in m (default 0.1)"
    )
    from eace_opt.robots import SCENARIOS

    g.add_argument(
        "--scenario", choices=tuple(SCENARIOS), default=None,
        help="robot parameters (default: the world file's, else simulation)",
    )  # fmt: skip
    g.add_argument(
        "--max-memory-gb", type=positive_float, default=None,
        help="refuse worlds whose grids need more (default: half the available memory)",
    )  # fmt: skip


def world_from_args(path: Path, args: argparse.Namespace) -> Any:
    """Load the world at ``path`` with the geometry options of ``args``."""
    from eace_opt.exploration.mesh_world import MeshTransform
    from eace_opt.exploration.world_loader import load_world

    transform = None
    if args.up is not None or args.scale is not None or args.translate is not None:
        transform = MeshTransform(
            scale=args.scale if args.scale is not None else 1.0,
            up=args.up or "z",
            translation=args.translate or (0.0, 0.0, 0.0),
        )
    limit = None if args.max_memory_gb is None else int(args.max_memory_gb * 2**30)
    return load_world(
        path,
        transform=transform,
        crop=args.crop,
        start_xy=args.start,
        resolution=args.resolution,
        scenario=args.scenario,
        memory_limit=limit,
    )


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``eace world`` and its subcommands."""
    p = subparsers.add_parser(
        "world", help="world files and mesh worlds: export, info, check, view"
    )
    sub = p.add_subparsers(dest="world_command", metavar="SUBCOMMAND", required=True)
    ex = sub.add_parser("export", help="write a built-in world as a world file")
    from eace_opt.exploration.layouts import ENVIRONMENTS

    ex.add_argument("env", choices=("1", "2", "3", *ENVIRONMENTS), help="built-in world")
    ex.add_argument("-o", "--out", type=Path, required=True, metavar="FILE.json")
    ex.add_argument(
        "--resolution", type=positive_float, default=0.1, help="voxel size (default 0.1)"
    )
    ex.add_argument("--force", action="store_true", help="overwrite an existing file")
    ex.set_defaults(func=run)
    for name, text in (
        ("info", "load a world file or mesh and print what was loaded"),
        ("check", "load a world file or mesh: exit 0 if usable, 2 (one line) if not"),
        ("view", "draw a world file or mesh: top-view PNG, optionally the 3-D page"),
    ):
        q = sub.add_parser(name, help=text)
        q.add_argument("file", type=Path, metavar="FILE", help="world file (.json) or mesh")
        add_world_arguments(q)
        if name == "view":
            q.add_argument(
                "-o", "--out", type=Path, default=None, metavar="OUT.png",
                help="top view to write (default: STEM-topview.png in the current folder)",
            )  # fmt: skip
            q.add_argument(
                "--html", type=Path, default=None, metavar="OUT.html",
                help="also write the offline 3-D viewer of the world",
            )  # fmt: skip
            q.add_argument("--force", action="store_true", help="overwrite existing files")
        else:
            q.add_argument("--json", action="store_true", help="print the figures as JSON")
        if name == "info":
            q.add_argument(
                "--png", type=Path, default=None, metavar="OUT.png",
                help="also write the top view (as 'eace world view')",
            )  # fmt: skip
            q.add_argument("--force", action="store_true", help="overwrite an existing --png")
        q.set_defaults(func=run)


def world_summary(world: Any, *, explorable: bool = False, progress: Any = None) -> dict[str, Any]:
    """Figures of a loaded world; with ``explorable``, also its explorable set (computed, or
    read from the cache) and the shares only one robot observes."""
    import numpy as np

    from eace_opt.exploration.mesh_world import BYTES_PER_VOXEL
    from eace_opt.exploration.traversability import floor_map

    r = float(world.resolution)
    occ = world.occupied
    n = int(occ.size)
    n_occ = int(occ.sum())
    scenario = world.scenario
    ugv, uav = scenario.ugv, scenario.uav
    zc = world.bounds_min[2] + (np.arange(occ.shape[2]) + 0.5) * r
    band = (zc >= uav.min_flight_z_m) & (zc <= min(uav.max_flight_z_m, world.bounds_max[2]))
    floor = floor_map(world, ugv)
    areas = floor.summary()
    out = {
        "name": world.name,
        "scenario": scenario.name,
        "meshes": list(world.metadata.get("meshes", [])),
        "mesh_triangles": int(world.metadata.get("mesh_triangles", 0)),
        "raycast_triangles": len(world.mesh.triangles),
        "closed_parts": int(world.metadata.get("closed_parts", 0)),
        "closed_part_triangles": int(world.metadata.get("closed_part_triangles", 0)),
        "boxes": len(world.boxes),
        "resolution_m": r,
        "bounds_min": [round(float(v), 6) for v in world.bounds_min],
        "bounds_max": [round(float(v), 6) for v in world.bounds_max],
        "extent_m": [round(float(v), 6) for v in world.bounds_max - world.bounds_min],
        "grid": [int(v) for v in world.shape],
        "voxels": n,
        "occupied_voxels": n_occ,
        "free_voxels": n - n_occ,
        "occupied_m3": round(n_occ * r**3, 3),
        "free_m3": round((n - n_occ) * r**3, 3),
        "floor": {**areas, "max_step_m": floor.max_step_m, "max_slope_deg": floor.max_slope_deg},
        "ugv_reachable_floor_m2": areas["reachable_m2"],
        "uav_band_free_m3": round(float((~occ[:, :, band]).sum()) * r**3, 3),
        "start_xy": [float(v) for v in world.start_xy],
        "memory_estimate_bytes": n * BYTES_PER_VOXEL,
    }
    if explorable:
        seen = world.compute_explorable(progress=progress)
        parts = world.explorable_parts
        n_seen = int(seen.sum())
        out["explorable_voxels"] = n_seen
        out["explorable_m3"] = round(n_seen * r**3, 3)
        if parts is not None and n_seen:
            out["only_uav_share"] = round(float(parts.only_air.sum()) / n_seen, 6)
            out["only_ugv_share"] = round(float(parts.only_ground.sum()) / n_seen, 6)
    return out


def _summary_with_progress(world: Any, *, explorable: bool) -> dict[str, Any]:
    """:func:`world_summary`, with a progress bar while the explorable set is computed."""
    if not explorable:
        return world_summary(world)
    from eace_opt.cli._common import explorable_progress

    with explorable_progress() as progress:
        return world_summary(world, explorable=True, progress=progress)


def _print_summary(path: Path, s: dict[str, Any]) -> None:
    from rich.markup import escape

    from eace_opt.cli._common import console

    con = console()
    b0, b1 = s["bounds_min"], s["bounds_max"]
    f = s["floor"]
    lines = [
        f"[bold]{escape(s['name'])}[/] ({escape(str(path))}), scenario {s['scenario']}",
        f"  meshes      {escape(', '.join(s['meshes']) or '—')}: {s['mesh_triangles']:,} "
        f"triangles kept, {s['raycast_triangles']:,} ray-cast (with {s['boxes']} boxes)",
        f"  solids      {s['closed_parts']:,} closed parts ({s['closed_part_triangles']:,} "
        "triangles) filled inside; the rest is surface only",
        f"  bounds      x [{b0[0]:g}, {b1[0]:g}]  y [{b0[1]:g}, {b1[1]:g}]  "
        f"z [{b0[2]:g}, {b1[2]:g}] m ({' x '.join(f'{v:g}' for v in s['extent_m'])} m)",
        f"  grid        {' x '.join(str(v) for v in s['grid'])} = {s['voxels']:,} voxels "
        f"of {s['resolution_m']:g} m (about {s['memory_estimate_bytes'] / 2**20:,.0f} MiB "
        "for a mission)",
        f"  occupied    {s['occupied_voxels']:,} voxels, {s['occupied_m3']:,.2f} m³",
        f"  free        {s['free_voxels']:,} voxels, {s['free_m3']:,.2f} m³",
        f"  floor       {f['floor_m2']:,.2f} m², {f['supported_m2']:,.2f} m² level under the "
        f"footprint (within {f['max_step_m']:g} m of z = 0, {f['max_slope_deg']:g}°)",
        f"  UGV         its body fits on {f['traversable_m2']:,.2f} m² of it, "
        f"{f['reachable_m2']:,.2f} m² connected to the start",
        f"  UAV band    {s['uav_band_free_m3']:,.2f} m³ free between its flight heights",
    ]
    if "explorable_m3" in s:
        share = ""
        if "only_uav_share" in s:
            share = (
                f": only the UAV observes {100 * s['only_uav_share']:.1f} %, only the UGV "
                f"{100 * s['only_ugv_share']:.1f} %"
            )
        lines.append(
            f"  explorable  {s['explorable_voxels']:,} voxels, {s['explorable_m3']:,.2f} m³" + share
        )
    lines.append(f"  start       ({s['start_xy'][0]:g}, {s['start_xy'][1]:g})")
    for line in lines:
        con.print(line, highlight=False)


def run(args: argparse.Namespace) -> int:
    """Export, describe or check a world."""
    if args.world_command == "export":
        from eace_opt.exploration.world_file import write_world_file
        from eace_opt.exploration.world_loader import env_spec

        path = write_world_file(env_spec(args.env, args.resolution), args.out, force=args.force)
        print(f"wrote {path}")
        return EXIT_OK
    if args.world_command not in ("info", "check", "view"):
        raise CLIError(f"unknown world subcommand {args.world_command!r}")
    if args.world_command == "view":
        return _view(args)
    png = getattr(args, "png", None)
    if png is not None:
        _check_outputs([png], args.force)
    world = world_from_args(args.file, args)
    if png is not None:
        from eace_opt.plotting.world_view import write_world_topview

        write_world_topview(world, png, force=args.force)
    summary = _summary_with_progress(world, explorable=args.world_command == "info")
    if args.json:
        json.dump(summary, sys.stdout, indent=1)
        sys.stdout.write("\n")
    elif args.world_command == "info":
        _print_summary(args.file, summary)
    else:
        print(
            f"{args.file}: ok ({' x '.join(str(v) for v in summary['grid'])} voxels, "
            f"{summary['mesh_triangles']:,} mesh triangles, start "
            f"({summary['start_xy'][0]:g}, {summary['start_xy'][1]:g}))"
        )
    return EXIT_OK


def _check_outputs(paths: list[Path], force: bool) -> None:
    """Refuse (before loading) outputs that exist without ``force`` or that name the input."""
    from eace_opt.atomic import check_writable

    for p in paths:
        check_writable(p, force=force)


def _view(args: argparse.Namespace) -> int:
    from eace_opt.plotting.world_view import write_world_topview, write_world_viewer

    png = args.out if args.out is not None else Path(f"{args.file.stem}-topview.png")
    outputs = [png] + ([args.html] if args.html is not None else [])
    for p in outputs:
        if p.resolve() == args.file.resolve():
            raise CLIError(f"{p}: is the world being viewed; choose another output file")
    _check_outputs(outputs, args.force)
    world = world_from_args(args.file, args)
    print(f"top view {write_world_topview(world, png, force=args.force)}")
    if args.html is not None:
        print(f"viewer {write_world_viewer(world, args.html, force=args.force)}")
    return EXIT_OK
