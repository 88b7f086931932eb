"""GRASP and the sparse LP bound on the large OPLib instances (417-7397 nodes, generations 1-3).

Every instance runs in a fresh Python process (so its peak resident memory is its own): read
the file, run ``grasp`` under ``--limit`` seconds (process CPU time by default, ``--clock``),
validate the route, record it (OPLib node numbers from 1, joined by ``-``), the time to the
first solution, the iterations and the peak RSS;
then, when ``n <= --bound-max-n``, compute the certified sparse LP bound
(:func:`eace_opt.solvers.sparse_bound.sparse_lp_bound`, at most ``--bound-limit`` seconds) and
the proven gap ``100 (bound - value) / bound``. Values are compared with the EA4OP routes of
``oplib-large/best_known.csv`` (heuristic values, none proven).

Outputs (``--out``, default ``benchmarks/results/op_scale.md``): the Markdown report, the CSV
beside it (one row per instance and time limit; rows of other limits are kept, so a 60 s and
a 600 s run share one report), a log-log PNG of the time per GRASP iteration and of the peak
memory against ``n`` with fitted exponents, and ``<out>.runs.json`` with the command and the
``uptime`` before and after every run. Rows already in the CSV for the same instance and limit
are skipped (``--fresh`` starts over). ``--stop-after-min M`` starts no instance after M
wall minutes (the running ones finish), so a sweep of many hours (the 600 s limit on all
123 is about 10 h on two workers) can be split into parts; the run record says how many ran.

``--bounds-only`` computes the bound alone for every instance with ``n <= --bound-max-n``
(one fresh process each, wall and process CPU seconds recorded) into ``<out>-bounds.csv``
and checks it against the GRASP value already in the CSV; the report takes the lowest bound
of either file, so the proven gap of a GRASP run needs no second GRASP run.

Data: ``$EACE_BENCHMARKS/oplib-large`` or ``../shared/benchmarks/op/oplib-large`` next to the
repository; without it the script says so and exits without writing anything.

Run: ``.venv/bin/python benchmarks/op_scale.py --limit 60 --workers 2
[--instances pr1002,rat783] [--bound-limit 120] [--out benchmarks/results/op_scale.md]``;
``--bounds-only --workers 2 --bound-limit 120`` adds the bounds.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from eace_opt.atomic import atomic_write_text
from eace_opt.io.benchmarks import benchmark_dir

RESULTS = Path(__file__).resolve().parent / "results"
BANDS = ((401, 1000), (1001, 2000), (2001, 7397))
FIELDS = (
    "instance", "set", "n", "budget", "best_known", "limit", "clock", "seed", "objective",
    "valid", "violation", "iterations", "time_to_first_s", "time_to_best_s", "cpu_s", "wall_s",
    "s_per_iteration", "rss_grasp_mb", "bound", "bound_s", "bound_rounds", "bound_priced",
    "rss_mb", "error", "route",
)  # fmt: skip
BOUND_FIELDS = (
    "instance", "set", "n", "bound_limit", "bound", "lp_value", "bound_s", "bound_cpu_s",
    "bound_rounds", "bound_cuts", "bound_edges", "bound_priced", "grasp_objective", "gap_pct",
    "rss_mb", "error",
)  # fmt: skip


def data_dir() -> Path | None:
    """The ``oplib-large`` folder, or None when absent."""
    root = benchmark_dir()
    if root is None:
        return None
    large = root / "oplib-large"
    return large if (large / "best_known.csv").is_file() else None


def best_known(root: Path) -> list[dict[str, str]]:
    """Rows of ``best_known.csv``."""
    with (root / "best_known.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def _rss_mb() -> float:
    """Peak resident set size of this process in MiB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def child(args: argparse.Namespace) -> None:
    """Run one instance in this (fresh) process and print one JSON line."""
    from eace_opt.io.oplib import read_oplib
    from eace_opt.solvers.grasp import solve_grasp, warm_up
    from eace_opt.solvers.grasp.stop import MaxRuntime
    from eace_opt.solvers.sparse_bound import proven_gap, sparse_lp_bound
    from eace_opt.validation import validate

    out: dict[str, Any] = {}
    try:
        warm_up()
        inst = read_oplib(Path(args.child))
        res = solve_grasp(inst, seed=args.seed, stop=MaxRuntime(args.limit, clock=args.clock))
        report = validate(inst, res)
        it = int(res.stats.get("iterations", 0))
        cpu = float(res.stats.get("cpu_s", 0.0))
        out.update(
            objective=res.objective,
            valid=report.ok,
            violation="" if report.ok else report.violations[0],
            iterations=it,
            time_to_first_s=round(float(res.stats.get("time_to_first_s") or 0.0), 4),
            time_to_best_s=round(float(res.stats.get("time_to_best_s", 0.0)), 4),
            cpu_s=round(cpu, 3),
            wall_s=round(res.runtime_s, 3),
            s_per_iteration=cpu / it if it else "",
            rss_grasp_mb=round(_rss_mb(), 1),
            route="-".join(str(v + 1) for v in res.route),
        )
        if inst.num_nodes <= args.bound_max_n and args.bound_limit > 0:
            t0 = time.perf_counter()
            b = sparse_lp_bound(inst, time_limit=args.bound_limit)
            proven_gap(res.objective, b.bound)  # raises if the value is above the bound
            out.update(
                bound=b.bound,
                bound_s=round(time.perf_counter() - t0, 2),
                bound_rounds=b.rounds,
                bound_priced=b.priced,
            )
    except Exception as exc:  # reported in the row, the sweep goes on
        out["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
    out["rss_mb"] = round(_rss_mb(), 1)
    print(json.dumps(out))


def bound_child(args: argparse.Namespace) -> None:
    """Compute the sparse LP bound of one instance in this (fresh) process; one JSON line."""
    from eace_opt.io.oplib import read_oplib
    from eace_opt.solvers.sparse_bound import sparse_lp_bound

    out: dict[str, Any] = {}
    try:
        inst = read_oplib(Path(args.child))
        t0, c0 = time.perf_counter(), time.process_time()
        b = sparse_lp_bound(inst, time_limit=args.bound_limit)
        out.update(
            bound=b.bound,
            lp_value=round(b.lp_value, 4),
            bound_s=round(time.perf_counter() - t0, 2),
            bound_cpu_s=round(time.process_time() - c0, 2),
            bound_rounds=b.rounds,
            bound_cuts=b.cuts,
            bound_edges=b.edges,
            bound_priced=b.priced,
        )
    except Exception as exc:  # reported in the row, the sweep goes on
        out["error"] = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
    out["rss_mb"] = round(_rss_mb(), 1)
    print(json.dumps(out))


def _child_json(cmd: list[str]) -> dict[str, Any]:
    """Run a child process with one BLAS thread; its last JSON line, or the error."""
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    data: dict[str, Any] = json.loads(lines[-1]) if lines else {}
    if not lines:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        data["error"] = f"process exited with {proc.returncode}: {tail}"[:300]
    return data


def run_bound(
    row: dict[str, str], root: Path, args: argparse.Namespace, grasp: float | None
) -> dict[str, Any]:
    """Bound one instance in a fresh process and check it against the recorded GRASP value
    ``grasp`` (None: no valid GRASP row); returns its bounds-CSV row."""
    from eace_opt.solvers.sparse_bound import proven_gap

    cmd = [
        sys.executable, __file__, "--child", str(root / row["instance_file"]), "--bounds-only",
        "--bound-limit", str(args.bound_limit),
    ]  # fmt: skip
    data = _child_json(cmd)
    if grasp is not None and _num(str(data.get("bound", ""))) is not None:
        try:
            data["gap_pct"] = round(proven_gap(grasp, float(data["bound"])), 4)
        except ValueError as exc:
            data["error"] = f"ValueError: {exc}"
        data["grasp_objective"] = grasp
    base = {
        "instance": Path(row["instance_file"]).stem,
        "set": row["set"],
        "n": int(row["n_nodes"]),
        "bound_limit": args.bound_limit,
    }
    return {k: {**base, **data}.get(k, "") for k in BOUND_FIELDS}


def run_instance(row: dict[str, str], root: Path, args: argparse.Namespace) -> dict[str, Any]:
    """Run one instance in a fresh process; returns its CSV row."""
    cmd = [
        sys.executable, __file__, "--child", str(root / row["instance_file"]),
        "--limit", str(args.limit), "--clock", args.clock, "--seed", str(args.seed),
        "--bound-limit", str(args.bound_limit), "--bound-max-n", str(args.bound_max_n),
    ]  # fmt: skip
    data = _child_json(cmd)
    name = Path(row["instance_file"]).stem
    base = {
        "instance": name,
        "set": row["set"],
        "n": int(row["n_nodes"]),
        "budget": row["budget"],
        "best_known": float(row["best_known"]),
        "limit": args.limit,
        "clock": args.clock,
        "seed": args.seed,
    }
    return {k: {**base, **data}.get(k, "") for k in FIELDS}


def read_rows(path: Path) -> list[dict[str, str]]:
    """Rows of the results CSV (empty when absent)."""
    if not path.is_file():
        return []
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def append_row(path: Path, row: dict[str, Any], fields: Sequence[str] = FIELDS) -> None:
    """Append one row, writing the header first when the file is new (and the whole file
    again, atomically, with the current header when it was written with other columns; only
    the header line is read otherwise)."""
    header: list[str] = []
    if path.is_file():
        with path.open(newline="") as fh:
            header = next(csv.reader(fh), [])
    if header and header != list(fields):
        old = read_rows(path)
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=fields)
        w.writeheader()
        w.writerows({k: r.get(k, "") for k in fields} for r in old)
        atomic_write_text(path, buf.getvalue())
    new = not path.is_file()
    with path.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        if new:
            w.writeheader()
        w.writerow(row)


