"""Collect by value (coupling ``value``) against Algorithm 2 and the joint optima.

For every saved instance of ``instances/coupled/`` and each seed, solves the tour with
``utility`` (Algorithm 2 + GRASP) and with ``value`` for several ``top_k``, validates every
result, and reports per node-count group the loss against the joint optimum of
``optima.csv`` (mean and max, %) and the process CPU time per call (median and 90th
percentile, ms). Writes ``benchmarks/results/coupled-value.md`` (and ``.csv``)::

    .venv/bin/python benchmarks/coupled_value.py --seeds 3
"""

from __future__ import annotations

import argparse
import csv
import platform
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from eace_opt.coupled import solve_coupled, validate_coupled
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.value import RANKS, VALUE_TOP_K
from eace_opt.io import read_instance

ROOT = Path(__file__).resolve().parent.parent
INSTANCES = ROOT / "instances" / "coupled"
RESULTS = ROOT / "benchmarks" / "results"
TOP_KS: tuple[int | None, ...] = (1, 3, 5, 10, None)


def _variants() -> list[tuple[str, str, dict[str, Any]]]:
    """``(label, coupling, options)`` of every measured variant."""
    out: list[tuple[str, str, dict[str, Any]]] = [("utility", "utility", {})]
    for rank in RANKS:
        for k in TOP_KS if rank == "bound" else TOP_KS[1:-1]:
            label = f"value {rank} k={'all' if k is None else k}"
            out.append((label, "value", {"top_k": k, "rank": rank}))
    return out


def _solve(
    inst: CoupledInstance, coupling: str, seed: int, opts: dict[str, Any]
) -> tuple[float, float]:
    """Objective and process CPU seconds of one call; the result must validate."""
    c0 = time.process_time()
    res = solve_coupled(inst, coupling=coupling, solver="grasp", seed=seed, **opts)
    cpu = time.process_time() - c0
    report = validate_coupled(inst, res)
    if not report.ok:
        raise SystemExit(f"{inst.name} {coupling} {opts}: invalid result: {report}")
    return res.objective, cpu


def measure(seeds: int) -> list[dict[str, Any]]:
    """One row per (instance, seed, variant)."""
    optima = {
        r["name"]: float(r["optimum"]) for r in csv.DictReader((INSTANCES / "optima.csv").open())
    }
    files = sorted(
        INSTANCES.glob("coupled-n*-s*.json"),
        key=lambda p: (int(p.stem.split("-n")[1].split("-")[0]), p.stem),
    )
    warm = read_instance(files[0])
    assert isinstance(warm, CoupledInstance)
    _solve(warm, "value", 0, {"top_k": None})  # loads the compiled GRASP kernels
    rows = []
    for path in files:
        inst = read_instance(path)
        assert isinstance(inst, CoupledInstance)
        n = int(path.stem.split("-n")[1].split("-")[0])
        for seed in range(seeds):
            for label, coupling, opts in _variants():
                obj, cpu = _solve(inst, coupling, seed, opts)
                opt = optima[inst.name]
                rows.append(
                    {
                        "instance": inst.name,
                        "n": n,
                        "seed": seed,
                        "variant": label,
                        "objective": obj,
                        "optimum": opt,
                        "loss_pct": 100.0 * (opt - obj) / opt if opt > 0 else 0.0,
                        "cpu_ms": 1000.0 * cpu,
                    }
                )
        print(f"{inst.name} done", file=sys.stderr, flush=True)
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    """Markdown: per group and variant, loss mean/max and CPU median/p90."""
    groups: dict[tuple[int, str], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        groups[(r["n"], r["variant"])].append(r)
    labels = [v[0] for v in _variants()]
    lines = [
        "| nodes/layer | variant | loss % mean | loss % max | optimum hit "
        "| CPU ms median | CPU ms p90 |",
        "|---:|---|---:|---:|---:|---:|---:|",
    ]
    for n in sorted({r["n"] for r in rows}):
        for label in labels:
            g = groups[(n, label)]
            loss = [r["loss_pct"] for r in g]
            cpu = [r["cpu_ms"] for r in g]
            hit = sum(r["objective"] >= r["optimum"] - 1e-9 for r in g)
            lines.append(
                f"| {n} | {label} | {statistics.fmean(loss):.2f} | {max(loss):.2f} | "
                f"{hit}/{len(g)} | {statistics.median(cpu):.1f} | "
                f"{float(np.percentile(cpu, 90)):.1f} |"
            )
    return "\n".join(lines)


def main() -> None:
    """Measure, then write the table and the raw rows."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="GRASP seeds per instance")
    ap.add_argument("--out", type=Path, default=RESULTS / "coupled-value.md")
    args = ap.parse_args()
    rows = measure(args.seeds)
    with args.out.with_suffix(".csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    header = (
        "# Collect by value: `value` coupling vs Algorithm 2 (`utility`) and the joint optimum\n\n"
        f"Machine: {platform.machine()}, Python {platform.python_version()}, shared cores; "
        "times are process CPU time per `solve_coupled` call (GRASP kernels loaded first).\n\n"
        f"Command: `.venv/bin/python benchmarks/coupled_value.py --seeds {args.seeds}`. "
        "Instances: the 20 of `instances/coupled/` (4 per size), each with seeds "
        f"0..{args.seeds - 1}; loss = (optimum - objective) / optimum against `optima.csv` "
        "(the joint MILP; for `coupled-n500-s1` the best known value). Every result passed "
        "`validate_coupled`.\n\n"
        "- *value bound k*: Algorithm 2's pair plus the k other candidates of largest closure "
        "bound (reward within both budget ellipses); *value utility k*: the top k by eq. (1). "
        "Screening OPs: GRASP, 10 iterations; Algorithm 2's pair and the winner: 50.\n"
        "- *optimum hit*: runs (instance x seed) that reached the joint optimum.\n"
        f"- Default of the coupling: `top_k = {VALUE_TOP_K}` (None: every feasible candidate).\n\n"
    )
    args.out.write_text(header + table(rows) + "\n")
    print(args.out)


if __name__ == "__main__":
    main()
