"""The paper's Tables II and III beside ours, from one grid run: ``reproduction.md``.

Runs (or resumes) the grid

- Env 1-3 × {ours, TERRA, UAV-only} × seeds at the paper's 30-minute limit,
- the lab scenario (the paper's hardware experiment) × {ours},
- the large worlds env1-large, env2-large × {ours, TERRA} at twice the limit (60 minutes),

one folder per mission under ``--out`` (``<env>/<method>/seed<k>/``: coverage.csv,
tours.json with the trajectory logs and every check, map.npz, topview.png, and ``done.json``,
the marker written last). The grid always resumes: a mission whose folder holds its marker is
not run again; one whose marker records other parameters or another package version is
refused in one line (exit 2); a folder without a marker runs again. SIGINT / SIGTERM stop the
workers, keep the finished missions and exit 130 / 143 (run the same command to resume); a
failed write names the file and exits 2. Then it writes ``--report`` with every cell of the
paper's tables (read from ``benchmarks/paper_tables.json``) beside ours (mean ± sd over seeds,
ratio of the means), the coverage-vs-mission-time figure (mean ± 1 sd per method and
environment), the Env 1 tours figure (top and side view), the lab section, the large worlds
and the check counts.

    .venv/bin/python benchmarks/reproduction.py --seeds 5 --jobs 2          # the full grid
    .venv/bin/python benchmarks/reproduction.py --envs env3 --seeds 1 --max-minutes 3 \\
        --out /tmp/repro --report /tmp/repro/reproduction.md               # a smoke run
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from eace_opt.errors import EaceError
from eace_opt.executors import TaskFailure, make_executor
from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.metrics import mean_sd, read_trace_csv, trace_on_grid
from eace_opt.exploration.mission import Mission
from eace_opt.exploration.resume import (
    STAGING,
    ResumeMismatch,
    clear_staging,
    publish,
    read_finished,
    write_marker,
)
from eace_opt.exploration.trajectory import TourLog
from eace_opt.exploration.worlds import env_name, env_scenario, make_world, world_boxes
from eace_opt.interrupts import exit_code, signal_name, stop_on_signals
from eace_opt.plotting.exploration import write_coverage_figure
from eace_opt.plotting.reproduction import write_tours_figure
from eace_opt.plotting.runs import write_mission_files
from eace_opt.robots import MissionParams

HERE = Path(__file__).resolve().parent
PAPER = HERE / "paper_tables.json"
MAIN = ("env1", "env2", "env3")
LARGE = ("env1-large", "env2-large")
METHODS = {"lab": ("ours",), **{e: ("ours", "terra") for e in LARGE}}
ALL_METHODS = ("ours", "terra", "uav-only")
LABEL = {"t_exp80_min": "t_exp^80% (min)", "t_exp95_min": "t_exp^95% (min)"}
LABEL |= {"t_comp95_s": "t_comp^95% (s)", "n_tours": "N_tours", "exp_at_30_pct": "Exp@30 (%)"}


@dataclass(frozen=True)
class Task:
    """One mission of the grid."""

    env: str
    method: str
    seed: int
    minutes: float

    def folder(self, out: Path) -> Path:
        """Where its files go."""
        return out / self.env / self.method / f"seed{self.seed}"


def grid(envs: Sequence[str], seeds: int, minutes: float) -> list[Task]:
    """Every mission of the selected environments (large worlds at twice ``minutes``)."""
    tasks = []
    for env in envs:
        limit = 2 * minutes if env in LARGE else minutes
        for method in METHODS.get(env, ALL_METHODS):
            tasks += [Task(env, method, s, limit) for s in range(seeds)]
    return tasks


def mission_config(task: Task) -> MissionConfig:
    """The configuration of one mission (the paper's method at the task's time limit)."""
    return MissionConfig(
        method=task.method,
        seed=task.seed,
        mission=MissionParams(max_mission_time_s=60.0 * task.minutes),
    ).with_scenario(env_scenario(task.env))


ConfigOf = Callable[[Task], MissionConfig]


def task_params(task: Task, config: ConfigOf = mission_config) -> dict[str, Any]:
    """What decides a mission, as its marker records it."""
    return {"task": asdict(task), "config": config(task).to_dict()}


def is_done(task: Task, out: Path, config: ConfigOf = mission_config) -> bool:
    """The mission's folder holds its marker, made with the same parameters and version
    (:class:`~eace_opt.exploration.resume.ResumeMismatch` when made differently)."""
    return read_finished(task.folder(out), task_params(task, config)) is not None


def run_task(task: Task, out: Path) -> str:
    """Run one mission and write its folder; returns a one-line summary."""
    world = make_world(task.env)
    cfg = mission_config(task)
    folder = task.folder(out)
    mission = Mission(world, cfg, instance_dir=None)
    t0 = time.perf_counter()
    result = mission.run()
    write_mission_files(result, folder, occ=mission.map, world=world)
    return (
        f"{task.env} {task.method} seed {task.seed}: {100 * result.trace[-1].explored:.1f} % "
        f"in {result.trace[-1].mission_s / 60:.1f} min, {result.n_tours} tours, "
        f"{result.violations}/{result.checks} violations, {time.perf_counter() - t0:.0f} s wall"
    )


def _run_staged(args: tuple) -> str:
    """One mission in the staging folder, its marker written last, then moved into ``out``."""
    run, task, out, staging, params = args
    line = run(task, staging)
    write_marker(task.folder(staging), params, {"summary": line})
    publish(task.folder(staging), task.folder(out))
    return line


def run_missions(
    tasks: Sequence[Task],
    out: Path,
    jobs: int,
    run: Callable[[Task, Path], str] = run_task,
    config: ConfigOf = mission_config,
) -> int:
    """Run the missions not finished in ``out``, ``jobs`` at a time; returns how many ran.

    ``run(task, folder_root)`` writes one mission. Raises on the first failed mission (its
    folder stays unfinished, the finished ones are kept); a signal stops the workers.
    """
    todo = [t for t in tasks if not is_done(t, out, config)]
    print(f"{len(tasks) - len(todo)} of {len(tasks)} missions already done", flush=True)
    for env in sorted({t.env for t in todo}):
        make_world(env)  # build and cache each explorable set before the workers need it
    clear_staging(out)
    staging = out / STAGING / f"{os.getpid()}"
    work = [(k, (run, t, out, staging, task_params(t, config))) for k, t in enumerate(todo)]

    def done(key: int, value: Any, k: int, n: int) -> None:
        if isinstance(value, TaskFailure):
            raise EaceError(f"{todo[key].folder(out)}: {value.error}")
        print(value, flush=True)

    try:
        make_executor(jobs).run(_run_staged, work, done)
    finally:
        clear_staging(out)
    return len(todo)


def run_grid(
    tasks: Sequence[Task],
    out: Path,
    jobs: int,
    argv: Sequence[str] | None,
    run: Callable[[Task, Path], str] = run_task,
    config: ConfigOf = mission_config,
) -> tuple[int, int]:
    """:func:`run_missions` as a command runs it: ``(exit code, missions run)``. SIGINT /
    SIGTERM stop the grid (130 / 143, with the command that resumes); a refused resume, a
    failed mission or a failed write is one line (exit 2)."""
    command = " ".join(["python", sys.argv[0], *(sys.argv[1:] if argv is None else argv)])
    try:
        with stop_on_signals():
            return 0, run_missions(tasks, out, jobs, run, config)
    except KeyboardInterrupt as exc:
        print(
            f"stopped by {signal_name(exit_code(exc) - 128)}; the finished missions are kept; "
            f"resume with: {command}",
            file=sys.stderr,
        )
        return exit_code(exc), 0
    except ResumeMismatch as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2, 0
    except (EaceError, OSError) as exc:
        where = f"{exc.filename}: " if isinstance(exc, OSError) and exc.filename else ""
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        print(f"error: {where}{reason}; resume with: {command}", file=sys.stderr)
        return 2, 0


# ---------------------------------------------------------------------- rows and cells
def longest_flight_s(logs: Sequence[TourLog]) -> float:
    """Longest airborne span of the logs (take-off to landing, or to the cut-off)."""
    worst = 0.0
    for log in logs:
        offs = [e.t_s for e in log.events if e.kind == "takeoff"]
        lands = [e.t_s for e in log.events if e.kind == "landing"]
        for k, t in enumerate(offs):
            worst = max(worst, (lands[k] if k < len(lands) else log.end_s) - t)
    return worst


def read_row(task: Task, out: Path) -> dict[str, Any]:
    """The numbers of one finished mission, read back from its ``tours.json``."""
    log = json.loads((task.folder(out) / "tours.json").read_text())
    logs = [TourLog.from_dict(log["prologue"])] if log.get("prologue") else []
    logs += [TourLog.from_dict(t["trajectory"]) for t in log["tours"] if t.get("trajectory")]
    m = log["metrics"]
    return {
        "env": task.env,
        "method": task.method,
        "seed": task.seed,
        **{k: m[k] for k in ("t_exp80_min", "t_exp95_min", "t_comp95_s", "n_tours")},
        "exp_at_30_pct": m["exp_at_30_pct"],
        "final_pct": m["final_explored_pct"],
        "t_exp50_min": (
            m["t_exp50_min"] if "t_exp50_min" in m else _t_exp_min(task.folder(out), 0.5)
        ),
        "checks": log["checks_by_scope"],
        "longest_flight_s": longest_flight_s(logs),
        "wall_s": log["wall_s"],
        "cpu_s": log.get("cpu_s"),
        "dir": task.folder(out),
    }


def _t_exp_min(folder: Path, level: float) -> float | None:
    """Active minutes when the explored share first reached ``level`` (from coverage.csv)."""
    for point in read_trace_csv(folder / "coverage.csv"):
        if point.explored >= level:
            return point.active_s / 60.0
    return None


def cell(values: Sequence[float | None], digits: int = 2) -> tuple[str, float | None]:
    """``mean ± sd`` of the values that exist (``(k/n)`` when some are missing), and the
    mean."""
    mean, sd, k = mean_sd(values)
    if mean is None:
        return "—", None
    text = f"{mean:.{digits}f} ± {sd:.{digits}f}"
    return (text if k == len(values) else f"{text} ({k}/{len(values)})"), mean


def compare(paper: list[float] | None, ours: Sequence[float | None], digits: int = 2) -> str:
    """``| paper | ours | ratio |`` cells of one metric."""
    text, mean = cell(ours, digits)
    if paper is None:
        return f"— | {text} | —"
    ratio = "—" if mean is None else f"{mean / paper[0]:.2f}" if paper[0] else "—"
    return f"{paper[0]:.{digits}f} ± {paper[1]:.{digits}f} | {text} | {ratio}"


def _select(rows: Sequence[dict], env: str, method: str) -> list[dict]:
    return [r for r in rows if r["env"] == env and r["method"] == method]


def _values(rs: Sequence[dict], metric: str) -> list[float | None]:
    """One metric over runs; Exp@30 only of the runs that missed 95 % (as the paper)."""
    if metric == "exp_at_30_pct":
        return [r[metric] for r in rs if r["t_exp95_min"] is None] or [None]
    return [r[metric] for r in rs]


def paper_table(rows: Sequence[dict], paper: dict, metrics: Sequence[str]) -> list[str]:
    """One Markdown table: per (method, environment) a line, per metric paper/ours/ratio."""
    head = "| method | env | " + " | ".join(f"{LABEL[m]} paper | ours | ratio" for m in metrics)
    lines = [head + " |", "|" + "---|" * (2 + 3 * len(metrics))]
    for method, per_env in paper.items():
        for env_key, cells in per_env.items():
            rs = _select(rows, f"env{env_key}", method)
            if not rs:
                continue
            digits = {"n_tours": 1, "exp_at_30_pct": 1}
            parts = [compare(cells.get(m), _values(rs, m), digits.get(m, 2)) for m in metrics]
            lines.append(f"| {method} | {env_key} | " + " | ".join(parts) + " |")
    return lines


# ---------------------------------------------------------------------- figures and sections
def curves(rows: Sequence[dict], env: str, methods: Sequence[str], horizon_s: float) -> dict:
    """Mean and sd of explored % over mission time, per method."""
    t = np.arange(0.0, horizon_s + 2.5, 5.0)
    out = {}
    for method in methods:
        rs = _select(rows, env, method)
        if rs:
            ys = np.array(
                [100 * trace_on_grid(read_trace_csv(r["dir"] / "coverage.csv"), t) for r in rs]
            )
            sd = ys.std(axis=0, ddof=1) if len(ys) > 1 else np.zeros(len(t))
            out[method] = (t / 60.0, ys.mean(axis=0), sd)
    return out


def tours_figure(rows: Sequence[dict], env: str, path: Path) -> str | None:
    """Top and side view of our method's tours (lowest seed) in ``env``."""
    rs = sorted(_select(rows, env, "ours"), key=lambda r: r["seed"])
    if not rs:
        return None
    log = json.loads((rs[0]["dir"] / "tours.json").read_text())
    logs = [TourLog.from_dict(t["trajectory"]) for t in log["tours"] if t.get("trajectory")]
    title = f"{env} · ours · seed {rs[0]['seed']}: UGV (blue) and UAV (red) tours"
    write_tours_figure(world_boxes(env)["boxes"], logs, path, title)
    return path.name


