"""Coupled UAV/UGV tours: Algorithm 2 + GRASP speed, joint exact MILP time, decomposition loss.

For generated instances with 50, 100, 200 and 500 nodes per layer (``eace_opt.coupled.generate``,
Table I robot parameters), measures

- Algorithm 2 (``coupling="utility"``) with GRASP: wall time per tour (median over instances and
  repeated seeds; GRASP's kernels are compiled before the clock starts);
- Algorithm 2 with exact OPs (``milp-gsec``): isolates the loss of the decomposition itself;
- the joint exact MILP (``coupling="joint"``): time to proven optimum;
- the loss of Algorithm 2 against the joint optimum, in %.

Every result is checked by the coupled validator (a failure aborts the run). Writes
``benchmarks/results/coupled.md`` and ``coupled.csv``.

    .venv/bin/python benchmarks/coupled.py [--quick] [--seeds 5] [--joint-limit 120]
        [--joint-backend scip|highs] [--sizes 50,100,200]

The target row counts the instances with at most ``TARGET_REWARD_NODES`` reward nodes per
layer that the joint MILP proved optimal within ``TARGET_S`` seconds of wall time (CPU time
beside it); the load averages at start and end are recorded with it.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import platform
import statistics
import time
from pathlib import Path

from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.generate import generate_coupled
from eace_opt.coupled.joint import default_joint_backend
from eace_opt.coupled.validation import validate_coupled
from eace_opt.solvers.registry import available_solvers

RESULTS = Path(__file__).parent / "results"
SIZES = (50, 100, 200, 500)
PIPELINE = Path(__file__).parents[1] / "instances" / "coupled" / "from-pipeline"
TARGET_REWARD_NODES = 60
"""The target covers instances with at most this many reward nodes on each layer."""
TARGET_S = 30.0
"""The target: proven optimal within this many seconds of wall time."""


def _checked(inst, res):
    report = validate_coupled(inst, res)
    if not report.ok:
        raise SystemExit(f"{inst.name} ({res.coupling}/{res.solver}): invalid: {report.violations}")
    return res


def _loss(opt: float, value: float) -> float:
    return 0.0 if opt <= 0 else 100.0 * (opt - value) / opt


def _warm_up() -> None:
    inst = generate_coupled(30, seed=999)
    solve_coupled(inst, solver="grasp", seed=0)


def generated(sizes, seeds) -> list[tuple[str, object]]:
    """``(group, instance)`` for every generated size and seed."""
    return [(str(n), generate_coupled(n, seed=s)) for n in sizes for s in seeds]


def pipeline(folder: Path) -> list[tuple[str, object]]:
    """``(name, instance)`` for every coupled file saved by the exploration pipeline."""
    from eace_opt.io.coupled_json import read_coupled_json

    return [(p.stem, read_coupled_json(p)) for p in sorted(folder.glob("*.json"))]


def run(items, repeats, joint_limit, exact_limit, console, joint_backend) -> list[dict]:
    """One row per instance."""
    rows = []
    exact_op = "milp-gsec" if "milp-gsec" in available_solvers() else "milp-mtz"
    with Progress(console=console) as progress:
        task = progress.add_task("coupled benchmark", total=len(items))
        for group, inst in items:
            times, cpus, objs = [], [], []
            for r in range(repeats):
                c0 = time.process_time()
                res = _checked(inst, solve_coupled(inst, solver="grasp", seed=r))
                cpus.append(time.process_time() - c0)
                times.append(res.runtime_s)
                objs.append(res.objective)
            util_exact = _checked(
                inst, solve_coupled(inst, solver=exact_op, time_limit=exact_limit)
            )
            c0 = time.process_time()
            joint = solve_coupled(
                inst, coupling="joint", time_limit=joint_limit, backend=joint_backend
            )
            joint_cpu = time.process_time() - c0
            _checked(inst, joint)
            # reference: the proven joint optimum, else the best objective any method found
            opt = max(joint.objective, statistics.median(objs), util_exact.objective)
            rows.append(
                {
                    "instance": inst.name,
                    "group": group,
                    "nodes_per_layer": f"{inst.uav_graph.number_of_nodes()}/"
                    f"{inst.ugv_graph.number_of_nodes()}",
                    "uav_reward_nodes": sum(1 for a in inst.uav_graph if inst.uav_reward(a) > 0),
                    "ugv_reward_nodes": sum(1 for g in inst.ugv_graph if inst.ugv_reward(g) > 0),
                    "feasible_candidates": joint.stats.get("feasible_candidates", 0),
                    "joint_uav_closure": joint.stats.get("uav_closure", 0),
                    "joint_ugv_closure": joint.stats.get("ugv_closure", 0),
                    "fallback": joint.fallback,
                    "grasp_median_ms": 1000 * statistics.median(times),
                    "grasp_max_ms": 1000 * max(times),
                    "grasp_cpu_median_ms": 1000 * statistics.median(cpus),
                    "grasp_objective_median": statistics.median(objs),
                    "utility_exact_objective": util_exact.objective,
                    "utility_exact_s": util_exact.runtime_s,
                    "joint_objective": opt,
                    "joint_bound": joint.bound,
                    "reference": opt,
                    "joint_gap_pct": 100.0 * (joint.gap or 0.0),
                    "joint_status": joint.status.value,
                    "joint_s": joint.runtime_s,
                    "joint_cpu_s": joint_cpu,
                    "joint_solver": joint.solver,
                    "joint_nodes": joint.stats.get("nodes"),
                    "joint_rounds": joint.stats.get("rounds"),
                    "loss_grasp_pct": _loss(opt, statistics.median(objs)),
                    "loss_utility_exact_pct": _loss(opt, util_exact.objective),
                    "all_grasp_times_ms": [round(1000 * t, 2) for t in times],
                    "all_grasp_cpu_ms": [round(1000 * t, 2) for t in cpus],
                }
            )
            progress.advance(task)
    return rows


def summarise(rows) -> list[dict]:
    """One row per size."""
    out = []
    for n in dict.fromkeys(r["group"] for r in rows):
        rs = [r for r in rows if r["group"] == n]
        times = [t for r in rs for t in r["all_grasp_times_ms"]]
        cpus = [t for r in rs for t in r["all_grasp_cpu_ms"]]
        proven = [r for r in rs if r["joint_status"] == "optimal"]
        out.append(
            {
                "n": n,
                "instances": len(rs),
                "reward_nodes": f"{statistics.median([r['uav_reward_nodes'] for r in rs]):g}/"
                f"{statistics.median([r['ugv_reward_nodes'] for r in rs]):g}",
                "closure": f"{statistics.median([r['joint_uav_closure'] for r in rs]):g}/"
                f"{statistics.median([r['joint_ugv_closure'] for r in rs]):g}",
                "grasp_median_ms": statistics.median(times),
                "grasp_p90_ms": sorted(times)[max(0, math.ceil(0.9 * len(times)) - 1)],
                "grasp_cpu_median_ms": statistics.median(cpus),
                "joint_cpu_median_s": statistics.median([r["joint_cpu_s"] for r in rs]),
                "proven_30s_cpu": f"{sum(1 for r in proven if r['joint_cpu_s'] <= 30)}/{len(rs)}",
                "joint_median_s": statistics.median([r["joint_s"] for r in rs]),
                "joint_max_s": max(r["joint_s"] for r in rs),
                "proven": f"{len(proven)}/{len(rs)}",
                "proven_30s": f"{sum(1 for r in proven if r['joint_s'] <= 30)}/{len(rs)}",
                "loss_grasp_mean": statistics.mean([r["loss_grasp_pct"] for r in rs]),
                "loss_grasp_max": max(r["loss_grasp_pct"] for r in rs),
                "loss_exact_mean": statistics.mean([r["loss_utility_exact_pct"] for r in rs]),
                "loss_exact_max": max(r["loss_utility_exact_pct"] for r in rs),
            }
        )
    return out


def target(rows) -> dict:
    """The target row: instances with at most ``TARGET_REWARD_NODES`` reward nodes per layer,
    how many were proven optimal within ``TARGET_S`` s wall (and CPU), and the slowest."""
    rs = [
        r for r in rows if max(r["uav_reward_nodes"], r["ugv_reward_nodes"]) <= TARGET_REWARD_NODES
    ]
    proven = [r for r in rs if r["joint_status"] == "optimal"]
    return {
        "instances": len(rs),
        "proven": len(proven),
        "proven_wall": sum(1 for r in proven if r["joint_s"] <= TARGET_S),
        "proven_cpu": sum(1 for r in proven if r["joint_cpu_s"] <= TARGET_S),
        "max_wall_s": max((r["joint_s"] for r in rs), default=0.0),
        "max_cpu_s": max((r["joint_cpu_s"] for r in rs), default=0.0),
        "misses": [r["instance"] for r in rs if r not in proven or r["joint_s"] > TARGET_S],
    }


def _loads(load) -> str:
    return " / ".join(f"{v:.2f}" for v in load)


def machine_line(load_start, load_end) -> str:
    return (
        f"Machine: {os.cpu_count()} cores, {platform.machine()}, Python "
        f"{platform.python_version()}; load average (1/5/15 min) {_loads(load_start)} at "
        f"start, {_loads(load_end)} at end (wall times above the core count's load are "
        "pessimistic; CPU times are not)."
    )


def write_markdown(path: Path, summary, rows, args, machine: str, goal: dict) -> None:
    flags = " --quick" if args.quick else " --pipeline" if args.pipeline else ""
    flags += f" --joint-backend {args.joint_backend}"
    if args.sizes and not args.pipeline:
        flags += f" --sizes {args.sizes}"
    source = (
        "Instances: the coupled instances saved by the exploration pipeline "
        "(`instances/coupled/from-pipeline/`, real tours of Algorithm 3: roadmap layers and "
        "information gains of that moment, 30 GetCandidates collect candidates)."
        if args.pipeline
        else "Instances: `generate_coupled(n, seed)` (constant node density, 20 % rewarded "
        "nodes, Table I: τ̄ = 120 s, budgets 30 m / 20.4 m)."
    )
    lines = [
        "# Coupled tours: Algorithm 2 + GRASP vs the joint exact MILP"
        + (" (pipeline tours)" if args.pipeline else ""),
        "",
        machine,
        "",
        f"Command: `.venv/bin/python benchmarks/coupled.py{flags}"
        f"{'' if args.pipeline else f' --seeds {args.seeds}'} --repeats {args.repeats} "
        f"--joint-limit {args.joint_limit:g} --exact-limit {args.exact_limit:g}`. "
        f"{source} Every result passed `validate_coupled`.",
        "",
        "- *reward nodes*: rewarded nodes per layer (UAV/UGV, median); *closure*: nodes of the",
        "  joint model per layer after reachability pruning (median).",
        "- *A2+GRASP*: Algorithm 2 with GRASP (50 iterations per OP, the online default), wall",
        "  time per tour over all instances and repeats (median, 90th percentile); CPU = process",
        "  time of the same calls (single-threaded code: what the tour costs without contention).",
        f"- *joint*: joint exact MILP (`{args.joint_backend}`: "
        + ("SCIP branch-and-cut" if args.joint_backend == "scip" else "GSEC cut loop")
        + "); *proven ≤ 30 s*: instances proven optimal within 30 s.",
        "- *loss*: (reference − Algorithm 2 objective) / reference, mean and max, for Algorithm 2",
        "  with GRASP (median over seeds) and with exact OPs (milp-gsec). The reference is the",
        "  joint optimum where it is proven, else the best objective any method found (a lower",
        "  bound on the optimum, so the loss shown there is a lower bound on the true loss; the",
        "  joint MILP's remaining gap is in the per-instance table).",
        "",
        "| group | inst. | reward nodes | closure | A2+GRASP median ms (CPU) | p90 ms "
        "| joint median s (CPU) | joint max s | proven | proven ≤ 30 s wall (CPU) "
        "| loss GRASP % (mean/max) | loss exact OPs % (mean/max) |",
        "|---:|---:|---|---|---:|---:|---:|---:|---|---|---|---|",
    ]
    target_lines = [
        "## Target",
        "",
        f"Joint exact MILP on the {goal['instances']} instances with at most "
        f"{TARGET_REWARD_NODES} reward nodes per layer:",
        "",
        f"| instances | proven | proven ≤ {TARGET_S:g} s wall | proven ≤ {TARGET_S:g} s CPU "
        "| max wall s | max CPU s | misses |",
        "|---:|---:|---:|---:|---:|---:|---|",
        f"| {goal['instances']} | {goal['proven']} | {goal['proven_wall']} | {goal['proven_cpu']} "
        f"| {goal['max_wall_s']:.2f} | {goal['max_cpu_s']:.2f} "
        f"| {', '.join(goal['misses']) or '-'} |",
        "",
    ]
    for s in summary:
        lines.append(
            f"| {s['n']} | {s['instances']} | {s['reward_nodes']} | {s['closure']} "
            f"| {s['grasp_median_ms']:.1f} ({s['grasp_cpu_median_ms']:.1f}) "
            f"| {s['grasp_p90_ms']:.1f} "
            f"| {s['joint_median_s']:.2f} ({s['joint_cpu_median_s']:.2f}) "
            f"| {s['joint_max_s']:.2f} | {s['proven']} | {s['proven_30s']} ({s['proven_30s_cpu']}) "
            f"| {s['loss_grasp_mean']:.2f} / {s['loss_grasp_max']:.2f} "
            f"| {s['loss_exact_mean']:.2f} / {s['loss_exact_max']:.2f} |"
        )
    lines += [
        "",
        *target_lines,
        "## Per instance",
        "",
        "| instance | reward nodes | closure | cands | A2+GRASP ms | A2+GRASP obj | A2+exact obj "
        "| joint obj | joint status (gap %) | joint s (CPU) | nodes / rounds |",
        "|---|---|---|---:|---:|---:|---:|---:|---|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['instance']} | {r['uav_reward_nodes']}/{r['ugv_reward_nodes']} "
            f"| {r['joint_uav_closure']}/{r['joint_ugv_closure']} | {r['feasible_candidates']} "
            f"| {r['grasp_median_ms']:.1f} | {r['grasp_objective_median']:g} "
            f"| {r['utility_exact_objective']:g} | {r['joint_objective']:g} "
            f"| {r['joint_status']} ({r['joint_gap_pct']:.1f}) "
            f"| {r['joint_s']:.2f} ({r['joint_cpu_s']:.2f}) "
            f"| {r['joint_nodes'] if r['joint_nodes'] is not None else '-'} / "
            f"{r['joint_rounds']} |"
        )
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="50 and 100 nodes, 2 seeds, 3 repeats")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--repeats", type=int, default=5, help="Algorithm 2 runs per instance")
    p.add_argument("--joint-limit", type=float, default=120.0)
    p.add_argument("--exact-limit", type=float, default=60.0)
    p.add_argument(
        "--pipeline", action="store_true", help="the coupled instances saved by the pipeline"
    )
    p.add_argument(
        "--joint-backend",
        default=default_joint_backend(),
        choices=("scip", "highs", "scipy", "cvxpy"),
        help="MILP backend of the joint model (default: scip when installed)",
    )
    p.add_argument("--sizes", default="", help="comma-separated nodes per layer (default: all)")
    args = p.parse_args()
    if args.quick:
        args.seeds, args.repeats = min(args.seeds, 2), min(args.repeats, 3)
    sizes = (
        tuple(int(v) for v in args.sizes.split(","))
        if args.sizes
        else (50, 100)
        if args.quick
        else SIZES
    )
    console = Console()
    load_start = os.getloadavg()
    t0 = time.perf_counter()
    _warm_up()
    items = pipeline(PIPELINE) if args.pipeline else generated(sizes, range(args.seeds))
    if not items:
        raise SystemExit(f"no coupled instances found in {PIPELINE}")
    rows = run(items, args.repeats, args.joint_limit, args.exact_limit, console, args.joint_backend)
    summary = summarise(rows)
    goal = target(rows)
    machine = machine_line(load_start, os.getloadavg())
    table = Table(title="coupled tours")
    cols = ("group", "reward_nodes", "closure", "grasp_median_ms", "joint_median_s",
            "proven_30s", "loss_grasp_mean", "loss_exact_mean")  # fmt: skip
    for col in cols:
        table.add_column(col, justify="right")
    for s in summary:
        table.add_row(
            str(s["n"]), s["reward_nodes"], s["closure"], f"{s['grasp_median_ms']:.1f}",
            f"{s['joint_median_s']:.2f}", s["proven_30s"], f"{s['loss_grasp_mean']:.2f}",
            f"{s['loss_exact_mean']:.2f}",
        )  # fmt: skip
    console.print(table)
    console.print(
        f"target: {goal['proven_wall']}/{goal['instances']} proven <= {TARGET_S:g} s wall "
        f"({goal['proven_cpu']} <= {TARGET_S:g} s CPU), misses: {', '.join(goal['misses']) or '-'}"
    )
    console.print(machine)
    RESULTS.mkdir(parents=True, exist_ok=True)
    suffix = "-quick" if args.quick else "-pipeline" if args.pipeline else ""
    # a run on another joint backend than the default is written beside the default's
    suffix += "" if args.joint_backend == default_joint_backend() else f"-{args.joint_backend}"
    write_markdown(RESULTS / f"coupled{suffix}.md", summary, rows, args, machine, goal)
    with (RESULTS / f"coupled{suffix}.csv").open("w", newline="", encoding="utf-8") as fh:
        fields = [k for k in rows[0] if not k.startswith("all_")]
        w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    console.print(f"wrote {RESULTS / f'coupled{suffix}.md'} in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
