"""``eace solvers``: list the registered solvers with their kind and options."""

from __future__ import annotations

import argparse
import json

from rich.table import Table

from eace_opt.cli import EXIT_OK
from eace_opt.cli._common import console
from eace_opt.formulations.separation import prepare_separation
from eace_opt.solvers.grasp import warm_up
from eace_opt.solvers.registry import available_solvers
from eace_opt.solvers.team_grasp import warm_up_team

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``eace solvers``."""
    p = subparsers.add_parser("solvers", help="list the registered solvers")
    p.add_argument("--format", choices=("table", "json"), default="table", help="stdout format")
    p.add_argument(
        "--compile",
        action="store_true",
        help="compile the numba kernels (heuristics, GSEC separation) into their on-disk cache "
        "and say how long it took (make setup runs it, so a first solve does not pay for it)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the registry (or, with ``--compile``, build the numba kernel cache)."""
    if args.compile:
        seconds = warm_up() + prepare_separation() + warm_up_team()
        print(f"numba kernels compiled and cached in {seconds:.1f} s")
        return EXIT_OK
    solvers = available_solvers()
    if args.format == "json":
        for info in solvers.values():
            row = {
                "name": info.name,
                "exact": info.exact,
                "options": list(info.options),
                "description": info.description,
            }
            print(json.dumps(row))
        return EXIT_OK
    table = Table(show_edge=False, header_style="bold")
    for col in ("solver", "kind", "options", "description"):
        table.add_column(col, no_wrap=col == "solver")
    for info in solvers.values():
        kind = "exact" if info.exact else "heuristic"
        table.add_row(info.name, kind, ", ".join(info.options) or "-", info.description)
    console().print(table)
    return EXIT_OK
