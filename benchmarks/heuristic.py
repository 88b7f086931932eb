"""GRASP on the classic OP benchmarks (Tsiligirides 1-3, Chao 64/66) and on OPLib gen1-3.

For every instance and seed, ``grasp`` runs under a per-run time limit, the route is checked
with the validator and compared with ``best_known.csv``. Reported per instance: the median
and best objective over the seeds, the gap of the median to the best known value
(``100 (best_known - median) / best_known``; negative when grasp beats it), the time to the
best solution and the time used. Outputs:

* ``benchmarks/results/heuristic_classic.md`` / ``.csv`` (10 seeds, 1 s per run by default),
* ``benchmarks/results/heuristic_oplib.md`` / ``.csv`` (OPLib ``n <= --max-n``, 10 s).

The time limit is measured in process CPU seconds by default (``--clock cpu``): the machine
is shared with other jobs and wall-clock limits would measure the load, not the solver. Wall
seconds are recorded too. On instances whose best known value is proven optimal the run also
stops when it reaches that value (``TargetObjective``), which cannot change its objective.
Rows are appended to the CSV as they finish and the Markdown is rewritten from the CSV, so an
interrupted run keeps its results (``--report-only`` rewrites the reports).

Run: ``.venv/bin/python benchmarks/heuristic.py [--quick] [--sets classic|oplib|all]
[--seeds K] [--time-limit S] [--max-n 400]``.
"""

from __future__ import annotations

import argparse
import csv
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir, iter_benchmark_files, load_best_known
from eace_opt.solvers import solve
from eace_opt.solvers.grasp.stop import MaxRuntime
from eace_opt.validation import validate

RESULTS = Path(__file__).resolve().parent / "results"
CLASSIC = ("tsiligirides_1", "tsiligirides_2", "tsiligirides_3", "chao_64", "chao_66")
OPLIB = ("oplib_gen1", "oplib_gen2", "oplib_gen3")
FIELDS = (
    "set", "instance", "n", "best_known", "proven_optimal", "seed", "time_limit", "clock",
    "objective", "valid", "iterations", "time_to_best_s", "cpu_s", "wall_s",
)  # fmt: skip


def machine_line() -> str:
    """One line describing the machine (it is shared with other jobs)."""
    import os

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"{os.cpu_count()} cores, {platform.machine()}, Python {platform.python_version()}, "
        "shared with other developers' jobs (load varies; timings pessimistic; "
        f"1-min load average {load:.1f} when this report was written)"
    )


def warm_up() -> None:
    """Compile / load the numba kernels outside any clock."""
    inst = OPInstance.from_coords([[0, 0], [1, 0], [0, 1], [1, 1]], [0, 1, 2, 0], budget=4, end=3)
    solve(inst, "grasp", iterations=3, seed=0)
    tour = OPInstance.from_coords([[0, 0], [1, 0], [0, 1], [1, 1]], [0, 1, 2, 1], budget=3)
    solve(tour, "grasp", iterations=3, seed=0)


def run_one(
    inst: OPInstance, best: float, proven: bool, seed: int, limit: float, clock: str
) -> dict[str, Any]:
    """One grasp run, validated."""
    target = best if proven else None
    res = solve(inst, "grasp", seed=seed, stop=MaxRuntime(limit, clock=clock), target=target)
    report = validate(inst, res)
    return {
        "seed": seed,
        "time_limit": limit,
        "clock": clock,
        "objective": res.objective,
        "valid": report.ok,
        "iterations": res.stats.get("iterations", 0),
        "time_to_best_s": round(float(res.stats.get("time_to_best_s", 0.0)), 4),
        "cpu_s": round(float(res.stats.get("cpu_s", 0.0)), 4),
        "wall_s": round(res.runtime_s, 4),
    }


def read_rows(path: Path) -> list[dict[str, str]]:
    """Rows of a results CSV (empty when absent)."""
    if not path.is_file():
        return []
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _done(csv_path: Path) -> set[tuple[str, int]]:
    return {(r["instance"], int(r["seed"])) for r in read_rows(csv_path)}


