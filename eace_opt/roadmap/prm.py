"""The dual-layer probabilistic roadmap of the paper (§III-A, Algorithm 1).

One :class:`DualLayerPRM` holds the UAV layer ``G_uav``, the UGV layer ``G_ugv`` and the
rendezvous edges ``E_rnd`` (``projection``: air node -> ground node). :meth:`update` runs
Algorithm 1 once on the current map and grows the roadmap incrementally; nodes already in
the roadmap are kept unless the map now shows them (or their edges) in collision.

Node ids are integers, unique across both layers. Node attributes: ``pos`` (np (3,)),
``reward`` and ``best_yaw`` (set by the pipeline from the gain model, see
:meth:`set_rewards`); edge attribute ``length`` (m).

The steps live in modules by role: :mod:`~eace_opt.roadmap.layers` (graphs, π, ids,
queries), :mod:`~eace_opt.roadmap.sampling` (the three stages), :mod:`~eace_opt.roadmap.connect`
(edges), :mod:`~eace_opt.roadmap.rendezvous` (projection and take-off nodes),
:mod:`~eace_opt.roadmap.prune` (blocked nodes and edges) and :mod:`~eace_opt.roadmap.export`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from eace_opt.coupled.instance import CoupledInstance
from eace_opt.errors import InstanceFormatError
from eace_opt.mapping.occupancy import OccupancyMap
from eace_opt.roadmap.changes import ChangeIndex
from eace_opt.roadmap.connect import connect, to_connect
from eace_opt.roadmap.export import edge_rows, export_graph, node_rows
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.roadmap.layers import UAV, UGV, NodeId, RoadmapLayers, as_node_id, as_point
from eace_opt.roadmap.params import PRMParams
from eace_opt.roadmap.projection import ring_offsets
from eace_opt.roadmap.prune import free_snapshot, prune_blocked
from eace_opt.roadmap.rendezvous import (
    air_above,
    air_nodes_to_project,
    anchor_exits,
    place_anchor,
    project_air_nodes,
)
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


@dataclass(frozen=True)
class PRMStats:
    """What one :meth:`DualLayerPRM.update` did.

    ``new_air`` / ``new_ground`` list the nodes added (ground nodes from projections
    included), ``removed`` the nodes pruned; the gain cache uses both. ``stages`` maps
    ``"uav.frontier"``, ``"uav.local"``, ... to (added, failures, attempts); ``timings_s``
    gives seconds per step.
    """

    new_air: tuple[NodeId, ...]
    new_ground: tuple[NodeId, ...]
    new_rendezvous: tuple[tuple[NodeId, NodeId], ...]
    new_air_edges: int
    new_ground_edges: int
    removed: tuple[NodeId, ...]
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


class DualLayerPRM(RoadmapLayers):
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
    anchors
        Air positions ``(x, y, z)`` of fixed take-off points (the UAV-only charger with the
        UAV's scan pose above it): each gets a ground node at its ``(x, y)`` and the air node
        itself, joined by a rendezvous edge, inserted by every update while missing and free
        in the map (see :func:`~eace_opt.roadmap.rendezvous.clear_rendezvous_volume`); an
        anchor air node without a UAV edge gets level exit nodes
        (:func:`~eace_opt.roadmap.rendezvous.anchor_exits`).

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
    - A projection within ``merge_radius_m`` of a ground node reuses it when that node is
      within ``projection_radius_m`` of the air node horizontally, as π's own search is.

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
        anchors: Iterable[Sequence[float] | np.ndarray] = (),
    ) -> None:
        super().__init__()
        self.anchors = tuple(as_point(p, "anchor") for p in anchors)
        self.uav = uav if uav is not None else UAVParams()
        self.ugv = ugv if ugv is not None else UGVParams()
        self.mission = mission if mission is not None else MissionParams()
        self.params = params if params is not None else PRMParams()
        self.seed = int(seed)
        self.geometry = RobotGeometry.from_params(self.uav, self.ugv, self.mission.resolution_m)
        self._rng = np.random.default_rng(self.seed)
        self._rings = ring_offsets(self.params.projection_radius_m, self.params.projection_step_m)
        self._free_prev: np.ndarray | None = None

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
        uav_pos = as_point(uav_position, "uav_position")
        ugv_pos = as_point(ugv_position, "ugv_position")

        t = time.perf_counter()
        newly_free, removed, removed_edges = prune_blocked(
            self, geom, occ, self._free_prev, self.mission.d_max_m
        )
        timings["prune"] = time.perf_counter() - t

        t = time.perf_counter()
        anchor_ground, anchor_air, anchor_pairs = self._place_anchors(geom, occ)
        timings["anchors"] = time.perf_counter() - t

        # Lines 3-16: the three sampling stages of the UAV layer, then its edges.
        new_air, n_air_edges = self._grow_layer(
            UAV, occ, list(frontiers), uav_pos, newly_free, stages, timings, anchor_air
        )
        exits, n_exit_edges = self._anchor_exits(geom, occ)
        new_air += exits
        n_air_edges += n_exit_edges

        # Lines 17-21: project air nodes to the ground, add valid ones with rendezvous edges.
        t = time.perf_counter()
        unprojected = air_nodes_to_project(
            self, geom, newly_free, new_air, self.params.projection_radius_m
        )
        rendezvous, projected_ground = project_air_nodes(
            self,
            geom,
            occ,
            unprojected,
            self._rings,
            self.params.merge_radius_m,
            self.params.projection_radius_m,
        )
        timings["projection"] = time.perf_counter() - t

        # Lines 22-35: the UGV layer's stages, then edges of projections and samples.
        new_ground, n_ground_edges = self._grow_layer(
            UGV,
            occ,
            self._ground_frontiers(frontiers),
            ugv_pos,
            newly_free,
            stages,
            timings,
            projected=[*anchor_ground, *projected_ground],
        )

        self._free_prev = free_snapshot(occ)
        return PRMStats(
            new_air=tuple(new_air),
            new_ground=tuple(new_ground),
            new_rendezvous=(*anchor_pairs, *rendezvous),
            new_air_edges=n_air_edges,
            new_ground_edges=n_ground_edges,
            removed=tuple(removed),
            removed_edges=removed_edges,
            stages=stages,
            runtime_s=time.perf_counter() - t_start,
            timings_s=timings,
        )

    def _grow_layer(
        self,
        layer: str,
        occ: OccupancyMap,
        frontiers: Sequence[FrontierLike],
        robot: np.ndarray,
        newly_free: ChangeIndex | None,
        stages: dict[str, tuple[int, int, int]],
        timings: dict[str, float],
        projected: Sequence[NodeId] = (),
    ) -> tuple[list[NodeId], int]:
        """Sampling stages and edges of one layer; ``(new nodes, edges added)``.

        ``projected`` are ground nodes the projection step added; they come first among the
        new nodes and are connected with the sampled ones.
        """
        t = time.perf_counter()
        lay = self._layer(layer, occ)
        nodes = NodeSet(self.positions(layer)[1])
        n_max = self.mission.max_failures_uav if layer == UAV else self.mission.max_failures_ugv
        self._run_stages(layer, lay, nodes, frontiers, robot, n_max, stages)
        new = [*projected, *self.add_nodes(layer, nodes.added)]
        timings[f"{layer}.sampling"] = time.perf_counter() - t
        t = time.perf_counter()
        edges = self._connect(
            layer, occ, to_connect(self, layer, new, newly_free, self.mission.d_max_m)
        )
        timings[f"{layer}.connect"] = time.perf_counter() - t
        return new, edges

    def _place_anchors(
        self, geom: RobotGeometry, occ: OccupancyMap
    ) -> tuple[list[NodeId], list[NodeId], list[tuple[NodeId, NodeId]]]:
        """The anchors' rendezvous pairs: ``(new ground ids, new air ids, new pairs)``."""
        first, before = self._next_id, dict(self.projection)
        pairs = [place_anchor(self, geom, occ, p) for p in self.anchors]
        ground = [g for g, _ in pairs if g is not None and g >= first]
        air = [a for _, a in pairs if a is not None and a >= first]
        new = [(a, g) for g, a in pairs if g is not None and a is not None and before.get(a) != g]
        return ground, air, new

    def add_anchor(self, air: Sequence[float] | np.ndarray) -> None:
        """Anchor a rendezvous pair at the air position ``air`` (see ``anchors``); the next
        update inserts it."""
        self.anchors = (*self.anchors, as_point(air, "anchor"))

    def _anchor_exits(self, geom: RobotGeometry, occ: OccupancyMap) -> tuple[list[NodeId], int]:
        """Level exit nodes of anchor air nodes without a UAV edge, connected like new
        nodes; ``(exit ids, edges added)``."""
        exits = [
            u
            for _, a in (self.anchor_pair(i) for i in range(len(self.anchors)))
            if a is not None
            for u in anchor_exits(self, geom, occ, a, self.mission.d_min_m)
        ]
        return exits, len(exits) + self._connect(UAV, occ, exits)

    def anchor_pair(self, index: int = 0) -> tuple[NodeId | None, NodeId | None]:
        """``(ground, air)`` ids of anchor ``index`` in the roadmap (None where missing)."""
        air = self.anchors[index]
        g = self.nearest_ground([air[0], air[1], self.geometry.ground_z])
        if g is None or not np.allclose(self.ugv_graph.nodes[g]["pos"][:2], air[:2], atol=1e-6):
            return None, None
        over = [a for a in self.air_over(g) if np.allclose(self.uav_graph.nodes[a]["pos"], air)]
        return g, (over[0] if over else None)

    def air_above(self, ground_node: Hashable, occ: OccupancyMap) -> NodeId | None:
        """Aerial projection of a ground node at take-off height (Algorithm 3, line 13).

        Returns an air node whose projection is ``ground_node``: an existing one, or a new
        node at take-off height straight above (added with its rendezvous edge and its UAV
        edges) when its body box and the take-off column are free; None otherwise.
        """
        geom = self._geometry_for(occ)
        return air_above(
            self,
            geom,
            occ,
            as_node_id(ground_node),
            merge_radius_m=self.params.merge_radius_m,
            k_connect=self.params.k_connect,
            d_max_m=self.mission.d_max_m,
        )

    # ------------------------------------------------------------------ rewards / export
    def set_rewards(
        self,
        uav: Mapping[NodeId, float] | None = None,
        ugv: Mapping[NodeId, float] | None = None,
        best_yaws: Mapping[NodeId, float] | None = None,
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
        release: tuple[Hashable, Hashable],
        *,
        candidates: Iterable[Hashable] | None = None,
        name: str = "tour",
        metadata: Mapping[str, Any] | None = None,
    ) -> CoupledInstance:
        """The coupled OP of one tour: both layers, π, the release pair and Table I limits.

        ``release`` is ``Pair(v_rel, v'_rel)`` (ground node, air node) with π(v'_rel) = v_rel;
        ``candidates`` restricts the collect points (default: rewarded projected air nodes).
        Node ``pos`` becomes a tuple of floats; ``best_yaw`` goes into ``metadata``.
        """
        uav_g = export_graph(self.uav_graph)
        ugv_g = export_graph(self.ugv_graph)
        meta = {
            "best_yaw": {int(u): float(d.get("best_yaw", 0.0)) for u, d in uav_g.nodes(data=True)}
        }
        meta.update(metadata or {})
        return CoupledInstance(
            uav_graph=uav_g,
            ugv_graph=ugv_g,
            projection={a: g for a, g in self.projection.items()},
            release=(as_node_id(release[0]), as_node_id(release[1])),
            candidates=None if candidates is None else tuple(as_node_id(c) for c in candidates),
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
        return {
            "uav": dataclasses.asdict(self.uav),
            "ugv": dataclasses.asdict(self.ugv),
            "mission": dataclasses.asdict(self.mission),
            "params": dataclasses.asdict(self.params),
            "seed": self.seed,
            "anchors": [[float(v) for v in p] for p in self.anchors],
            "next_id": self._next_id,
            "rng_state": self._rng.bit_generator.state,
            "air_nodes": node_rows(self.uav_graph),
            "ground_nodes": node_rows(self.ugv_graph),
            "air_edges": edge_rows(self.uav_graph),
            "ground_edges": edge_rows(self.ugv_graph),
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
                anchors=d.get("anchors", ()),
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

    def _connect(self, layer: str, occ: OccupancyMap, nodes: Sequence[NodeId]) -> int:
        """Lines 16/35: edges from ``nodes`` to their k nearest within ``d_max``, if free."""
        return connect(
            self,
            layer,
            occ,
            nodes,
            self.geometry,
            k_connect=self.params.k_connect,
            d_max_m=self.mission.d_max_m,
        )
