"""``eace solve INSTANCE...``: solve instance files with a registered solver.

Every instance is read (format detected) before any is solved, so a bad file fails fast.
``--format json`` prints one JSON object per instance per line; the default prints a rich
table. ``--output DIR`` writes ``DIR/<instance name>.solution.json`` per instance (the name made
safe as a file name, see :func:`~eace_opt.cli._common.safe_stem`) and never overwrites an
existing file without ``--force``. Coupled UAV/UGV instances are solved with
:func:`eace_opt.coupled.solve_coupled` (``--coupling``, any registered coupling); ``--set``
options go to its OP solver (``utility``, ``exhaustive``) or to the joint model (``joint``).
The arguments, the solver options and the output folder are all checked before any solving.

``--time-limit`` covers, per instance, reading its file and everything after, and for the
first instance also the command's start-up (interpreter and imports, when run as ``eace``):
one :class:`~eace_opt.deadline.Deadline` is created for it, charged with those seconds, and
passed to the solver, which leaves a small reserve for validating and writing the answer
(see ``docs/time-limits.md``). SIGINT and SIGTERM stop the command at any point, in
the model's set-up as in the search: exit 130 or 143, one line on stderr, no solution file
half-written (files are written atomically, only after a solve ends).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from eace_opt.cli import EXIT_FAILED, EXIT_OK, CLIError
from eace_opt.cli._common import (
    check_output_dir,
    console,
    non_negative_int,
    parse_assignments,
    safe_stem,
    seconds,
)
from eace_opt.deadline import Deadline
from eace_opt.errors import EaceError, UnknownSolverError
from eace_opt.interrupts import Stopped, exit_code, signal_name, stop_on_signals

if TYPE_CHECKING:  # imported when a command runs, so that building the parser stays light
    from rich.console import JustifyMethod

    from eace_opt.instance import OPInstance
    from eace_opt.result import Result
    from eace_opt.solvers.registry import SolverInfo

__all__ = ["COUPLINGS", "MESSAGE_STATUSES", "add_parser", "result_line", "run", "startup_seconds"]

COUPLINGS = ("utility", "joint", "exhaustive", "value")
"""The couplings ``--coupling`` accepts: the names of
:data:`eace_opt.coupled.registry.COUPLINGS`, spelled out so that building the parser does
not import the coupled package (a test checks that both agree)."""


def _is_coupled(inst: Any) -> bool:
    """Whether ``inst`` is a coupled instance (whose module is loaded when one exists)."""
    module = sys.modules.get("eace_opt.coupled.instance")
    return module is not None and isinstance(inst, module.CoupledInstance)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``eace solve``."""
    p = subparsers.add_parser(
        "solve",
        help="solve instance files",
        description="Solve OP (classic, OPLib, JSON) or coupled UAV/UGV instance files.",
    )
    p.add_argument("instances", nargs="+", metavar="INSTANCE", help="instance files")
    p.add_argument(
        "--solver", default=None, help="registered solver (see 'eace solvers'; default grasp)"
    )
    p.add_argument("--time-limit", type=seconds, default=None, metavar="S", help="seconds")
    p.add_argument("--seed", type=non_negative_int, default=None, metavar="N", help="random seed")
    p.add_argument("--backend", default=None, help="MILP backend of exact solvers")
    p.add_argument(
        "--coupling", choices=COUPLINGS, default="utility", help="coupled instances only"
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="extra solver option, repeatable (e.g. --set iterations=200)",
    )
    p.add_argument("--output", type=Path, default=None, metavar="DIR", help="solution folder")
    p.add_argument("--format", choices=("table", "json"), default="table", help="stdout format")
    p.add_argument("--force", action="store_true", help="overwrite existing solution files")
    p.set_defaults(func=run)


def solve(instance: OPInstance, solver: str, **arguments: Any) -> Result:
    """:func:`eace_opt.solvers.registry.solve`, imported on first use."""
    from eace_opt.solvers.registry import solve as registry_solve

    return registry_solve(instance, solver, **arguments)


def _solver(name: str | None) -> SolverInfo:
    """The registry entry of ``--solver`` (importing only that solver's module)."""
    from eace_opt.solvers.registry import available_solvers, find_solver

    if name is None:
        name = "grasp" if find_solver("grasp") is not None else "greedy"
    info = find_solver(name)
    if info is None:
        solvers = available_solvers()
        raise CLIError(f"--solver: unknown solver {name!r}; known: {', '.join(solvers)}")
    return info


JOINT_OPTIONS = ("backend", "mip_rel_gap", "root_rounds")
"""``--set`` keys of the ``joint`` coupling (the others go to the OP solver)."""


def _options(args: argparse.Namespace) -> dict[str, Any]:
    """The ``--set`` options plus ``--backend``."""
    options = parse_assignments(args.set)
    if args.backend is not None:
        options["backend"] = args.backend
    return options