def summarise(rows: list[dict[str, str]]) -> list[dict[str, Any]]:
    """Per-instance summary: median / best objective over seeds and gaps."""
    by: dict[str, list[dict[str, str]]] = {}
    seen = set()
    for r in rows:  # a seed run twice (two workers) counts once
        if (r["instance"], r["seed"]) in seen:
            continue
        seen.add((r["instance"], r["seed"]))
        by.setdefault(r["instance"], []).append(r)
    out = []
    for name, rs in by.items():
        objs = [float(r["objective"]) for r in rs]
        bk = float(rs[0]["best_known"])
        med = statistics.median(objs)
        out.append(
            {
                "set": rs[0]["set"],
                "instance": name,
                "n": int(rs[0]["n"]),
                "best_known": bk,
                "proven": rs[0]["proven_optimal"] == "True",
                "seeds": len(rs),
                "median": med,
                "best": max(objs),
                "gap": 100.0 * (bk - med) / bk if bk else 0.0,
                "all_valid": all(r["valid"] == "True" for r in rs),
                "ttb": statistics.median(float(r["time_to_best_s"]) for r in rs),
                "cpu": max(float(r["cpu_s"]) for r in rs),
                "wall": max(float(r["wall_s"]) for r in rs),
                "iters": statistics.median(int(r["iterations"]) for r in rs),
            }
        )
    return sorted(out, key=lambda s: (s["set"], s["n"], s["instance"]))