def check_lines(rows: Sequence[dict]) -> list[str]:
    """Checks and violations per scope over every mission."""
    lines = ["| scope | checks | violations |", "|---|---|---|"]
    for scope in ("trajectory", "plan"):
        n = sum(r["checks"][scope]["checks"] for r in rows)
        v = sum(r["checks"][scope]["violations"] for r in rows)
        lines.append(f"| {scope} | {n} | {v} |")
    return lines


def large_lines(rows: Sequence[dict]) -> list[str]:
    """Ours vs TERRA at 50/80/95 % on the large worlds."""
    lines = ["| env | method | t_exp^50% | t_exp^80% | t_exp^95% | explored at the limit (%) |"]
    lines.append("|---|---|---|---|---|---|")
    for env in LARGE:
        for method in ("ours", "terra"):
            rs = _select(rows, env, method)
            if rs:
                cells = [cell([r[k] for r in rs])[0] for k in ("t_exp50_min", "t_exp80_min")]
                cells += [cell([r["t_exp95_min"] for r in rs])[0]]
                cells += [cell([r["final_pct"] for r in rs], 1)[0]]
                lines.append(f"| {env} | {method} | " + " | ".join(cells) + " |")
    return lines


def lab_lines(rows: Sequence[dict], paper: dict) -> list[str]:
    """The lab scenario against the paper's hardware experiment."""
    rs = _select(rows, "lab", "ours")
    if not rs:
        return []
    return [
        "| quantity | paper | ours |",
        "|---|---|---|",
        f"| explored (%) | > {paper['explored_pct_min']:g} | "
        f"{cell([r['final_pct'] for r in rs], 1)[0]} |",
        f"| tours | {paper['n_tours']} | {cell([r['n_tours'] for r in rs], 1)[0]} |",
        f"| longest flight (s) | ≤ {paper['max_flight_time_s']:g} | "
        f"{max(r['longest_flight_s'] for r in rs):.1f} |",
    ]


