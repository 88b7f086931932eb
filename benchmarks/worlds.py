"""World scale benchmark: the explorable set of every environment and, optionally, missions.

Prints (and with ``--out`` writes as Markdown), per world: size, explorable voxels and m³,
the share above the UGV LiDAR's reach (``sensor_z + range · tan(vfov / 2)`` plus its 2.5-D
slab: 1.74 m in Table I, 0.6 m in the lab; only the UAV can map it), the shares only UAV
poses and only UGV poses observe (claim (d)), and the ratios to Env 3. With ``--methods``,
runs missions per world and adds t_exp^95 (active minutes to 95 %), N_tours and Exp@30
beside the paper's figures.

    .venv/bin/python benchmarks/worlds.py
    .venv/bin/python benchmarks/worlds.py --envs env1,env3 --methods ours,terra --seeds 0
    .venv/bin/python benchmarks/worlds.py --out benchmarks/results/worlds-explorable.md
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.mission import Mission
from eace_opt.exploration.worlds import ENV_NAMES, World, env_name, env_scenario, make_world

PAPER = {
    ("env1", "ours"): (14.13, 8.0),
    ("env2", "ours"): (15.46, 9.2),
    ("env3", "ours"): (8.63, 5.0),
    ("env1", "terra"): (18.53, 7.2),
    ("env2", "terra"): (24.18, 8.5),
    ("env3", "terra"): (12.24, 5.2),
    ("env3", "uav-only"): (10.86, 9.0),
    ("lab", "ours"): (None, 4.0),
}
"""(env, method) -> the paper's (t_exp^95 in minutes, N_tours); None: not reported."""


@dataclass(frozen=True)
class WorldRow:
    """The explorable-set figures of one world."""

    name: str
    size: tuple[float, float, float]
    voxels: int
    voxel_m3: float
    above_lidar: int
    only_uav: int
    only_ugv: int

    @property
    def m3(self) -> float:
        """Explorable volume (m³)."""
        return self.voxels * self.voxel_m3

    @property
    def above_m3(self) -> float:
        """Explorable volume above the LiDAR's reach (m³)."""
        return self.above_lidar * self.voxel_m3


def world_row(world: World) -> WorldRow:
    """Figures of ``world``'s explorable set, for the robots of its scenario."""
    scenario = world.scenario
    explorable = world.explorable_for(scenario.uav, scenario.ugv)
    parts = world.explorable_parts
    assert parts is not None
    r = world.resolution
    zc = world.bounds_min[2] + (np.arange(world.shape[2]) + 0.5) * r
    high = zc > scenario.ugv.top_seen_z_m + scenario.ugv.slab_m[1]  # plus a planar slab
    ext = world.bounds_max - world.bounds_min
    return WorldRow(
        name=world.name,
        size=(float(ext[0]), float(ext[1]), float(world.bounds_max[2])),
        voxels=int(explorable.sum()),
        voxel_m3=r**3,
        above_lidar=int(explorable[:, :, high].sum()),
        only_uav=int(parts.only_air.sum()),
        only_ugv=int(parts.only_ground.sum()),
    )


def world_table(rows: Sequence[WorldRow]) -> list[str]:
    """Markdown table of the world figures, with ratios to Env 3 when it is among them."""
    ref = next((r for r in rows if r.name == "env3"), None)
    head = (
        "| world | size (m) | explorable voxels | m³ | above LiDAR reach m³ (share) "
        "| only UAV observes | only UGV observes | explorable / Env 3 | above reach / Env 3 |"
    )
    out = [head, "|" + "---|" * 9]
    for r in rows:
        ratio = f"{r.voxels / ref.voxels:.2f}" if ref else "—"
        high = f"{r.above_lidar / ref.above_lidar:.2f}" if ref and ref.above_lidar else "—"
        out.append(
            f"| {r.name} | {r.size[0]:g} × {r.size[1]:g} × {r.size[2]:g} | {r.voxels:,} "
            f"| {r.m3:.0f} | {r.above_m3:.0f} ({100 * r.above_lidar / r.voxels:.1f} %) "
            f"| {100 * r.only_uav / r.voxels:.1f} % | {100 * r.only_ugv / r.voxels:.1f} % "
            f"| {ratio} | {high} |"
        )
    return out


def mission_row(world: World, method: str, seed: int) -> list[str]:
    """One mission on ``world``: t_exp^95, N_tours, Exp@30 and the UAV's longest flight."""
    cfg = MissionConfig(method=method, seed=seed).with_scenario(world.scenario)
    result = Mission(world, cfg).run()
    m = result.metrics()
    paper_t, paper_n = PAPER.get((world.name, method), (None, None))
    longest = max((t.uav_time_s for t in result.tours if t.uav_time_s), default=0.0)

    def fmt(x: float | None, spec: str = ".2f") -> str:
        return "—" if x is None else format(x, spec)

    return [
        world.name,
        method,
        str(seed),
        fmt(m.t_exp95_min),
        fmt(paper_t),
        str(m.n_tours),
        fmt(paper_n, ".1f"),
        f"{m.exp_at_30_pct:.1f}",
        f"{m.final_explored_pct:.1f}",
        f"{longest:.1f} / {cfg.uav.max_flight_time_s:g}",
        result.stop_reason,
    ]


MISSION_HEAD = [
    "world",
    "method",
    "seed",
    "t_exp^95 (min)",
    "paper",
    "N_tours",
    "paper",
    "Exp@30 (%)",
    "final (%)",
    "longest UAV flight (s)",
    "stop",
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", default=",".join(ENV_NAMES), help="comma-separated world names")
    ap.add_argument("--methods", default="", help="also run missions, e.g. ours,terra")
    ap.add_argument("--seeds", default="0", help="comma-separated seeds for the missions")
    ap.add_argument("--out", type=Path, default=None, help="write the tables as Markdown")
    args = ap.parse_args(argv)
    names = [env_name(e) for e in args.envs.split(",") if e]
    worlds = {n: make_world(n, explorable=False) for n in names}
    for n, w in worlds.items():
        sc = env_scenario(n)
        w.explorable_for(sc.uav, sc.ugv)
    lines = world_table([world_row(w) for w in worlds.values()])
    methods = [m for m in args.methods.split(",") if m]
    if methods:
        lines += ["", "| " + " | ".join(MISSION_HEAD) + " |", "|" + "---|" * len(MISSION_HEAD)]
        for w in worlds.values():
            for method in methods:
                for seed in (int(s) for s in args.seeds.split(",") if s):
                    lines.append("| " + " | ".join(mission_row(w, method, seed)) + " |")
                    print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.out is not None:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
