"""Team orienteering solvers on the 387 Chao, Golden & Wasil (1996) instances.

Runs every requested registered team solver (``--solvers``, e.g. ``milp-top`` or
``milp-top,grasp-top``; options in brackets, ``milp-top[formulation=vehicle]``) on every
instance of the requested sets (``--sets p1,p2`` or ``all``)
under a per-instance time limit, validates every answer, compares it with the folder's
``best_known.csv`` and writes ``benchmarks/results/top.md`` / ``.csv``: per set and overall,
per solver, the share of runs at the best-known value, the mean and max gap to it, the share
proven optimal, median and max wall seconds with CPU seconds beside them, and every proven
value above a best known with its routes.

Each run records wall seconds and CPU seconds of its worker process (the machine may be
shared, so wall time can be inflated). Rows are appended to the CSV as runs finish and the
report is rewritten from the CSV, so an interrupted benchmark resumes where it stopped
(a run is keyed by instance, solver, time limit and seed; ``--fresh`` starts over,
``--report-only`` rewrites the report). ``--instances`` picks files by their path in the
folder (``Set_21_234/p2.2.a.txt``), for a quick check that the script runs.

Run: ``.venv/bin/python benchmarks/top.py [--solvers milp-top] [--sets all] [--time-limit 60]
[--jobs 2] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.markup import escape

from eace_opt.atomic import atomic_write_text
from eace_opt.cli._common import CLIError, parse_assignments
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import TopBestKnown, load_top_best_known, top_benchmark_dir

RESULTS = Path(__file__).resolve().parent / "results"
SETS = ("p1", "p2", "p3", "p4", "p5", "p6", "p7")
"""The Chao set names, from the first part of a file name (``p2.3.h.txt`` is set p2)."""
FIELDS = (
    "set", "instance", "n", "vehicles", "tmax", "best_known", "proven_best", "solver",
    "time_limit", "seed", "objective", "bound", "status", "seconds", "cpu_seconds", "valid",
    "at_best", "above_best", "gap_to_best", "routes", "message",
)  # fmt: skip
TOL = 1e-6
"""Relative tolerance of a comparison with a best-known value."""


def set_of(instance_file: str) -> str:
    """The Chao set (``p1`` .. ``p7``) of a file path in the folder."""
    return Path(instance_file).name.split(".")[0]


def parse_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """A solver label ``name`` or ``name[key=value;...]`` as the registered name and its
    options (values read as ``eace solve --set`` reads them: JSON literals, else text)."""
    name, _, rest = spec.partition("[")
    options: dict[str, Any] = {}
    if rest:
        if not rest.endswith("]"):
            raise ValueError(f"solver {spec!r}: options go in one pair of brackets")
        try:
            options = parse_assignments(list(filter(None, rest[:-1].split(";"))))
        except CLIError:
            raise ValueError(f"solver {spec!r}: options are key=value pairs") from None
    return name.strip(), options


def warm_up(solvers: list[str]) -> None:
    """Solve a 4-node team instance with each solver once, so no run's time includes the
    one-off loading or compiling of the numba kernels."""
    from eace_opt.solvers.registry import solve

    tiny = OPInstance.from_coords(
        [[0, 0], [1, 0], [0, 1], [2, 0]], [0, 1, 1, 0], start=0, end=3, budget=4.0, vehicles=2
    )
    for spec in solvers:
        name, options = parse_spec(spec)
        solve(tiny, name, time_limit=1.0, seed=0, **options)


def run_one(task: dict[str, Any]) -> dict[str, Any]:
    """Solve one instance with one solver in a worker process."""
    from eace_opt.solvers.registry import solve
    from eace_opt.validation import validate

    inst = read_instance(task["path"])
    if not isinstance(inst, OPInstance):
        raise TypeError(f"{task['path']} is not an OP instance")
    cpu0, t0 = time.process_time(), time.perf_counter()
    name, options = parse_spec(task["solver"])
    res = solve(inst, name, time_limit=task["time_limit"], seed=task["seed"], **options)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    report = validate(inst, res)
    best = float(task["best_known"])
    tol = TOL * max(1.0, abs(best))
    gap = 0.0 if best <= 0 else max(0.0, (best - res.objective) / best)
    above = res.objective > best + tol
    return {
        **{k: task[k] for k in ("set", "instance", "best_known", "proven_best", "solver")},
        **{k: task[k] for k in ("time_limit", "seed")},
        "n": inst.num_nodes,
        "vehicles": inst.vehicles,
        "tmax": inst.budget,
        "objective": res.objective,
        "bound": "" if res.bound is None else res.bound,
        "status": str(res.status),
        "seconds": round(wall, 3),
        "cpu_seconds": round(cpu, 3),
        "valid": report.ok,
        "at_best": abs(res.objective - best) <= tol,
        "above_best": above,
        "gap_to_best": round(gap, 9),
        "routes": " | ".join(" ".join(map(str, r)) for r in res.routes) if above else "",
        "message": "; ".join(report.violations)[:200],
    }


def _tasks(
    root: Path,
    best: dict[str, TopBestKnown],
    args: argparse.Namespace,
    done: set[tuple[str, str, float, int]],
) -> list[dict[str, Any]]:
    sets = SETS if args.sets == "all" else tuple(args.sets.split(","))
    chosen = args.instances.split(",") if args.instances else None
    tasks = []
    for rel, bk in sorted(best.items(), key=lambda kv: (kv[1].n_nodes, kv[0])):
        if chosen is not None and rel not in chosen:
            continue
        if chosen is None and set_of(rel) not in sets:
            continue
        for solver in args.solvers.split(","):
            if (rel, solver, float(args.time_limit), args.seed) in done:
                continue
            tasks.append({
                "path": str(root / rel), "set": set_of(rel), "instance": rel,
                "best_known": bk.best_known, "proven_best": bk.proven_optimal,
                "solver": solver, "time_limit": float(args.time_limit), "seed": args.seed,
            })  # fmt: skip
    return tasks


def _read_csv(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _truthy(v: Any) -> bool:
    return str(v).lower() in ("true", "1")


def _machine_line(load: tuple[float, float] | None, jobs: int) -> str:
    seen = (
        ""
        if load is None
        else f"; 1-min load average {load[0]:.1f} at the start, {load[1]:.1f} at the end"
    )
    return (
        f"Machine: {os.cpu_count()} cores, {platform.machine()}, Python "
        f"{platform.python_version()}, {jobs} worker process(es){seen}. Wall seconds grow "
        "with any other load on the machine, CPU seconds much less."
    )


def _share(count: int, total: int) -> str:
    return f"{count}/{total} ({100 * count / total:.1f} %)" if total else "-"


def _summary_row(label: str, solver: str, rs: list[dict[str, Any]]) -> str:
    """One line of a summary table: a solver's runs of one group."""
    gaps = [float(r["gap_to_best"]) for r in rs]
    secs = [float(r["seconds"]) for r in rs]
    cpus = [float(r["cpu_seconds"]) for r in rs]
    limits = "/".join(sorted({f"{float(r['time_limit']):g}" for r in rs}))
    return (
        f"| {label} | {solver} | {limits} | {len(rs)} | "
        f"{_share(sum(_truthy(r['at_best']) for r in rs), len(rs))} | "
        f"{100 * statistics.fmean(gaps):.3f} | {100 * max(gaps):.3f} | "
        f"{_share(sum(r['status'] == 'optimal' for r in rs), len(rs))} | "
        f"{sum(not _truthy(r['valid']) for r in rs)} | "
        f"{statistics.median(secs):.2f} | {max(secs):.2f} | "
        f"{statistics.median(cpus):.2f} | {max(cpus):.2f} |"
    )