def uptime() -> str:
    """The output of ``uptime`` (load averages), or why it is missing."""
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError) as exc:
        return f"uptime unavailable ({exc})"


def _num(x: str) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def fit_exponent(ns: Iterable[float], ys: Iterable[float]) -> float | None:
    """Slope of ``log y`` against ``log n`` (least squares); None with fewer than 2 points."""
    pts = [(math.log(n), math.log(y)) for n, y in zip(ns, ys, strict=True) if n > 0 and y > 0]
    if len(pts) < 2 or len({p[0] for p in pts}) < 2:
        return None
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def _band(n: int) -> str:
    for lo, hi in BANDS:
        if lo <= n <= hi:
            return f"{lo}-{hi}"
    return "other"


def _fmt(v: float | None, digits: int = 1) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def figure(rows: list[dict[str, str]], path: Path) -> tuple[float | None, float | None]:
    """Log-log PNG of seconds per iteration and peak RSS against n; the two fitted exponents."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    it: list[tuple[int, float]] = []
    mem: list[tuple[int, float]] = []
    for r in rows:
        t, m = _num(r["s_per_iteration"]), _num(r["rss_grasp_mb"])
        if t:
            it.append((int(r["n"]), t))
        if m:
            mem.append((int(r["n"]), m))
    e_it = fit_exponent([n for n, _ in it], [y for _, y in it])
    e_mem = fit_exponent([n for n, _ in mem], [y for _, y in mem])
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, pts, e, label in (
        (axes[0], it, e_it, "CPU s per GRASP iteration"),
        (axes[1], mem, e_mem, "peak RSS of the GRASP process (MiB)"),
    ):
        if pts:
            ax.loglog([n for n, _ in pts], [y for _, y in pts], "o", ms=3)
        ax.set_xlabel("n (nodes)")
        ax.set_ylabel(label)
        ax.set_title(f"fitted exponent {_fmt(e, 2)}")
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return e_it, e_mem


def bounds_csv(md_path: Path) -> Path:
    """The CSV of ``--bounds-only`` runs beside the report ``md_path``."""
    return md_path.with_name(md_path.stem + "-bounds.csv")


def bound_summary(
    by: dict[str, dict[float, dict[str, str]]],
    bounds: dict[str, float],
    bound_time: dict[str, tuple[float | None, float | None]],
    bound_rows: list[dict[str, str]],
) -> list[str]:
    """Lines of the bound section: how many instances up to the largest bounded size carry a
    proven gap, the median and worst gap of the best GRASP value, and the bound's cost."""
    if not bounds:
        return []
    top = max(int(next(iter(by[k].values()))["n"]) for k in bounds if k in by)
    within = [k for k, per in by.items() if int(next(iter(per.values()))["n"]) <= top]
    gaps = []
    for k in within:
        objs = [float(r["objective"]) for r in by[k].values() if r["valid"] == "True"]
        if k in bounds and objs:
            gaps.append(100 * (bounds[k] - max(objs)) / bounds[k])
    walls = [w for w, _ in bound_time.values() if w is not None]
    cpus = [c for _, c in bound_time.values() if c is not None]
    limits = sorted({r["bound_limit"] for r in bound_rows if r["bound_limit"]})
    errors = [f"{r['instance']}: {r['error']}" for r in bound_rows if r["error"]]
    out = [
        "",
        "## Proven gaps",
        "",
        f"* {len(gaps)} of the {len(within)} instances with n <= {top} carry a proven gap "
        "(certified sparse LP bound against the best valid GRASP value)",
    ]
    if gaps:
        out.append(
            f"* gap: median {statistics.median(gaps):.2f} %, mean {statistics.mean(gaps):.2f} %,"
            f" max {max(gaps):.2f} %"
        )
    if walls:
        cpu_part = f", CPU median {statistics.median(cpus):.1f} s" if cpus else ""
        lim = f" (limit {', '.join(limits)} s)" if limits else ""
        out.append(
            f"* bound time{lim}: wall median {statistics.median(walls):.1f} s, "
            f"max {max(walls):.1f} s{cpu_part}"
        )
    out += [f"* bound error: {e}" for e in errors]
    return out


