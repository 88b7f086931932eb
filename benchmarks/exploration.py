"""Exploration benchmark: the paper's Tables II and III and coverage figure on our worlds.

Runs the grid Env 1-3 × {ours, TERRA, UAV-only} × 5 seeds with ``--jobs 2`` (the same code
as ``eace experiment``), then writes ``benchmarks/results/exploration.md`` with both tables,
the targets checked against the measured figures, and the figures
(``exploration-coverage.png``, one top view per environment for our method).

    .venv/bin/python benchmarks/exploration.py            # full grid
    .venv/bin/python benchmarks/exploration.py --quick    # Env 3, 2 seeds, 10 minutes
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import sys
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from eace_opt.exploration.experiment import (
    markdown_table,
    read_runs_csv,
    table2_rows,
    table3_rows,
)
from eace_opt.exploration.metrics import mean_sd
from eace_opt.plotting.runs import run_experiment, write_tables_and_figure
from eace_opt.robots import MissionParams

RESULTS = Path(__file__).resolve().parent / "results"
LEVELS = (("t_exp50_min", "50 %"), ("t_exp80_min", "80 %"), ("t_exp95_min", "95 %"))


def _targets(runs: list[dict], envs: list[int], wall_s: float, jobs: int) -> list[str]:
    lines = ["| check | target | measured | met |", "|---|---|---|---|"]
    for env in envs:
        ours = [r["t_exp95_min"] for r in runs if r["env"] == env and r["method"] == "ours"]
        terra = [r["t_exp95_min"] for r in runs if r["env"] == env and r["method"] == "terra"]
        mo, _, ko = mean_sd(ours)
        mt, _, kt = mean_sd(terra)
        if mo is None or mt is None or not terra:
            lines.append(
                f"| Env {env}: ours t_exp^95 / TERRA t_exp^95 | ≤ 0.75 | "
                f"not measurable (ours reached 95 % in {ko}/{len(ours)}, "
                f"TERRA in {kt}/{len(terra)}) | no |"
            )
            continue
        ratio = mo / mt
        note = "" if ko == len(ours) and kt == len(terra) else f" (ours {ko}, TERRA {kt} runs)"
        lines.append(
            f"| Env {env}: ours t_exp^95 / TERRA t_exp^95 | ≤ 0.75 | "
            f"{mo:.2f} / {mt:.2f} = {ratio:.2f}{note} | {'yes' if ratio <= 0.75 else 'no'} |"
        )
    for env in (1, 2):
        if env not in envs:
            continue
        rs = [r for r in runs if r["env"] == env and r["method"] == "uav-only"]
        if not rs:
            continue
        reached = sum(1 for r in rs if r["t_exp95_min"] is not None)
        exp, sd, _ = mean_sd([r["exp_at_30_pct"] for r in rs])
        lines.append(
            f"| Env {env}: UAV-only below 95 % at 30 min | every seed | "
            f"{len(rs) - reached}/{len(rs)} seeds below; Exp@30 {exp:.1f} ± {sd:.1f} % | "
            f"{'yes' if reached == 0 else 'no'} |"
        )
    viol = sum(int(r["violations"]) for r in runs)
    checks = sum(int(r["checks"]) for r in runs)
    lines.append(
        f"| invariant violations | 0 | {viol} in {checks} checks | {'yes' if viol == 0 else 'no'} |"
    )
    worst = max(r["wall_s"] for r in runs)
    cpu = [r["cpu_s"] for r in runs if r.get("cpu_s") not in (None, "")]
    cpu_note = (
        f"; CPU time max {max(cpu):.1f} s, median {float(np.median(cpu)):.1f} s" if cpu else ""
    )
    met = "yes" if worst <= 60 else "no"
    lines.append(f"| wall time of one mission | ≤ 60 s | max {worst:.1f} s{cpu_note} | {met} |")
    met = "yes" if wall_s <= 1800 and len(runs) >= 45 else "no"
    lines.append(
        f"| wall time of the grid ({len(runs)} missions, --jobs {jobs}) | ≤ 30 min | "
        f"{wall_s / 60:.1f} min | {met} |"
    )
    return lines


def _supplementary(runs: list[dict], envs: list[int]) -> list[str]:
    """Ours vs TERRA at the levels both reach (50 / 80 / 95 %), and Exp@30 of all three."""
    lines = [
        "| Env | level | ours t_exp (min) | TERRA t_exp (min) | ratio | reached (ours, TERRA) |",
        "|---|---|---|---|---|---|",
    ]
    for env in envs:
        for key, label in (
            ("t_exp50_min", "50 %"),
            ("t_exp80_min", "80 %"),
            ("t_exp95_min", "95 %"),
        ):
            o = [r.get(key) for r in runs if r["env"] == env and r["method"] == "ours"]
            t = [r.get(key) for r in runs if r["env"] == env and r["method"] == "terra"]
            mo, so, ko = mean_sd(o)
            mt, st, kt = mean_sd(t)
            both = mo is not None and mt is not None
            ratio = f"{mo / mt:.2f}" if both else "—"
            cell_o = "—" if mo is None else f"{mo:.2f} ± {so:.2f}"
            cell_t = "—" if mt is None else f"{mt:.2f} ± {st:.2f}"
            reached = f"{ko}/{len(o)}, {kt}/{len(t)}"
            lines.append(f"| {env} | {label} | {cell_o} | {cell_t} | {ratio} | {reached} |")
    lines += [
        "",
        "| Env | ours Exp@30 (%) | TERRA Exp@30 (%) | UAV-only Exp@30 (%) |",
        "|---|---|---|---|",
    ]
    for env in envs:
        cells = []
        for m in ("ours", "terra", "uav-only"):
            mm, sd, _ = mean_sd(
                [r["exp_at_30_pct"] for r in runs if r["env"] == env and r["method"] == m]
            )
            cells.append("—" if mm is None else f"{mm:.1f} ± {sd:.1f}")
        lines.append(f"| {env} | " + " | ".join(cells) + " |")
    return lines


def _diagnostics(out: Path, runs: list[dict], envs: list[int]) -> list[str]:
    """Measured per-tour yields and where the unexplored remainder lies (final maps)."""
    from eace_opt.exploration.worlds import make_world
    from eace_opt.mapping.occupancy import UNKNOWN, OccupancyMap

    lines = [
        "| Env | method | new voxels per tour: UAV | UGV | tours | unexplored share above "
        "1.74 m (out of the UGV LiDAR's reach) |",
        "|---|---|---|---|---|---|",
    ]
    sizes: dict[int, int] = {}
    for env in envs:
        world = make_world(env)
        for method in ("ours", "terra", "uav-only"):
            rs = [r for r in runs if r["env"] == env and r["method"] == method]
            uav, ugv, high = [], [], []
            for r in rs:
                log = json.loads((out / r["dir"] / "tours.json").read_text())
                for t in log["tours"]:
                    uav.append(t["info"].get("new_voxels_uav", 0))
                    ugv.append(t["info"].get("new_voxels_ugv", 0))
                occ = OccupancyMap.load(out / r["dir"] / "map.npz")
                miss = world.explorable & (occ.grid_view == UNKNOWN)
                z = occ.origin[2] + (np.nonzero(miss)[2] + 0.5) * occ.resolution
                if z.size:
                    high.append(float(np.mean(z > 1.74)))
            if not rs:
                continue
            sizes[env] = log["explorable_voxels"]
            share = f"{100 * np.mean(high):.0f} %" if high else "—"
            lines.append(
                f"| {env} | {method} | {np.mean(uav):.0f} | {np.mean(ugv):.0f} | {len(uav)} | "
                f"{share} |"
            )
    lines += [
        "",
        "Explorable set (the denominator of explored %): "
        + ", ".join(f"Env {e} {n:,} voxels ({n / 1000:.0f} m³)" for e, n in sizes.items())
        + ".",
    ]
    return lines


def _long_horizon(run: Path) -> list[str]:
    """Ours vs TERRA on a longer mission-time limit (a separate ``eace experiment`` run)."""
    rows = read_runs_csv(run / "runs.csv")
    meta = json.loads((run / "experiment.json").read_text())
    log = json.loads((run / rows[0]["dir"] / "tours.json").read_text())
    limit = log["config"]["mission"]["max_mission_time_s"] / 60
    lines = [
        f"Separate run: `eace experiment --envs {','.join(map(str, meta['envs']))} --methods "
        f"{','.join(meta['methods'])} --seeds {len(meta['seeds'])} --max-minutes {limit:g} "
        f"--jobs {meta['jobs']}` ({meta['wall_s'] / 60:.1f} min wall). Active time (min) to "
        f"each level within {limit:g} min of mission time; ratio = ours / TERRA.",
        "",
        "| Env | level | ours | TERRA | ratio | reached (ours, TERRA) |",
        "|---|---|---|---|---|---|",
    ]
    for env in meta["envs"]:
        for key, label in (
            ("t_exp50_min", "50 %"),
            ("t_exp80_min", "80 %"),
            ("t_exp95_min", "95 %"),
        ):
            o = [r[key] for r in rows if r["env"] == env and r["method"] == "ours"]
            t = [r[key] for r in rows if r["env"] == env and r["method"] == "terra"]
            mo, so, ko = mean_sd(o)
            mt, st, kt = mean_sd(t)
            ratio = f"{mo / mt:.2f}" if mo is not None and mt is not None else "—"
            cell_o = "—" if mo is None else f"{mo:.2f} ± {so:.2f}"
            cell_t = "—" if mt is None else f"{mt:.2f} ± {st:.2f}"
            reached = f"{ko}/{len(o)}, {kt}/{len(t)}"
            lines.append(f"| {env} | {label} | {cell_o} | {cell_t} | {ratio} | {reached} |")
        for m in ("ours", "terra"):
            fin = [r["final_explored_pct"] for r in rows if r["env"] == env and r["method"] == m]
            mm, sd, _ = mean_sd(fin)
            if mm is not None:
                lines.append(f"| {env} | explored at the end ({m}) | {mm:.1f} ± {sd:.1f} % | | | |")
    return lines


def run_grid(args: argparse.Namespace, envs, methods, seeds, overrides) -> tuple[list, float]:
    """Run the missions (same code as ``eace experiment``); returns rows and wall seconds."""
    out = args.out
    if out.exists():
        shutil.rmtree(out)
    con = Console()
    total = len(envs) * len(methods) * len(seeds)
    t0 = time.perf_counter()
    with Progress(
        TextColumn("[bold]missions"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[last]}"),
        TimeElapsedColumn(),
        console=con,
    ) as bar:
        task = bar.add_task("grid", total=total, last="")

        def done(row: dict, k: int, n: int) -> None:
            bar.update(
                task,
                completed=k,
                last=f"env {row['env']} {row['method']} s{row['seed']}: "
                f"{row['final_explored_pct']:.1f} %, {row['wall_s']:.0f} s",
            )

        res = run_experiment(
            envs, methods, seeds, out, jobs=args.jobs, overrides=overrides, on_done=done
        )
    wall = time.perf_counter() - t0
    return res.runs, wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="Env 3 only, 2 seeds, 10 min missions")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument(
        "--out", type=Path, default=Path("benchmarks") / ".exploration-run", help="run folder"
    )
    ap.add_argument(
        "--from-run",
        action="store_true",
        help="do not run: rebuild the report from the missions already in --out",
    )
    ap.add_argument("--wall-s", type=float, default=None, help="grid wall time (--from-run)")
    ap.add_argument(
        "--long-run", type=Path, default=None, help="extra eace experiment folder, longer limit"
    )
    args = ap.parse_args(argv)
    envs = [3] if args.quick else [1, 2, 3]
    seeds = list(range(2 if args.quick else args.seeds))
    methods = ["ours", "terra", "uav-only"]
    overrides = {}
    if args.quick:
        overrides["mission"] = MissionParams(max_mission_time_s=600.0)
    out: Path = args.out
    con = Console()
    if args.from_run:
        runs = read_runs_csv(out / "runs.csv")
        meta = out / "experiment.json"
        wall = json.loads(meta.read_text())["wall_s"] if meta.exists() else args.wall_s
        if wall is None:
            raise SystemExit("--from-run needs experiment.json in --out or --wall-s")
        write_tables_and_figure(out, runs, envs, methods)
    else:
        runs, wall = run_grid(args, envs, methods, seeds, overrides)
    runs = sorted(runs, key=lambda r: (r["env"], r["method"], r["seed"]))
    t2 = markdown_table(table2_rows(runs, envs))
    t3 = markdown_table(table3_rows(runs, envs, methods))
    con.print(t2)
    con.print(t3)
    RESULTS.mkdir(parents=True, exist_ok=True)
    suffix = "-quick" if args.quick else ""
    fig = RESULTS / f"exploration{suffix}-coverage.png"
    shutil.copy(out / "coverage.png", fig)
    for name in ("runs.csv", "table2.csv", "table3.csv"):
        shutil.copy(out / name, RESULTS / f"exploration{suffix}-{name}")
    tops = []
    for env in envs:
        for method in methods:
            src = out / f"env{env}" / method / "seed0" / "topview.png"
            if src.exists():
                dst = RESULTS / f"exploration{suffix}-env{env}-{method}-topview.png"
                shutil.copy(src, dst)
                tops.append(dst.name)
    machine = (
        f"{platform.machine()}, 2 cores shared with other developers' jobs (shared load), "
        f"Python {platform.python_version()}"
    )
    limit_min = (overrides.get("mission") or MissionParams()).max_mission_time_s / 60
    if args.from_run:
        provenance = (
            f"Missions run by `eace experiment --envs {','.join(map(str, envs))} --methods "
            f"{','.join(methods)} --seeds {len(seeds)} --jobs {args.jobs} --out RUN`, report "
            "written by `benchmarks/exploration.py --from-run --out RUN`."
        )
    else:
        provenance = (
            f"Produced by `benchmarks/exploration.py{' --quick' if args.quick else ''}` "
            "(the code behind `eace experiment`)."
        )
    lines = [
        "# Exploration: our method vs TERRA vs UAV-only",
        "",
        f"Grid: Env {', '.join(map(str, envs))} × {', '.join(methods)} × {len(seeds)} seeds "
        f"(seeds {seeds[0]}–{seeds[-1]}), `--jobs {args.jobs}`, GRASP (30 iterations per OP) + "
        f"utility coupling, Table I parameters; stop at 95 % explored or {limit_min:g} min of "
        f"mission time. {provenance} The missions took {wall / 60:.1f} min wall in all.",
        "",
        f"Machine: {machine}.",
        "",
        "Times in the tables are **active exploration time** (robots moving and sensing); "
        "t_comp^95 is the measured planning wall time until 95 %; the figure's x-axis is "
        "mission time (active + charging + computation). A cell `(k/n)` averages only the k "
        "seeds that reached the level; `—` means no seed did.",
        "",
        "## Table II — our method per environment",
        "",
        t2,
        "## Table III — our method vs TERRA vs UAV-only",
        "",
        t3,
        "## Targets",
        "",
        *_targets(runs, envs, wall, args.jobs),
        "",
        "## Supplementary: common explored levels and Exp@30",
        "",
        "Not in the paper: where a method misses 95 % within the mission-time limit, the "
        "active time to the levels both methods reach still compares them (t_exp^50 is "
        "defined like t_exp^80). Exp@30 here is the explored % at the cut-off for every run "
        "(runs that stopped at 95 % keep their final value).",
        "",
        *_supplementary(runs, envs),
        "",
        *(
            ["## Supplementary: longer missions", "", *_long_horizon(args.long_run), ""]
            if args.long_run
            else []
        ),
        "## Diagnostics (measured on the same runs)",
        "",
        "Voxels of the explorable set newly mapped per tour by each robot, and the share of "
        "the explorable voxels still unknown at the end that lie above 1.74 m, the highest "
        "point the UGV LiDAR sees (0.4 m + 5 m · tan 15°), i.e. space only the UAV can map.",
        "",
        *_diagnostics(out, runs, envs),
        "",
        "## How the runs are made",
        "",
        "- Execution: both robots follow their expanded roadmap walks at 0.25 / 0.17 m/s and "
        "sense at every node (the UAV at the node's best yaw) and every 0.5 m along edges; a "
        "tour lasts until both reach the collect point; τ_c = 5 s after each flight.",
        "- Computation time is the measured wall time of frontiers, Algorithm 1, the gain "
        "update and planning; one-time set-up (numba compilation of GRASP, the gain model's "
        "visibility trees) happens before the clocks start. Under the shared load it is "
        "inflated, and with it mission time.",
        "- Invariants checked on every tour: UAV flight time ≤ τ̄; UGV time ≤ τ̄ on tours with "
        "a collect pair (Algorithm 2's fallback and repositioning moves have no rendezvous and "
        "no budget, as in the paper); every traversed edge is a roadmap edge whose swept robot "
        "box is free in the ground truth; the coupled validator (ours) or the closed-tour "
        "check (baselines); take-off from the air node above the UGV; walks executed as "
        "planned.",
        "- GRASP runs a fixed 30 iterations per OP so that missions are deterministic per "
        "seed; GetCandidates keeps the 30 best air nodes.",
        "",
        "## Figures",
        "",
        f"![coverage]({fig.name})",
        "",
        *[f"![{t}]({t})" for t in tops],
        "",
        "Per-run rows (every metric, stop reason, invariant checks, wall and CPU time): "
        f"`exploration{suffix}-runs.csv`.",
        "",
    ]
    md = RESULTS / f"exploration{suffix}.md"
    md.write_text("\n".join(lines))
    con.print(f"wrote {md}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
