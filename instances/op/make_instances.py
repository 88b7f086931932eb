"""Generate the bundled OP instances and record their proven optima in ``optima.csv``.

Run from the repository root::

    .venv/bin/python instances/op/make_instances.py [--force] [--time-limit S]

Each instance is written in the format its kind suits (OPLib for integer-distance tours,
the classic text format for Euclidean paths, eace JSON otherwise), read back from the file,
solved with the strongest exact solver registered (``milp-gsec``, else ``milp-mtz``),
checked by the validator and, when small, cross-checked with ``milp-mtz``. Only proven
optima are recorded: the script stops with an error if a solve ends without a proof.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path
from typing import Any

from eace_opt.generate import generate, generate_roadmap
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance, write_instance
from eace_opt.result import Status
from eace_opt.solvers.registry import available_solvers, solve
from eace_opt.validation import validate

HERE = Path(__file__).resolve().parent

SPECS: tuple[tuple[str, dict[str, Any], str], ...] = (
    (
        "uniform-gen2-n20-tour",
        {"n": 20, "scores": "gen2", "distance": "EUC_2D", "seed": 1},
        ".oplib",
    ),
    (
        "clustered-gen3-n25-tour",
        {"n": 25, "layout": "clustered", "scores": "gen3", "distance": "EUC_2D", "seed": 2},
        ".oplib",
    ),
    (
        "uniform-gen1-n30-tour",
        {"n": 30, "scores": "gen1", "distance": "EUC_2D", "seed": 3},
        ".oplib",
    ),
    ("uniform-random-n15-path", {"n": 15, "scores": "random", "closed": False, "seed": 4}, ".txt"),
    (
        "clustered-gen2-n25-path",
        {"n": 25, "layout": "clustered", "scores": "gen2", "closed": False, "seed": 5},
        ".txt",
    ),
    (
        "uniform-gen3-n40-path",
        {"n": 40, "scores": "gen3", "closed": False, "budget_fraction": 0.4, "seed": 6},
        ".json",
    ),
    (
        "clustered-random-n35-tour",
        {"n": 35, "layout": "clustered", "scores": "random", "budget_fraction": 0.4, "seed": 7},
        ".json",
    ),
    ("roadmap-n40-path", {"roadmap": True, "n": 40, "seed": 8}, ".json"),
)
"""(name, generator arguments, file suffix) of every bundled instance."""

CROSS_CHECK_MAX_N = 20
"""Instances with at most this many (closure) nodes are also solved with ``milp-mtz``."""


def build(name: str, kwargs: dict[str, Any]) -> OPInstance:
    """The instance of one spec."""
    args = dict(kwargs)
    if args.pop("roadmap", False):
        return generate_roadmap(args.pop("n"), name=name, **args)
    return generate(args.pop("n"), name=name, **args)


def main(argv: list[str] | None = None) -> int:
    """Write every instance and ``optima.csv``; exit 1 if an optimum is not proven."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="overwrite existing files")
    parser.add_argument("--time-limit", type=float, default=600.0, help="seconds per solve")
    args = parser.parse_args(argv)
    solver = "milp-gsec" if "milp-gsec" in available_solvers() else "milp-mtz"
    rows = []
    for name, kwargs, suffix in SPECS:
        path = HERE / f"{name}{suffix}"
        write_instance(build(name, kwargs), path, force=args.force)
        inst = read_instance(path)
        assert isinstance(inst, OPInstance)
        t0 = time.perf_counter()
        res = solve(inst, solver, time_limit=args.time_limit, seed=0)
        wall = time.perf_counter() - t0
        report = validate(inst, res)
        if res.status is not Status.OPTIMAL or not report.ok:
            print(f"{name}: {res.status}, {report}", file=sys.stderr)
            return 1
        check = ""
        if inst.num_nodes <= CROSS_CHECK_MAX_N and solver != "milp-mtz":
            mtz = solve(inst, "milp-mtz", time_limit=args.time_limit)
            if mtz.status is not Status.OPTIMAL or mtz.objective != res.objective:
                msg = f"{name}: milp-mtz disagrees ({mtz.status}, {mtz.objective})"
                print(msg, file=sys.stderr)
                return 1
            check = "milp-mtz"
        rows.append(
            {
                "file": path.name,
                "name": inst.name,
                "n_nodes": inst.num_nodes,
                "closed": inst.is_tour,
                "budget": inst.budget,
                "optimum": res.objective,
                "length": round(res.length, 6),
                "solver": res.solver,
                "runtime_s": round(wall, 2),
                "cross_check": check,
                "route": "-".join(map(str, res.route)),
            }
        )
        print(f"{name:28s} n={inst.num_nodes:3d} optimum {res.objective:g} ({wall:.1f} s)")
    out = HERE / "optima.csv"
    if out.exists() and not args.force:
        print(f"{out.name}: exists (use --force)", file=sys.stderr)
        return 1
    with out.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
