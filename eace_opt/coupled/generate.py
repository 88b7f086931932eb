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
   every obstacle (3-D test on the UAV layer, footprints on the UGV layer); length = Euclidean,
   rounded to ``LENGTH_DECIMALS`` decimals (1 nm) so that the instance does not depend on the
   last bit of a library's norm;
4. rewards: each node except the release pair has a positive information gain with probability
   ``reward_fraction``, an integer drawn uniformly in [1, 100].
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import networkx as nx
import numpy as np
from scipy.spatial import cKDTree

from eace_opt.boxes import Box, points_in_boxes, segments_hit_boxes
from eace_opt.coupled.instance import (
    TABLE_I_MISSION,
    TABLE_I_UAV,
    TABLE_I_UGV,
    CoupledInstance,
)
from eace_opt.coupled.result import CoupledResult
from eace_opt.errors import InvalidInstanceError
from eace_opt.pair import Pair

__all__ = ["GENERATOR", "LENGTH_DECIMALS", "OPTIMA_FIELDS", "generate_coupled", "optima_row"]

LENGTH_DECIMALS = 9
"""Edge lengths are rounded to this many decimals of a metre (the saved instances' precision)."""

GENERATOR = "eace_opt.generate_coupled"
"""The ``metadata.generator`` tag of generated instances. It names the generator's first home
and is kept so instances made from the same seed stay identical to the saved ones."""

MARGIN_M = 0.2
"""Clearance (m) kept between sampled nodes and the obstacle boxes."""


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
            length = round(float(np.linalg.norm(pos[i] - pos[j])), LENGTH_DECIMALS)
            g.add_edge(ids[i], ids[j], length=length)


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
    flight_z_m: tuple[float, float] = (
        TABLE_I_UAV.min_flight_z_m,
        TABLE_I_UAV.max_flight_z_m,
    ),
    max_flight_time_s: float = TABLE_I_UAV.max_flight_time_s,
    v_uav: float = TABLE_I_UAV.speed_mps,
    v_ugv: float = TABLE_I_UGV.speed_mps,
    lambda_: float = TABLE_I_MISSION.lambda_,
    charge_time_s: float = TABLE_I_MISSION.charge_time_s,
    name: str | None = None,
) -> CoupledInstance:
    """A seeded coupled instance with ``n_air`` air nodes and ``n_ground`` ground nodes.

    ``n_ground`` defaults to ``n_air`` (the same size per layer). Robot parameters default to
    the paper's Table I. Node ids: air nodes ``0..n_air-1``, ground nodes
    ``n_air..n_air+n_ground-1``; the release pair is ``(n_air, 0)``.
    """
    n_ground = _check_sizes(n_air, n_ground, reward_fraction)
    rng = np.random.default_rng(seed)
    side = float(np.sqrt(n_air * area_per_node_m2))
    centre = np.array([side / 2, side / 2])
    z_lo, z_hi = flight_z_m
    n_obs = max(1, n_air // 25) if n_obstacles is None else n_obstacles
    boxes = _obstacles(rng, n_obs, side, centre, z_lo, z_hi)
    air = _air_nodes(rng, n_air, side, centre, flight_z_m, spacing_m, boxes)
    ground, proj_idx = _ground_nodes(rng, air, n_ground, side, spacing_m, boxes)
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
    projection: dict[Hashable, Hashable] = {
        air_ids[int(a)]: ground_ids[i] for i, a in enumerate(proj_idx)
    }
    return CoupledInstance(
        uav_g,
        ugv_g,
        projection,
        Pair(ground_ids[0], air_ids[0]),
        max_flight_time_s=max_flight_time_s,
        v_uav=v_uav,
        v_ugv=v_ugv,
        lambda_=lambda_,
        charge_time_s=charge_time_s,
        name=name or f"coupled-n{n_air}-s{seed}",
        metadata={
            "generator": GENERATOR,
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


def _check_sizes(n_air: int, n_ground: int | None, reward_fraction: float) -> int:
    """Validate the sizes and the reward fraction; returns ``n_ground`` (default ``n_air``)."""
    if n_air < 1:
        raise InvalidInstanceError(f"need at least one air node, got {n_air}", field="n_air")
    n_ground = n_air if n_ground is None else n_ground
    if n_ground < 1:
        raise InvalidInstanceError(
            f"need at least one ground node, got {n_ground}", field="n_ground"
        )
    if not 0 <= reward_fraction <= 1:
        raise InvalidInstanceError(f"{reward_fraction} is not in [0, 1]", field="reward_fraction")
    return n_ground


def _air_nodes(
    rng: np.random.Generator,
    n_air: int,
    side: float,
    centre: np.ndarray,
    flight_z_m: tuple[float, float],
    spacing_m: float,
    boxes: Sequence[Box],
) -> np.ndarray:
    """Air node positions: the release above the centre, then ``n_air - 1`` sampled ones."""
    z_lo, z_hi = flight_z_m
    release_air = np.array([centre[0], centre[1], (z_lo + z_hi) / 2])
    sampled = _sample(
        rng,
        n_air - 1,
        np.array([0.0, 0.0, z_lo]),
        np.array([side, side, z_hi]),
        spacing_m,
        boxes,
        MARGIN_M,
        release_air[None, :],
    )
    return np.vstack([release_air, sampled])


def _ground_nodes(
    rng: np.random.Generator,
    air: np.ndarray,
    n_ground: int,
    side: float,
    spacing_m: float,
    boxes: Sequence[Box],
) -> tuple[np.ndarray, np.ndarray]:
    """Ground node positions and the air nodes they project (rendezvous edges).

    The first ground nodes lie under the air nodes outside every obstacle footprint (the
    release always); extra ones are sampled until there are ``n_ground``.
    """
    n_air = len(air)
    proj_ok = ~points_in_boxes(np.c_[air[:, :2], np.zeros(n_air)], boxes, MARGIN_M)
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
            MARGIN_M,
            ground_pts,
        )
        ground_xy = np.vstack([ground_xy, more[:, :2]])
    return np.c_[ground_xy, np.zeros(len(ground_xy))], proj_idx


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
        lo = (float(lo_xy[0]), float(lo_xy[1]), 0.0)
        boxes.append(Box(lo, (float(hi_xy[0]), float(hi_xy[1]), float(height))))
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


def optima_row(
    instance: CoupledInstance, result: CoupledResult, instance_file: str, seed: int
) -> dict[str, object]:
    """The ``optima.csv`` row (:data:`OPTIMA_FIELDS`) of one saved instance and its joint result."""
    res = result
    return {
        "instance_file": instance_file,
        "name": instance.name,
        "n_air": instance.uav_graph.number_of_nodes(),
        "n_ground": instance.ugv_graph.number_of_nodes(),
        "seed": seed,
        "uav_reward_nodes": sum(1 for a in instance.uav_graph if instance.uav_reward(a) > 0),
        "ugv_reward_nodes": sum(1 for g in instance.ugv_graph if instance.ugv_reward(g) > 0),
        "candidates": len(instance.candidates or ()),
        "feasible_candidates": res.stats.get("feasible_candidates", 0),
        "uav_closure": res.stats.get("uav_closure", ""),
        "ugv_closure": res.stats.get("ugv_closure", ""),
        "optimum": res.objective,
        "bound": "" if res.bound is None else res.bound,
        "status": "fallback" if res.fallback else res.status.value,
        "collect_ground": "" if res.collect is None else res.collect.ground,
        "collect_air": "" if res.collect is None else res.collect.air,
        "runtime_s": round(res.runtime_s, 3),
    }
