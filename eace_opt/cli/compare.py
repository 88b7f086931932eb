"""``eace compare INSTANCE... --solvers milp-gsec,grasp``: exact against heuristic solvers.

Runs every solver on every instance (heuristics once per seed), validates every route and
prints a table: instance, n, best known (``best_known.csv`` of the benchmark folder, or
``--reference CSV``), and per solver the median and best objective, the gap to the best known
value, the gap to the certified bound (exact bound or LP relaxation) and seconds; then a
summary row per solver. ``--output DIR`` writes ``compare.csv``, ``compare.json`` and
``compare.png`` (gap and time against n). ``--executor`` / ``--scheduler`` send the runs to a
Dask cluster; a run that fails is named and the rest are kept (exit code 1). The logic lives
in :mod:`eace_opt.compare`.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import Any

from rich.progress import Progress
from rich.table import Table

from eace_opt.atomic import atomic_call
from eace_opt.cli import EXIT_FAILED, EXIT_OK, CLIError, compare_coupled
from eace_opt.cli._common import (
    check_output_dir,
    clamp_jobs,
    console,
    parse_assignments,
    positive_int,
    seconds,
)
from eace_opt.cli._executor import add_executor_arguments, executor_from_args
from eace_opt.compare import Comparison, Reference, compare, load_reference_csv, reference_for
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.errors import EaceError, InstanceFormatError
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir, load_best_known
from eace_opt.solvers.registry import available_solvers, check_arguments

__all__ = ["add_parser", "print_comparison", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``eace compare``."""
    p = subparsers.add_parser(
        "compare",
        help="compare solvers (exact vs heuristic) on instance files",
        description="Run several solvers on instance files and compare them against best "
        "known values and certified bounds.",
    )
    p.add_argument("instances", nargs="+", metavar="INSTANCE", help="OP instance files")
    p.add_argument(
        "--solvers", default="milp-gsec,grasp", help="comma-separated registered solvers"
    )
    p.add_argument("--time-limit", type=seconds, default=None, metavar="S", help="seconds per run")
    p.add_argument("--seeds", type=positive_int, default=1, metavar="K", help="seeds per heuristic")
    p.add_argument(
        "--jobs", type=positive_int, default=1, metavar="N", help="worker processes (capped)"
    )
    add_executor_arguments(p)
    p.add_argument("--output", type=Path, default=None, metavar="DIR", help="output folder")
    p.add_argument("--reference", type=Path, default=None, metavar="CSV", help="best known values")
    p.add_argument("--backend", default=None, help="MILP backend of the exact solvers")
    p.add_argument(
        "--set",
        action="append",
        metavar="SOLVER.KEY=VALUE",
        help="option of one solver, repeatable (e.g. --set grasp.iterations=100)",
    )
    p.add_argument("--no-lp-bound", action="store_true", help="skip the LP relaxation bounds")
    p.add_argument("--force", action="store_true", help="overwrite files in --output")
    p.set_defaults(func=run)


def _solver_options(args: argparse.Namespace, solvers: list[str]) -> dict[str, dict[str, Any]]:
    infos = available_solvers()
    out: dict[str, dict[str, Any]] = {s: {} for s in solvers}
    for key, value in parse_assignments(args.set).items():
        solver, sep, option = key.partition(".")
        if not sep or solver not in out:
            raise CLIError(
                f"--set: expected SOLVER.KEY=VALUE with SOLVER in --solvers, got {key!r}"
            )
        if option not in infos[solver].options:
            known = ", ".join(infos[solver].options) or "none"
            raise CLIError(f"solver {solver!r} has no option {option!r} (its options: {known})")
        out[solver][option] = value
    if args.backend is not None:
        for s in solvers:
            if "backend" in infos[s].options:
                out[s]["backend"] = args.backend
    for s in solvers:
        try:
            check_arguments(infos[s], time_limit=args.time_limit, options=out[s])
        except EaceError as exc:
            raise CLIError(f"--set: {exc}") from None
    return out


def _fmt(x: float | None, spec: str = ".2f") -> str:
    return "-" if x is None else format(x, spec)


def print_comparison(result: Comparison) -> None:
    """The comparison table (one row per instance and solver) and a summary row per solver."""
    table = Table(title="solver comparison")
    table.add_column("instance", overflow="fold")
    for col in ("n", "best known", "bound", "solver", "median", "best"):
        table.add_column(col, justify="left" if col == "solver" else "right")
    for col in ("gap BK %", "gap bound %", "s", "runs"):
        table.add_column(col, justify="right")
    for i in result.instances:
        first = True
        for s in result.solvers:
            x = i.solvers.get(s)
            if x is None:
                continue
            head = (
                [i.instance, str(i.n), _fmt(i.best_known, "g"), _fmt(i.bound, ".6g")]
                if first
                else ["", "", "", ""]
            )
            first = False
            table.add_row(
                *head,
                s + ("" if x.valid else " (INVALID)"),
                f"{x.median:g}",
                f"{x.best:g}",
                _fmt(x.gap_best_known),
                _fmt(x.gap_bound),
                f"{x.seconds:.2f}",
                str(x.runs),
            )
        table.add_section()
    for s, t in result.solver_totals().items():
        table.add_row(
            "summary",
            str(t["instances"]),
            f"{t['reaches_best_known']}/{t['with_best_known']} at BK",
            f"{t['optimal']} optimal",
            s,
            "",
            f"{t['invalid_runs']} invalid",
            _fmt(t["mean_gap_best_known"]),
            _fmt(t["mean_gap_bound"]),
            f"{t['mean_seconds']:.2f}",
            "",
        )
    console().print(table)