def report(csv_path: Path, md_path: Path, runs_path: Path) -> None:
    """Rewrite the Markdown report and the figure from the CSV."""
    rows = read_rows(csv_path)
    runs = json.loads(runs_path.read_text()) if runs_path.is_file() else []
    limits = sorted({float(r["limit"]) for r in rows})
    by: dict[str, dict[float, dict[str, str]]] = {}
    for r in rows:
        by.setdefault(r["instance"], {})[float(r["limit"])] = r
    bound_rows = read_rows(bounds_csv(md_path))
    bounds: dict[str, float] = {}
    bound_time: dict[str, tuple[float | None, float | None]] = {}
    for r in rows:
        b = _num(r["bound"])
        if b is not None and b < bounds.get(r["instance"], math.inf):
            bounds[r["instance"]] = b
            bound_time[r["instance"]] = (_num(r["bound_s"]), None)
    for r in bound_rows:
        b = _num(r["bound"])
        if b is not None and not r["error"] and b < bounds.get(r["instance"], math.inf):
            bounds[r["instance"]] = b
            bound_time[r["instance"]] = (_num(r["bound_s"]), _num(r["bound_cpu_s"]))
    png = md_path.with_suffix(".png")
    e_it, e_mem = figure(rows, png) if rows else (None, None)
    lines = [
        "# GRASP and the sparse LP bound on the large OPLib instances",
        "",
        "Written by `benchmarks/op_scale.py` (one fresh process per instance; time limits in "
        "process CPU seconds unless the clock column says wall; EA4OP values are heuristic, "
        "none proven). Gap = 100 (bound - GRASP) / bound, from the certified sparse LP bound "
        "(n <= the bound limit); shortfall = 100 (EA4OP - GRASP) / EA4OP.",
        "",
        f"Machine: {os.cpu_count()} cores, {platform.machine()}, Python "
        f"{platform.python_version()}.",
        "",
        "## Runs",
        "",
    ]
    for run in runs:
        lines += [
            f"* `{run['command']}` ({run['instances']} instances, {run['started']} to "
            f"{run.get('finished', 'unfinished')})",
            f"  * uptime before: `{run['uptime_before']}`",
            f"  * uptime after: `{run.get('uptime_after', '-')}`",
            *([f"  * {run['stopped']}"] if run.get("stopped") else []),
        ]
    lines += ["", "## By size band", ""]
    head = "| band | limit (s) | instances | valid | >= EA4OP | mean shortfall where below (%) "
    head += "| with bound | median gap (%) | max gap (%) | median time to first (s) "
    head += "| max peak RSS (MiB) |"
    lines += [head, "|" + "---|" * 11]
    for lo, hi in BANDS:
        for lim in limits:
            rs = [v[lim] for v in by.values() if lim in v and lo <= int(v[lim]["n"]) <= hi]
            if not rs:
                continue
            ok = [r for r in rs if r["valid"] == "True"]
            obj = [(float(r["objective"]), float(r["best_known"])) for r in ok]
            ge = sum(o >= b for o, b in obj)
            gaps = [
                100 * (bounds[r["instance"]] - float(r["objective"])) / bounds[r["instance"]]
                for r in ok
                if r["instance"] in bounds
            ]
            ttf = [_num(r["time_to_first_s"]) for r in ok]
            rss = [_num(r["rss_mb"]) for r in rs]
            lines.append(
                f"| {lo}-{hi} | {lim:g} | {len(rs)} | {len(ok)} | {ge} | "
                f"{_shortfall_cell(obj)} | {len(gaps)} | "
                f"{_fmt(statistics.median(gaps) if gaps else None, 2)} | "
                f"{_fmt(max(gaps) if gaps else None, 2)} | "
                f"{_fmt(statistics.median([t for t in ttf if t is not None]) if ok else None, 2)}"
                f" | {_fmt(max([m for m in rss if m is not None], default=None), 0)} |"
            )
    lines += limit_comparison(by, limits)
    lines += bound_summary(by, bounds, bound_time, bound_rows)
    lines += [
        "",
        "## Cost growth",
        "",
        f"![time per iteration and peak memory against n]({png.name})",
        "",
        f"* CPU seconds per GRASP iteration ~ n^{_fmt(e_it, 2)} (least squares on log-log, "
        "all rows)",
        f"* peak RSS of the GRASP process ~ n^{_fmt(e_mem, 2)}",
        "",
        "## Per instance",
        "",
    ]
    cols = "| instance | n | EA4OP | " + " | ".join(
        f"GRASP {lim:g} s | first (s) | iters" for lim in limits
    )
    cols += " | bound | gap (%) | bound s | bound CPU s | peak RSS (MiB) | note |"
    lines += [cols, "|" + "---|" * (3 + 3 * len(limits) + 6)]
    for name, per in sorted(
        by.items(), key=lambda kv: (int(next(iter(kv[1].values()))["n"]), kv[0])
    ):
        any_r = next(iter(per.values()))
        cells = [name, any_r["n"], f"{float(any_r['best_known']):g}"]
        notes = []
        best_obj = None
        for lim in limits:
            if lim not in per:
                cells += ["-", "-", "-"]
                continue
            r = per[lim]
            if r["error"]:
                notes.append(r["error"])
            if r["valid"] == "True":
                o = float(r["objective"])
                best_obj = o if best_obj is None else max(best_obj, o)
                cells += [f"{o:g}", _fmt(_num(r["time_to_first_s"]), 2), r["iterations"]]
            else:
                cells += ["invalid" if r["valid"] else "-", "-", "-"]
                if r["violation"]:
                    notes.append(r["violation"])
        b = bounds.get(name)
        gap = 100 * (b - best_obj) / b if b and best_obj is not None else None
        wall, cpu = bound_time.get(name, (None, None))
        rss = [_num(r["rss_mb"]) for r in per.values()]
        cells += [
            _fmt(b, 0),
            _fmt(gap, 2),
            _fmt(wall, 1),
            _fmt(cpu, 1),
            _fmt(max([x for x in rss if x is not None], default=None), 0),
            "; ".join(notes),
        ]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    atomic_write_text(md_path, "\n".join(lines) + "\n")


