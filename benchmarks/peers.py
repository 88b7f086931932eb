"""GRASP against two general routing solvers, PyVRP 0.14 and OR-Tools, on the same OPs.

Both peers get the orienteering problem in the form a user who knows them would choose:

* **PyVRP** as a prize-collecting VRP: every rewarded node is an optional client
  (``required=False``) with ``prize = score * (B + 1)``, one vehicle with start and end depot
  (one depot for a closed tour), ``max_distance = B`` and unit distance cost, so collected
  prize dominates and length only breaks ties.
* **OR-Tools routing**: one vehicle from start to end, arc cost = distance, a disjunction per
  rewarded node with penalty ``score * (B + 1)``, a distance dimension capped at ``B``,
  first solution LOCAL_CHEAPEST_INSERTION and TABU_SEARCH.

Both need integer data: real distances are scaled by ``SCALE`` and rounded *up*, the budget
rounded *down*, so an integer-feasible route is feasible in real distances; OPLib distances
are integers already (scale 1). Every returned route is re-validated on the true distances
with ``eace_opt.validation.validate``; an invalid route counts as the trivial route.

Clocks: grasp and PyVRP stop on process CPU time (PyVRP through a custom stopping
criterion), because the machine is shared; OR-Tools only offers a wall-clock limit, so under
load it gets less CPU than the others (its row says so). On instances whose best known value
is proven optimal, grasp and PyVRP also stop when they reach it (OR-Tools runs to its limit).

The peers are optional (extra ``peers``: ``pip install -e '.[peers]'``); the package never
imports them. Outputs ``benchmarks/results/peers.md`` and ``peers.csv`` (rows appended as they
finish; ``--report-only`` rewrites the Markdown).

Run: ``.venv/bin/python benchmarks/peers.py [--quick] [--sets classic|oplib100|all]
[--limits 1,10] [--solvers grasp,pyvrp,ortools]``.
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.progress import Progress

from eace_opt.instance import OPInstance
from eace_opt.io import read_instance
from eace_opt.io.benchmarks import benchmark_dir, iter_benchmark_files, load_best_known
from eace_opt.result import Result, Status
from eace_opt.solvers import solve
from eace_opt.solvers.grasp.stop import MaxRuntime
from eace_opt.validation import validate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from heuristic import machine_line, warm_up

RESULTS = Path(__file__).resolve().parent / "results"
CLASSIC = ("tsiligirides_1", "tsiligirides_2", "tsiligirides_3", "chao_64", "chao_66")
OPLIB = ("oplib_gen1", "oplib_gen2", "oplib_gen3")
SCALE = 10_000
"""Scale of real distances for the integer peers (OPLib integer distances use 1)."""
FIELDS = (
    "set", "instance", "n", "best_known", "proven_optimal", "time_limit", "solver",
    "objective", "valid", "raw_objective", "cpu_s", "wall_s", "message",
)  # fmt: skip


class IntegerOP:
    """The integer data both peers see: scaled distances, budget and prizes."""

    def __init__(self, inst: OPInstance) -> None:
        d = inst.dist
        integral = bool(np.all(d == np.round(d))) and float(inst.budget).is_integer()
        self.scale = 1 if integral else SCALE
        self.dist = np.ceil(d * self.scale - 1e-9).astype(np.int64)
        np.fill_diagonal(self.dist, 0)
        self.budget = math.floor(inst.budget * self.scale + 1e-9)
        self.clients = [
            i
            for i in range(inst.num_nodes)
            if i not in (inst.start, inst.end) and inst.rewards[i] > 0
        ]
        scores = inst.rewards[self.clients]
        if not np.all(scores == np.round(scores)):
            raise ValueError(f"{inst.name}: fractional scores are not supported here")
        self.prizes = [int(s) * (self.budget + 1) for s in scores]
        self.total = int(inst.rewards[self.clients].sum())


def _fixed_reward(inst: OPInstance) -> float:
    r = float(inst.rewards[inst.start])
    return r + (float(inst.rewards[inst.end]) if inst.end != inst.start else 0.0)


def run_pyvrp(inst: OPInstance, limit: float, seed: int, target: float | None) -> list[int]:
    """Route found by PyVRP (instance indices, start to end)."""
    from pyvrp import Model

    data = IntegerOP(inst)
    m = Model()
    nodes = [inst.start] if inst.is_tour else [inst.start, inst.end]
    nodes += data.clients
    locs = {i: m.add_location(x=0, y=0) for i in nodes}
    d0 = m.add_depot(locs[inst.start])
    d1 = d0 if inst.is_tour else m.add_depot(locs[inst.end])
    for i, prize in zip(data.clients, data.prizes, strict=True):
        m.add_client(locs[i], prize=prize, required=False)
    m.add_vehicle_type(
        num_available=1,
        start_depot=d0,
        end_depot=d1,
        max_distance=data.budget,
        unit_distance_cost=1,
    )
    for i in nodes:
        for j in nodes:
            if i != j:
                m.add_edge(locs[i], locs[j], distance=int(data.dist[i, j]))
    # a cost below this means the collected score reached ``target``
    fixed = _fixed_reward(inst)
    cutoff = (
        None if target is None else (data.total - round(target - fixed) + 1) * (data.budget + 1)
    )

    class Stop:
        """CPU-time limit, or the target collected score reached."""

        def __init__(self) -> None:
            self.t0: float | None = None

        def __call__(self, best_cost: float) -> bool:
            if self.t0 is None:
                self.t0 = time.process_time()
            if cutoff is not None and best_cost < cutoff:
                return True
            return time.process_time() - self.t0 >= limit

    res = m.solve(stop=Stop(), seed=seed, display=False, collect_stats=False)
    index = {k: i for k, i in enumerate(data.clients)}
    route = [inst.start]
    if res.is_feasible():
        routes = res.best.routes()
        if routes:
            route += [index[a.idx] for a in routes[0] if a.is_client()]  # 0-based client ids
    route.append(inst.end if not inst.is_tour else inst.start)
    return route


def run_ortools(inst: OPInstance, limit: float) -> list[int]:
    """Route found by OR-Tools routing (instance indices, start to end)."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    data = IntegerOP(inst)
    nodes = [inst.start] if inst.is_tour else [inst.start, inst.end]
    nodes += data.clients
    sub = data.dist[np.ix_(nodes, nodes)]
    end_local = 0 if inst.is_tour else 1
    manager = pywrapcp.RoutingIndexManager(len(nodes), 1, [0], [end_local])
    routing = pywrapcp.RoutingModel(manager)

    def transit(a: int, b: int) -> int:
        return int(sub[manager.IndexToNode(a), manager.IndexToNode(b)])

    cb = routing.RegisterTransitCallback(transit)
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    routing.AddDimension(cb, 0, data.budget, True, "Distance")
    n_fixed = 1 if inst.is_tour else 2
    for k, prize in enumerate(data.prizes):
        routing.AddDisjunction([manager.NodeToIndex(n_fixed + k)], prize)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = (
        routing_enums_pb2.FirstSolutionStrategy.LOCAL_CHEAPEST_INSERTION
    )
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.TABU_SEARCH
    params.time_limit.FromMilliseconds(max(1, int(limit * 1000)))
    sol = routing.SolveWithParameters(params)
    route = [inst.start]
    if sol is not None:
        idx = sol.Value(routing.NextVar(routing.Start(0)))
        while not routing.IsEnd(idx):
            local = manager.IndexToNode(idx)
            if local >= n_fixed:
                route.append(nodes[local])
            idx = sol.Value(routing.NextVar(idx))
    route.append(inst.end if not inst.is_tour else inst.start)
    return route