SUMMARY_HEAD = [
    "| set | solver | limit s | runs | at best known | mean gap to best % | max gap to best % | "
    "proven optimal | invalid | median s | max s | median CPU s | max CPU s |",
    "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
]


def write_report(rows: list[dict[str, Any]], path: Path, notes: list[str]) -> None:
    """The Markdown report: per set and overall per solver, then the exceptions, then runs."""
    configs = list(dict.fromkeys((r["solver"], float(r["time_limit"])) for r in rows))
    lines = ["# Team orienteering: the Chao, Golden & Wasil instances", "", *notes, ""]
    lines += ["## Per set and overall", "", *SUMMARY_HEAD]
    for solver, limit in configs:
        mine = [r for r in rows if r["solver"] == solver and float(r["time_limit"]) == limit]
        for name in [s for s in SETS if any(r["set"] == s for r in mine)]:
            lines.append(_summary_row(name, solver, [r for r in mine if r["set"] == name]))
        lines.append(_summary_row("**all**", solver, mine))
        hard = [r for r in mine if float(r["best_known"]) > 0]
        if hard and len(hard) < len(mine):
            lines.append(_summary_row("non-trivial (best known > 0)", solver, hard))
    lines += [
        "",
        "The gap to the best known value is (best known - objective) / best known (0 when "
        "the best known is 0); `proven optimal` is status `optimal` (the solver's bound "
        "meets its objective); every answer was re-checked by the validator.",
        "",
        "## Proven values that differ from the best known",
        "",
    ]
    odd = [
        r
        for r in rows
        if r["status"] == "optimal" and not _truthy(r["at_best"]) and _truthy(r["valid"])
    ]
    if not odd:
        lines.append("None.")
    for r in odd:
        routes = f"; routes {r['routes']}" if r["routes"] else ""
        lines.append(
            f"- {r['instance']} ({r['solver']}): proven {_fmt(r['objective'])}, best known "
            f"{_fmt(r['best_known'])}{routes}"
        )
    lines += ["", "## Runs", ""]
    lines += [
        "| instance | n | m | tmax | best known | solver | limit s | objective | bound | "
        "status | seconds | CPU s | valid |",
        "|---|---:|---:|---:|---:|---|---:|---:|---:|---|---:|---:|---|",
    ]
    order = lambda r: (SETS.index(r["set"]), r["instance"], r["solver"], float(r["time_limit"]))  # noqa: E731
    for r in sorted(rows, key=order):
        lines.append(
            f"| {Path(r['instance']).name} | {r['n']} | {r['vehicles']} | {_fmt(r['tmax'])} | "
            f"{_fmt(r['best_known'])} | {r['solver']} | {_fmt(r['time_limit'])} | "
            f"{_fmt(r['objective'])} | "
            f"{_fmt(r['bound'])} | {r['status']} | {float(r['seconds']):.2f} | "
            f"{float(r['cpu_seconds']):.2f} | {'yes' if _truthy(r['valid']) else 'NO'} |"
        )
    atomic_write_text(path, "\n".join(lines) + "\n")


