"""Exact OP solvers on the classic benchmarks (Tsiligirides 1-3, Chao 64/66) and OPLib.

Runs every requested formulation × backend on every instance under a per-instance time
limit, validates each returned route, compares it with ``best_known.csv`` and writes

* ``benchmarks/results/exact_classic.md`` / ``.csv`` (sets ``tsiligirides_1..3``,
  ``chao_64``, ``chao_66``),
* ``benchmarks/results/exact_oplib.md`` / ``.csv`` (OPLib gen1-3 with ``n <= --max-n``).

Each run records wall seconds and CPU seconds of its worker process (the machine may be
shared, so wall time can be inflated). Rows are appended to the CSV as runs finish and the
Markdown report is rewritten from the CSV, so an interrupted benchmark keeps its results;
``--report-only`` rewrites the reports from the CSV files.

Configurations are ``formulation:backend`` pairs (``--configs``), or the product of
``--formulations`` and ``--backends``. MTZ and flow get the shorter ``--short-limit``
(they mostly hit it beyond ~30 nodes); GSEC gets ``--time-limit`` (classic) and
``--oplib-limit`` (OPLib).

Run: ``.venv/bin/python benchmarks/exact.py [--quick] [--sets classic|oplib|all|SET,...]
[--configs gsec:scip,flow:highs] [--jobs 2]``.

``--ablation`` measures the components of the ``milp-gsec`` branch-and-cut on SCIP instead:
the ``--ablation-count`` (20) instances that took gsec/scip longest in the
``exact_classic.csv`` and ``exact_oplib.csv`` of ``--ablation-from`` (default ``--out``;
``--ablation-sets classic`` ranks only the classic runs) are solved with every component on,
then with each one off in turn (:data:`ABLATION`), under the same limits (``--time-limit``
classic, ``--oplib-limit`` OPLib). Runs go to ``exact_ablation.csv`` (resumable like the
others) and the table to ``exact_ablation.md``: proven count, median and max seconds and
mean final gap per configuration. With ``--quick`` it takes 3 instances at 2 s (a check that
it runs).
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import sys
import time
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from eace_opt.atomic import atomic_write_text
from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir, iter_benchmark_files, load_best_known
from eace_opt.result import relative_gap

RESULTS = Path(__file__).resolve().parent / "results"
CLASSIC = ("tsiligirides_1", "tsiligirides_2", "tsiligirides_3", "chao_64", "chao_66")
OPLIB = ("oplib_gen1", "oplib_gen2", "oplib_gen3")
FIELDS = (
    "set", "instance", "n", "budget", "best_known", "proven_best", "formulation", "backend",
    "time_limit", "objective", "bound", "status", "seconds", "cpu_seconds", "valid",
    "matches_best", "above_best", "message",
)  # fmt: skip
DEFAULT_CONFIGS = (
    "gsec:scip,gsec:highs,gsec:scipy,gsec:cvxpy,flow:highs,flow:scip,flow:scipy,mtz:scipy,mtz:highs"
)
ORDER = {"gsec": 0, "flow": 1, "mtz": 2}
CUT_FAMILIES = ("gsec", "logical", "conflict", "blossom", "cover")
FLAGS = (
    "shrink", "reachability", "reduced_cost_fixing", "heuristic_incumbents", "branch_priority",
    "root_converge",
)  # fmt: skip
ALL_ON: dict[str, Any] = {"cuts": ",".join(CUT_FAMILIES), **dict.fromkeys(FLAGS, True)}
ABLATION: dict[str, dict[str, Any]] = {
    "all": ALL_ON,
    **{
        f"no-{fam}": {**ALL_ON, "cuts": ",".join(f for f in CUT_FAMILIES if f != fam)}
        for fam in CUT_FAMILIES
    },
    **{f"no-{flag}": {**ALL_ON, flag: False} for flag in FLAGS},
    "defaults": {},
}
"""Ablation configurations of milp-gsec/scip: options passed to the solver."""
ABLATION_FIELDS = ("config", *FIELDS, "gap", "nodes")


def warm_up() -> None:
    """Compile what a first solve would compile (the numba kernels of ``grasp``, used as the
    start heuristic), so no run's time includes one-off JIT compilation."""
    from eace_opt.instance import OPInstance
    from eace_opt.solvers.cutloop import start_route

    pts = [[0, 0], [1, 0], [1, 1], [0, 1], [2, 2]]
    start_route(OPInstance.from_coords(pts, [0, 1, 2, 3, 4], budget=4.0), time_limit=0.2)


