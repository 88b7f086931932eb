"""Several UAVs carried by one UGV: exploration with k = 1, 2, 3 UAVs on the same worlds.

Variants (``eace explore --uavs K``): ``k1``, ``k2``, ``k3`` of the paper's planner
(Algorithm 2, ``paper-k*``) and of the best variant (``--coupling value --uav-gaze gain``,
``k*``), the UAVs charged one after another on one pad (``--charging sequential``). One
folder per mission under ``--out``, resumable and interruptible as ``planners.py`` (the same
grid runner), then the report with, per world and variant: t_exp^80, t_exp^95, its ratio to
the same planner with one UAV, Exp@30, N_tours, planning CPU per tour (median of the
planning step's process time plus the in-flight gaze choice), violations (every trajectory
check, UAV-UAV separation included), whether every seed reached 95 % in 30 minutes, the
coverage curves per world (one curve per k) and the top view of one two-UAV tour::

    .venv/bin/python benchmarks/team.py --envs env1,env2,env3,lab --seeds 5 --jobs 2

The issue's targets are printed under the table: with the best variant two UAVs reach 95 %
in at most 0.65 of the one-UAV time and three in at most 0.5, in Env 1 and Env 2.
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
import planners  # noqa: E402  (one mission's numbers from its tours.json)
import reproduction  # noqa: E402  (the grid's runner, cells and curves)
from machine import uptime  # noqa: E402  (the benchmarks' shared machine facts)

BEST = {"method": "ours", "coupling": "value", "uav_gaze": "gain"}
VARIANTS: dict[str, dict[str, Any]] = {
    **{f"paper-k{k}": {"method": "ours", "uavs": k} for k in (1, 2, 3)},
    **{f"k{k}": {**BEST, "uavs": k} for k in (1, 2, 3)},
}
COMMITTED = {
    "paper-k1": ("reproduction-runs.csv", "ours"),
    "k1": ("planners-runs.csv", "value-gaze"),
}
"""Each one-UAV variant's committed table (in ``benchmarks/results``) and its name there."""
SAME_COLUMNS = ("t_exp80_min", "t_exp95_min", "n_tours", "exp_at_30_pct")
"""The non-time columns a one-UAV mission must reproduce."""
TARGETS = {2: 0.65, 3: 0.5}
"""t_exp^95 of k UAVs over that of one UAV, at most (best variant, Env 1 and Env 2)."""

Task = reproduction.Task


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
    mission = Mission(world, mission_config(task), instance_dir=None)
    result = mission.run()
    write_mission_files(result, task.folder(out), occ=mission.map, world=world)
    return (
        f"{task.env} {task.method} seed {task.seed}: {100 * result.trace[-1].explored:.1f} % "
        f"in {result.trace[-1].mission_s / 60:.1f} min, {result.n_tours} tours, "
        f"{result.violations}/{result.checks} violations, {result.wall_s:.0f} s wall"
    )


PLAN_TARGET_S = 2.0
"""Planning CPU per tour for three UAVs with GRASP on the air layer, at most (the issue's)."""


def read_row(task: Task, out: Path) -> dict[str, Any]:
    """The numbers of one finished mission (:func:`planners.read_row`), plus the medians over
    its tours of the planning step alone and of the in-flight gaze choice (``plan_cpu_s`` is
    their sum per tour): the gaze runs on board, once per reading of every UAV, so it grows
    with k while the planning step is the TOP and the coupling."""
    row = planners.read_row(task, out)
    log = json.loads((task.folder(out) / "tours.json").read_text())
    tours = [t["comp_breakdown_s"] for t in log["tours"] if t["kind"] != "idle"]
    for key, part in (("plan_step_cpu_s", "plan"), ("gaze_cpu_s", "gaze")):
        values = [float(t.get(part, 0.0)) for t in tours]
        row[key] = statistics.median(values) if values else None
    return row


def _one_uav(variant: str) -> str:
    """The one-UAV variant of the same planner."""
    return variant[:-1] + "1"