def _shortfall_cell(values: Iterable[tuple[float, float]]) -> str:
    """The mean shortfall (%) against EA4OP of the ``(value, EA4OP)`` pairs below it, as a
    table cell (``-`` when none is below)."""
    short = [100 * (e - v) / e for v, e in values if v < e]
    return _fmt(statistics.mean(short) if short else None, 2)


def _valid_value(row: dict[str, str] | None) -> float | None:
    return float(row["objective"]) if row is not None and row["valid"] == "True" else None


def limit_comparison(by: dict[str, dict[float, dict[str, str]]], limits: list[float]) -> list[str]:
    """Report lines comparing every longer limit with the shortest on the instances run at
    both (a longer limit is often run on part of the instances first)."""
    if len(limits) < 2:
        return []
    base = limits[0]
    lines = [
        "",
        f"## Longer limits against {base:g} s on the same instances",
        "",
        f"| limit (s) | instances run (of {len(by)}) | >= EA4OP at {base:g} s | >= EA4OP "
        f"| better than at {base:g} s | mean shortfall where below at {base:g} s (%) "
        "| mean shortfall where below (%) |",
        "|" + "---|" * 7,
    ]
    for lim in limits[1:]:
        pairs = []
        for per in by.values():
            a, b = _valid_value(per.get(base)), _valid_value(per.get(lim))
            if a is not None and b is not None:
                pairs.append((a, b, float(per[lim]["best_known"])))
        if not pairs:
            continue
        lines.append(
            f"| {lim:g} | {len(pairs)} | {sum(a >= e for a, _, e in pairs)} | "
            f"{sum(b >= e for _, b, e in pairs)} | {sum(b > a for a, b, _ in pairs)} | "
            f"{_shortfall_cell((a, e) for a, _, e in pairs)} | "
            f"{_shortfall_cell((b, e) for _, b, e in pairs)} |"
        )
    return lines