def _check_options(
    args: argparse.Namespace, info: SolverInfo, options: dict[str, Any], coupled: bool
) -> None:
    """Raise a one-line error for an option the run would refuse, before any solving."""
    from eace_opt.solvers.registry import check_arguments

    try:
        if coupled and args.coupling == "joint":
            unknown = [k for k in options if k not in JOINT_OPTIONS]
            if unknown:
                raise CLIError(
                    f"--set: the joint coupling has no option {unknown[0]!r} "
                    f"(its options: {', '.join(JOINT_OPTIONS)})"
                )
            from eace_opt.solvers.exact import check_exact_options

            check_exact_options(options)
            return
        check_arguments(info, time_limit=args.time_limit, seed=args.seed, options=options)
    except CLIError:
        raise
    except EaceError as exc:
        flag = "--backend" if getattr(exc, "field", None) == "backend" else "--set"
        if isinstance(exc, UnknownSolverError):
            flag = "--backend"
        raise CLIError(f"{flag}: {exc}") from None


def _length(r: dict[str, Any]) -> str:
    """``length / budget``; for a team the longest route against the per-vehicle budget."""
    if r.get("route_lengths"):
        return f"{max(r['route_lengths']):.6g} / {r['budget']:g} ×{r['vehicles']}"
    return f"{r['length']:.6g} / {r['budget']:g}"


MESSAGE_STATUSES = ("infeasible", "error", "time_limit")
"""Statuses whose record carries the solver's message (why, and for a limit that left no
room for the model, what would fit): the values of ``Status.INFEASIBLE``, ``Status.ERROR``
and ``Status.TIME_LIMIT`` (a :class:`~eace_opt.result.Status` equals its value), spelled
out so that this module imports no solver data when the parser is built."""


def result_line(instance: OPInstance, result: Result, path: str) -> dict[str, Any]:
    """The JSON-lines record of one solved OP instance."""
    from eace_opt.io import solution_to_dict

    line: dict[str, Any] = {
        "instance": instance.name,
        "file": path,
        "solver": result.solver,
        "status": result.status.value,
        "objective": result.objective,
        "bound": result.bound,
        "gap": result.gap,
        "runtime_s": result.runtime_s,
        "length": result.length,
        "budget": instance.budget,
        "route": list(result.route),
    }
    if result.is_team:
        line["routes"] = [list(r) for r in result.routes]
        line["route_lengths"] = [float(x) for x in result.stats.get("route_lengths", [])]
        line["vehicles"] = instance.vehicles
    sol = solution_to_dict(result, instance)
    if "route_ids" in sol:
        line["route_ids"] = sol["route_ids"]
    if result.walk is not None:
        line["walk"] = sol["walk"]
    if "message" in result.stats and result.status in MESSAGE_STATUSES:
        line["message"] = str(result.stats["message"])
    return line


def run(args: argparse.Namespace) -> int:
    """Solve every instance; exit 1 when a solver reported an error, else 0; 130 or 143 when
    stopped by SIGINT or SIGTERM."""
    try:
        with stop_on_signals():
            return _run(args)
    except Stopped as exc:
        print(f"eace: stopped by {signal_name(exc.signum)}; nothing more written", file=sys.stderr)
        return exit_code(exc)


COMMAND_NAMES = ("eace", "eace.exe", "__main__.py")
"""``sys.argv[0]`` names of a process started as the ``eace`` command."""


