"""Planner ablation: the paper's planner, its variants and TERRA on the same worlds and seeds.

Variants of our method (``eace explore --coupling/--rewards/--lookahead/--uav-gaze``):
``paper`` (Algorithm 2, summed gains: the default), ``value`` (collect pair by the value of
both OPs), ``value-ahead`` (the same, scoring each pair with its next-tour potential too),
``coverage`` (each voxel counted once per tour across both robots), ``joint`` (the joint exact
MILP under the per-tour ``coupling_time_limit``, wall clock), ``gaze`` and ``value-gaze`` (the
paper's planner and the value coupling with the UAV camera turned towards unknown space in
flight, ``--uav-gaze gain``); TERRA beside them. One folder per mission under ``--out``
(resumable as ``reproduction.py``: a mission whose folder holds its ``done.json`` marker, made
with the same parameters and package version, is not run again; one made differently is
refused in one line; SIGINT / SIGTERM keep the finished missions and exit 130 / 143), then
``--report`` with,
per world and variant: t_exp^80, t_exp^95, Exp@30, N_tours, planning CPU per tour (median of
the planning step's process time plus the in-flight gaze choice), the planned / realised gain
ratio (planned UAV + UGV gain of a tour over the voxels it newly mapped; median over tours),
violations, and the coverage curves::

    .venv/bin/python benchmarks/planners.py --envs env1,env2,env3,lab --seeds 5 --jobs 2
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.mission import Mission
from eace_opt.exploration.worlds import env_name, env_scenario, make_world
from eace_opt.plotting.exploration import write_coverage_figure
from eace_opt.plotting.runs import write_mission_files
from eace_opt.robots import MissionParams

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import reproduction  # noqa: E402  (the grid's cells and curves, shared)

VARIANTS: dict[str, dict[str, Any]] = {
    "paper": {"method": "ours"},
    "value": {"method": "ours", "coupling": "value"},
    "value-ahead": {"method": "ours", "coupling": "value", "lookahead": 1.0},
    "joint": {"method": "ours", "coupling": "joint"},
    "gaze": {"method": "ours", "uav_gaze": "gain"},
    "value-gaze": {"method": "ours", "coupling": "value", "uav_gaze": "gain"},
    "coverage": {"method": "ours", "rewards": "coverage"},
    "terra": {"method": "terra"},
}
LARGE = ("env1-large", "env2-large")


Task = reproduction.Task
"""One mission: world, variant (its ``method`` field), seed and mission-time limit (minutes)."""


def mission_config(task: Task) -> MissionConfig:
    """The configuration of one mission: the variant (the task's ``method``) at its limit."""
    return MissionConfig(
        seed=task.seed,
        mission=MissionParams(max_mission_time_s=60.0 * task.minutes),
        **VARIANTS[task.method],
    ).with_scenario(env_scenario(task.env))


def run_task(task: Task, out: Path) -> str:
    """Run one mission and write its folder; returns a one-line summary."""
    world = make_world(task.env)
    cfg = mission_config(task)
    mission = Mission(world, cfg, instance_dir=None)
    result = mission.run()
    write_mission_files(result, task.folder(out), occ=mission.map, world=world)
    return (
        f"{task.env} {task.method} seed {task.seed}: {100 * result.trace[-1].explored:.1f} % "
        f"in {result.trace[-1].mission_s / 60:.1f} min, {result.n_tours} tours, "
        f"{result.violations}/{result.checks} violations, {result.wall_s:.0f} s wall"
    )


def read_row(task: Task, out: Path) -> dict[str, Any]:
    """The numbers of one finished mission, from its ``tours.json``."""
    log = json.loads((task.folder(out) / "tours.json").read_text())
    m = log["metrics"]
    tours = log["tours"]
    plan = [
        float(t["comp_breakdown_s"].get("plan", 0.0))
        + float(t["comp_breakdown_s"].get("gaze", 0.0))
        for t in tours
        if t["kind"] != "idle"
    ]
    ratios = [
        (t["planned_uav_gain"] + t["planned_ugv_gain"]) / t["new_voxels"]
        for t in tours
        if t["new_voxels"] > 0 and t["kind"] != "idle"
    ]
    checks = log["checks_by_scope"]
    return {
        "env": task.env,
        "method": task.method,
        "seed": task.seed,
        **{k: m[k] for k in ("t_exp80_min", "t_exp95_min", "n_tours", "exp_at_30_pct")},
        "plan_cpu_s": statistics.median(plan) if plan else None,
        "gain_ratio": statistics.median(ratios) if ratios else None,
        "violations": sum(v["violations"] for v in checks.values()),
        "checks": sum(v["checks"] for v in checks.values()),
        "wall_s": log["wall_s"],
        "dir": task.folder(out),
    }


def table(rows: Sequence[dict], envs: Sequence[str]) -> list[str]:
    """One line per world and variant; t_exp^95 also as the ratio to the paper's planner."""
    head = "| env | variant | t_exp^80 (min) | t_exp^95 (min) | vs paper | Exp@30 (%) | N_tours"
    lines = [head + " | plan CPU / tour (s) | planned / realised | violations |"]
    lines.append("|---|---|---|---|---|---|---|---|---|---|")
    for env in envs:
        base = reproduction.cell([r["t_exp95_min"] for r in _sel(rows, env, "paper")])[1]
        for variant in VARIANTS:
            rs = _sel(rows, env, variant)
            if not rs:
                continue
            t95, mean95 = reproduction.cell([r["t_exp95_min"] for r in rs])
            vs = "—" if base is None or mean95 is None else f"{mean95 / base:.2f}"
            cells = [
                reproduction.cell([r["t_exp80_min"] for r in rs])[0],
                t95,
                vs,
                reproduction.cell([r["exp_at_30_pct"] for r in rs], 1)[0],
                reproduction.cell([r["n_tours"] for r in rs], 1)[0],
                reproduction.cell([r["plan_cpu_s"] for r in rs], 3)[0],
                reproduction.cell([r["gain_ratio"] for r in rs], 2)[0],
                f"{sum(r['violations'] for r in rs)} / {sum(r['checks'] for r in rs)}",
            ]
            lines.append(f"| {env} | {variant} | " + " | ".join(cells) + " |")
    return lines


def _sel(rows: Sequence[dict], env: str, variant: str) -> list[dict]:
    return [r for r in rows if r["env"] == env and r["method"] == variant]


def main(argv: Sequence[str] | None = None) -> int:
    """Run or resume the ablation, then write the report."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--envs", default="env1,env2,env3,lab", help="comma-separated worlds")
    p.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--out", type=Path, default=HERE.parent / "runs" / "planners")
    p.add_argument("--report", type=Path, default=HERE / "results" / "planners.md")
    p.add_argument("--note", action="append", default=[], help="extra paragraph for the report")
    a = p.parse_args(argv)
    envs = [env_name(e) for e in a.envs.split(",") if e.strip()]
    variants = [v for v in a.variants.split(",") if v.strip()]
    tasks = [
        Task(e, v, s, 60.0 if e in LARGE else 30.0)
        for e in envs
        for v in variants
        if not (e == "lab" and v == "terra")
        for s in range(a.seeds)
    ]
    load0, t0 = os.getloadavg(), time.perf_counter()
    code, ran = reproduction.run_grid(tasks, a.out, a.jobs, argv, run_task, mission_config)
    if code:
        return code
    wall, load1 = time.perf_counter() - t0, os.getloadavg()
    rows = [read_row(t, a.out) for t in tasks]
    panels = {e: reproduction.curves(rows, e, variants, 1800.0) for e in envs if e not in LARGE}
    fig = a.report.with_name(a.report.stem + "-coverage.png")
    write_coverage_figure(panels, fig)
    text = [
        "# Planner ablation: the paper's planner, its variants and TERRA",
        "",
        f"Generated by `benchmarks/planners.py {' '.join(sys.argv[1:] if argv is None else argv)}`"
        f" from {len(rows)} missions ({ran} run in this invocation, {wall / 60:.1f} min"
        f" wall, `--jobs {a.jobs}`; load average before {load0[0]:.2f}, after {load1[0]:.2f}).",
        "Cells: mean ± sd over seeds (`(k/n)`: only k of n seeds reached the level). Plan CPU:",
        "median over a mission's tours of the planning step's process CPU time. Planned /",
        "realised: median over tours of (planned UAV + UGV gain) / voxels newly mapped.",
        "",
        *table(rows, envs),
        "",
        *(line for note in a.note for line in (note, "")),
        "",
        f"![coverage]({fig.name})",
        "",
    ]
    a.report.write_text("\n".join(text) + "\n")
    with a.report.with_name(a.report.stem + "-runs.csv").open("w", newline="") as fh:
        keys = [k for k in rows[0] if k != "dir"]
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    print(f"{a.report} written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