def run_one(
    inst: OPInstance, solver: str, limit: float, target: float | None, seed: int = 0
) -> dict[str, Any]:
    """One solver run, re-validated on the true distances."""
    t0, c0 = time.perf_counter(), time.process_time()
    message = ""
    if solver == "grasp":
        res = solve(inst, "grasp", seed=seed, stop=MaxRuntime(limit, clock="cpu"), target=target)
        route = list(res.route)
    elif solver == "pyvrp":
        route = run_pyvrp(inst, limit, seed, target)
    elif solver == "ortools":
        route = run_ortools(inst, limit)
    else:
        raise ValueError(f"unknown solver {solver!r}")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    res = Result.from_route(inst, route, status=Status.FEASIBLE, solver=solver, runtime_s=wall)
    report = validate(inst, res)
    objective = res.objective
    if not report.ok:
        message = "; ".join(report.violations)[:200]
        trivial = [inst.start, inst.end] if not inst.is_tour else [inst.start, inst.start]
        objective = Result.from_route(
            inst, trivial, status=Status.FEASIBLE, solver=solver, runtime_s=0.0
        ).objective
    return {
        "solver": solver,
        "time_limit": limit,
        "objective": objective,
        "valid": report.ok,
        "raw_objective": res.objective,
        "cpu_s": round(cpu, 4),
        "wall_s": round(wall, 4),
        "message": message,
    }


