"""Seeded generator of coupled instances: a layered PRM-like roadmap with box obstacles.

The scene is a square of side ``sqrt(n_air · area_per_node_m2)`` (constant node density, as a
roadmap sampled with spacing in [d_min, d_max] grows with the explored area) with axis-aligned
box obstacles: *walls* taller than the flight ceiling block both robots, *low blocks* below the
flight floor block only the UGV. Construction:

1. air nodes: rejection-sampled at flight heights [z_min, z_max], at least ``spacing_m`` apart
   and outside the (inflated) obstacles; the first is the release air node above the centre;
2. ground nodes: the projection (x, y, 0) of every air node that is not inside an obstacle
   footprint (its rendezvous edge), then extra ground nodes until the UGV layer has
   ``n_ground`` nodes;
3. edges: each node to its ``k`` nearest neighbours within ``d_max_m`` when the segment misses
   every obstacle (3-D test on the UAV layer, footprints on the UGV layer); length = Euclidean;
4. rewards: each node except the release pair has a positive information gain with probability
   ``reward_fraction``, an integer drawn uniformly in [1, 100].
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import networkx as nx
import numpy as np
from scipy.spatial import cKDTree

from eace_opt.boxes import Box, points_in_boxes, segments_hit_boxes
from eace_opt.coupled_instance import CoupledInstance
from eace_opt.errors import InvalidInstanceError

__all__ = ["Box", "generate_coupled", "main", "segments_hit_boxes", "write_instance_set"]


def _sample(
    rng: np.random.Generator,
    n: int,
    lo: np.ndarray,
    hi: np.ndarray,
    spacing: float,
    boxes: Sequence[Box],
    margin: float,
    seed_points: np.ndarray,
) -> np.ndarray:
    """Rejection sampling: ``n`` new points ``spacing`` apart from each other and the seeds."""
    pts = [p for p in seed_points]
    new: list[np.ndarray] = []
    tries = 0
    while len(new) < n and tries < 200 * n + 1000:
        batch = rng.uniform(lo, hi, size=(64, lo.size))
        batch = batch[~points_in_boxes(batch, boxes, margin)]
        for p in batch:
            tries += 1
            if pts and np.min(np.linalg.norm(np.asarray(pts) - p, axis=1)) < spacing:
                continue
            pts.append(p)
            new.append(p)
            if len(new) == n:
                break
    if len(new) < n:
        raise InvalidInstanceError(
            f"could place only {len(new)} of {n} nodes; lower spacing_m or raise area_per_node_m2",
            field="spacing_m",
        )
    return np.asarray(new).reshape(-1, lo.size)


def _knn_edges(
    g: nx.Graph, pos: np.ndarray, ids: Sequence[int], k: int, d_max: float, boxes: Sequence[Box]
) -> None:
    if len(ids) < 2:
        return
    tree = cKDTree(pos)
    dist, nb = tree.query(pos, k=min(k + 1, len(ids)), distance_upper_bound=d_max)
    pairs = {
        (min(i, int(j)), max(i, int(j)))
        for i in range(len(ids))
        for dj, j in zip(dist[i], nb[i], strict=True)
        if np.isfinite(dj) and int(j) != i
    }
    if not pairs:
        return
    pa = np.array(sorted(pairs))
    blocked = segments_hit_boxes(pos[pa[:, 0]], pos[pa[:, 1]], boxes)
    for (i, j), bad in zip(pa, blocked, strict=True):
        if not bad:
            g.add_edge(ids[i], ids[j], length=float(np.linalg.norm(pos[i] - pos[j])))


def generate_coupled(
    n_air: int,
    n_ground: int | None = None,
    *,
    seed: int = 0,
    area_per_node_m2: float = 2.5,
    reward_fraction: float = 0.2,
    n_obstacles: int | None = None,
    k: int = 8,
    d_max_m: float = 3.0,
    spacing_m: float = 0.9,
    flight_z_m: tuple[float, float] = (1.0, 3.4),
    max_flight_time_s: float = 120.0,
    v_uav: float = 0.25,
    v_ugv: float = 0.17,
    lambda_: float = 0.001,
    charge_time_s: float = 5.0,
    name: str | None = None,
) -> CoupledInstance:
    """A seeded coupled instance with ``n_air`` air nodes and ``n_ground`` ground nodes.

    ``n_ground`` defaults to ``n_air`` (the same size per layer). Robot parameters default to
    the paper's Table I. Node ids: air nodes ``0..n_air-1``, ground nodes
    ``n_air..n_air+n_ground-1``; the release pair is ``(n_air, 0)``.
    """
    if n_air < 1:
        raise InvalidInstanceError(f"need at least one air node, got {n_air}", field="n_air")
    n_ground = n_air if n_ground is None else n_ground
    if n_ground < 1:
        raise InvalidInstanceError(
            f"need at least one ground node, got {n_ground}", field="n_ground"
        )
    if not 0 <= reward_fraction <= 1:
        raise InvalidInstanceError(f"{reward_fraction} is not in [0, 1]", field="reward_fraction")
    rng = np.random.default_rng(seed)
    side = float(np.sqrt(n_air * area_per_node_m2))
    centre = np.array([side / 2, side / 2])
    z_lo, z_hi = flight_z_m
    n_obs = max(1, n_air // 25) if n_obstacles is None else n_obstacles
    boxes = _obstacles(rng, n_obs, side, centre, z_lo, z_hi)
    margin = 0.2
    release_air = np.array([centre[0], centre[1], (z_lo + z_hi) / 2])
    air = np.vstack(
        [
            release_air,
            _sample(
                rng,
                n_air - 1,
                np.array([0.0, 0.0, z_lo]),
                np.array([side, side, z_hi]),
                spacing_m,
                boxes,
                margin,
                release_air[None, :],
            ),
        ]
    )
    proj_ok = ~points_in_boxes(np.c_[air[:, :2], np.zeros(n_air)], boxes, margin)
    proj_ok[0] = True
    proj_idx = np.flatnonzero(proj_ok)[:n_ground]
    ground_xy = air[proj_idx, :2]
    extra = n_ground - proj_idx.size
    if extra > 0:
        ground_pts = np.c_[ground_xy, np.zeros(proj_idx.size)]
        more = _sample(
            rng,
            extra,
            np.array([0.0, 0.0, 0.0]),
            np.array([side, side, 0.0]),
            spacing_m / 2,
            boxes,
            margin,
            ground_pts,
        )
        ground_xy = np.vstack([ground_xy, more[:, :2]])
    ground = np.c_[ground_xy, np.zeros(len(ground_xy))]
    uav_g, ugv_g = nx.Graph(), nx.Graph()
    air_ids = list(range(n_air))
    ground_ids = list(range(n_air, n_air + n_ground))
    air_rew = _rewards(rng, n_air, reward_fraction)
    ground_rew = _rewards(rng, n_ground, reward_fraction)
    for i, u in enumerate(air_ids):
        uav_g.add_node(u, pos=air[i], reward=air_rew[i])
    for i, u in enumerate(ground_ids):
        ugv_g.add_node(u, pos=ground[i], reward=ground_rew[i])
    _knn_edges(uav_g, air, air_ids, k, d_max_m, boxes)
    flat = ground.copy()
    flat[:, 2] = 0.05
    _knn_edges(ugv_g, flat, ground_ids, k, d_max_m, boxes)
    projection = {air_ids[int(a)]: ground_ids[i] for i, a in enumerate(proj_idx)}
    return CoupledInstance(
        uav_g,
        ugv_g,
        projection,
        (ground_ids[0], air_ids[0]),
        max_flight_time_s=max_flight_time_s,
        v_uav=v_uav,
        v_ugv=v_ugv,
        lambda_=lambda_,
        charge_time_s=charge_time_s,
        name=name or f"coupled-n{n_air}-s{seed}",
        metadata={
            "generator": "eace_opt.generate_coupled",
            "seed": seed,
            "n_air": n_air,
            "n_ground": n_ground,
            "side_m": side,
            "reward_fraction": reward_fraction,
            "k": k,
            "d_max_m": d_max_m,
            "spacing_m": spacing_m,
            "obstacles": [{"lo": list(b.lo), "hi": list(b.hi)} for b in boxes],
        },
    )


def _rewards(rng: np.random.Generator, n: int, fraction: float) -> np.ndarray:
    positive = rng.random(n) < fraction
    values = rng.integers(1, 101, size=n).astype(float)
    out = np.where(positive, values, 0.0)
    out[0] = 0.0
    return out


def _obstacles(
    rng: np.random.Generator, n: int, side: float, centre: np.ndarray, z_lo: float, z_hi: float
) -> list[Box]:
    """``n`` boxes 1-3 m wide, clear of a 2 m disc around the release point."""
    boxes: list[Box] = []
    tries = 0
    while len(boxes) < n and tries < 100 * n:
        tries += 1
        w = rng.uniform(1.0, 3.0, size=2)
        lo_xy = rng.uniform(0.0, max(side - w.max(), 0.0), size=2)
        hi_xy = lo_xy + w
        nearest = np.clip(centre, lo_xy, hi_xy)
        if np.linalg.norm(nearest - centre) < 2.0:
            continue
        height = z_hi + 0.6 if rng.random() < 0.5 else max(z_lo - 0.3, 0.1)
        boxes.append(Box((*map(float, lo_xy), 0.0), (*map(float, hi_xy), float(height))))
    return boxes


OPTIMA_FIELDS = (
    "instance_file",
    "name",
    "n_air",
    "n_ground",
    "seed",
    "uav_reward_nodes",
    "ugv_reward_nodes",
    "candidates",
    "feasible_candidates",
    "uav_closure",
    "ugv_closure",
    "optimum",
    "bound",
    "status",
    "collect_ground",
    "collect_air",
    "runtime_s",
)
"""Columns of ``optima.csv``: the joint exact solver's answer for every saved instance."""


