"""Mapping and roadmap costs on Env 1 at mid-exploration.

A small greedy exploration drives the team through Env 1 with the simulated sensors: each
tour builds the heuristic frontiers, updates the dual-layer PRM (Algorithm 1), updates the
node gains of new nodes and of nodes within sensor range of the voxels mapped last tour
(UpdateInfoGain, with the gain caches), sends each robot along its roadmap to its
highest-gain node within its distance budget (τ̄·v), and senses at every node it passes
(UAV camera at the node's best yaw, UGV LiDAR). This driver is not the paper's planner (no
rendezvous); it only produces a realistic map and roadmap state so that the per-call costs
can be measured.

Measured per call: one sensor integration (ray cast + map integration), one frontier
detection, one PRM update, one gain update; peak memory (``tracemalloc`` over one extra tour,
and the process's peak RSS). Targets (issue): PRM update + gain update ≤ 0.5 s per tour on
Env 1 at mid-exploration; one sensor integration ≤ 20 ms.

Writes ``benchmarks/results/mapping.md``, ``mapping.csv`` and the Env 1 pictures under
``benchmarks/results/figures/``. Run: ``.venv/bin/python benchmarks/mapping.py [--quick]``.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import platform
import resource
import statistics
import time
import tracemalloc
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from eace_opt.roadmap.prm import DualLayerPRM
from eace_opt.robots import MissionParams, UAVParams, UGVParams

RESULTS = Path(__file__).resolve().parent / "results"
FIGURES = RESULTS / "figures"
MID_BAND = (0.25, 0.75)


@dataclass
class TourRow:
    """Costs and state of one tour."""

    tour: int
    explored: float
    air_nodes: int
    ground_nodes: int
    rendezvous: int
    frontiers: int
    frontier_s: float
    prm_s: float
    gain_s: float
    gain_nodes: int
    integrations: int
    prm_cpu_s: float = 0.0
    gain_cpu_s: float = 0.0
    integration_ms: list[float] = field(default_factory=list)
    integration_cpu_ms: list[float] = field(default_factory=list)

    @property
    def prm_gain_s(self) -> float:
        """PRM update + gain update (the 0.5 s target), wall clock."""
        return self.prm_s + self.gain_s

    @property
    def prm_gain_cpu_s(self) -> float:
        """PRM update + gain update, CPU time of this process."""
        return self.prm_cpu_s + self.gain_cpu_s


class Explorer:
    """Greedy exploration of a world with the roadmap, the gain model and the sensors."""

    def __init__(self, world: Any, seed: int) -> None:
        from eace_opt.mapping.gain import GainModel
        from eace_opt.mapping.gain_cache import GainCache
        from eace_opt.mapping.sensors import Sensors

        self.world = world
        self.uav, self.ugv, self.mission = UAVParams(), UGVParams(), MissionParams()
        self.map = world.new_map()
        self.sensors = Sensors(world, self.uav, self.ugv)
        self.gain = GainModel(self.uav, self.ugv)
        self.uav_cache = GainCache(self.gain, "uav")
        self.ugv_cache = GainCache(self.gain, "ugv")
        # One-off set-up (the sensors' visibility trees), kept out of the per-tour figures.
        self.gain.warm_up(self.map.resolution)
        self.prm = DualLayerPRM(self.uav, self.ugv, self.mission, seed=seed)
        g = self.prm.geometry
        sx, sy = (float(v) for v in world.start_xy)
        self.uav_pos = np.array([sx, sy, 1.5])
        self.ugv_pos = np.array([sx, sy, g.ground_z])
        self.uav_node: int | None = None
        self.ugv_node: int | None = None
        self.changed: list[np.ndarray] = []
        self.integration_ms: list[float] = []
        self.integration_cpu_ms: list[float] = []

    # ------------------------------------------------------------------ sensing
    def sense_uav(self, pos: np.ndarray, yaw: float) -> None:
        t, c = time.perf_counter(), time.process_time()
        ch = self.sensors.sense_uav(self.map, pos, yaw)
        self.integration_ms.append(1e3 * (time.perf_counter() - t))
        self.integration_cpu_ms.append(1e3 * (time.process_time() - c))
        self.changed.append(np.asarray(ch, dtype=np.int64))

    def sense_ugv(self, pos: np.ndarray) -> None:
        t, c = time.perf_counter(), time.process_time()
        ch = self.sensors.sense_ugv(self.map, pos)
        self.integration_ms.append(1e3 * (time.perf_counter() - t))
        self.integration_cpu_ms.append(1e3 * (time.process_time() - c))
        self.changed.append(np.asarray(ch, dtype=np.int64))

    def initial_scan(self) -> None:
        """V⁰_mapped: a 360° UAV scan above the start and one LiDAR scan."""
        for k in range(8):
            self.sense_uav(self.uav_pos, 2 * math.pi * k / 8)
        self.sense_ugv(self.ugv_pos)

    # ------------------------------------------------------------------ one tour
    def explored(self) -> float:
        return float(self.map.explored_fraction(self.world.explorable))

    def update(self) -> dict[str, Any]:
        """Frontiers, PRM update and gain update; returns their costs (wall and CPU)."""
        from eace_opt.mapping.frontiers import heuristic_frontiers

        t0 = time.perf_counter()
        frontiers = heuristic_frontiers(self.map)
        t1, c1 = time.perf_counter(), time.process_time()
        stats = self.prm.update(self.map, self.uav_pos, self.ugv_pos, frontiers)
        t2, c2 = time.perf_counter(), time.process_time()
        n = self.update_gains(stats)
        t3, c3 = time.perf_counter(), time.process_time()
        return {
            "frontier_s": t1 - t0,
            "prm_s": t2 - t1,
            "gain_s": t3 - t2,
            "prm_cpu_s": c2 - c1,
            "gain_cpu_s": c3 - c2,
            "gain_nodes": n,
            "frontiers": frontiers,
        }

    def update_gains(self, stats: Any) -> int:
        """UpdateInfoGain with the gain caches: new nodes and nodes near newly mapped voxels."""
        changed = np.concatenate(self.changed) if self.changed else np.zeros(0, np.int64)
        self.changed.clear()
        prm = self.prm
        air = {int(u): d["pos"] for u, d in prm.uav_graph.nodes(data=True)}
        ground = {int(u): d["pos"] for u, d in prm.ugv_graph.nodes(data=True)}
        up_a = self.uav_cache.update(self.map, air, changed)
        up_g = self.ugv_cache.update(self.map, ground, changed)
        prm.set_rewards(
            uav={u: self.uav_cache.gain(u) for u in up_a.recomputed},
            ugv={u: self.ugv_cache.gain(u) for u in up_g.recomputed},
            best_yaws={u: self.uav_cache.best_yaw(u) for u in up_a.recomputed},
        )
        return len(up_a.recomputed) + len(up_g.recomputed)

    def _goal_walk(self, g: nx.Graph, start: int, budget: float) -> list[int]:
        """Shortest walk to the highest-reward node within ``budget`` (``[start]`` if none)."""
        dist, paths = nx.single_source_dijkstra(g, start, cutoff=budget, weight="length")
        best = max(dist, key=lambda u: (g.nodes[u]["reward"], -dist[u]))
        if g.nodes[best]["reward"] <= 0:
            return [start]
        return paths[best]

    def move(self) -> None:
        """Send both robots to their best node and sense along the way."""
        prm = self.prm
        if self.ugv_node is None or self.ugv_node not in prm.ugv_graph:
            self.ugv_node = prm.nearest_ground(self.ugv_pos)
        if self.uav_node is None or self.uav_node not in prm.uav_graph:
            self.uav_node = prm.nearest_air(self.uav_pos)
        if self.uav_node is not None:
            walk = self._goal_walk(prm.uav_graph, self.uav_node, self.uav.budget_m)
            for u in walk[1:]:
                d = prm.uav_graph.nodes[u]
                self.sense_uav(d["pos"], d["best_yaw"])
            self.uav_node = walk[-1]
            self.uav_pos = np.asarray(prm.uav_graph.nodes[walk[-1]]["pos"], dtype=float)
        if self.ugv_node is not None:
            budget = self.uav.max_flight_time_s * self.ugv.speed_mps
            walk = self._goal_walk(prm.ugv_graph, self.ugv_node, budget)
            for u in walk[1:]:
                self.sense_ugv(np.asarray(prm.ugv_graph.nodes[u]["pos"], dtype=float))
            self.ugv_node = walk[-1]
            self.ugv_pos = np.asarray(prm.ugv_graph.nodes[walk[-1]]["pos"], dtype=float)


def env1_regions(boxes: Any) -> dict[str, tuple[tuple[float, ...], tuple[float, ...]]]:
    """Tunnel passage (below its roof) and the space above each slab (footprint + 0.5 m)."""
    roof = next(b for b in boxes if b.kind == "tunnel" and b.lo[2] > 0)
    out = {"tunnel": ((roof.lo[0], roof.lo[1], 0.0), (roof.hi[0], roof.hi[1], roof.lo[2]))}
    slabs = [b for b in boxes if b.kind == "scaffold" and b.lo[2] > 0]
    m = 0.5
    for i, s in enumerate(slabs, start=1):
        lo, hi = (s.lo[0] - m, s.lo[1] - m, s.hi[2]), (s.hi[0] + m, s.hi[1] + m, s.hi[2] + 1.0)
        out[f"scaffold {i}"] = (lo, hi)
    return out


def region_counts(prm: DualLayerPRM, regions: dict[str, Any]) -> dict[str, tuple[int, int]]:
    """(air nodes, ground nodes) inside each region box."""
    _, air = prm.positions("uav")
    _, ground = prm.positions("ugv")
    out = {}
    for name, (lo, hi) in regions.items():
        lo_a, hi_a = np.asarray(lo), np.asarray(hi)

        def count(p: np.ndarray, lo_a: np.ndarray = lo_a, hi_a: np.ndarray = hi_a) -> int:
            return int(np.all((p >= lo_a) & (p <= hi_a), axis=1).sum()) if len(p) else 0

        out[name] = (count(air), count(ground))
    return out


def full_map_roadmap(world: Any, seed: int, regions: dict[str, Any]) -> DualLayerPRM:
    """The roadmap grown on the fully known Env 1 (local stages at the tunnel and scaffolds)."""
    truth = world.ground_truth_map()
    prm = DualLayerPRM(seed=seed)
    lo, hi = (np.asarray(v) for v in regions["tunnel"])
    entrance = np.array([lo[0] - 0.5, 0.5 * (lo[1] + hi[1]), 0.4])
    spots = [
        ((0.0, 0.0, 1.5), (0.0, 0.0, 0.4)),
        ((-6.0, 6.0, 3.0), tuple(entrance)),
        ((-3.5, 7.0, 3.2), tuple(entrance + np.array([4.0, 0.0, 0.0]))),
        ((6.0, 6.0, 2.0), (6.0, 0.0, 0.4)),
        ((-5.0, 6.5, 3.2), (-5.0, -5.0, 0.4)),
        ((0.0, -6.0, 2.5), tuple(entrance + np.array([7.0, 0.0, 0.0]))),
    ]
    for uav_pos, ugv_pos in spots:
        prm.update(truth, uav_pos, ugv_pos, [])
    return prm


def close_ups(regions: dict[str, Any]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """View boxes around the tunnel and around the scaffolding."""
    t_lo, t_hi = (np.asarray(v, dtype=float) for v in regions["tunnel"])
    s_boxes = [np.asarray(v, dtype=float) for k, v in regions.items() if k.startswith("scaffold")]
    s_lo = np.min([b[0] for b in s_boxes], axis=0)
    s_hi = np.max([b[1] for b in s_boxes], axis=0)
    pad = np.array([1.0, 1.5, 0.0])
    return {
        "tunnel": (np.array([*(t_lo - pad)[:2], 0.0]), np.array([*(t_hi + pad)[:2], 3.0])),
        "scaffolding": (np.array([*(s_lo - pad)[:2], 0.0]), np.array([*(s_hi + pad)[:2], 3.6])),
    }


def save_figures(
    prm: DualLayerPRM,
    occ: Any,
    frontiers: list[Any],
    regions: dict[str, Any],
    stem: str,
    label: str,
) -> list[Path]:
    """Top view, and a 3-D view with close-ups of the tunnel and the scaffolding."""
    import matplotlib.pyplot as plt

    from eace_opt.plotting.roadmap import plot_roadmap_3d, plot_roadmap_top

    FIGURES.mkdir(parents=True, exist_ok=True)
    out = []
    ax = plot_roadmap_top(prm, occ, z=0.3, frontiers=frontiers, regions=regions, title=label)
    p = FIGURES / f"{stem}_top.png"
    ax.figure.savefig(p, dpi=100, bbox_inches="tight")
    plt.close(ax.figure)
    out.append(p)
    fig = plt.figure(figsize=(18, 6))
    views = [("whole world", None, -60.0), *((k, v, -70.0) for k, v in close_ups(regions).items())]
    for i, (name, box, azim) in enumerate(views, start=1):
        ax3 = fig.add_subplot(1, 3, i, projection="3d")
        plot_roadmap_3d(
            prm, occ, regions=regions, bounds=box, ax=ax3, title=f"{label}: {name}", azim=azim
        )
    fig.tight_layout()
    p = FIGURES / f"{stem}_3d.png"
    fig.savefig(p, dpi=85, bbox_inches="tight")
    plt.close(fig)
    out.append(p)
    return out


def machine_line() -> str:
    """One line describing the machine (shared by several developers)."""
    load = os.getloadavg()
    return (
        f"{os.cpu_count()} cores, {platform.machine()}, Python {platform.python_version()}, "
        f"shared load (load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} during the run)"
    )


def _ms(xs: list[float]) -> str:
    return f"{statistics.median(xs):.1f} / {np.percentile(xs, 95):.1f} / {max(xs):.1f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer tours (smoke run)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-tours", type=int, default=None)
    parser.add_argument("--stop-at", type=float, default=0.6, help="explored fraction to stop")
    args = parser.parse_args(argv)
    console = Console()
    max_tours = args.max_tours or (4 if args.quick else 14)

    from eace_opt.exploration.worlds import make_world

    with console.status("Env 1: world and explorable set (cached after the first run)"):
        world = make_world(1)
    ex = Explorer(world, args.seed)
    ex.initial_scan()
    rows: list[TourRow] = []
    frontiers: list[Any] = []
    with Progress(console=console) as progress:
        task = progress.add_task("tours", total=max_tours)
        for k in range(max_tours):
            before = len(ex.integration_ms)
            cost = ex.update()
            frontiers = cost["frontiers"]
            ex.move()
            prm = ex.prm
            rows.append(
                TourRow(
                    tour=k,
                    explored=ex.explored(),
                    air_nodes=prm.uav_graph.number_of_nodes(),
                    ground_nodes=prm.ugv_graph.number_of_nodes(),
                    rendezvous=len(prm.projection),
                    frontiers=len(frontiers),
                    frontier_s=cost["frontier_s"],
                    prm_s=cost["prm_s"],
                    gain_s=cost["gain_s"],
                    gain_nodes=cost["gain_nodes"],
                    integrations=len(ex.integration_ms) - before,
                    prm_cpu_s=cost["prm_cpu_s"],
                    gain_cpu_s=cost["gain_cpu_s"],
                    integration_ms=ex.integration_ms[before:],
                    integration_cpu_ms=ex.integration_cpu_ms[before:],
                )
            )
            progress.update(task, advance=1, description=f"tours ({rows[-1].explored:.0%})")
            if rows[-1].explored >= args.stop_at:
                break
    # Peak Python-level memory of one more tour (tracemalloc slows numpy, so timed apart).
    tracemalloc.start()
    ex.update()
    ex.move()
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0

    regions = env1_regions(world.boxes)
    mid_counts = region_counts(ex.prm, regions)
    figs = save_figures(
        ex.prm, ex.map, frontiers, regions, "mapping_env1_mid", "Env 1 at mid-exploration"
    )
    full = full_map_roadmap(world, args.seed, regions)
    full_counts = region_counts(full, regions)
    figs += save_figures(
        full,
        world.ground_truth_map(),
        [],
        regions,
        "mapping_env1_full",
        "Env 1, roadmap on the fully known map",
    )
    write_results(rows, traced_peak, rss_peak_mb, mid_counts, full_counts, figs, args, console)
    return 0


def write_results(
    rows: list[TourRow],
    traced_peak: int,
    rss_peak_mb: float,
    mid_counts: dict[str, tuple[int, int]],
    full_counts: dict[str, tuple[int, int]],
    figs: list[Path],
    args: argparse.Namespace,
    console: Console,
) -> None:
    """Print the table and write the markdown and CSV results."""
    cols = [
        "tour",
        "explored %",
        "air",
        "ground",
        "rendezvous",
        "frontiers",
        "frontier s",
        "PRM s (cpu)",
        "gain s (cpu) [nodes]",
        "PRM+gain s (cpu)",
        "integrations",
        "integration ms med/p95/max",
    ]
    table = Table(title="Env 1: costs per tour (wall clock)")
    for c in ("tour", "explored %", "air", "ground", "PRM s", "gain s", "PRM+gain s", "int. ms"):
        table.add_column(c, justify="right")
    lines = []
    for r in rows:
        ints = _ms(r.integration_ms) if r.integration_ms else "-"
        cells = [
            str(r.tour),
            f"{100 * r.explored:.1f}",
            str(r.air_nodes),
            str(r.ground_nodes),
            str(r.rendezvous),
            str(r.frontiers),
            f"{r.frontier_s:.3f}",
            f"{r.prm_s:.3f} ({r.prm_cpu_s:.3f})",
            f"{r.gain_s:.3f} ({r.gain_cpu_s:.3f}) [{r.gain_nodes}]",
            f"{r.prm_gain_s:.3f} ({r.prm_gain_cpu_s:.3f})",
            str(r.integrations),
            ints,
        ]
        table.add_row(*cells[:4], f"{r.prm_s:.3f}", f"{r.gain_s:.3f}", f"{r.prm_gain_s:.3f}", ints)
        lines.append("| " + " | ".join(cells) + " |")
    console.print(table)

    mid = [r for r in rows if MID_BAND[0] <= r.explored <= MID_BAND[1]]
    band = f"explored in [{MID_BAND[0]:.0%}, {MID_BAND[1]:.0%}]"
    if not mid:
        mid, band = rows[-3:], "the last three tours (none reached the band)"
    pg = [r.prm_gain_s for r in mid]
    pg_cpu = [r.prm_gain_cpu_s for r in mid]
    ints = [x for r in rows for x in r.integration_ms]
    ints_cpu = [x for r in rows for x in r.integration_cpu_ms]
    p95 = float(np.percentile(ints, 95))
    RESULTS.mkdir(parents=True, exist_ok=True)
    with (RESULTS / "mapping.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            ["tour", "explored", "air_nodes", "ground_nodes", "rendezvous", "frontiers",
             "frontier_s", "prm_s", "prm_cpu_s", "gain_s", "gain_cpu_s", "gain_nodes",
             "integrations", "integration_ms_median", "integration_ms_max"]
        )  # fmt: skip
        for r in rows:
            w.writerow(
                [r.tour, f"{r.explored:.4f}", r.air_nodes, r.ground_nodes, r.rendezvous,
                 r.frontiers, f"{r.frontier_s:.4f}", f"{r.prm_s:.4f}", f"{r.prm_cpu_s:.4f}",
                 f"{r.gain_s:.4f}", f"{r.gain_cpu_s:.4f}", r.gain_nodes, r.integrations,
                 f"{statistics.median(r.integration_ms):.2f}" if r.integration_ms else "",
                 f"{max(r.integration_ms):.2f}" if r.integration_ms else ""]
            )  # fmt: skip
    md = [
        "# Mapping and roadmap costs on Env 1",
        "",
        f"Machine: {machine_line()}.",
        f"Command: `.venv/bin/python benchmarks/mapping.py{' --quick' if args.quick else ''}` "
        f"(seed {args.seed}). Times are wall clock unless marked cpu (CPU time of this "
        "process, all threads); the shared load inflates wall-clock times.",
        "",
        "A greedy driver (not the paper's planner) explores Env 1: per tour it detects the "
        "heuristic frontiers, updates the dual-layer PRM (Algorithm 1), updates the gains of "
        "new nodes and of nodes within sensor range of last tour's newly mapped voxels, then "
        "sends each robot to its highest-gain node within its budget and senses at every node "
        "it passes. Explored % is of the world's explorable set; mid-exploration = the tours "
        f"with {band}.",
        "",
        "## Against the targets",
        "",
        "| measure | target | measured (wall) | cpu | met (wall) |",
        "|---|---|---|---|---|",
        f"| PRM update + gain update per tour at mid-exploration, worst of {len(mid)} tours "
        f"(median {statistics.median(pg):.3f} s) | ≤ 0.5 s | {max(pg):.3f} s | "
        f"{max(pg_cpu):.3f} s | {'yes' if max(pg) <= 0.5 else 'no'} |",
        f"| one sensor integration (ray cast + map update), p95 of {len(ints)} "
        f"(median {statistics.median(ints):.1f} ms, max {max(ints):.1f} ms) | ≤ 20 ms | "
        f"{p95:.1f} ms | {np.percentile(ints_cpu, 95):.1f} ms | {'yes' if p95 <= 20 else 'no'} |",
        "",
        f"Peak memory: {traced_peak / 2**20:.1f} MiB traced by `tracemalloc` over one extra "
        f"tour (update and moves, timed apart); peak RSS of the whole process {rss_peak_mb:.0f} "
        "MiB (Open3D, the world mesh and ground truth, the map and the roadmap).",
        "",
        "## Per tour",
        "",
        "| " + " | ".join(cols) + " |",
        "|" + "---|" * len(cols),
        *lines,
        "",
        "## Tunnel and scaffolding",
        "",
        "Nodes inside the tunnel passage (below its roof) and above each scaffolding slab "
        "(slab footprint plus 0.5 m, up to 1 m above the slab), as (air, ground). The second "
        "roadmap is grown by six updates on the fully known map (local stages at the start, "
        "the tunnel and the scaffolding), for the pictures.",
        "",
        "| region | mid-exploration roadmap | roadmap on the fully known map |",
        "|---|---|---|",
        *[
            f"| {k} | {mid_counts[k][0]} air, {mid_counts[k][1]} ground | "
            f"{full_counts[k][0]} air, {full_counts[k][1]} ground |"
            for k in full_counts
        ],
        "",
        "The UAV cannot enter the tunnel (0.8 m high; its lowest flight height plus body is "
        "1.2 m) and the UGV layer stays at z = 0.4 m, so the space above the scaffolding "
        "holds air nodes only.",
        "",
        "## Pictures",
        "",
        *[f"![{p.stem}](figures/{p.name})" for p in figs],
        "",
    ]
    (RESULTS / "mapping.md").write_text("\n".join(md))
    console.print(f"wrote {RESULTS / 'mapping.md'}")


if __name__ == "__main__":
    raise SystemExit(main())