def read_rows(path: Path) -> list[dict[str, str]]:
    """Rows of the results CSV (empty when absent)."""
    if not path.is_file():
        return []
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def write_report(csv_path: Path, md_path: Path) -> None:
    """Rewrite ``peers.md`` from the CSV."""
    rows = read_rows(csv_path)
    if not rows:
        return
    table: dict[tuple[str, str], dict[str, dict[str, str]]] = {}
    for r in rows:
        table.setdefault((r["time_limit"], r["instance"]), {})[r["solver"]] = r
    limits = sorted({k[0] for k in table}, key=float)
    solvers = [s for s in ("grasp", "pyvrp", "ortools") if any(r["solver"] == s for r in rows)]
    lines = [
        "# GRASP against PyVRP and OR-Tools",
        "",
        "Same instances, same time limit per run, every route re-validated with "
        "`eace_opt.validation.validate` on the true (real-valued) distances. grasp and PyVRP "
        "stop on process CPU time; OR-Tools on wall-clock time (its only option), so under "
        "the shared load it received less CPU. On instances with a proven optimal best known "
        "value grasp and PyVRP also stop once they reach it. One seed (0) per solver. "
        "Gap = 100 (best known - objective) / best known.",
        "",
        f"Machine: {machine_line()}.",
        "",
        "| limit s | sets | instances | solver | reaches best known | mean gap % | max gap % |"
        " invalid routes | mean CPU s | mean wall s |",
        "|---:|---|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    compare_lines = [
        "",
        "## grasp against each peer (instances where both ran)",
        "",
        "| limit s | peer | instances | grasp > peer | grasp = peer | grasp < peer |"
        " grasp >= peer |",
        "|---:|---|---:|---:|---:|---:|---:|",
    ]
    for lim in limits:
        keys = [k for k in table if k[0] == lim]
        sets = sorted({next(iter(table[k].values()))["set"] for k in keys})
        set_label = ", ".join(sets)
        for s in solvers:
            rs = [table[k][s] for k in keys if s in table[k]]
            if not rs:
                continue
            gaps = [
                100 * (float(r["best_known"]) - float(r["objective"])) / float(r["best_known"])
                for r in rs
            ]
            hit = sum(g <= 1e-9 for g in gaps)
            lines.append(
                f"| {lim} | {set_label} | {len(rs)} | {s} | {hit} ({100 * hit / len(rs):.1f} %)"
                f" | {statistics.mean(gaps):.3f} | {max(gaps):.2f} |"
                f" {sum(r['valid'] != 'True' for r in rs)} |"
                f" {statistics.mean(float(r['cpu_s']) for r in rs):.2f} |"
                f" {statistics.mean(float(r['wall_s']) for r in rs):.2f} |"
            )
        for peer in solvers:
            if peer == "grasp":
                continue
            both = [table[k] for k in keys if "grasp" in table[k] and peer in table[k]]
            if not both:
                continue
            g = [float(b["grasp"]["objective"]) for b in both]
            p = [float(b[peer]["objective"]) for b in both]
            gt = sum(a > b + 1e-9 for a, b in zip(g, p, strict=True))
            eq = sum(abs(a - b) <= 1e-9 for a, b in zip(g, p, strict=True))
            lt = len(both) - gt - eq
            compare_lines.append(
                f"| {lim} | {peer} | {len(both)} | {gt} | {eq} | {lt} |"
                f" {gt + eq} ({100 * (gt + eq) / len(both):.1f} %) |"
            )
    lines += compare_lines
    lines += [
        "",
        "## Per instance",
        "",
        "| limit s | instance | n | best known | " + " | ".join(solvers) + " |",
        "|---:|---|---:|---:|" + "---:|" * len(solvers),
    ]
    for (lim, name), rs in sorted(table.items(), key=lambda kv: (float(kv[0][0]), kv[0][1])):
        any_row = next(iter(rs.values()))
        cells = []
        for s in solvers:
            r = rs.get(s)
            cells.append(
                "-"
                if r is None
                else f"{float(r['objective']):g}" + ("" if r["valid"] == "True" else " (invalid)")
            )
        lines.append(
            f"| {lim} | {name} | {any_row['n']} | {float(any_row['best_known']):g} | "
            + " | ".join(cells)
            + " |"
        )
    md_path.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="a few instances, 0.5 s")
    ap.add_argument("--sets", default="classic", choices=("classic", "oplib100", "all"))
    ap.add_argument("--limits", default="1,10")
    ap.add_argument("--solvers", default="grasp,pyvrp,ortools")
    ap.add_argument("--max-n", type=int, default=100, help="largest OPLib instance (oplib100)")
    ap.add_argument("--only", default=None, help="keep instance files containing this text")
    ap.add_argument("--report-only", action="store_true")
    args = ap.parse_args(argv)
    RESULTS.mkdir(parents=True, exist_ok=True)
    suffix = "_quick" if args.quick else ""
    csv_path = RESULTS / f"peers{suffix}.csv"
    md_path = RESULTS / f"peers{suffix}.md"
    if args.report_only:
        write_report(csv_path, md_path)
        return 0
    root = benchmark_dir()
    if root is None:
        sys.exit("benchmark folder not found (set EACE_BENCHMARKS)")
    best = load_best_known(root)
    sets: tuple[str, ...] = ()
    if args.sets in ("classic", "all"):
        sets += CLASSIC
    if args.sets in ("oplib100", "all"):
        sets += OPLIB
    files = []
    for path in iter_benchmark_files(root, sets):
        rel = path.relative_to(root).as_posix()
        row = best.get(rel)
        if row is None or (row.set.startswith("oplib") and row.n_nodes > args.max_n):
            continue
        if args.only is not None and args.only not in rel:
            continue
        files.append((row, path))
    limits = [float(x) for x in args.limits.split(",")]
    if args.quick:
        files = files[:: max(1, len(files) // 5)]
        limits = [0.5]
    solvers = args.solvers.split(",")
    done = {(r["instance"], r["time_limit"], r["solver"]) for r in read_rows(csv_path)}
    warm_up()
    new = not csv_path.is_file()
    with csv_path.open("a", newline="") as fh, Progress(console=Console()) as progress:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        if new:
            writer.writeheader()
        task = progress.add_task("peers", total=len(files) * len(limits) * len(solvers))
        for lim in limits:
            for row, path in files:
                inst = read_instance(path)
                assert isinstance(inst, OPInstance)
                target = row.best_known if row.proven_optimal else None
                for s in solvers:
                    if (row.instance_file, str(lim), s) in done:
                        progress.advance(task)
                        continue
                    out = run_one(inst, s, lim, target)
                    writer.writerow(
                        {
                            "set": row.set,
                            "instance": row.instance_file,
                            "n": row.n_nodes,
                            "best_known": row.best_known,
                            "proven_optimal": row.proven_optimal,
                            **out,
                        }
                    )
                    fh.flush()
                    progress.advance(task)
                write_report(csv_path, md_path)
    write_report(csv_path, md_path)
    print(md_path.read_text().split("## Per instance")[0])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