def _fmt(v: Any) -> str:
    if v in ("", None):
        return "-"
    return f"{float(v):.6g}"


def _run(
    tasks: list[dict[str, Any]], path: Path, jobs: int, solvers: list[str], console: Console
) -> None:
    new = not path.exists()
    with path.open("a", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        if new:
            writer.writeheader()
        with ProcessPoolExecutor(max_workers=jobs, initializer=warm_up, initargs=(solvers,)) as ex:
            futures = [ex.submit(run_one, t) for t in tasks]
            for i, fut in enumerate(as_completed(futures), start=1):
                row = fut.result()
                writer.writerow(row)
                fh.flush()
                mark = "" if row["valid"] else " INVALID"
                console.print(
                    f"\\[{i}/{len(tasks)}] {Path(row['instance']).name} {escape(row['solver'])}: "
                    f"{row['status']} {row['objective']:g} (best {row['best_known']:g}) "
                    f"{row['seconds']:.1f} s{mark}"
                )


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (see the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--solvers",
        default="milp-top",
        help="registered team solvers, by name, options in brackets",
    )
    p.add_argument("--sets", default="all", help="p1..p7 separated by commas, or all")
    p.add_argument("--instances", default="", help="files by path in the folder, commas")
    p.add_argument("--time-limit", type=float, default=60.0, help="seconds per instance")
    p.add_argument("--seed", type=int, default=0, help="seed passed to every solver")
    p.add_argument("--jobs", type=int, default=1, help="parallel worker processes")
    p.add_argument("--fresh", action="store_true", help="ignore runs already in the CSV")
    p.add_argument("--report-only", action="store_true", help="rewrite the report from the CSV")
    p.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    p.add_argument("--note", action="append", default=[], help="extra paragraph for the report")
    args = p.parse_args(argv)
    console = Console()
    root = top_benchmark_dir()
    if root is None:
        console.print("the TOP benchmark folder (top/ beside the OP folder) was not found")
        return 2
    from eace_opt.solvers.registry import available_solvers

    solvers = args.solvers.split(",")
    teams = [name for name, info in available_solvers().items() if info.team]
    try:
        names = [parse_spec(s)[0] for s in solvers]
    except ValueError as exc:
        console.print(str(exc))
        return 2
    unknown = [s for s in names if s not in teams]
    if unknown and not args.report_only:
        console.print(f"not a registered team solver: {unknown[0]}; known: {', '.join(teams)}")
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "top.csv"
    load0 = os.getloadavg()[0]
    if not args.report_only:
        if args.fresh and path.exists():
            path.unlink()
        done = {
            (r["instance"], r["solver"], float(r["time_limit"]), int(r["seed"]))
            for r in _read_csv(path)
        }
        tasks = _tasks(root, load_top_best_known(root), args, done)
        console.print(f"{len(tasks)} runs, {args.jobs} worker(s)")
        _run(tasks, path, args.jobs, solvers, console)
    load = None if args.report_only else (load0, os.getloadavg()[0])
    notes = [_machine_line(load, args.jobs), *[x for n in args.note for x in ("", n)]]
    rows = _read_csv(path)
    if rows:
        write_report(rows, args.out / "top.md", notes)
        console.print(f"wrote {args.out / 'top.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
