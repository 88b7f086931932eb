"""``eace view RUN_DIR``: write the interactive 3-D viewer of one ``eace explore`` run.

One self-contained HTML file (plotly.js embedded, opens offline) with the final occupancy map
(at most 60,000 points), both roadmap layers and the rendezvous edges, each tour's paths with
its release and collect pairs, a slider over tours and the explored share over time.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from eace_opt.cli import EXIT_OK
from eace_opt.plotting.viewer import write_viewer

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``eace view``."""
    p = subparsers.add_parser(
        "view",
        help="write the interactive 3-D viewer (one offline HTML file) of an explore run",
        description=(
            "Write one self-contained HTML page (no network needed) showing the final "
            "occupancy map as a point cloud of at most 60,000 occupied voxels coloured by "
            "height (larger maps are merged on a coarser grid), the UAV and UGV roadmaps and "
            "rendezvous edges, every tour's paths with release and collect pairs, a slider "
            "over tours and the explored share over time."
        ),
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="output folder of 'eace explore'")
    p.add_argument(
        "-o",
        "--out",
        type=Path,
        default=None,
        metavar="FILE.html",
        help="page to write (default: RUN_DIR/viewer.html)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing page")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build the page and print where it went."""
    path = write_viewer(args.run_dir, args.out, force=args.force)
    print(f"viewer {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return EXIT_OK