def write_instance_set(
    out: str | Path,
    sizes: Sequence[int],
    seeds: Sequence[int],
    *,
    time_limit: float = 600.0,
    force: bool = False,
) -> list[dict[str, object]]:
    """Generate, save and solve (joint exact) one instance per size and seed.

    Writes ``coupled-n<size>-s<seed>.json`` files and ``optima.csv`` into ``out``; each joint
    result is checked by the coupled validator first (a failure raises). Returns the rows.
    """
    import csv

    from rich.progress import Progress

    from eace_opt.io.coupled_json import OutputExistsError, write_coupled_json
    from eace_opt.solvers.coupled import solve_coupled
    from eace_opt.validation_coupled import validate_coupled

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    csv_path = folder / "optima.csv"
    if csv_path.exists() and not force:
        raise OutputExistsError(f"{csv_path} exists; pass force=True to overwrite")
    rows: list[dict[str, object]] = []
    jobs = [(n, s) for n in sizes for s in seeds]
    with Progress() as progress:
        task = progress.add_task("coupled instances", total=len(jobs))
        for n, s in jobs:
            inst = generate_coupled(n, seed=s)
            path = write_coupled_json(inst, folder / f"{inst.name}.json", force=force)
            res = solve_coupled(inst, coupling="joint", time_limit=time_limit)
            report = validate_coupled(inst, res)
            if not report.ok:
                raise RuntimeError(f"{inst.name}: joint result invalid: {report.violations}")
            rows.append(
                {
                    "instance_file": path.name,
                    "name": inst.name,
                    "n_air": inst.uav_graph.number_of_nodes(),
                    "n_ground": inst.ugv_graph.number_of_nodes(),
                    "seed": s,
                    "uav_reward_nodes": sum(1 for a in inst.uav_graph if inst.uav_reward(a) > 0),
                    "ugv_reward_nodes": sum(1 for g in inst.ugv_graph if inst.ugv_reward(g) > 0),
                    "candidates": len(inst.candidates),
                    "feasible_candidates": res.stats.get("feasible_candidates", 0),
                    "uav_closure": res.stats.get("uav_closure", ""),
                    "ugv_closure": res.stats.get("ugv_closure", ""),
                    "optimum": res.objective,
                    "bound": "" if res.bound is None else res.bound,
                    "status": "fallback" if res.fallback else res.status.value,
                    "collect_ground": "" if res.collect is None else res.collect[0],
                    "collect_air": "" if res.collect is None else res.collect[1],
                    "runtime_s": round(res.runtime_s, 3),
                }
            )
            progress.advance(task)
    with csv_path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=OPTIMA_FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m eace_opt.generate_coupled --out instances/coupled``: the saved set."""
    import argparse

    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("--out", default="instances/coupled")
    p.add_argument("--sizes", type=int, nargs="+", default=[20, 50, 100, 200, 500])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    p.add_argument("--time-limit", type=float, default=600.0)
    p.add_argument("--force", action="store_true")
    args = p.parse_args(argv)
    rows = write_instance_set(
        args.out, args.sizes, args.seeds, time_limit=args.time_limit, force=args.force
    )
    for r in rows:
        print(f"{r['name']:<18} {r['status']:<10} optimum {r['optimum']:<8g} {r['runtime_s']:>8} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
