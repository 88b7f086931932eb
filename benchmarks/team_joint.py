"""The joint exact MILP with two UAVs on the committed coupled instances.

Every coupled instance under ``instances/coupled`` (the generated ones and those saved from
exploration missions) with at most ``--max-reward-nodes`` reward nodes per layer is solved
with ``uavs = 2`` by the joint MILP (``coupling="joint"``) under ``--limit`` seconds, and by
the value coupling with GRASP for comparison. Every answer goes through the coupled
validator; a proven joint optimum must collect at least what the value coupling collects.
Wall and process CPU seconds of each joint solve are recorded (SCIP runs in this process).
Writes ``benchmarks/results/team-joint.md`` and ``.csv``::

    .venv/bin/python benchmarks/team_joint.py [--limit 30] [--uavs 2]

Timings mean something on a quiet machine only: run it there, alone.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from eace_opt.coupled import solve_coupled
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.validation import validate_coupled
from eace_opt.io.coupled_json import read_coupled_json

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import uptime

HERE = Path(__file__).resolve().parent
INSTANCES = HERE.parent / "instances" / "coupled"
TOL = 1e-6


def reward_nodes(inst: CoupledInstance) -> tuple[int, int]:
    """Nodes with a positive reward in the air and the ground layer."""
    air = sum(1 for _, d in inst.uav_graph.nodes(data=True) if d.get("reward", 0.0) > 0)
    ground = sum(1 for _, d in inst.ugv_graph.nodes(data=True) if d.get("reward", 0.0) > 0)
    return air, ground


def solve_one(path: Path, uavs: int, limit: float, seed: int) -> dict[str, Any]:
    """Joint MILP and value coupling on one instance with ``uavs`` UAVs, both validated."""
    inst = read_coupled_json(path).replace(uavs=uavs)
    air, ground = reward_nodes(inst)
    t0, c0 = time.perf_counter(), time.process_time()
    joint = solve_coupled(inst, coupling="joint", time_limit=limit, seed=seed)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    value = solve_coupled(inst, coupling="value", solver="grasp", seed=seed)
    checks = {"joint": validate_coupled(inst, joint), "value": validate_coupled(inst, value)}
    bad = [f"{k}: {'; '.join(map(str, r.violations))}" for k, r in checks.items() if not r.ok]
    proven = str(joint.status) == "optimal"
    if proven and joint.objective < value.objective - TOL:
        bad.append(f"proven joint {joint.objective:.3f} < value {value.objective:.3f}")
    return {
        "instance": path.relative_to(INSTANCES).as_posix(),
        "uav_reward_nodes": air,
        "ugv_reward_nodes": ground,
        "status": str(joint.status),
        "joint_objective": joint.objective,
        "bound": joint.bound,
        "value_objective": value.objective,
        "wall_s": wall,
        "cpu_s": cpu,
        "valid": not bad,
        "problems": " | ".join(bad),
    }


def _gap(r: dict[str, Any]) -> str:
    if r["bound"] is None or r["joint_objective"] <= 0:
        return "—"
    return f"{100 * (r['bound'] - r['joint_objective']) / r['joint_objective']:.2f}"


def report(rows: list[dict[str, Any]], args: argparse.Namespace, up: tuple[str, str]) -> str:
    """The Markdown report: one line per instance and the target line."""
    proven = [r for r in rows if r["status"] == "optimal" and r["wall_s"] <= args.limit]
    head = (
        "| instance | reward nodes (air / ground) | status | joint | bound | gap % | value "
        "| wall s | CPU s | valid |"
    )
    lines = [
        f"# The joint exact MILP with {args.uavs} UAVs on the committed coupled instances",
        "",
        f"`benchmarks/team_joint.py --limit {args.limit:g} --uavs {args.uavs} "
        f"--max-reward-nodes {args.max_reward_nodes}`; eace-opt on Python "
        f"{platform.python_version()}, {os.cpu_count()} CPUs, one solve at a time.",
        "",
        f"- uptime before: `{up[0]}`",
        f"- uptime after: `{up[1]}`",
        "",
        f"Instances with at most {args.max_reward_nodes} reward nodes per layer, each with "
        f"`uavs = {args.uavs}`: the joint MILP (SCIP, limit {args.limit:g} s from the call) and "
        "the value coupling with GRASP; both answers validated. `value` is what the value "
        "coupling collects.",
        "",
        head,
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        bound = "—" if r["bound"] is None else f"{r['bound']:.2f}"
        lines.append(
            f"| {r['instance']} | {r['uav_reward_nodes']} / {r['ugv_reward_nodes']} "
            f"| {r['status']} | {r['joint_objective']:.2f} | {bound} | {_gap(r)} "
            f"| {r['value_objective']:.2f} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} "
            f"| {'yes' if r['valid'] else '**no**: ' + r['problems']} |"
        )
    walls = [r["wall_s"] for r in rows]
    lines += [
        "",
        f"**Proven optimal within {args.limit:g} s wall: {len(proven)} of {len(rows)}**; "
        f"median wall {statistics.median(walls):.2f} s, max {max(walls):.2f} s; "
        f"invalid answers: {sum(1 for r in rows if not r['valid'])}.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Solve every small committed instance with k UAVs and write the report."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--uavs", type=int, default=2)
    p.add_argument("--limit", type=float, default=30.0, help="joint MILP seconds")
    p.add_argument("--max-reward-nodes", type=int, default=60)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=HERE / "results" / "team-joint.md")
    args = p.parse_args(argv)
    paths = sorted(INSTANCES.rglob("*.json"))
    small = []
    for path in paths:
        air, ground = reward_nodes(read_coupled_json(path))
        if max(air, ground) <= args.max_reward_nodes:
            small.append(path)
    up0 = uptime()
    rows = []
    for i, path in enumerate(small, 1):
        rows.append(solve_one(path, args.uavs, args.limit, args.seed))
        r = rows[-1]
        print(
            f"[{i}/{len(small)}] {r['instance']}: {r['status']} {r['joint_objective']:.2f} "
            f"in {r['wall_s']:.2f} s wall, {r['cpu_s']:.2f} s CPU",
            file=sys.stderr,
        )
    if not rows:
        print(f"no coupled instance with at most {args.max_reward_nodes} reward nodes per layer")
        return 1
    text = report(rows, args, (up0, uptime()))
    tmp = args.out.with_name(args.out.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(args.out)
    csv_path = args.out.with_suffix(".csv")
    tmp = csv_path.with_name(csv_path.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(csv_path)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
