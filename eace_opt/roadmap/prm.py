"""The dual-layer probabilistic roadmap of the paper (§III-A, Algorithm 1).

One :class:`DualLayerPRM` holds the UAV layer ``G_uav``, the UGV layer ``G_ugv`` and the
rendezvous edges ``E_rnd`` (``projection``: air node -> ground node). :meth:`update` runs
Algorithm 1 once on the current map and grows the roadmap incrementally; nodes already in
the roadmap are kept unless the map now shows them (or their edges) in collision.

Node ids are integers, unique across both layers. Node attributes: ``pos`` (np (3,)),
``reward`` and ``best_yaw`` (set by the pipeline from the gain model, see
:meth:`set_rewards`); edge attribute ``length`` (m).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np
from scipy.spatial import cKDTree

from eace_opt.coupled.instance import CoupledInstance
from eace_opt.errors import InstanceFormatError
from eace_opt.mapping.occupancy import FREE, OCCUPIED, OccupancyMap
from eace_opt.roadmap.changes import ChangeIndex
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.roadmap.params import PRMParams
from eace_opt.roadmap.projection import project_to_ground, ring_offsets
from eace_opt.roadmap.sampling import (
    FrontierLike,
    Layer,
    NodeSet,
    StageStats,
    frontier_guided,
    region_sampling,
)
from eace_opt.robots import MissionParams, UAVParams, UGVParams

__all__ = ["DualLayerPRM", "PRMStats"]

UAV = "uav"
UGV = "ugv"


@dataclass(frozen=True)
class PRMStats:
    """What one :meth:`DualLayerPRM.update` did.

    ``new_air`` / ``new_ground`` list the nodes added (ground nodes from projections
    included), ``removed`` the nodes pruned; the gain cache uses both. ``stages`` maps
    ``"uav.frontier"``, ``"uav.local"``, ... to (added, failures, attempts); ``timings_s``
    gives seconds per step.
    """

    new_air: tuple[int, ...]
    new_ground: tuple[int, ...]
    new_rendezvous: tuple[tuple[int, int], ...]
    new_air_edges: int
    new_ground_edges: int
    removed: tuple[int, ...]
    removed_edges: int
    stages: Mapping[str, tuple[int, int, int]]
    runtime_s: float
    timings_s: Mapping[str, float] = field(default_factory=dict)

    def summary(self) -> str:
        """One line for logs."""
        return (
            f"+{len(self.new_air)} air, +{len(self.new_ground)} ground, "
            f"+{len(self.new_rendezvous)} rendezvous, +{self.new_air_edges}/"
            f"{self.new_ground_edges} edges, -{len(self.removed)} nodes in {self.runtime_s:.3f} s"
        )


class DualLayerPRM:
    """Incremental air/ground roadmap with rendezvous edges (Algorithm 1).

    Parameters
    ----------
    uav, ugv, mission
        Robot and mission parameters (Table I); ``mission`` gives ``d_min``, ``d_max``,
        ``N_max^uav``, ``N_max^ugv`` and the map resolution.
    seed
        Seed of the roadmap's own random generator.
    params
        Sampling tunables beyond Table I (:class:`PRMParams`).

    Notes
    -----
    Choices where Algorithm 1 leaves room (each bounded or documented in :class:`PRMParams`):

    - Frontier stage: only spacing rejections count as failures (line 13), as written; the
      number of frontier picks is bounded too, since extensions into unknown space are
      rejected at line 8 without counting.
    - Local and global stages follow Xu et al.: a free draw closer than ``d_min`` to a node
      is a failure; the number of draws is bounded.
    - Lines 17-21 iterate over all air nodes: an air node without a rendezvous edge is
      projected again whenever space near it became free (or its ground node was pruned).
    - Edges (lines 16 and 35) are tried for new nodes and again for old nodes near newly
      free space, so edges blocked by unknown space appear once it is mapped.
    - The UGV's frontier stage uses the frontiers its LiDAR can see from the ground
      (centre below ``sensor_z + range·tan(vfov/2)``), all of them if there is none.
    - A projection within ``merge_radius_m`` of a ground node reuses it.

    References
    ----------
    Paper §III-A; Xu et al., heuristic-based incremental PRM (ICRA 2024).
    """

    def __init__(
        self,
        uav: UAVParams | None = None,
        ugv: UGVParams | None = None,
        mission: MissionParams | None = None,
        seed: int = 0,
        *,
        params: PRMParams | None = None,
    ) -> None:
        self.uav = uav if uav is not None else UAVParams()
        self.ugv = ugv if ugv is not None else UGVParams()
        self.mission = mission if mission is not None else MissionParams()
        self.params = params if params is not None else PRMParams()
        self.seed = int(seed)
        self.geometry = RobotGeometry.from_params(self.uav, self.ugv, self.mission.resolution_m)
        self.uav_graph: nx.Graph = nx.Graph()
        self.ugv_graph: nx.Graph = nx.Graph()
        self.projection: dict[int, int] = {}
        self._rng = np.random.default_rng(self.seed)
        self._next_id = 0
        self._rings = ring_offsets(self.params.projection_radius_m, self.params.projection_step_m)
        self._free_prev: np.ndarray | None = None
        self._reproject: set[int] = set()
        self._trees: dict[str, tuple[np.ndarray, cKDTree] | None] = {}

    # ------------------------------------------------------------------ queries
    def graph(self, layer: str) -> nx.Graph:
        """The layer graph, ``"uav"`` or ``"ugv"``."""
        if layer == UAV:
            return self.uav_graph
        if layer == UGV:
            return self.ugv_graph
        raise ValueError(f"layer must be 'uav' or 'ugv', got {layer!r}")

    def positions(self, layer: str) -> tuple[np.ndarray, np.ndarray]:
        """``(ids (N,), positions (N, 3))`` of a layer, in insertion order."""
        g = self.graph(layer)
        ids = np.fromiter(g.nodes, dtype=np.int64, count=g.number_of_nodes())
        if len(ids) == 0:
            return ids, np.zeros((0, 3))
        return ids, np.array([g.nodes[int(u)]["pos"] for u in ids], dtype=float)

    def nearest_air(self, pos: Sequence[float] | np.ndarray) -> int | None:
        """The air node nearest to ``pos`` (None when the layer is empty)."""
        return self._nearest(UAV, pos)

    def nearest_ground(self, pos: Sequence[float] | np.ndarray) -> int | None:
        """The ground node nearest to ``pos`` (None when the layer is empty)."""
        return self._nearest(UGV, pos)

    def ground_of(self, air: int) -> int | None:
        """π(air) when the rendezvous edge exists."""
        return self.projection.get(int(air))

    def air_over(self, ground: int) -> list[int]:
        """Air nodes whose projection is ``ground``."""
        return [a for a, g in self.projection.items() if g == ground]

    def nodes_near(
        self, layer: str, occ: OccupancyMap, changed: np.ndarray, reach_m: float
    ) -> np.ndarray:
        """Ids of ``layer`` nodes within ``reach_m`` (box) of voxels ``changed`` (flat indices).

        The nodes whose information gain a map update can have changed when ``reach_m`` is
        the sensor range (UpdateInfoGain); conservative, it may return a few more.
        """
        ids, pos = self.positions(layer)
        flat = np.asarray(changed, dtype=np.int64).reshape(-1)
        if len(ids) == 0 or len(flat) == 0:
            return ids[:0]
        mask = np.zeros(tuple(occ.shape), dtype=bool)
        mask.reshape(-1)[flat] = True
        index = ChangeIndex(mask, np.asarray(occ.origin, dtype=float), float(occ.resolution))
        return ids[index.near(pos, reach_m)]

    # ------------------------------------------------------------------ Algorithm 1
    def update(
        self,
        occ: OccupancyMap,
        uav_position: Sequence[float] | np.ndarray,
        ugv_position: Sequence[float] | np.ndarray,
        frontiers: Sequence[FrontierLike],
    ) -> PRMStats:
        """Run Algorithm 1 once on ``occ`` and grow the roadmap.

        Parameters
        ----------
        occ
            Current occupancy map (only known-free space is used).
        uav_position, ugv_position
            ξ_r^uav and ξ_r^ugv, centres of the local sampling stages.
        frontiers
            Heuristic frontiers (``center``, ``radius_m``, ``weight``), S_f of line 2.
        """
        t_start = time.perf_counter()
        timings: dict[str, float] = {}
        stages: dict[str, tuple[int, int, int]] = {}
        geom = self._geometry_for(occ)
        uav_pos = _point(uav_position, "uav_position")
        ugv_pos = _point(ugv_position, "ugv_position")

        t = time.perf_counter()
        newly_free, removed, removed_edges = self._prune(occ)
        timings["prune"] = time.perf_counter() - t

        m = self.mission
        p = self.params
        # Lines 3-15: the three sampling stages of the UAV layer.
        t = time.perf_counter()
        air_layer = self._layer(UAV, occ)
        air_nodes = NodeSet(self.positions(UAV)[1])
        air_frontiers = list(frontiers)
        self._run_stages(
            UAV, air_layer, air_nodes, air_frontiers, uav_pos, m.max_failures_uav, stages
        )
        new_air = self._add_nodes(UAV, air_nodes.added)
        timings["uav.sampling"] = time.perf_counter() - t

        # Line 16: connect the new UAV configurations (and those near newly free space).
        t = time.perf_counter()
        n_air_edges = self._connect(UAV, occ, self._to_connect(UAV, new_air, newly_free))
        timings["uav.connect"] = time.perf_counter() - t

        # Lines 17-21: project air nodes to the ground, add valid ones with rendezvous edges.
        t = time.perf_counter()
        unprojected = [a for a in self.uav_graph.nodes if a not in self.projection]
        if newly_free is not None:
            fresh = set(new_air) | self._reproject
            ids = np.array(unprojected, dtype=np.int64)
            if len(ids):
                pos = np.array([self.uav_graph.nodes[int(a)]["pos"] for a in ids])
                reach = geom.air_z_max + p.projection_radius_m + geom.ugv_half[0]
                near = newly_free.near(pos, reach)
                unprojected = [int(a) for a, k in zip(ids, near, strict=True) if k or a in fresh]
        self._reproject.clear()
        rendezvous, projected_ground = self._project(occ, unprojected)
        timings["projection"] = time.perf_counter() - t

        # Lines 22-34: the three sampling stages of the UGV layer.
        t = time.perf_counter()
        ground_layer = self._layer(UGV, occ)
        ground_nodes = NodeSet(self.positions(UGV)[1])
        self._run_stages(
            UGV,
            ground_layer,
            ground_nodes,
            self._ground_frontiers(frontiers),
            ugv_pos,
            m.max_failures_ugv,
            stages,
        )
        sampled_ground = self._add_nodes(UGV, ground_nodes.added)
        timings["ugv.sampling"] = time.perf_counter() - t

        # Line 35: connect the new UGV configurations (projections and samples).
        t = time.perf_counter()
        new_ground = projected_ground + sampled_ground
        n_ground_edges = self._connect(UGV, occ, self._to_connect(UGV, new_ground, newly_free))
        timings["ugv.connect"] = time.perf_counter() - t

        self._snapshot(occ)
        return PRMStats(
            new_air=tuple(new_air),
            new_ground=tuple(new_ground),
            new_rendezvous=tuple(rendezvous),
            new_air_edges=n_air_edges,
            new_ground_edges=n_ground_edges,
            removed=tuple(removed),
            removed_edges=removed_edges,
            stages=stages,
            runtime_s=time.perf_counter() - t_start,
            timings_s=timings,
        )

    def air_above(self, ground_node: int, occ: OccupancyMap) -> int | None:
        """Aerial projection of a ground node at take-off height (Algorithm 3, line 13).

        Returns an air node whose projection is ``ground_node``: an existing one, or a new
        node at take-off height straight above (added with its rendezvous edge and its UAV
        edges) when its body box and the take-off column are free; None otherwise.
        """
        g = int(ground_node)
        if g not in self.ugv_graph:
            raise KeyError(f"ground node {g!r} is not in the UGV layer")
        existing = self.air_over(g)
        if existing:
            gpos = self.ugv_graph.nodes[g]["pos"]
            return min(existing, key=lambda a: abs(self.uav_graph.nodes[a]["pos"][2] - gpos[2]))
        geom = self._geometry_for(occ)
        gpos = np.asarray(self.ugv_graph.nodes[g]["pos"], dtype=float)
        target = np.array([gpos[0], gpos[1], geom.takeoff_z])
        near = self.nearest_air(target)
        if near is not None and near not in self.projection:
            npos = np.asarray(self.uav_graph.nodes[near]["pos"], dtype=float)
            if np.linalg.norm(npos - target) <= self.params.merge_radius_m and bool(
                geom.column_free(occ, npos[None], gpos[None])[0]
            ):
                self.projection[near] = g
                return near
        if not (
            geom.air_free(occ, target[None])[0]
            and geom.column_free(occ, target[None], gpos[None])[0]
        ):
            return None
        (a,) = self._add_nodes(UAV, target[None])
        self.projection[a] = g
        self._connect(UAV, occ, [a])
        return a

    # ------------------------------------------------------------------ rewards / export
    def set_rewards(
        self,
        uav: Mapping[int, float] | None = None,
        ugv: Mapping[int, float] | None = None,
        best_yaws: Mapping[int, float] | None = None,
    ) -> None:
        """Set node rewards (information gain) and the UAV's best yaw per air node.

        Raises ``KeyError`` naming the node when an id is not in its layer and
        ``ValueError`` on a negative or non-finite reward.
        """
        for layer, values in ((UAV, uav), (UGV, ugv)):
            if values is None:
                continue
            g = self.graph(layer)
            for u, r in values.items():
                if u not in g:
                    raise KeyError(f"node {u!r} is not in the {layer} layer")
                r = float(r)
                if not math.isfinite(r) or r < 0:
                    raise ValueError(f"reward of {layer} node {u!r} must be finite and >= 0")
                g.nodes[u]["reward"] = r
        for u, yaw in (best_yaws or {}).items():
            if u not in self.uav_graph:
                raise KeyError(f"node {u!r} is not in the uav layer")
            self.uav_graph.nodes[u]["best_yaw"] = float(yaw)

    def to_coupled_instance(
        self,
        release: tuple[int, int],
        *,
        candidates: Iterable[int] | None = None,
        name: str = "tour",
        metadata: Mapping[str, Any] | None = None,
    ) -> CoupledInstance:
        """The coupled OP of one tour: both layers, π, the release pair and Table I limits.

        ``release`` is ``(v_rel, v'_rel)`` (ground node, air node) with π(v'_rel) = v_rel;
        ``candidates`` restricts the collect points (default: rewarded projected air nodes).
        Node ``pos`` becomes a tuple of floats; ``best_yaw`` goes into ``metadata``.
        """
        uav_g = _export_graph(self.uav_graph)
        ugv_g = _export_graph(self.ugv_graph)
        meta = {
            "best_yaw": {int(u): float(d.get("best_yaw", 0.0)) for u, d in uav_g.nodes(data=True)}
        }
        meta.update(metadata or {})
        return CoupledInstance(
            uav_graph=uav_g,
            ugv_graph=ugv_g,
            projection=dict(self.projection),
            release=(int(release[0]), int(release[1])),
            candidates=None if candidates is None else tuple(int(c) for c in candidates),
            max_flight_time_s=self.uav.max_flight_time_s,
            v_uav=self.uav.speed_mps,
            v_ugv=self.ugv.speed_mps,
            lambda_=self.mission.lambda_,
            charge_time_s=self.mission.charge_time_s,
            name=name,
            metadata=meta,
        )

    # ------------------------------------------------------------------ state
    def to_state(self) -> dict[str, Any]:
        """JSON-able state: parameters, both layers (id, position, reward, best yaw; edges
        with their length), π, the next node id and the generator state, so a roadmap
        rebuilt by :meth:`from_state` continues exactly as this one would. The map snapshot
        is left out: the first update after a rebuild re-checks every node and edge."""

        def nodes(g: nx.Graph) -> list[list[float]]:
            return [
                [int(u), *(float(x) for x in d["pos"]), float(d["reward"]), float(d["best_yaw"])]
                for u, d in g.nodes(data=True)
            ]

        def edges(g: nx.Graph) -> list[list[float]]:
            return [[int(u), int(v), float(d["length"])] for u, v, d in g.edges(data=True)]

        return {
            "uav": dataclasses.asdict(self.uav),
            "ugv": dataclasses.asdict(self.ugv),
            "mission": dataclasses.asdict(self.mission),
            "params": dataclasses.asdict(self.params),
            "seed": self.seed,
            "next_id": self._next_id,
            "rng_state": self._rng.bit_generator.state,
            "air_nodes": nodes(self.uav_graph),
            "ground_nodes": nodes(self.ugv_graph),
            "air_edges": edges(self.uav_graph),
            "ground_edges": edges(self.ugv_graph),
            "projection": [[int(a), int(g)] for a, g in self.projection.items()],
        }

    @classmethod
    def from_state(cls, state: Mapping[str, Any], *, source: str | None = None) -> DualLayerPRM:
        """Rebuild a roadmap from :meth:`to_state` output.

        Malformed content raises :class:`InstanceFormatError` naming ``source`` (a file).
        """
        d = state
        try:
            prm = cls(
                UAVParams(**d["uav"]),
                UGVParams(**d["ugv"]),
                MissionParams(**d["mission"]),
                seed=int(d["seed"]),
                params=PRMParams(**d["params"]),
            )
            for g, key in ((prm.uav_graph, "air_nodes"), (prm.ugv_graph, "ground_nodes")):
                for u, x, y, z, reward, yaw in d[key]:
                    g.add_node(
                        int(u), pos=np.array([x, y, z], dtype=float), reward=reward, best_yaw=yaw
                    )
            for g, key in ((prm.uav_graph, "air_edges"), (prm.ugv_graph, "ground_edges")):
                for u, v, length in d[key]:
                    if int(u) not in g or int(v) not in g:
                        raise InstanceFormatError(
                            f"{key}: edge ({u}, {v}) has a missing node", path=source
                        )
                    g.add_edge(int(u), int(v), length=float(length))
            for a, gid in d["projection"]:
                if int(a) not in prm.uav_graph or int(gid) not in prm.ugv_graph:
                    raise InstanceFormatError(
                        f"projection: ({a}, {gid}) has a missing node", path=source
                    )
                prm.projection[int(a)] = int(gid)
            prm._next_id = int(d["next_id"])
            prm._rng.bit_generator.state = d["rng_state"]
        except InstanceFormatError:
            raise
        except (KeyError, TypeError, ValueError) as exc:
            raise InstanceFormatError(f"malformed roadmap file: {exc!r}", path=source) from exc
        return prm

    def _geometry_for(self, occ: OccupancyMap) -> RobotGeometry:
        r = float(occ.resolution)
        if not math.isclose(r, self.geometry.resolution):
            self.geometry = RobotGeometry.from_params(self.uav, self.ugv, r)
        return self.geometry

    def _layer(self, layer: str, occ: OccupancyMap) -> Layer:
        geom = self.geometry
        bmin = np.asarray(occ.bounds_min, dtype=float)
        bmax = np.asarray(occ.bounds_max, dtype=float)
        if layer == UAV:
            h = np.asarray(geom.uav_half)
            lo = np.array([bmin[0] + h[0], bmin[1] + h[1], max(geom.air_z_min, bmin[2] + h[2])])
            hi = np.array([bmax[0] - h[0], bmax[1] - h[1], min(geom.air_z_max, bmax[2] - h[2])])
            return Layer(UAV, lo, hi, lambda pts: geom.air_free(occ, pts))
        h = np.asarray(geom.ugv_half)
        lo = np.array([bmin[0] + h[0], bmin[1] + h[1], geom.ground_z])
        hi = np.array([bmax[0] - h[0], bmax[1] - h[1], geom.ground_z])
        return Layer(UGV, lo, hi, lambda pts: geom.ground_free(occ, pts))

    def _ground_frontiers(self, frontiers: Sequence[FrontierLike]) -> list[FrontierLike]:
        """Frontiers the UGV LiDAR can look at from the ground (all of them if none is)."""
        top = self.geometry.ground_z + self.ugv.sensor_range_m * math.tan(
            math.radians(self.ugv.vfov_deg / 2)
        )
        low = [f for f in frontiers if float(np.asarray(f.center)[2]) <= top]
        return low if low else list(frontiers)

    def _run_stages(
        self,
        layer: str,
        lay: Layer,
        nodes: NodeSet,
        frontiers: Sequence[FrontierLike],
        robot: np.ndarray,
        n_max: int,
        stages: dict[str, tuple[int, int, int]],
    ) -> None:
        m, p = self.mission, self.params
        s: StageStats = frontier_guided(
            lay,
            nodes,
            frontiers,
            self._rng,
            d_min=m.d_min_m,
            d_max=m.d_max_m,
            k=p.k_frontier,
            max_failures=n_max,
            max_picks=p.max_frontier_picks,
            picks_per_batch=p.frontier_batch,
        )
        stages[f"{layer}.frontier"] = (s.added, s.failures, s.attempts)
        half = np.array([p.local_half_xy_m, p.local_half_xy_m, p.local_half_z_m])
        if lay.planar:
            half[2] = 0.0
        boxes = (("local", robot - half, robot + half), ("global", lay.lo, lay.hi))
        for stage, lo, hi in boxes:
            limit = p.max_failures_local if stage == "local" else p.max_failures_global
            s = region_sampling(
                lay,
                nodes,
                lo,
                hi,
                self._rng,
                d_min=m.d_min_m,
                max_failures=limit if limit is not None else n_max,
                max_draws=p.max_region_draws,
                batch_size=p.batch_size,
            )
            stages[f"{layer}.{stage}"] = (s.added, s.failures, s.attempts)

    def _add_nodes(self, layer: str, positions: np.ndarray) -> list[int]:
        g = self.graph(layer)
        ids = []
        for pos in np.asarray(positions, dtype=float).reshape(-1, 3):
            u = self._next_id
            self._next_id += 1
            g.add_node(u, pos=pos.copy(), reward=0.0, best_yaw=0.0)
            ids.append(u)
        if ids:
            self._trees.pop(layer, None)
        return ids

    def _remove_nodes(self, layer: str, nodes: Iterable[int]) -> None:
        g = self.graph(layer)
        nodes = list(nodes)
        g.remove_nodes_from(nodes)
        gone = set(nodes)
        if layer == UAV:
            for a in gone & self.projection.keys():
                del self.projection[a]
        else:
            for a in [a for a, gg in self.projection.items() if gg in gone]:
                del self.projection[a]
                self._reproject.add(a)
        if nodes:
            self._trees.pop(layer, None)

    def _nearest(self, layer: str, pos: Sequence[float] | np.ndarray) -> int | None:
        if layer not in self._trees:
            ids, pts = self.positions(layer)
            self._trees[layer] = (ids, cKDTree(pts)) if len(ids) else None
        entry = self._trees[layer]
        if entry is None:
            return None
        ids, tree = entry
        _, i = tree.query(_point(pos, "pos"))
        return int(ids[int(i)])

    def _to_connect(
        self, layer: str, new: Sequence[int], newly_free: ChangeIndex | None
    ) -> list[int]:
        """New nodes plus old nodes within ``d_max`` of newly free space (all on a fresh map)."""
        ids, pos = self.positions(layer)
        if newly_free is None:
            return [int(u) for u in ids]
        fresh = set(new)
        near = newly_free.near(pos, self.mission.d_max_m)
        return [int(u) for u, k in zip(ids, near, strict=True) if k or u in fresh]

    def _connect(self, layer: str, occ: OccupancyMap, nodes: Sequence[int]) -> int:
        """Lines 16/35: edges from ``nodes`` to their k nearest within ``d_max``, if free."""
        g = self.graph(layer)
        if not nodes or g.number_of_nodes() < 2:
            return 0
        ids, pos = self.positions(layer)
        index = {int(u): i for i, u in enumerate(ids)}
        tree = cKDTree(pos)
        q = np.array([index[int(u)] for u in nodes])
        k = min(self.params.k_connect + 1, len(ids))
        dist, nb = tree.query(pos[q], k=k, distance_upper_bound=self.mission.d_max_m)
        dist, nb = dist.reshape(len(q), k), nb.reshape(len(q), k)
        src = np.repeat(q, k)
        dst = nb.ravel()
        ok = (dst < len(ids)) & (dst != src) & np.isfinite(dist.ravel())
        a, b = np.minimum(src[ok], dst[ok]), np.maximum(src[ok], dst[ok])
        pairs = np.unique(np.column_stack([a, b]), axis=0) if len(a) else np.zeros((0, 2), int)
        pairs = np.array(
            [(i, j) for i, j in pairs if not g.has_edge(int(ids[i]), int(ids[j]))], dtype=int
        ).reshape(-1, 2)
        if len(pairs) == 0:
            return 0
        check = (
            self.geometry.air_segments_free if layer == UAV else self.geometry.ground_segments_free
        )
        free = check(occ, pos[pairs[:, 0]], pos[pairs[:, 1]])
        added = 0
        for (i, j), f in zip(pairs, free, strict=True):
            if f:
                length = float(np.linalg.norm(pos[i] - pos[j]))
                g.add_edge(int(ids[i]), int(ids[j]), length=length)
                added += 1
        return added

    def _project(
        self, occ: OccupancyMap, air_nodes: Sequence[int]
    ) -> tuple[list[tuple[int, int]], list[int]]:
        """Lines 17-21: π of each air node, added with its rendezvous edge when valid.

        A projection within ``merge_radius_m`` of a ground node reuses that node if the
        column to it is free (stacked air nodes share one ground node).
        """
        if not air_nodes:
            return [], []
        geom = self.geometry
        air = np.array([self.uav_graph.nodes[a]["pos"] for a in air_nodes], dtype=float)
        ground, ok = project_to_ground(geom, occ, air, self._rings)
        g_ids, g_pos = self.positions(UGV)
        tree = cKDTree(g_pos) if len(g_ids) else None
        r = self.params.merge_radius_m
        rendezvous: list[tuple[int, int]] = []
        new_ids: list[int] = []
        new_pos: list[np.ndarray] = []
        reuse: list[tuple[int, int, np.ndarray]] = []
        for i in np.flatnonzero(ok):
            a = int(air_nodes[i])
            gid: int | None = None
            if tree is not None:
                d, j = tree.query(ground[i])
                if d <= r:
                    gid = int(g_ids[j])
            if gid is None and new_pos:
                d_new = np.linalg.norm(np.asarray(new_pos) - ground[i], axis=1)
                if d_new.min() <= r:
                    gid = new_ids[int(np.argmin(d_new))]
            if gid is None:
                (gid,) = self._add_nodes(UGV, ground[i][None])
                new_ids.append(gid)
                new_pos.append(ground[i])
                self.projection[a] = gid
                rendezvous.append((a, gid))
            else:
                reuse.append((a, gid, ground[i]))
        if reuse:
            a_pos = np.array([self.uav_graph.nodes[a]["pos"] for a, _, _ in reuse])
            g_pos2 = np.array([self.ugv_graph.nodes[gid]["pos"] for _, gid, _ in reuse])
            col = geom.column_free(occ, a_pos, g_pos2)
            for (a, gid, own), c in zip(reuse, col, strict=True):
                if not c:
                    (gid,) = self._add_nodes(UGV, own[None])
                    new_ids.append(gid)
                self.projection[a] = gid
                rendezvous.append((a, gid))
        return rendezvous, new_ids

    def _prune(self, occ: OccupancyMap) -> tuple[ChangeIndex | None, list[int], int]:
        """Drop nodes, edges and rendezvous edges that the map now shows blocked.

        Only a voxel that went from free to occupied can invalidate anything, so only nodes
        and edges near such voxels are checked again (everything on the first update, or
        after a load). Returns the index of newly free voxels (None when there is no earlier
        snapshot), the removed node ids and the number of removed edges.
        """
        grid = _grid(occ)
        prev = self._free_prev
        newly_free: ChangeIndex | None = None
        newly_occ: ChangeIndex | None = None
        if prev is not None and prev.shape == grid.shape:
            corner = np.asarray(occ.origin, dtype=float)
            newly_free = ChangeIndex((grid == FREE) & ~prev, corner, occ.resolution)
            newly_occ = ChangeIndex((grid == OCCUPIED) & prev, corner, occ.resolution)
            if not newly_occ.any:
                return newly_free, [], 0
        geom = self.geometry
        removed: list[int] = []
        removed_edges = 0
        for layer in (UAV, UGV):
            g = self.graph(layer)
            ids, pos = self.positions(layer)
            if len(ids) == 0:
                continue
            half = max(geom.uav_half) if layer == UAV else max(geom.ugv_half) + geom.resolution
            node_check = geom.air_free if layer == UAV else geom.ground_free
            edge_check = geom.air_segments_free if layer == UAV else geom.ground_segments_free
            if newly_occ is None:
                touched = np.ones(len(ids), dtype=bool)
                edge_touched = touched
            else:
                touched = newly_occ.near(pos, half)
                edge_touched = newly_occ.near(pos, self.mission.d_max_m + half)
            if touched.any():
                bad = [int(u) for u in ids[touched][~node_check(occ, pos[touched])]]
                self._remove_nodes(layer, bad)
                removed += bad
            near = {int(u) for u in ids[edge_touched]} - set(removed)
            edges = [(u, v) for u, v in g.edges if u in near or v in near]
            if edges:
                a = np.array([g.nodes[u]["pos"] for u, _ in edges])
                b = np.array([g.nodes[v]["pos"] for _, v in edges])
                drop = [e for e, f in zip(edges, edge_check(occ, a, b), strict=True) if not f]
                g.remove_edges_from(drop)
                removed_edges += len(drop)
        pairs = list(self.projection.items())
        if pairs:
            a_pos = np.array([self.uav_graph.nodes[a]["pos"] for a, _ in pairs])
            g_pos = np.array([self.ugv_graph.nodes[gid]["pos"] for _, gid in pairs])
            for (a, _), c in zip(pairs, geom.column_free(occ, a_pos, g_pos), strict=True):
                if not c:
                    del self.projection[a]
                    self._reproject.add(a)
        return newly_free, removed, removed_edges

    def _snapshot(self, occ: OccupancyMap) -> None:
        self._free_prev = _grid(occ) == FREE


def _grid(occ: OccupancyMap) -> np.ndarray:
    """The map's state array without invalidating its query caches."""
    view = getattr(occ, "grid_view", None)
    return np.asarray(view if view is not None else occ.grid)


def _point(p: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(p, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise ValueError(f"{name} must be a finite (x, y, z) point, got {p!r}")
    return arr


def _export_graph(g: nx.Graph) -> nx.Graph:
    out = nx.Graph()
    for u, d in g.nodes(data=True):
        out.add_node(
            int(u),
            pos=tuple(float(x) for x in d["pos"]),
            reward=float(d.get("reward", 0.0)),
            best_yaw=float(d.get("best_yaw", 0.0)),
        )
    for u, v, d in g.edges(data=True):
        out.add_edge(int(u), int(v), length=float(d["length"]))
    return out