def _now() -> float:
    """The sweep's wall clock (a function, so a test can move it)."""
    return time.monotonic()


def sweep_deadline(args: argparse.Namespace) -> float | None:
    """When no new instance may start: ``--stop-after-min`` from now (None: no budget)."""
    return None if args.stop_after_min <= 0 else _now() + 60.0 * args.stop_after_min


def gated(deadline: float | None, fn: Any, *fn_args: Any) -> Any:
    """``fn(*fn_args)``, or None without running it once ``deadline`` has passed: a long
    sweep stops between instances and a later call resumes it from the CSV."""
    if deadline is not None and _now() >= deadline:
        return None
    return fn(*fn_args)


def sweep(
    todo: list[dict[str, str]],
    work: Callable[[dict[str, str]], dict[str, Any]],
    record: Callable[[int, dict[str, Any]], None],
    args: argparse.Namespace,
    runs_path: Path,
) -> None:
    """Run ``work`` on every row of ``todo`` on ``--workers`` threads (each starts its own
    process), pass each result to ``record`` as it comes (with its rank), and keep the run
    record: start, end, ``uptime`` and the instances ``--stop-after-min`` left unstarted."""
    runs, run = start_run(runs_path, args, len(todo))
    deadline, left = sweep_deadline(args), 0
    with ThreadPoolExecutor(max_workers=args.workers) as pool:
        futures = [pool.submit(gated, deadline, work, r) for r in todo]
        for i, fut in enumerate(as_completed(futures), 1):
            row = fut.result()
            if row is None:
                left += 1
            else:
                record(i, row)
    finish_run(runs_path, runs, run, left)
    if left:
        print(f"wall budget reached: {left} instances left for a later run")