def run_one(task: dict[str, Any]) -> dict[str, Any]:
    """Solve one instance with one configuration in a worker process."""
    from eace_opt.solvers.registry import solve
    from eace_opt.validation import validate

    inst = read_instance(task["path"])
    if not isinstance(inst, OPInstance):
        raise TypeError(f"{task['path']} is not an OP instance")
    cpu0, t0 = time.process_time(), time.perf_counter()
    res = solve(
        inst,
        f"milp-{task['formulation']}",
        time_limit=task["time_limit"],
        seed=0,
        backend=task["backend"],
        **task.get("options", {}),
    )
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    report = validate(inst, res)
    best = task["best_known"]
    tol = 1e-6 * max(1.0, abs(best))
    return {
        **{k: task[k] for k in ("set", "instance", "budget", "best_known", "proven_best")},
        "n": inst.num_nodes,
        "formulation": task["formulation"],
        "backend": task["backend"],
        "time_limit": task["time_limit"],
        "objective": res.objective,
        "bound": "" if res.bound is None else res.bound,
        "status": str(res.status),
        "seconds": round(wall, 3),
        "cpu_seconds": round(cpu, 3),
        "valid": report.ok,
        "matches_best": abs(res.objective - best) <= tol,
        "above_best": res.objective > best + tol,
        "message": "; ".join(report.violations)[:200],
        **(
            {"config": task["config"], "gap": res.gap, "nodes": res.stats.get("nodes", "")}
            if "config" in task
            else {}
        ),
    }


def _tasks(
    root: Path,
    sets: Iterable[str],
    configs: list[tuple[str, str]],
    limits: dict[str, float],
    max_n: int,
    done: set[tuple[str, str, str]],
    min_n: int = 0,
) -> list[dict[str, Any]]:
    best = load_best_known(root)
    tasks = []
    for path in iter_benchmark_files(root, sets):
        rel = path.resolve().relative_to(root.resolve()).as_posix()
        bk = best.get(rel)
        if bk is None or not min_n <= bk.n_nodes <= max_n:
            continue
        for form, backend in dict.fromkeys(configs):
            if (rel, form, backend) in done:
                continue
            oplib = bk.set.startswith("oplib")
            limit = limits["short"] if form != "gsec" else limits["oplib" if oplib else "gsec"]
            tasks.append({
                "path": str(path), "set": bk.set, "instance": rel, "budget": bk.budget,
                "best_known": bk.best_known, "proven_best": bk.proven_optimal,
                "formulation": form, "backend": backend, "time_limit": limit,
                "n_nodes": bk.n_nodes,
            })  # fmt: skip
    return tasks