def table(rows: Sequence[dict], envs: Sequence[str], variants: Sequence[str]) -> list[str]:
    """One line per world and variant; t_exp^95 also as the ratio to one UAV."""
    lines = [
        "| env | variant | t_exp^80 (min) | t_exp^95 (min) | vs 1 UAV | Exp@30 (%) | N_tours"
        " | plan CPU / tour (s) | planning step (s) | gaze (s) | violations | all seeds 95 % |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for env in envs:
        for variant in variants:
            rs = _sel(rows, env, variant)
            if not rs:
                continue
            ratio = _ratio(rows, env, variant)
            cells = [
                reproduction.cell([r["t_exp80_min"] for r in rs])[0],
                reproduction.cell([r["t_exp95_min"] for r in rs])[0],
                "—" if ratio is None else f"{ratio:.2f}",
                reproduction.cell([r["exp_at_30_pct"] for r in rs], 1)[0],
                reproduction.cell([r["n_tours"] for r in rs], 1)[0],
                reproduction.cell([r["plan_cpu_s"] for r in rs], 3)[0],
                reproduction.cell([r["plan_step_cpu_s"] for r in rs], 3)[0],
                reproduction.cell([r["gaze_cpu_s"] for r in rs], 3)[0],
                f"{sum(r['violations'] for r in rs)} / {sum(r['checks'] for r in rs)}",
                "yes" if all(r["t_exp95_min"] is not None for r in rs) else "no",
            ]
            lines.append(f"| {env} | {variant} | " + " | ".join(cells) + " |")
    return lines


def _ratio(rows: Sequence[dict], env: str, variant: str) -> float | None:
    """Mean t_exp^95 of ``variant`` over that of its one-UAV variant (None: not reached)."""
    base = reproduction.cell([r["t_exp95_min"] for r in _sel(rows, env, _one_uav(variant))])[1]
    mean = reproduction.cell([r["t_exp95_min"] for r in _sel(rows, env, variant)])[1]
    return None if base is None or mean is None or base == 0 else mean / base


def targets(rows: Sequence[dict], envs: Sequence[str]) -> list[str]:
    """The issue's speed-up targets, met or not, per world (Env 1 and Env 2)."""
    out = []
    for env in (e for e in envs if e in ("env1", "env2")):
        for k, most in TARGETS.items():
            ratio = _ratio(rows, env, f"k{k}")
            verdict = "not reached" if ratio is None else ("met" if ratio <= most else "missed")
            shown = "—" if ratio is None else f"{ratio:.2f}"
            out.append(f"- {env}, {k} UAVs: t_exp^95 ratio {shown} (target <= {most}): {verdict}")
    for env in envs:
        rs = _sel(rows, env, "k3")
        if not rs:
            continue
        step = reproduction.cell([r["plan_step_cpu_s"] for r in rs])[1]
        both = reproduction.cell([r["plan_cpu_s"] for r in rs])[1]
        if step is None or both is None:
            continue
        verdict = "met" if step <= PLAN_TARGET_S else "missed"
        out.append(
            f"- {env}, 3 UAVs: planning step {step:.2f} s per tour (target <= "
            f"{PLAN_TARGET_S:g} s): {verdict}; with the three UAVs' gaze {both:.2f} s"
        )
    return out


def _number(text: str) -> float | None:
    return None if text in ("", "None") else float(text)


def _shown(v: Any) -> str:
    return "—" if v is None else f"{float(v):.4g}"


def _same(a: Any, b: Any) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return abs(float(a) - float(b)) <= 1e-9 * max(1.0, abs(float(b)))


def one_uav_unchanged(rows: Sequence[dict], results: Path) -> list[str]:
    """k = 1 against the committed tables: the same seeds give the same non-time columns."""
    lines = [
        "| env | variant | committed table (name there) | seeds compared | same | differing |",
        "|---|---|---|---|---|---|",
    ]
    for variant, (name, method) in COMMITTED.items():
        path = results / name
        if not path.is_file():
            continue
        with path.open(newline="") as fh:
            committed = {
                (r["env"], int(r["seed"])): r for r in csv.DictReader(fh) if r["method"] == method
            }
        for env in sorted({r["env"] for r in rows if r["method"] == variant}):
            pairs = [
                (r, committed[(env, r["seed"])])
                for r in _sel(rows, env, variant)
                if (env, r["seed"]) in committed
            ]
            if not pairs:
                continue
            differ = [
                f"seed {r['seed']}: "
                + ", ".join(
                    f"{c} {_shown(r[c])} vs {_shown(c_old)}"
                    for c in SAME_COLUMNS
                    if not _same(r[c], c_old := _number(old[c]))
                )
                for r, old in pairs
                if not all(_same(r[c], _number(old[c])) for c in SAME_COLUMNS)
            ]
            lines.append(
                f"| {env} | {variant} | {name} ({method}) | {len(pairs)} | "
                f"{len(pairs) - len(differ)}/{len(pairs)} | {'; '.join(differ) or '—'} |"
            )
    return lines


def tour_picture(rows: Sequence[dict], path: Path) -> Path | None:
    """Top view of the first two-UAV tour of the first ``k2`` mission (None without one)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for r in rows:
        if r["method"] != "k2":
            continue
        tours = json.loads((r["dir"] / "tours.json").read_text())["tours"]
        for t in tours:
            paths = t.get("info", {}).get("uav_paths", [])
            if sum(1 for p in paths if p) < 2:
                continue
            fig, ax = plt.subplots(figsize=(5, 5))
            g = [p[:2] for p in t["ugv_path"]]
            if g:
                ax.plot(*zip(*g, strict=True), "k-", lw=2, label="UGV")
            for u, p in enumerate(paths):
                if p:
                    xy = [q[:2] for q in p]
                    ax.plot(*zip(*xy, strict=True), "-o", ms=3, label=f"UAV {u}")
            ax.set_aspect("equal")
            ax.set_title(f"{r['env']} seed {r['seed']}, tour {t['index']}")
            ax.legend(loc="best", fontsize=8)
            fig.savefig(path, dpi=120, bbox_inches="tight")
            plt.close(fig)
            return path
    return None


def _sel(rows: Sequence[dict], env: str, variant: str) -> list[dict]:
    return [r for r in rows if r["env"] == env and r["method"] == variant]


def main(argv: Sequence[str] | None = None) -> int:
    """Run or resume the team grid, then write the report."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--envs", default="env1,env2,env3,lab", help="comma-separated worlds")
    p.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--minutes", type=float, default=30.0, help="mission-time limit")
    p.add_argument("--out", type=Path, default=HERE.parent / "runs" / "team")
    p.add_argument("--report", type=Path, default=HERE / "results" / "team.md")
    a = p.parse_args(argv)
    envs = [env_name(e) for e in a.envs.split(",") if e.strip()]
    variants = [v for v in a.variants.split(",") if v.strip()]
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        p.error(f"unknown variants {unknown}; known: {', '.join(VARIANTS)}")
    tasks = [Task(e, v, s, a.minutes) for e in envs for v in variants for s in range(a.seeds)]
    up0, load0, t0 = uptime(), os.getloadavg(), time.perf_counter()
    code, ran = reproduction.run_grid(tasks, a.out, a.jobs, argv, run_task, mission_config)
    if code:
        return code
    wall, load1, up1 = time.perf_counter() - t0, os.getloadavg(), uptime()
    rows = [read_row(t, a.out) for t in tasks]
    panels = {e: reproduction.curves(rows, e, variants, 60.0 * a.minutes) for e in envs}
    fig = a.report.with_name(a.report.stem + "-coverage.png")
    write_coverage_figure(panels, fig)
    tour = tour_picture(rows, a.report.with_name(a.report.stem + "-tour.png"))
    text = [
        "# Several UAVs carried by one UGV: k = 1, 2, 3",
        "",
        f"Generated by `benchmarks/team.py {' '.join(sys.argv[1:] if argv is None else argv)}`"
        f" from {len(rows)} missions ({ran} run in this invocation, {wall / 60:.1f} min"
        f" wall, `--jobs {a.jobs}`; load average before {load0[0]:.2f}, after {load1[0]:.2f}).",
        "",
        f"- uptime before: `{up0}`",
        f"- uptime after: `{up1}`",
        "",
        "Cells: mean ± sd over seeds (`(k/n)`: only k of n seeds reached the level). Plan CPU:",
        "median over a mission's tours of the planning step's process CPU time plus the gaze;",
        "planning step and gaze: the medians of each alone. The gaze is the in-flight yaw",
        "choice, run on board once per reading of every UAV, so it grows with k.",
        "",
        *table(rows, envs, variants),
        "",
        *targets(rows, envs),
        "",
        "## One UAV reproduces the committed tables",
        "",
        f"Columns compared: {', '.join(SAME_COLUMNS)}. t_exp counts simulated active time;",
        "Exp@30 and the tour count read the mission clock, which adds the measured planning",
        "CPU time, so a tour close to the 30-minute end can fall either side of it.",
        "",
        *one_uav_unchanged(rows, HERE / "results"),
        "",
        f"![coverage]({fig.name})",
        "",
        *([f"![a two-UAV tour]({tour.name})", ""] if tour is not None else []),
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