def start_run(
    runs_path: Path, args: argparse.Namespace, instances: int
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Record a run's command, size, start and ``uptime`` in ``runs_path`` (atomically);
    returns every run and this one, for :func:`finish_run`."""
    runs = json.loads(runs_path.read_text()) if runs_path.is_file() else []
    run = {
        "command": " ".join([".venv/bin/python", "benchmarks/op_scale.py", *args.argv]),
        "instances": instances,
        "started": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
        "uptime_before": uptime(),
    }
    runs.append(run)
    atomic_write_text(runs_path, json.dumps(runs, indent=1))
    return runs, run


def finish_run(
    runs_path: Path, runs: list[dict[str, Any]], run: dict[str, Any], left: int = 0
) -> None:
    """Add the end time and ``uptime`` to ``run`` (and, when the wall budget left ``left``
    instances unstarted, how many ran) and write ``runs_path`` again."""
    run["finished"] = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    if left:
        run["stopped"] = (
            f"wall budget reached: {run['instances'] - left} of {run['instances']} instances "
            f"run, {left} left for a later run (it resumes from the CSV)"
        )
    run["uptime_after"] = uptime()
    atomic_write_text(runs_path, json.dumps(runs, indent=1))


def best_grasp(rows: list[dict[str, str]]) -> dict[str, float]:
    """The best valid GRASP objective per instance over the CSV rows (every limit)."""
    best: dict[str, float] = {}
    for r in rows:
        if r["valid"] == "True" and _num(r["objective"]) is not None:
            best[r["instance"]] = max(float(r["objective"]), best.get(r["instance"], -math.inf))
    return best


def run_bounds(rows: list[dict[str, str]], root: Path, args: argparse.Namespace, md: Path) -> int:
    """The ``--bounds-only`` sweep: bound every instance with ``n <= --bound-max-n`` not yet
    in the bounds CSV at this limit, smallest first, then rewrite the report."""
    csv_path, runs_path = md.with_suffix(".csv"), md.with_suffix(".runs.json")
    out = bounds_csv(md)
    grasp = best_grasp(read_rows(csv_path))
    done = {(r["instance"], float(r["bound_limit"])) for r in read_rows(out)}
    todo = [
        r for r in rows
        if int(r["n_nodes"]) <= args.bound_max_n
        and (Path(r["instance_file"]).stem, args.bound_limit) not in done
    ]  # fmt: skip
    todo.sort(key=lambda r: int(r["n_nodes"]))
    print(f"{len(todo)} instances to bound (n <= {args.bound_max_n}, {args.bound_limit:g} s each)")

    def record(i: int, row: dict[str, Any]) -> None:
        append_row(out, row, BOUND_FIELDS)
        print(
            f"[{i}/{len(todo)}] {row['instance']:>24} n={row['n']:>5} bound={row['bound']} "
            f"grasp={row['grasp_objective']} gap={row['gap_pct']} % "
            f"wall={row['bound_s']} s cpu={row['bound_cpu_s']} s {row['error']}",
            flush=True,
        )

    sweep(
        todo, lambda r: run_bound(r, root, args, grasp.get(Path(r["instance_file"]).stem)),
        record, args, runs_path,
    )  # fmt: skip
    report(csv_path, md, runs_path)
    print(f"wrote {md}, {out.name}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", type=float, default=60.0, help="GRASP time limit per instance")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    ap.add_argument("--workers", type=int, default=1, help="parallel processes (1 or 2)")
    ap.add_argument("--instances", default="", help="comma-separated name substrings")
    ap.add_argument("--max-n", type=int, default=0, help="only instances up to this size (0: all)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--bound-limit", type=float, default=120.0, help="seconds per bound, 0: off")
    ap.add_argument("--bound-max-n", type=int, default=2000)
    ap.add_argument("--out", type=Path, default=RESULTS / "op_scale.md")
    ap.add_argument("--fresh", action="store_true", help="discard earlier rows of the CSV")
    ap.add_argument(
        "--stop-after-min", type=float, default=0.0,
        help="start no new instance after this many wall minutes (0: no budget); "
        "a later call resumes from the CSV",
    )  # fmt: skip
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument(
        "--bounds-only", action="store_true",
        help="compute the bounds alone, against the GRASP values already in the CSV",
    )  # fmt: skip
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    args.argv = sys.argv[1:] if argv is None else list(argv)
    if args.child:
        (bound_child if args.bounds_only else child)(args)
        return 0
    if not 1 <= args.workers <= 2:
        ap.error("--workers must be 1 or 2 (the machine has two cores)")
    if not args.stop_after_min >= 0:
        ap.error(f"--stop-after-min must be >= 0, got {args.stop_after_min:g}")
    md = Path(args.out)
    csv_path, runs_path = md.with_suffix(".csv"), md.with_suffix(".runs.json")
    if args.report_only:
        report(csv_path, md, runs_path)
        return 0
    root = data_dir()
    if root is None:
        print(
            "skipped: oplib-large not found (set EACE_BENCHMARKS to the folder holding "
            "oplib-large/, or place it in ../shared/benchmarks/op)"
        )
        return 0
    md.parent.mkdir(parents=True, exist_ok=True)
    if args.fresh:
        for p in (csv_path, runs_path):
            p.unlink(missing_ok=True)
    wanted = [w.strip() for w in args.instances.split(",") if w.strip()]
    rows = [
        r
        for r in best_known(root)
        if (not wanted or any(w in r["instance_file"] for w in wanted))
        and (args.max_n <= 0 or int(r["n_nodes"]) <= args.max_n)
    ]
    if args.bounds_only:
        if args.bound_limit <= 0:
            ap.error("--bounds-only needs --bound-limit > 0")
        return run_bounds(rows, root, args, md)
    done = {(r["instance"], float(r["limit"])) for r in read_rows(csv_path)}
    todo = [r for r in rows if (Path(r["instance_file"]).stem, args.limit) not in done]
    todo.sort(key=lambda r: int(r["n_nodes"]))
    print(f"{len(todo)} instances to run ({len(rows) - len(todo)} already in {csv_path.name})")

    def record(i: int, row: dict[str, Any]) -> None:
        append_row(csv_path, row)
        print(
            f"{row['instance']:>24} n={row['n']:>5} grasp={row['objective']} "
            f"ea4op={row['best_known']:g} bound={row['bound']} rss={row['rss_mb']} MiB "
            f"{row['error']}",
            flush=True,
        )

    sweep(todo, lambda r: run_instance(r, root, args), record, args, runs_path)
    report(csv_path, md, runs_path)
    print(f"wrote {md}, {csv_path.name}, {md.with_suffix('.png').name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