def ratio_lines(rows: Sequence[dict]) -> list[str]:
    """Ours / TERRA t_exp^95 per environment beside the paper's."""
    paper = {"env1": 14.13 / 18.53, "env2": 15.46 / 24.18, "env3": 8.63 / 12.24}
    lines = ["| env | paper | ours |", "|---|---|---|"]
    for env, p in paper.items():
        o = mean_sd([r["t_exp95_min"] for r in _select(rows, env, "ours")])[0]
        t = mean_sd([r["t_exp95_min"] for r in _select(rows, env, "terra")])[0]
        ours = "—" if o is None or t is None else f"{o / t:.2f}"
        if _select(rows, env, "ours"):
            lines.append(f"| {env} | {p:.2f} | {ours} |")
    return lines


def write_report(
    rows: Sequence[dict], path: Path, argv: Sequence[str], run: GridRun, jobs: int
) -> Path:
    """Write the Markdown report and its figures next to it."""
    paper = json.loads(PAPER.read_text())
    figs = path.parent
    stem = path.stem
    main = [e for e in MAIN if any(r["env"] == e for r in rows)]
    panels = {e: curves(rows, e, ALL_METHODS, 1800.0) for e in main}
    parts = [
        "# Reproduction of the paper's Tables II and III",
        "",
        f"Generated by `benchmarks/reproduction.py {' '.join(argv)}` from {len(rows)} missions.",
        "Cells: paper mean ± sd | ours mean ± sd over seeds, `(k/n)` when only k of n seeds",
        "reached the level | ratio ours / paper of the means.",
        "",
        "## Table II (our method)",
        *paper_table(
            rows, paper["table2"], ("t_exp80_min", "t_exp95_min", "t_comp95_s", "n_tours")
        ),
        "",
        "## Table III (ours, TERRA, UAV-only)",
        *paper_table(
            rows, paper["table3"], ("t_exp80_min", "t_exp95_min", "exp_at_30_pct", "n_tours")
        ),
        "",
        "Exp@30 is given for the runs that did not reach 95 % (as in the paper).",
        "",
        "## Ours / TERRA, t_exp^95",
        *ratio_lines(rows),
        "",
        "The ratio uses the means of the seeds that reached 95 %; a TERRA seed that had not",
        "reached it at the 30-minute cut-off would only lower the ratio further.",
        "",
    ]
    if panels:
        write_coverage_figure(panels, figs / f"{stem}-coverage.png")
        parts += ["## Coverage vs mission time", "", f"![coverage]({stem}-coverage.png)", ""]
    if (name := tours_figure(rows, "env1", figs / f"{stem}-env1-tours.png")) is not None:
        parts += ["## Env 1: tunnel and scaffolding", "", f"![env1 tours]({name})", ""]
    if lab := lab_lines(rows, paper["lab"]):
        parts += ["## Lab scenario (the hardware experiment)", "", *lab, ""]
        if (name := tours_figure(rows, "lab", figs / f"{stem}-lab-tours.png")) is not None:
            parts += [f"![lab tours]({name})", ""]
    if any(r["env"] in LARGE for r in rows):
        large = {e: curves(rows, e, ("ours", "terra"), 2 * 1800.0) for e in LARGE}
        write_coverage_figure(large, figs / f"{stem}-large-coverage.png")
        parts += ["## Large worlds at 60 minutes", "", *large_lines(rows), ""]
        parts += [f"![large coverage]({stem}-large-coverage.png)", ""]
    parts += ["## Checks", "", *check_lines(rows), ""]
    parts += ["## Run", "", *timing_lines(rows, run, jobs), ""]
    path.write_text("\n".join(parts) + "\n")
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """Run or resume the grid, then write the report."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--envs", default=",".join((*MAIN, "lab", *LARGE)), help="comma-separated")
    p.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 per (env, method)")
    p.add_argument("--jobs", type=int, default=2, help="missions run in parallel")
    p.add_argument("--max-minutes", type=float, default=30.0, help="mission-time limit")
    p.add_argument("--out", type=Path, default=HERE.parent / "runs" / "reproduction")
    p.add_argument("--report", type=Path, default=HERE / "results" / "reproduction.md")
    args = p.parse_args(argv)
    envs = [env_name(e) for e in args.envs.split(",") if e.strip()]
    if args.seeds < 1 or args.jobs < 1 or args.max_minutes <= 0:
        p.error("--seeds and --jobs must be >= 1 and --max-minutes > 0")
    tasks = grid(envs, args.seeds, args.max_minutes)
    args.out.mkdir(parents=True, exist_ok=True)
    load0, t0, c0 = os.getloadavg(), time.perf_counter(), _children_cpu()
    code, ran = run_grid(tasks, args.out, args.jobs, argv)
    if code:
        return code
    run = GridRun(ran, time.perf_counter() - t0, _children_cpu() - c0, load0, os.getloadavg())
    rows = [read_row(t, args.out) for t in tasks]
    args.report.parent.mkdir(parents=True, exist_ok=True)
    argv_used = sys.argv[1:] if argv is None else list(argv)
    report = write_report(rows, args.report, argv_used, run, args.jobs)
    write_rows_csv(rows, args.report.with_name(args.report.stem + "-runs.csv"))
    print(f"{report} written ({run.wall_s:.0f} s)")
    return 0


@dataclass(frozen=True)
class GridRun:
    """What this invocation ran: missions, wall and CPU seconds, load before and after."""

    missions: int
    wall_s: float
    cpu_s: float
    load_before: tuple[float, float, float]
    load_after: tuple[float, float, float]


def _children_cpu() -> float:
    """CPU seconds of this process and its finished children (the mission workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timing_lines(rows: Sequence[dict], run: GridRun, jobs: int) -> list[str]:
    """The grid's wall time and the slowest mission, with the load that went with them."""
    walls = sorted(float(r["wall_s"]) for r in rows)
    cpus = sorted(float(r["cpu_s"]) for r in rows if r.get("cpu_s") is not None)
    load = "load average (1/5/15 min) {:.2f} / {:.2f} / {:.2f}"
    lines = [
        f"- this invocation ran {run.missions} of {len(rows)} missions with `--jobs {jobs}` in "
        f"**{run.wall_s / 60:.1f} min wall** ({run.cpu_s / 60:.1f} min CPU)",
        f"- one mission: median {walls[len(walls) // 2]:.1f} s, **at most {walls[-1]:.1f} s "
        "wall**"
        + (f"; CPU median {cpus[len(cpus) // 2]:.1f} s, at most {cpus[-1]:.1f} s" if cpus else ""),
        "- before: " + load.format(*run.load_before) + "; after: " + load.format(*run.load_after),
    ]
    return lines


def write_rows_csv(rows: Sequence[dict], path: Path) -> None:
    """One row per mission (the numbers behind the tables)."""
    keys = [k for k in rows[0] if k not in ("checks", "dir")] + ["violations", "checks"]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for r in rows:
            n = sum(v["checks"] for v in r["checks"].values())
            bad = sum(v["violations"] for v in r["checks"].values())
            w.writerow([*(r[k] for k in keys[:-2]), bad, n])


if __name__ == "__main__":
    raise SystemExit(main())