def summary_lines(inst: list[dict[str, Any]], label: str) -> list[str]:
    """Markdown summary table per set and overall."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for s in inst:
        groups.setdefault(s["set"], []).append(s)
    if len(groups) > 1:
        groups[f"all {label}"] = inst
    lines = [
        "| set | instances | median reaches best known | mean gap (gap<0 counted 0) |"
        " mean signed gap | max gap | beats best known | all routes valid | max CPU s |"
        " max wall s |",
        "|---|---:|---:|---:|---:|---:|---:|---|---:|---:|",
    ]
    for g, ss in groups.items():
        hit = sum(s["gap"] <= 1e-9 for s in ss)
        clipped = [max(s["gap"], 0.0) for s in ss]
        lines.append(
            f"| {g} | {len(ss)} | {hit} ({100 * hit / len(ss):.1f} %) |"
            f" {statistics.mean(clipped):.3f} % | {statistics.mean(s['gap'] for s in ss):.3f} % |"
            f" {max(s['gap'] for s in ss):.2f} % | {sum(s['gap'] < -1e-9 for s in ss)} |"
            f" {'yes' if all(s['all_valid'] for s in ss) else 'NO'} |"
            f" {max(s['cpu'] for s in ss):.2f} | {max(s['wall'] for s in ss):.2f} |"
        )
    return lines


def write_report(csv_path: Path, md_path: Path, title: str, args: argparse.Namespace) -> None:
    """Rewrite the Markdown report from the CSV."""
    rows = read_rows(csv_path)
    if not rows:
        return
    inst = summarise(rows)
    lo, hi = min(s["seeds"] for s in inst), max(s["seeds"] for s in inst)
    seeds = str(hi) if lo == hi else f"{lo}-{hi}"
    limit = rows[0]["time_limit"]
    clock = rows[0]["clock"]
    lines = [
        f"# {title}",
        "",
        f"`grasp` (default options), {seeds} seeds per instance, time limit {limit} s of "
        f"{'process CPU' if clock == 'cpu' else 'wall-clock'} time per run; on instances "
        "whose best known value is proven optimal a run also stops when it reaches it. "
        "Gap = 100 (best known - median over seeds) / best known; negative = better than the "
        "best known value in `best_known.csv`. Every route was checked with "
        "`eace_opt.validation.validate`.",
        "",
        f"Machine: {machine_line()}.",
        "",
        *summary_lines(inst, title.split()[-1]),
        "",
        "## Per instance",
        "",
        "| set | instance | n | best known | proven | median | best | gap % | iterations |"
        " time to best (wall) s | CPU s | wall s |",
        "|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in inst:
        lines.append(
            f"| {s['set']} | {s['instance']} | {s['n']} | {s['best_known']:g} |"
            f" {'yes' if s['proven'] else 'no'} | {s['median']:g} | {s['best']:g} |"
            f" {s['gap']:.2f} | {s['iters']:g} | {s['ttb']:.3f} | {s['cpu']:.2f} |"
            f" {s['wall']:.2f} |"
        )
    md_path.write_text("\n".join(lines) + "\n")


def run_set(
    name: str, sets: tuple[str, ...], seeds: int, limit: float, args: argparse.Namespace
) -> None:
    """Run grasp over the instances of ``sets`` and write the ``heuristic_<name>`` reports."""
    root = benchmark_dir()
    if root is None:
        sys.exit("benchmark folder not found (set EACE_BENCHMARKS)")
    best = load_best_known(root)
    csv_path = RESULTS / f"heuristic_{name}{args.suffix}.csv"
    md_path = RESULTS / f"heuristic_{name}{args.suffix}.md"
    done = {(r["instance"], int(r["seed"])) for r in read_rows(csv_path)}
    files = []
    for path in iter_benchmark_files(root, sets):
        rel = path.relative_to(root).as_posix()
        row = best.get(rel)
        if row is None or row.n_nodes > args.max_n:
            continue
        files.append((row.n_nodes, rel, path, row))
    files.sort(key=lambda t: (t[0], t[1]), reverse=args.descending)
    if args.quick:
        files = files[:: max(1, len(files) // 6)]
    new = not csv_path.is_file()
    console = Console()
    with csv_path.open("a", newline="") as fh, Progress(console=console) as progress:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        if new:
            writer.writeheader()
        task = progress.add_task(f"grasp {name}", total=len(files) * seeds)
        for seed in range(seeds):  # every instance once before the next seed
            for _, rel, path, row in files:
                if (rel, seed) in done or (rel, seed) in _done(csv_path):
                    progress.advance(task)  # done before, or by a second worker
                    continue
                inst = read_instance(path)
                assert isinstance(inst, OPInstance)
                out = run_one(inst, row.best_known, row.proven_optimal, seed, limit, args.clock)
                writer.writerow(
                    {
                        "set": row.set,
                        "instance": rel,
                        "n": row.n_nodes,
                        "best_known": row.best_known,
                        "proven_optimal": row.proven_optimal,
                        **out,
                    }
                )
                fh.flush()
                progress.advance(task)
                write_report(csv_path, md_path, f"GRASP on {name}", args)
    write_report(csv_path, md_path, f"GRASP on {name}", args)
    table = Table(title=f"grasp on {name}")
    lines = summary_lines(summarise(read_rows(csv_path)), name)
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    for h in header:
        table.add_column(h)
    for line in lines[2:]:
        table.add_row(*[c.strip() for c in line.strip("|").split("|")])
    console.print(table)


def numba_gain(iterations: int = 20) -> None:
    """CPU time of the same grasp run with and without numba (subprocesses), same route."""
    import json
    import os
    import subprocess

    root = benchmark_dir()
    if root is None:
        sys.exit("benchmark folder not found (set EACE_BENCHMARKS)")
    files = ["chao/set_66/set_66_1_080.txt", "oplib/instances/gen2/eil76-gen2-50.oplib"]
    code = (
        "import json, sys, time\n"
        "from eace_opt.io import read_instance\n"
        "from eace_opt.solvers import solve\n"
        "inst = read_instance(sys.argv[1])\n"
        "solve(inst, 'grasp', iterations=2, seed=0)\n"
        "t = time.process_time()\n"
        f"r = solve(inst, 'grasp', iterations={iterations}, seed=0)\n"
        "print(json.dumps([time.process_time() - t, r.objective, list(r.route)]))\n"
    )
    lines = [
        "# numba gain of the grasp kernels",
        "",
        f"Same run (`iterations={iterations}`, seed 0) compiled with numba and with "
        "`NUMBA_DISABLE_JIT=1` (plain Python); CPU seconds of the run, compilation excluded.",
        "",
        f"Machine: {machine_line()}.",
        "",
        "| instance | numba CPU s | plain Python CPU s | speed-up | same route |",
        "|---|---:|---:|---:|---|",
    ]
    for f in files:
        out = {}
        for jit in ("1", "0"):
            env = dict(os.environ, NUMBA_DISABLE_JIT="0" if jit == "1" else "1")
            proc = subprocess.run(
                [sys.executable, "-c", code, str(root / f)],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
            out[jit] = json.loads(proc.stdout.strip().splitlines()[-1])
        on, off = out["1"], out["0"]
        lines.append(
            f"| {f} | {on[0]:.3f} | {off[0]:.2f} | {off[0] / max(on[0], 1e-9):.0f}x |"
            f" {'yes' if on[2] == off[2] else 'no'} |"
        )
        print(lines[-1])
    (RESULTS / "heuristic_numba.md").write_text("\n".join(lines) + "\n")


COMPARE_SET = (
    "tsiligirides/set_2/tsiligirides_problem_2_budget_15.txt",
    "tsiligirides/set_1/tsiligirides_problem_1_budget_40.txt",
    "chao/set_64/set_64_1_30.txt",
    "oplib/instances/gen1/att48-gen1-50.oplib",
    "oplib/instances/gen2/eil51-gen2-50.oplib",
)
"""A mixed set (paths and tours, real and integer distances) for the ``eace compare`` demo."""


def compare_demo(limit: float, seeds: int) -> None:
    """Run ``eace compare`` (milp-gsec against grasp) on :data:`COMPARE_SET`; keep its output."""
    import contextlib
    import io

    from eace_opt.cli import main as eace

    root = benchmark_dir()
    if root is None:
        sys.exit("benchmark folder not found (set EACE_BENCHMARKS)")
    files = [str(root / f) for f in COMPARE_SET]
    out_dir = RESULTS / "heuristic_compare"
    buf = io.StringIO()
    args = ["compare", *files, "--solvers", "milp-gsec,grasp", "--time-limit", str(limit)]
    args += ["--seeds", str(seeds), "--output", str(out_dir), "--force"]
    with contextlib.redirect_stdout(buf):
        code = eace(args)
    text = buf.getvalue().replace(str(RESULTS.parent.parent) + "/", "")
    print(text)
    shown = " ".join(["eace", *args[:1], *COMPARE_SET, *args[1 + len(files) :]])
    (RESULTS / "heuristic_compare.md").write_text(
        "# eace compare: exact (milp-gsec) against grasp on a mixed set\n\n"
        f"Machine: {machine_line()}.\n\n"
        f"Command (instance paths relative to the benchmark folder; exit code {code}):\n\n"
        f"```\n{shown.replace(str(out_dir), 'benchmarks/results/heuristic_compare')}\n```\n\n"
        "`bound` is the certified upper bound (the exact solver's bound, or the LP relaxation "
        "when smaller); `gap bound %` is the gap of each median objective to it.\n\n"
        f"```\n{text}```\n"
    )


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="a few instances, 2 seeds, short limit")
    ap.add_argument("--sets", default="all", choices=("classic", "oplib", "all"))
    ap.add_argument("--seeds", type=int, default=None, help="seeds (default 10 classic, 3 OPLib)")
    ap.add_argument("--classic-limit", type=float, default=1.0)
    ap.add_argument("--oplib-limit", type=float, default=10.0)
    ap.add_argument("--oplib-seeds", type=int, default=3)
    ap.add_argument("--max-n", type=int, default=400)
    ap.add_argument("--clock", default="cpu", choices=("cpu", "wall"))
    ap.add_argument("--suffix", default="", help="suffix of the output file names")
    ap.add_argument(
        "--descending",
        action="store_true",
        help="largest instances first (a second worker; runs already in the CSV are skipped)",
    )
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--numba-gain", action="store_true", help="only measure the numba speed-up")
    ap.add_argument("--compare-demo", action="store_true", help="only the eace compare demo")
    args = ap.parse_args(argv)
    RESULTS.mkdir(parents=True, exist_ok=True)
    if args.numba_gain:
        numba_gain()
        return 0
    if args.compare_demo:
        compare_demo(args.classic_limit * 10, 3)
        return 0
    if args.quick:
        args.suffix = args.suffix or "_quick"
    jobs = []
    if args.sets in ("classic", "all"):
        seeds = args.seeds or (2 if args.quick else 10)
        jobs.append(("classic", CLASSIC, seeds, 0.2 if args.quick else args.classic_limit))
    if args.sets in ("oplib", "all"):
        seeds = args.seeds or (1 if args.quick else args.oplib_seeds)
        jobs.append(("oplib", OPLIB, seeds, 1.0 if args.quick else args.oplib_limit))
    if args.report_only:
        for name, *_ in jobs:
            write_report(
                RESULTS / f"heuristic_{name}{args.suffix}.csv",
                RESULTS / f"heuristic_{name}{args.suffix}.md",
                f"GRASP on {name}",
                args,
            )
        return 0
    t0 = time.perf_counter()
    warm_up()
    print(f"kernels ready in {time.perf_counter() - t0:.1f} s")
    for name, sets, seeds, limit in jobs:
        run_set(name, sets, seeds, limit, args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
