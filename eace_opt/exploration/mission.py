"""The exploration mission loop (paper Algorithm 3), shared by our method and both baselines.

One :class:`Mission` owns the map, the sensors, the dual-layer roadmap, the gains, the clocks
and the coverage trace. Each iteration:

1. construction: heuristic frontiers, Algorithm 1 (``DualLayerPRM.update``), gain update;
2. planning: the method's planner (:mod:`eace_opt.exploration.planners`) returns a
   :class:`~eace_opt.exploration.records.TourPlan` (for our method: GetCandidates and
   Algorithm 2 through ``solve_coupled``);
3. execution: both robots follow their walks at the Table I speeds, sensing at every node and
   every ~0.5 m (:mod:`eace_opt.exploration.execution`), the map is updated reading by reading;
4. invariants checked and recorded; the UAV recharges (τ_c) when it flew; the collect pair
   becomes the next release pair (aerial projection of the UGV node when the UAV did not fly).

Computation time is the measured wall time of steps 1-2. The loop stops at the target
explored fraction (95 %), at the mission-time limit (30 min), when neither robot can move any
more (``max_idle_tours`` consecutive idle tours), or at ``max_tours``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Hashable
from pathlib import Path
from typing import Any

import numpy as np

from eace_opt.exploration.baselines import plan_terra, plan_uav_only
from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.execution import merge_events, walk_events, walk_length
from eace_opt.exploration.gains import GainState, refresh_gains
from eace_opt.exploration.invariants import (
    Check,
    check_closed_tour,
    check_edges_collision_free,
    check_time_budget,
)
from eace_opt.exploration.metrics import Clocks, TracePoint
from eace_opt.exploration.planners import plan_ours, resolve_solver
from eace_opt.exploration.records import MissionResult, TourPlan, TourRecord

__all__ = ["PLANNERS", "ExploredCounter", "Mission", "run_mission"]

ProgressFn = Callable[["Mission", TourRecord | None], None]

PLANNERS: dict[str, Callable[[Mission], TourPlan]] = {
    "ours": plan_ours,
    "terra": plan_terra,
    "uav-only": plan_uav_only,
}
"""Method name -> per-tour planner."""


def map_grid(occ: Any) -> np.ndarray:
    """The map's state array, read-only (keeps the map's query caches valid)."""
    view = getattr(occ, "grid_view", None)
    return np.asarray(view if view is not None else occ.grid)


class ExploredCounter:
    """Incremental count of mapped voxels inside the world's explorable set.

    A voxel never returns to unknown, so the count only grows: each sensor integration
    reports the voxels whose state changed and only those are looked at.
    """

    def __init__(self, explorable: np.ndarray, grid: np.ndarray) -> None:
        self._mask = np.asarray(explorable, dtype=bool).ravel()
        self.total = int(self._mask.sum())
        if self.total == 0:
            raise ValueError("the world's explorable set is empty")
        flat = np.asarray(grid).ravel()
        self._known = self._mask & (flat != 0)
        self.count = int(self._known.sum())

    def update(self, grid: np.ndarray, changed: np.ndarray) -> int:
        """Account for ``changed`` flat indices; returns the number of newly mapped voxels."""
        idx = np.asarray(changed, dtype=np.int64).ravel()
        if idx.size == 0:
            return 0
        flat = np.asarray(grid).ravel()
        idx = idx[self._mask[idx] & ~self._known[idx] & (flat[idx] != 0)]
        if idx.size == 0:
            return 0
        idx = np.unique(idx)
        self._known[idx] = True
        self.count += int(idx.size)
        return int(idx.size)

    @property
    def fraction(self) -> float:
        """Explored fraction of the explorable set."""
        return self.count / self.total


class Mission:
    """State and loop of one mission on one world (see the module docstring)."""

    def __init__(
        self,
        world: Any,
        config: MissionConfig,
        *,
        instance_dir: str | Path | None = None,
        progress: ProgressFn | None = None,
    ) -> None:
        from eace_opt.mapping.gain import GainModel
        from eace_opt.mapping.sensors import Sensors
        from eace_opt.roadmap.geometry import RobotGeometry
        from eace_opt.roadmap.prm import DualLayerPRM

        self.world = world
        self.cfg = config
        self.rng = np.random.default_rng(config.seed)
        self.map = world.new_map()
        self.sensors = Sensors(world)
        self.gain_model = GainModel(config.uav, config.ugv)
        self.prm = DualLayerPRM(
            uav=config.uav, ugv=config.ugv, mission=config.mission, seed=config.seed
        )
        self.geometry = RobotGeometry.from_params(
            config.uav, config.ugv, float(self.map.resolution)
        )
        self.counter = ExploredCounter(world.explorable, map_grid(self.map))
        self.clocks = Clocks()
        self.trace: list[TracePoint] = []
        self.tours: list[TourRecord] = []
        self.instance_dir = Path(instance_dir) if instance_dir is not None else None
        self.progress = progress
        self._changed: list[np.ndarray] = []
        self._reanchored = False
        self.gains = GainState.from_model(self.gain_model)
        sx, sy = (float(v) for v in world.start_xy)
        self.start_ground = np.array([sx, sy, self.geometry.ground_z])
        self.start_air = np.array([sx, sy, self._scan_height()])
        # Team state: the release pair of the next tour (None until the roadmap exists).
        self.ugv_node: Hashable | None = None
        self.uav_node: Hashable | None = None
        self.ugv_pos = self.start_ground.copy()
        self.uav_pos = self.start_air.copy()
        # UAV-only keeps its static charger here (ground node, air node).
        self.depot: tuple[Hashable, Hashable] | None = None
        self.stop_reason = ""
        self._warm_up_solver()
        # The gain model compiles each sensor into a visibility tree once; do it now.
        self.gain_model.tree("camera", float(self.map.resolution))
        if self.has_ugv:
            self.gain_model.tree("lidar", float(self.map.resolution))

    def _warm_up_solver(self) -> None:
        """Solve two tiny roadmap OPs (closed and open) before the clocks start, so one-time
        costs (JIT compilation, caches) stay out of the measured computation time."""
        import networkx as nx

        from eace_opt.instance import OPInstance
        from eace_opt.solvers.registry import solve

        g = nx.path_graph(4)
        nx.set_node_attributes(g, 1.0, "reward")
        nx.set_edge_attributes(g, 1.0, "length")
        for end in (0, 3):
            inst = OPInstance.from_roadmap(
                g, "reward", start=0, end=end, budget=6.0, weight="length"
            )
            solve(inst, resolve_solver(self.cfg.solver), seed=0, **self.cfg.op_options())

    # ------------------------------------------------------------------ helpers
    @property
    def has_ugv(self) -> bool:
        """False for the UAV-only ablation."""
        return self.cfg.method != "uav-only"

    @property
    def explored(self) -> float:
        """Explored fraction of the world's explorable set."""
        return self.counter.fraction

    def next_seed(self) -> int:
        """A fresh solver seed drawn from the mission's generator."""
        return int(self.rng.integers(0, 2**31 - 1))

    def _scan_height(self) -> float:
        g = self.geometry
        return float(min(max(g.takeoff_z, 1.5), g.air_z_max))

    def _sense(self, robot: str, position: Any, yaw: float = 0.0) -> int:
        if robot == "uav":
            changed = self.sensors.sense_uav(self.map, np.asarray(position, float), float(yaw))
        else:
            changed = self.sensors.sense_ugv(self.map, np.asarray(position, float))
        changed = np.asarray(changed, dtype=np.int64)
        if changed.size:
            self._changed.append(changed)
        return self.counter.update(map_grid(self.map), changed)

    def _point(self, extra_active_s: float = 0.0) -> None:
        self.trace.append(
            TracePoint.at(len(self.tours), self.clocks, self.explored, extra_active_s)
        )

    # ------------------------------------------------------------------ gains
    def update_gains(self, *, ugv: bool) -> None:
        """UpdateInfoGain: recompute node gains near newly mapped voxels and for new nodes.

        Gains go to the roadmap node attributes ``reward`` (and ``best_yaw`` for air nodes),
        where the coupled instance and the OP instances read them.
        """
        changed = np.concatenate(self._changed) if self._changed else np.zeros(0, np.int64)
        self._changed.clear()
        refresh_gains(self, changed, ugv=ugv, track_ugv=self.has_ugv)

    def candidates(self) -> tuple[Hashable, ...]:
        """GetCandidates: the top-k air nodes by gain with positive gain and a projection."""
        g = self.prm.uav_graph
        proj = self.prm.projection
        cands = [a for a in g.nodes if a in proj and g.nodes[a].get("reward", 0.0) > 0]
        cands.sort(key=lambda a: (-g.nodes[a]["reward"], a))
        return tuple(cands[: self.cfg.num_candidates])

    # ------------------------------------------------------------------ mission
    def initial_scan(self) -> None:
        """V⁰_mapped: the UAV takes off at the start and scans 360°; the UGV scans once."""
        n = self.cfg.initial_scan_yaws
        for k in range(n):
            self._sense("uav", self.start_air, 2 * math.pi * k / n)
        if self.has_ugv:
            self._sense("ugv", self.start_ground)
        self._point()

    def run(self) -> MissionResult:
        """Run the mission to its stop criterion and return the result."""
        wall0 = time.perf_counter()
        cpu0 = time.process_time()
        planner = PLANNERS[self.cfg.method]
        self.initial_scan()
        initial = self.explored
        if self.progress:
            self.progress(self, None)
        idle = 0
        target = self.cfg.mission.target_explored
        limit = self.cfg.mission.max_mission_time_s
        while True:
            if self.explored >= target - 1e-12:
                self.stop_reason = "target"
                break
            if self.clocks.mission_s >= limit:
                self.stop_reason = "time limit"
                break
            if len(self.tours) >= self.cfg.max_tours:
                self.stop_reason = "max tours"
                break
            if idle >= self.cfg.max_idle_tours:
                self.stop_reason = "stalled"
                break
            record = self.tour(planner)
            idle = idle + 1 if record.kind == "idle" else 0
            if self.progress:
                self.progress(self, record)
        return MissionResult(
            world=str(getattr(self.world, "name", "world")),
            config=self.cfg.to_dict(),
            tours=self.tours,
            trace=self.trace,
            stop_reason=self.stop_reason,
            wall_s=time.perf_counter() - wall0,
            cpu_s=time.process_time() - cpu0,
            explorable_voxels=self.counter.total,
            initial_explored=initial,
        )

    def tour(self, planner: Callable[[Mission], TourPlan]) -> TourRecord:
        """One iteration of Algorithm 3: construct, plan, execute, check, recharge."""
        from eace_opt.mapping.frontiers import heuristic_frontiers

        index = len(self.tours)
        t0 = time.perf_counter()
        frontiers = heuristic_frontiers(self.map)
        t1 = time.perf_counter()
        self.prm.update(self.map, self.uav_pos, self.ugv_pos, frontiers)
        self.after_prm_update()
        t2 = time.perf_counter()
        # Ground gains are rewards of our UGV-OP only; TERRA needs them in its fallback alone.
        self.update_gains(ugv=self.cfg.method == "ours")
        t3 = time.perf_counter()
        plan = planner(self)
        t4 = time.perf_counter()
        if self._reanchored:
            plan.info["ugv_reanchored"] = True
            self._reanchored = False
        breakdown = {
            "frontiers": t1 - t0,
            "prm": t2 - t1,
            "gain": t3 - t2,
            "plan": t4 - t3,
        }
        comp = t4 - t0
        self.clocks.comp_s += comp
        self._point()
        return self.execute(index, plan, comp, breakdown)

    def after_prm_update(self) -> None:
        """Make sure the release pair exists on the (possibly new) roadmap."""
        if not self.has_ugv:
            if self.depot is None:
                g = self.prm.nearest_ground(self.start_ground)
                a = self.prm.air_above(g, self.map) if g is not None else None
                if a is None:
                    a = self.prm.nearest_air(self.start_air)
                self.depot = (g, a)
            g, a = self.depot
            if a is not None and a not in self.prm.uav_graph:
                a = self.prm.nearest_air(self.start_air)
                self.depot = (g, a)
            self.uav_node = a
            if a is not None:
                self.uav_pos = np.asarray(self.prm.uav_graph.nodes[a]["pos"], float)
            return
        # The update may prune nodes the map now shows blocked: re-anchor the team.
        if self.ugv_node is None or self.ugv_node not in self.prm.ugv_graph:
            if self.ugv_node is not None:
                # Logged in the tour record: the UGV snaps to the nearest remaining node.
                self._reanchored = True
            self.ugv_node = self.prm.nearest_ground(self.ugv_pos)
            self.uav_node = None
        if self.uav_node is not None and (
            self.uav_node not in self.prm.uav_graph
            or self.prm.projection.get(self.uav_node) != self.ugv_node
        ):
            self.uav_node = None
        if self.uav_node is None and self.ugv_node is not None:
            self.uav_node = self.prm.air_above(self.ugv_node, self.map)

    # ------------------------------------------------------------------ execution
    def execute(
        self, index: int, plan: TourPlan, comp_s: float, breakdown: dict[str, float]
    ) -> TourRecord:
        """Run a plan: sense along both walks in time order, check invariants, recharge."""
        cfg = self.cfg
        ug, vg = self.prm.uav_graph, self.prm.ugv_graph
        before = self.explored
        count0 = self.counter.count
        uav_walk = tuple(plan.uav_walk)
        ugv_walk = tuple(plan.ugv_walk)
        uav_len = walk_length(ug, uav_walk) if len(uav_walk) > 1 else 0.0
        ugv_len = walk_length(vg, ugv_walk) if len(ugv_walk) > 1 else 0.0
        t_ugv = ugv_len / cfg.ugv.speed_mps
        t_uav = uav_len / cfg.uav.speed_mps
        ugv_events = walk_events(
            vg, ugv_walk, robot="ugv", speed_mps=cfg.ugv.speed_mps, spacing_m=cfg.sense_spacing_m
        )
        uav_t0 = t_ugv if plan.sequential else 0.0
        uav_events = walk_events(
            ug,
            uav_walk,
            robot="uav",
            speed_mps=cfg.uav.speed_mps,
            spacing_m=cfg.sense_spacing_m,
            t0_s=uav_t0,
        )
        by_robot = {"uav": 0, "ugv": 0}
        for e in merge_events(ugv_events, uav_events):
            by_robot[e.robot] += self._sense(e.robot, e.position, e.yaw)
            self._point(extra_active_s=e.t_s)
        duration = max(t_ugv + t_uav, 0.0) if plan.sequential else max(t_ugv, t_uav)
        checks = self.check_tour(plan, uav_walk, ugv_walk)
        self.clocks.active_s += duration
        charge = cfg.mission.charge_time_s if uav_len > 0 else 0.0
        self.clocks.charge_s += charge
        self._point()
        self._advance(plan, uav_walk, ugv_walk)
        instance_file = self._save_instance(plan, index)
        moved = uav_len > 0 or ugv_len > 0
        kind = plan.kind if moved or self.counter.count > count0 else "idle"
        record = TourRecord(
            index=index,
            kind=kind,
            release=plan.release,
            collect=plan.collect,
            uav_walk=list(uav_walk),
            ugv_walk=list(ugv_walk),
            uav_path=[list(map(float, ug.nodes[u]["pos"])) for u in uav_walk],
            ugv_path=[list(map(float, vg.nodes[u]["pos"])) for u in ugv_walk],
            uav_length_m=uav_len,
            ugv_length_m=ugv_len,
            uav_time_s=t_uav,
            ugv_time_s=t_ugv,
            duration_s=duration,
            charge_s=charge,
            comp_s=comp_s,
            comp_breakdown_s=breakdown,
            planned_uav_gain=float(plan.planned_uav_gain),
            planned_ugv_gain=float(plan.planned_ugv_gain),
            new_voxels=self.counter.count - count0,
            explored_before=before,
            explored_after=self.explored,
            mission_end_s=self.clocks.mission_s,
            checks=checks,
            instance_file=instance_file,
            info=dict(
                plan.info,
                sensing_events=len(ugv_events) + len(uav_events),
                new_voxels_uav=by_robot["uav"],
                new_voxels_ugv=by_robot["ugv"],
                ugv_window_s=_window(ugv_events),
                uav_window_s=_window(uav_events),
            ),
        )
        self.tours.append(record)
        return record

    def _advance(self, plan: TourPlan, uav_walk: tuple, ugv_walk: tuple) -> None:
        """Algorithm 3, lines 10-14: the collect pair becomes the next release pair."""
        if not self.has_ugv:
            return
        if ugv_walk:
            self.ugv_node = ugv_walk[-1]
            self.ugv_pos = np.asarray(self.prm.ugv_graph.nodes[self.ugv_node]["pos"], float)
        if uav_walk and plan.kind == "coupled":
            self.uav_node = uav_walk[-1]
        elif uav_walk and plan.uav_depot is not None:
            self.uav_node = plan.uav_depot[0]
        else:
            self.uav_node = self.prm.air_above(self.ugv_node, self.map)
        if self.uav_node is not None:
            self.uav_pos = np.asarray(self.prm.uav_graph.nodes[self.uav_node]["pos"], float)
        else:
            self.uav_pos = self.ugv_pos + np.array([0.0, 0.0, self._scan_height()])
            self.uav_pos[2] = self._scan_height()

    def _save_instance(self, plan: TourPlan, index: int) -> str | None:
        if self.instance_dir is None or plan.instance is None:
            return None
        from eace_opt.io.coupled_json import write_coupled_json

        self.instance_dir.mkdir(parents=True, exist_ok=True)
        path = self.instance_dir / f"tour-{index:03d}.json"
        write_coupled_json(plan.instance, path, force=True)
        return path.name

    # ------------------------------------------------------------------ invariants
    def check_tour(self, plan: TourPlan, uav_walk: tuple, ugv_walk: tuple) -> list[Check]:
        """The invariants of one tour (see :mod:`eace_opt.exploration.invariants`)."""
        cfg, g = self.cfg, self.geometry
        ug, vg = self.prm.uav_graph, self.prm.ugv_graph
        checks = [
            check_time_budget(
                "uav_flight_time", ug, uav_walk, cfg.uav.speed_mps, cfg.uav.max_flight_time_s
            ),
            check_edges_collision_free("uav_edges_free", self.world, ug, uav_walk, g.uav_half),
        ]
        if ugv_walk:
            checks.append(
                check_edges_collision_free(
                    "ugv_edges_free",
                    self.world,
                    vg,
                    ugv_walk,
                    g.ugv_half,
                    z_offset_m=g.ugv_body_z - g.ground_z,
                )
            )
        if plan.kind == "coupled":
            checks.append(
                check_time_budget(
                    "ugv_rendezvous_time",
                    vg,
                    ugv_walk,
                    cfg.ugv.speed_mps,
                    cfg.uav.max_flight_time_s,
                )
            )
        if plan.instance is not None and plan.result is not None:
            from eace_opt.validation_coupled import validate_coupled

            rep = validate_coupled(plan.instance, plan.result)
            checks.append(
                Check("rendezvous", rep.ok, "valid" if rep.ok else "; ".join(rep.violations))
            )
            same = tuple(plan.result.uav_walk) == tuple(uav_walk) and tuple(
                plan.result.ugv_walk
            ) == tuple(ugv_walk)
            checks.append(Check("executed_as_planned", same, "" if same else "walks differ"))
        if plan.uav_depot is not None and uav_walk:
            air, ground = plan.uav_depot
            proj = self.prm.projection if ground is not None else {air: None}
            checks.append(check_closed_tour("rendezvous", uav_walk, air, ground, proj))
        if uav_walk and self.has_ugv and ugv_walk:
            below = ugv_walk[-1] if plan.sequential else ugv_walk[0]
            ok = self.prm.projection.get(uav_walk[0]) == below
            checks.append(Check("takeoff_from_ugv", ok, "" if ok else "UAV not above the UGV"))
        return checks


def _window(events: list) -> list[float] | None:
    """First and last time a robot sensed in a tour (None when it did not)."""
    return [events[0].t_s, events[-1].t_s] if events else None


def run_mission(
    world: Any,
    config: MissionConfig,
    *,
    instance_dir: str | Path | None = None,
    progress: ProgressFn | None = None,
) -> MissionResult:
    """Run one mission of ``config.method`` on ``world`` and return its result."""
    return Mission(world, config, instance_dir=instance_dir, progress=progress).run()
