"""``eace compare`` on coupled instance files: the table on screen and the optional files.

The comparison itself is :func:`eace_opt.coupled.compare.compare_coupled`; this module only
prints it (:func:`coupled_table`) and writes ``compare-coupled.csv`` / ``.json``
(:func:`write_comparison`).
"""

from __future__ import annotations

import argparse
import csv
import json
from collections.abc import Sequence
from pathlib import Path

from rich.table import Table

from eace_opt.atomic import atomic_open, atomic_write_text
from eace_opt.cli import EXIT_FAILED, EXIT_OK
from eace_opt.cli._common import console
from eace_opt.coupled.compare import CoupledComparison, compare_coupled, methods_from_solvers
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.errors import OutputExistsError

__all__ = ["OUTPUT_FILES", "coupled_table", "run", "write_comparison"]

OUTPUT_FILES = ("compare-coupled.csv", "compare-coupled.json")
"""The files ``--output`` receives for coupled instances."""


def coupled_table(cmp: CoupledComparison) -> Table:
    """A rich Table: instance, optimum (``*`` = not proven), per method objective/loss/seconds."""
    table = Table(title="coupled methods (loss vs the joint optimum)")
    table.add_column("instance")
    table.add_column("optimum", justify="right")
    for m in cmp.methods:
        table.add_column(f"{m} obj", justify="right")
        table.add_column("loss %", justify="right")
        table.add_column("s", justify="right")
    for row in cmp.rows():
        cells = [row["instance"], f"{row['optimum']:g}{'' if row['proven'] else '*'}"]
        for m in cmp.methods:
            obj, loss, sec = row[f"{m}:objective"], row[f"{m}:loss_pct"], row[f"{m}:seconds"]
            cells += [
                "-" if obj is None else f"{obj:g}",
                "-" if loss is None else f"{loss:.2f}",
                "-" if sec is None else f"{sec:.3f}",
            ]
        table.add_row(*cells)
    return table


def write_comparison(cmp: CoupledComparison, folder: Path, *, force: bool = False) -> list[Path]:
    """``compare-coupled.csv`` (one row per instance) and ``compare-coupled.json`` (every run)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / name for name in OUTPUT_FILES]
    for p in paths:
        if p.exists() and not force:
            raise OutputExistsError(p)
    rows = cmp.rows()
    with atomic_open(paths[0], "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    runs = [
        {
            "instance": r.instance,
            "method": r.method,
            "seed": r.seed,
            "valid": r.valid,
            **r.result.to_dict(),
        }
        for r in cmp.records
    ]
    atomic_write_text(paths[1], json.dumps({"rows": rows, "runs": runs}, indent=1) + "\n")
    return paths


def run(args: argparse.Namespace, instances: Sequence[CoupledInstance]) -> int:
    """``eace compare`` on coupled files: table, optional ``--output`` files; 1 if invalid."""
    out = console()
    methods = methods_from_solvers(getattr(args, "solvers", None))
    cmp = compare_coupled(
        instances,
        methods,
        time_limit=getattr(args, "time_limit", None),
        seeds=max(1, int(getattr(args, "seeds", 1) or 1)),
    )
    out.print(coupled_table(cmp))
    folder = getattr(args, "output", None)
    if folder is not None:
        for p in write_comparison(cmp, Path(folder), force=bool(getattr(args, "force", False))):
            out.print(f"wrote {p}")
    return EXIT_FAILED if any(not r.valid for r in cmp.records) else EXIT_OK