OUTPUT_FILES = ("compare.csv", "compare.json", "compare.png")
"""The files ``--output`` receives."""


def _check_outputs(out: Path, force: bool, names: tuple[str, ...] = OUTPUT_FILES) -> None:
    """Refuse, before any solving, an output folder that is a file or holds our files."""
    check_output_dir(out)
    existing = [out / n for n in names if (out / n).exists()]
    if existing and not force:
        raise CLIError(f"{existing[0]}: file exists (use --force to overwrite)")


def _write_outputs(result: Comparison, out: Path, force: bool) -> list[Path]:
    _check_outputs(out, force)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / name for name in OUTPUT_FILES]
    atomic_call(paths[0], result.write_csv)
    atomic_call(paths[1], result.write_json)
    from eace_opt.plotting.compare import plot_gap_time

    rows = [
        {"solver": s, "n": i.n, "gap_best_known": x.gap_best_known, "seconds": x.seconds}
        for i in result.instances
        for s, x in i.solvers.items()
    ]
    fig = plot_gap_time(rows, result.solvers, title="gap and time against n")
    atomic_call(paths[2], lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    import matplotlib.pyplot as plt

    plt.close(fig)
    return paths


def _reference(path: Path) -> dict[str, Reference]:
    """The ``--reference`` CSV; a file that is not UTF-8 text is one error naming it."""
    try:
        return load_reference_csv(path)
    except UnicodeDecodeError:
        raise InstanceFormatError("not UTF-8 text", path=str(path)) from None
    except (csv.Error, RecursionError) as exc:
        raise InstanceFormatError(f"not a readable CSV ({exc})", path=str(path)) from None


def run(args: argparse.Namespace) -> int:
    """Run ``eace compare``; every argument, option and output is checked before solving."""
    if args.output is not None:
        check_output_dir(args.output)
    loaded = [read_instance(p) for p in args.instances]
    if loaded and all(isinstance(i, CoupledInstance) for i in loaded):
        if args.executor == "dask" or args.scheduler:
            raise CLIError("--executor dask and --scheduler apply to OP instances only")
        if args.output is not None:
            _check_outputs(args.output, args.force, compare_coupled.OUTPUT_FILES)
        return compare_coupled.run(args, [i for i in loaded if isinstance(i, CoupledInstance)])
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()]
    known = available_solvers()
    for s in solvers:
        if s not in known:
            raise CLIError(f"--solvers: unknown solver {s!r}; known: {', '.join(known)}")
    if not solvers:
        raise CLIError("--solvers: give at least one solver")
    options = _solver_options(args, solvers)
    if args.output is not None:
        _check_outputs(args.output, args.force)
    paths = [Path(p) for p in args.instances]
    instances: list[OPInstance] = []
    for p, inst in zip(paths, loaded, strict=True):
        if not isinstance(inst, OPInstance):
            raise CLIError(f"{p}: give either OP instances or coupled instances, not a mix")
        instances.append(inst)
    references: dict[str, Reference] = {}
    if args.reference is not None:
        references = _reference(args.reference)
    root = benchmark_dir()
    best_known = load_best_known(root) if root is not None else {}
    refs = [
        reference_for(p, inst, references, root, best_known)
        for p, inst in zip(paths, instances, strict=True)
    ]
    heuristics = sum(not known[s].exact for s in solvers)
    total = len(instances) * (len(solvers) - heuristics + heuristics * args.seeds)
    jobs = clamp_jobs(args.jobs, total)
    executor = executor_from_args(args, jobs)
    with Progress(console=console(), transient=True) as progress:
        task = progress.add_task("solving", total=total)
        result = compare(
            instances,
            solvers,
            time_limit=args.time_limit,
            seeds=args.seeds,
            jobs=jobs,
            references=refs,
            lp_bounds=not args.no_lp_bound,
            options=options,
            progress=lambda rec: progress.advance(task),
            executor=executor,
        )
    print_comparison(result)
    for f in result.failures:
        seed = "" if f.seed is None else f" seed {f.seed}"
        console().print(
            f"FAILED {f.instance} {f.solver}{seed}: {f.error}", markup=False, highlight=False
        )
    if args.output is not None:
        for p in _write_outputs(result, args.output, args.force):
            console().print(f"wrote {p}")
    invalid = any(not r.valid for r in result.records)
    return EXIT_FAILED if invalid or result.failures else EXIT_OK