def _read_csv(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _truthy(v: Any) -> bool:
    return str(v).lower() in ("true", "1")


def _machine_line(load: tuple[float, float] | None, jobs: int = 1) -> str:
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


def _fmt(v: Any, digits: int = 6) -> str:
    if v in ("", None):
        return "-"
    try:
        f = float(v)
    except ValueError:
        return str(v)
    return f"{f:.{digits}g}"


def _final_gap(row: dict[str, Any]) -> float | None:
    """The relative gap of a run's recorded bound and objective, None when either is missing."""
    return relative_gap(_float(row.get("objective")), _float(row.get("bound")))


def _float(text: Any) -> float | None:
    return None if text in ("", None) else float(text)


def _paragraphs(notes: list[str]) -> list[str]:
    """``notes`` as Markdown paragraphs (a blank line before each)."""
    return [x for note in notes for x in ("", note)]


def write_report(rows: list[dict[str, Any]], path: Path, title: str, notes: list[str]) -> None:
    """The Markdown report: summary per formulation × backend, then one row per run."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["formulation"], r["backend"]), []).append(r)
    lines = [f"# {title}", "", *notes, "", "## Summary per formulation × backend", ""]
    lines += [
        "| formulation | backend | limit s | runs | proven optimal | = best known | "
        "above best known (of which proven) | invalid | median s | max s | median CPU s | "
        "max CPU s | mean gap % of the open runs |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for (form, be), rs in sorted(groups.items(), key=lambda kv: (ORDER.get(kv[0][0], 9), kv[0])):
        secs = [float(r["seconds"]) for r in rs]
        cpus = [float(r["cpu_seconds"]) for r in rs]
        limits = sorted({_fmt(r["time_limit"]) for r in rs})
        gaps = [g for r in rs if r["status"] != "optimal" and (g := _final_gap(r)) is not None]
        lines.append(
            f"| {form} | {be} | {'/'.join(limits)} | {len(rs)} | "
            f"{sum(r['status'] == 'optimal' for r in rs)} | "
            f"{sum(_truthy(r['matches_best']) for r in rs)} | "
            f"{sum(_truthy(r['above_best']) for r in rs)} "
            f"({sum(_truthy(r['above_best']) and _truthy(r['proven_best']) for r in rs)}) | "
            f"{sum(not _truthy(r['valid']) for r in rs)} | "
            f"{statistics.median(secs):.2f} | {max(secs):.2f} | {statistics.median(cpus):.2f} | "
            f"{max(cpus):.2f} | {f'{100 * statistics.fmean(gaps):.2f}' if gaps else '-'} |"
        )
    lines += [
        "",
        "The gap of a run left open is (bound - objective) / bound; runs without a bound "
        "are left out of the mean.",
        "",
        "## Per set",
        "",
    ]
    lines += [
        "| set | formulation | backend | runs | proven optimal | = best known | median s |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    by_set: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in rows:
        by_set.setdefault((r["set"], r["formulation"], r["backend"]), []).append(r)
    for (name, form, be), rs in sorted(
        by_set.items(), key=lambda kv: (kv[0][0], ORDER.get(kv[0][1], 9), kv[0][2])
    ):
        lines.append(
            f"| {name} | {form} | {be} | {len(rs)} | "
            f"{sum(r['status'] == 'optimal' for r in rs)} | "
            f"{sum(_truthy(r['matches_best']) for r in rs)} | "
            f"{statistics.median(float(r['seconds']) for r in rs):.2f} |"
        )
    lines += ["", "## Runs", ""]
    lines += [
        "| instance | n | budget | best known | formulation | backend | objective | bound | "
        "status | seconds | CPU s | valid |",
        "|---|---:|---:|---:|---|---|---:|---:|---|---:|---:|---|",
    ]
    key = lambda r: (r["instance"], ORDER.get(r["formulation"], 9), r["backend"])  # noqa: E731
    for r in sorted(rows, key=key):
        bk = _fmt(r["best_known"]) + ("" if _truthy(r["proven_best"]) else " (lb)")
        lines.append(
            f"| {Path(r['instance']).name} | {r['n']} | {_fmt(r['budget'])} | {bk} | "
            f"{r['formulation']} | {r['backend']} | {_fmt(r['objective'])} | "
            f"{_fmt(r['bound'])} | {r['status']} | {float(r['seconds']):.2f} | "
            f"{float(r['cpu_seconds']):.2f} | {'yes' if _truthy(r['valid']) else 'NO'} |"
        )
    atomic_write_text(path, "\n".join(lines) + "\n")


def _notes(
    kind: str, limits: dict[str, float], load: tuple[float, float] | None, jobs: int = 1
) -> list[str]:
    gsec_limit = limits["oplib" if kind == "oplib" else "gsec"]
    return [
        _machine_line(load, jobs),
        "",
        f"Time limits per instance: GSEC {gsec_limit:g} s; MTZ and flow {limits['short']:g} s "
        "(they rarely prove optimality beyond ~30 nodes, so a longer limit only costs time).",
        "`proven optimal` = status `optimal` (bound = objective); `= best known` compares "
        "with `best_known.csv` (values marked `(lb)` there are not proven optimal, so a run "
        "may legitimately match or exceed them); every route was re-checked by the validator.",
        "Solver `milp-<formulation>` with `backend=<backend>`; `gsec` on `scip` is "
        "branch-and-cut, on the other backends the cutting-plane loop.",
        "Every solver starts from the `grasp` route (short run; `greedy` when grasp is not "
        "registered) and never returns a worse one, so on time-limited runs `= best known` "
        "mostly credits that start heuristic; `proven optimal` is what the exact method adds.",
    ]


def hardest_instances(
    results: Path, count: int, kinds: tuple[str, ...] = ("classic", "oplib")
) -> list[str]:
    """The ``count`` instances gsec/scip took longest on in the CSVs of ``results`` (the
    ``exact_<kind>.csv`` of each kind): the ones where a component can make a difference."""
    rows = [
        r
        for kind in kinds
        for r in _read_csv(results / f"exact_{kind}.csv")
        if r["formulation"] == "gsec" and r["backend"] == "scip"
    ]
    rows.sort(key=lambda r: -float(r["seconds"]))
    return list(dict.fromkeys(r["instance"] for r in rows))[:count]


def _ablation_tasks(
    root: Path,
    instances: list[str],
    limits: dict[str, float],
    done: set[tuple[str, str]],
) -> list[dict[str, Any]]:
    best = load_best_known(root)
    tasks = []
    for rel in instances:
        bk = best[rel]
        limit = limits["oplib" if bk.set.startswith("oplib") else "gsec"]
        for label, options in ABLATION.items():
            if (rel, label) in done:
                continue
            tasks.append({
                "path": str(root / rel), "set": bk.set, "instance": rel, "budget": bk.budget,
                "best_known": bk.best_known, "proven_best": bk.proven_optimal,
                "formulation": "gsec", "backend": "scip", "time_limit": limit,
                "n_nodes": bk.n_nodes, "config": label, "options": options,
            })  # fmt: skip
    return tasks


def _ratio(rows: list[dict[str, Any]], base: dict[str, dict[str, Any]], key: str) -> str:
    """Median over instances of ``key`` in ``rows`` divided by ``key`` of the same instance's
    ``all`` run: what turning one component off costs (> 1) or saves (< 1)."""
    ratios = [
        float(r[key]) / float(base[r["instance"]][key])
        for r in rows
        if r["instance"] in base
        and r[key] not in ("", None)
        and float(base[r["instance"]][key] or 0) > 0
    ]
    return f"{statistics.median(ratios):.2f}" if ratios else "-"


def write_ablation(rows: list[dict[str, Any]], path: Path, notes: list[str]) -> None:
    """The ablation report: one line per configuration, then every run."""
    lines = ["# milp-gsec/scip: ablation of the branch-and-cut components", "", *notes, ""]
    lines += [
        "| configuration | runs | proven optimal | median s | median CPU s | max s | "
        "mean final gap % | median nodes | s / all | nodes / all |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(r["config"], []).append(r)
    base = {r["instance"]: r for r in groups.get("all", [])}
    for label in [c for c in ABLATION if c in groups]:
        rs = groups[label]
        secs = [float(r["seconds"]) for r in rs]
        cpus = [float(r["cpu_seconds"]) for r in rs if r.get("cpu_seconds") not in ("", None)]
        gaps = [0.0 if r["gap"] in ("", None) else float(r["gap"]) for r in rs]
        nodes = [float(r["nodes"]) for r in rs if r["nodes"] not in ("", None)]
        lines.append(
            f"| {label} | {len(rs)} | {sum(r['status'] == 'optimal' for r in rs)} | "
            f"{statistics.median(secs):.2f} | "
            f"{f'{statistics.median(cpus):.2f}' if cpus else '-'} | {max(secs):.2f} | "
            f"{100 * statistics.fmean(gaps):.3f} | "
            f"{statistics.median(nodes) if nodes else '-'} | "
            f"{_ratio(rs, base, 'seconds')} | {_ratio(rs, base, 'nodes')} |"
        )
    lines += [
        "",
        "`s / all` and `nodes / all`: the median over the instances of the run's wall "
        "seconds (search nodes) divided by those of the same instance with every component "
        "on; above 1, the component off costs time (nodes).",
        "",
        "## Runs",
        "",
    ]
    lines += [
        "| instance | configuration | objective | bound | status | seconds | CPU s | nodes | "
        "valid |",
        "|---|---|---:|---:|---|---:|---:|---:|---|",
    ]
    rank = {c: i for i, c in enumerate(ABLATION)}
    for r in sorted(rows, key=lambda r: (r["instance"], rank.get(r["config"], 99))):
        lines.append(
            f"| {Path(r['instance']).name} | {r['config']} | {_fmt(r['objective'])} | "
            f"{_fmt(r['bound'])} | {r['status']} | {float(r['seconds']):.2f} | "
            f"{_fmt(r.get('cpu_seconds'))} | {_fmt(r['nodes'])} | "
            f"{'yes' if _truthy(r['valid']) else 'NO'} |"
        )
    atomic_write_text(path, "\n".join(lines) + "\n")


def _ablation_notes(
    limits: dict[str, float], load: tuple[float, float] | None, jobs: int = 1
) -> list[str]:
    return [
        _machine_line(load, jobs),
        "",
        f"Limits: classic {limits['gsec']:g} s, OPLib {limits['oplib']:g} s per run. "
        "`all`: every component on; `no-X`: all but X (cut families gsec = fractional "
        "max-flow GSECs, logical, conflict, blossom, cover; flags shrink, reachability, "
        "reduced_cost_fixing, heuristic_incumbents, branch_priority, root_converge); "
        "`defaults`: the "
        "solver's defaults. The mean final gap counts proven runs as 0.",
    ]


def ablation(args: argparse.Namespace, root: Path, console: Console) -> int:
    """The ``--ablation`` mode (see the module docstring)."""
    limits = {"gsec": args.time_limit, "oplib": args.oplib_limit}
    count, suffix = args.ablation_count, ""
    if args.quick:
        limits, count, suffix = {"gsec": 2.0, "oplib": 2.0}, min(count, 3), "_quick"
    kinds = ("classic", "oplib") if args.ablation_sets == "all" else (args.ablation_sets,)
    ranked_from = args.ablation_from or args.out
    instances = hardest_instances(ranked_from, count, kinds)
    if not instances:
        console.print(f"no gsec/scip runs to rank in {ranked_from}")
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"exact_ablation{suffix}.csv"
    load0 = os.getloadavg()[0]
    if not args.report_only:
        if args.fresh and path.exists():
            path.unlink()
        done = {(r["instance"], r["config"]) for r in _read_csv(path)}
        tasks = _ablation_tasks(root, instances, limits, done)
        console.print(f"{len(tasks)} ablation runs on {len(instances)} instances")
        _run(tasks, {"ablation": path}, args.jobs, console, load0, fields=ABLATION_FIELDS)
    load = None if args.report_only else (load0, os.getloadavg()[0])
    md = args.out / f"exact_ablation{suffix}.md"
    notes = [*_ablation_notes(limits, load, args.jobs), *_paragraphs(args.note)]
    write_ablation(_read_csv(path), md, notes)
    console.print(f"wrote {md}")
    return 0


def _parse_configs(args: argparse.Namespace) -> list[tuple[str, str]]:
    if args.formulations or args.backends:
        forms = (args.formulations or "gsec,flow,mtz").split(",")
        bes = (args.backends or "scip,highs,scipy,cvxpy").split(",")
        return [(f, b) for f in forms for b in bes]
    out = []
    for item in args.configs.split(","):
        form, _, be = item.partition(":")
        out.append((form.strip(), be.strip()))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (see the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sets", default="all", help="classic, oplib, all, or set names")
    p.add_argument("--configs", default=DEFAULT_CONFIGS, help="formulation:backend pairs")
    p.add_argument("--formulations", default=None, help="e.g. gsec,flow (with --backends)")
    p.add_argument("--backends", default=None, help="e.g. scip,highs (with --formulations)")
    p.add_argument("--time-limit", type=float, default=30.0, help="GSEC limit, classic sets")
    p.add_argument("--oplib-limit", type=float, default=120.0, help="GSEC limit, OPLib")
    p.add_argument("--short-limit", type=float, default=10.0, help="MTZ and flow limit")
    p.add_argument("--max-n", type=int, default=150, help="largest OPLib instance")
    p.add_argument("--min-n", type=int, default=0, help="smallest instance (e.g. 151)")
    p.add_argument("--jobs", type=int, default=1, help="parallel worker processes")
    p.add_argument("--quick", action="store_true", help="a few small instances, short limits")
    p.add_argument("--fresh", action="store_true", help="ignore runs already in the CSV")
    p.add_argument("--report-only", action="store_true", help="rewrite reports from the CSV")
    p.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    p.add_argument("--note", action="append", default=[], help="extra line for the reports")
    p.add_argument("--ablation", action="store_true", help="milp-gsec component ablation")
    p.add_argument("--ablation-count", type=int, default=20, help="hardest instances to take")
    p.add_argument(
        "--ablation-sets", choices=("classic", "oplib", "all"), default="all",
        help="which runs to rank the hardest instances from",
    )  # fmt: skip
    p.add_argument(
        "--ablation-from", type=Path, default=None,
        help="results folder whose CSVs rank the instances (default: --out)",
    )  # fmt: skip
    args = p.parse_args(argv)
    console = Console()
    root = benchmark_dir()
    if root is None:
        console.print("benchmark folder not found (set EACE_BENCHMARKS)")
        return 2
    if args.ablation:
        return ablation(args, root, console)
    if args.sets == "classic":
        sets = list(CLASSIC)
    elif args.sets == "oplib":
        sets = list(OPLIB)
    elif args.sets == "all":
        sets = [*CLASSIC, *OPLIB]
    else:
        sets = args.sets.split(",")
    limits = {"gsec": args.time_limit, "oplib": args.oplib_limit, "short": args.short_limit}
    configs = _parse_configs(args)
    suffix = ""
    if args.quick:
        limits = {"gsec": 10.0, "oplib": 10.0, "short": 5.0}
        args.max_n = min(args.max_n, 52)
        suffix = "_quick"
    args.out.mkdir(parents=True, exist_ok=True)
    kinds = [k for k, group in (("classic", CLASSIC), ("oplib", OPLIB)) if set(sets) & set(group)]
    csv_paths = {k: args.out / f"exact_{k}{suffix}.csv" for k in kinds}
    load0 = os.getloadavg()[0]
    if not args.report_only:
        done: set[tuple[str, str, str]] = set()
        for path in csv_paths.values():
            if args.fresh and path.exists():
                path.unlink()
            done |= {(r["instance"], r["formulation"], r["backend"]) for r in _read_csv(path)}
        tasks = _tasks(root, sets, configs, limits, args.max_n, done, args.min_n)
        if args.quick:
            tasks = [t for t in tasks if t["n_nodes"] <= 33 or t["set"] == "oplib_gen1"][:40]
        rank = {c: i for i, c in enumerate(configs)}
        tasks.sort(key=lambda t: (rank[(t["formulation"], t["backend"])], t["n_nodes"]))
        console.print(f"{len(tasks)} runs, {args.jobs} worker(s)")
        _run(tasks, csv_paths, args.jobs, console, load0)
    load1 = os.getloadavg()[0]
    for k, path in csv_paths.items():
        rows = _read_csv(path)
        if not rows:
            continue
        title = "Exact solvers on the classic OP instances" if k == "classic" else (
            f"Exact solvers on OPLib gen1-3, {args.min_n} <= n <= {args.max_n}"
        )  # fmt: skip
        md = args.out / f"exact_{k}{suffix}.md"
        load = None if args.report_only else (load0, load1)
        write_report(
            rows, md, title, [*_notes(k, limits, load, args.jobs), *_paragraphs(args.note)]
        )
        _print_summary(console, rows, k)
        console.print(f"wrote {md}")
    return 0


def _run(
    tasks: list[dict[str, Any]],
    csv_paths: dict[str, Path],
    jobs: int,
    console: Console,
    load0: float,
    fields: tuple[str, ...] = FIELDS,
) -> None:
    writers = {}
    handles = []
    for k, path in csv_paths.items():
        new = not path.exists()
        fh = path.open("a", newline="")
        handles.append(fh)
        w = csv.DictWriter(fh, fieldnames=fields)
        if new:
            w.writeheader()
        writers[k] = (w, fh)
    try:
        with (
            Progress(console=console) as progress,
            ProcessPoolExecutor(max_workers=jobs, initializer=warm_up) as ex,
        ):
            bar = progress.add_task("solving", total=len(tasks))
            futures = {ex.submit(run_one, t): t for t in tasks}
            for fut in as_completed(futures):
                row = fut.result()
                kind = "oplib" if row["set"].startswith("oplib") else "classic"
                w, fh = writers["ablation" if "config" in row else kind]
                w.writerow(row)
                fh.flush()
                mark = "" if row["valid"] else " INVALID"
                label = row.get("config", f"{row['formulation']}/{row['backend']}")
                progress.console.print(
                    f"{Path(row['instance']).name} {label}: "
                    f"{row['status']} {row['objective']:g} (best {row['best_known']:g}) "
                    f"{row['seconds']:.1f} s{mark}"
                )
                progress.advance(bar)
    finally:
        for fh in handles:
            fh.close()


def _print_summary(console: Console, rows: list[dict[str, Any]], kind: str) -> None:
    table = Table(title=f"exact solvers, {kind}")
    for col in ("formulation", "backend", "runs", "optimal", "= best", "median s", "max s"):
        table.add_column(col)
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["formulation"], r["backend"]), []).append(r)
    for (form, be), rs in sorted(groups.items()):
        secs = [float(r["seconds"]) for r in rs]
        table.add_row(
            form, be, str(len(rs)), str(sum(r["status"] == "optimal" for r in rs)),
            str(sum(_truthy(r["matches_best"]) for r in rs)),
            f"{statistics.median(secs):.2f}", f"{max(secs):.2f}",
        )  # fmt: skip
    console.print(table)


if __name__ == "__main__":
    sys.exit(main())