def startup_seconds() -> float:
    """Seconds since this process started (starting the interpreter and importing) when it
    runs as the ``eace`` command on Linux; 0 otherwise (e.g. ``main()`` called in a process
    that did other things first, where that time is not this command's)."""
    if Path(sys.argv[0]).name not in COMMAND_NAMES:
        return 0.0
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        started = int(fields[19]) / os.sysconf("SC_CLK_TCK")
        now = float(Path("/proc/uptime").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 0.0
    return max(0.0, now - started)


def _read(path: Path) -> tuple[Any, float]:
    """The instance in ``path`` and the seconds reading it took."""
    t0 = time.perf_counter()
    from eace_opt.io import read_instance

    inst = read_instance(path)
    return inst, time.perf_counter() - t0


def _run(args: argparse.Namespace) -> int:
    info = _solver(args.solver)
    options = _options(args)
    if args.output is not None:
        check_output_dir(args.output)
    startup = startup_seconds()
    read = [(str(p), *_read(p)) for p in args.instances]
    instances = [(path, inst) for path, inst, _ in read]
    read_s = [seconds for _, _, seconds in read]
    read_s[0] += startup  # the first instance's limit also covers the command's start-up
    for coupled in {_is_coupled(inst) for _, inst in instances}:
        _check_options(args, info, options, coupled)
    targets = _output_paths(args, instances)
    records: list[dict[str, Any]] = []
    failed = False
    with _progress(len(instances)) as progress:
        task = progress.add_task("solving", total=len(instances))
        for k, (path, inst) in enumerate(instances):
            progress.update(task, description=f"{info.name} {inst.name}")
            target = targets[k] if targets else None
            deadline = Deadline(args.time_limit, spent=read_s[k])
            failed |= _solve_one(args, info, path, inst, target, records, dict(options), deadline)
            progress.advance(task)
    if args.format == "table" and records:
        _print_table(records)
    return EXIT_FAILED if failed else EXIT_OK


def _solve_one(
    args: argparse.Namespace,
    info: SolverInfo,
    path: str,
    inst: Any,
    target: Path | None,
    records: list[dict[str, Any]],
    options: dict[str, Any],
    deadline: Deadline,
) -> bool:
    """Solve one instance within ``deadline``, print or collect its record; True when the
    solver failed."""
    from eace_opt.io import write_solution
    from eace_opt.io.common import write_text
    from eace_opt.result import Status

    if _is_coupled(inst):
        from eace_opt.coupled import solve_coupled

        cres = solve_coupled(
            inst,
            coupling=args.coupling,
            solver=info.name,
            time_limit=deadline.seconds(),
            seed=args.seed,
            **options,
        )
        record = {"instance": inst.name, "file": path, **cres.to_dict()}
        if target is not None:
            write_text(target, json.dumps(record, indent=1) + "\n", force=args.force)
        _emit(args, record, cres.summary())
        return cres.status is Status.ERROR
    res = solve(
        inst, info.name, time_limit=args.time_limit, seed=args.seed, deadline=deadline, **options
    )
    record = result_line(inst, res, path)
    if target is not None:
        write_solution(res, target, force=args.force, instance=inst)
    records.append(record)
    if args.format == "json":
        print(json.dumps(record), flush=True)
    return res.status is Status.ERROR


class _NoProgress:
    """What :func:`_progress` returns for one file: no bar, and no rich import."""

    def __enter__(self) -> _NoProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def add_task(self, description: str, total: float | None = None) -> int:
        return 0

    def update(self, task: int, **fields: Any) -> None:
        return None

    def advance(self, task: int) -> None:
        return None


def _progress(total: int) -> Any:
    """A transient progress bar on stderr, shown only on a terminal and for several files
    (a rich ``Progress``; for one file a stand-in with the same calls)."""
    if total < 2:
        return _NoProgress()
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    err = Console(stderr=True)
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err,
        transient=True,
        disable=total < 2 or not err.is_terminal,
    )


def _emit(args: argparse.Namespace, record: dict[str, Any], summary: str) -> None:
    if args.format == "json":
        print(json.dumps(record, default=str), flush=True)
    else:
        print(f"{record['instance']} ({record['file']})\n{summary}\n", flush=True)


def _output_paths(args: argparse.Namespace, instances: list[tuple[str, Any]]) -> list[Path]:
    """One solution path per instance, inside ``--output``; checks clashes and existing files
    before solving. A name that is not a safe file name falls back to the input file's stem."""
    if args.output is None:
        return []
    folder = Path(args.output)
    paths = [
        folder / f"{safe_stem(inst.name, Path(path).stem)}.solution.json"
        for path, inst in instances
    ]
    seen: set[Path] = set()
    for p in paths:
        if p.resolve().parent != folder.resolve():
            raise CLIError(f"--output: {p} would be written outside {folder}")
        if p in seen:
            raise CLIError(f"--output: two instances are named {p.stem!r}; solve them separately")
        seen.add(p)
        if p.exists() and not args.force:
            raise CLIError(f"{p}: file exists (use --force to overwrite)")
    return paths


def _fmt(x: float | None, spec: str = "g") -> str:
    return "-" if x is None else format(x, spec)


def _print_table(records: list[dict[str, Any]]) -> None:
    from rich.table import Table

    table = Table(show_edge=False, header_style="bold")
    columns: tuple[tuple[str, JustifyMethod], ...] = (
        ("instance", "left"),
        ("solver", "left"),
        ("status", "left"),
        ("objective", "right"),
        ("bound", "right"),
        ("gap %", "right"),
        ("length / budget", "right"),
        ("time s", "right"),
    )
    for col, justify in columns:
        table.add_column(col, justify=justify, no_wrap=col == "instance")
    for r in records:
        gap = None if r["gap"] is None else 100 * r["gap"]
        table.add_row(
            r["instance"],
            r["solver"],
            r["status"],
            _fmt(r["objective"]),
            _fmt(r["bound"]),
            _fmt(gap, ".2f"),
            _length(r),
            f"{r['runtime_s']:.3f}",
        )
    out = console()
    out.print(table)
    for r in records:
        if "routes" in r:
            for k, team_route in enumerate(r["routes"], start=1):
                line = " ".join(map(str, team_route)) or "(none)"
                out.print(f"{r['instance']}: route {k} {line}", soft_wrap=True, highlight=False)
            continue
        ids = r.get("route_ids", r.get("walk", r["route"]))
        route = " ".join(map(str, ids)) or "(none)"
        out.print(f"{r['instance']}: route {route}", soft_wrap=True, highlight=False)
        if "message" in r:
            out.print(f"{r['instance']}: {r['message']}", soft_wrap=True, highlight=False)
