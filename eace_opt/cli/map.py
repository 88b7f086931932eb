"""``eace map export RUN -o FILE``: the explored map of a finished run in other tools' formats.

``RUN`` is an ``eace explore`` output folder (its ``map.npz``) or a ``map.npz`` itself.
``FILE`` ends in ``.ply`` (occupied voxel centres as a point cloud: Open3D, CloudCompare,
MeshLab) or ``.bt`` (an OctoMap tree: octovis, RViz), or ``--format`` names the format.
An existing ``FILE`` is kept unless ``--force``; the file is written atomically.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from eace_opt.cli import EXIT_OK, CLIError

if TYPE_CHECKING:
    from eace_opt.mapping.occupancy import OccupancyMap

__all__ = ["MAP_FILE", "add_parser", "read_run_map", "run"]

MAP_FILE = "map.npz"
"""The final occupancy map in a run folder."""


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``eace map`` and ``eace map export``."""
    from eace_opt.mapping.map_export import MAP_FORMATS

    p = subparsers.add_parser("map", help="explored maps of finished runs: export")
    sub = p.add_subparsers(dest="map_command", metavar="SUBCOMMAND", required=True)
    ex = sub.add_parser(
        "export",
        help="write a run's final map as a PLY point cloud or an OctoMap .bt file",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
    )
    ex.add_argument("run", type=Path, metavar="RUN", help="'eace explore' output folder or map.npz")
    ex.add_argument("-o", "--out", type=Path, required=True, metavar="FILE", help=".ply or .bt")
    ex.add_argument(
        "--format", choices=MAP_FORMATS, default=None, help="format (default: FILE's suffix)"
    )
    ex.add_argument("--force", action="store_true", help="overwrite an existing FILE")
    ex.set_defaults(func=run)


def read_run_map(run: Path) -> OccupancyMap:
    """The occupancy map of a run folder or of a ``map.npz`` file."""
    from eace_opt.errors import InstanceFormatError
    from eace_opt.mapping.occupancy import OccupancyMap

    path = run / MAP_FILE if run.is_dir() else run
    if not path.is_file():
        what = "missing (RUN must be a folder written by 'eace explore' or its map.npz)"
        raise InstanceFormatError(what, path=str(path))
    return OccupancyMap.load(path)


def run(args: argparse.Namespace) -> int:
    """Export the map and print where it went."""
    from eace_opt.atomic import check_writable
    from eace_opt.mapping.map_export import export_map

    if args.map_command != "export":
        raise CLIError(f"unknown map subcommand {args.map_command!r}")
    occ = read_run_map(args.run)
    if args.out.resolve() == args.run.resolve() or args.out.suffix == ".npz":
        raise CLIError(f"{args.out}: the export must not replace the run's map; write .ply or .bt")
    check_writable(args.out, force=args.force)
    path = export_map(occ, args.out, args.format, force=args.force)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return EXIT_OK
