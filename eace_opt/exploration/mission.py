"""The exploration mission loop (paper Algorithm 3), shared by our method and both baselines.

One :class:`Mission` owns the map, the sensors, the dual-layer roadmap, the gains, the clocks
and the coverage trace. Each iteration:

1. construction: heuristic frontiers, Algorithm 1 (``DualLayerPRM.update``), gain update;
2. planning: the method's planner (:mod:`eace_opt.exploration.planners`) returns a
   :class:`~eace_opt.exploration.records.TourPlan` (for our method: GetCandidates and
   Algorithm 2 through ``solve_coupled``);
3. execution: both robots follow their walks at the Table I speeds, sensing at every node and
   every ~0.5 m (:mod:`eace_opt.exploration.execution`), the map is updated reading by reading;
4. the execution model writes the tour's trajectory log (:func:`~.execution.tour_log`),
   which :mod:`eace_opt.exploration.invariants` checks against the ground truth; the UAV
   recharges (τ_c) when it flew; the collect pair becomes the next release pair (aerial
   projection of the UGV node when the UAV did not fly).

Clocks: computation time is the process CPU time of steps 1-2 (``time.process_time``, so
machine load does not move it; the wall time is recorded beside it). The initial scan costs
its duration: the climb from the carrier to the scan height and back at the UAV's speed and
a 360° turn at ``MissionConfig.scan_yaw_rate_dps``. The mission stops at the target explored
fraction (95 %), when neither robot can move any more (``max_idle_tours`` consecutive idle
tours), at ``max_tours``, or at the mission-time limit (30 min), which also cuts a tour short:
nothing is sensed or counted after it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Hashable
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from eace_opt.exploration.baselines import plan_terra, plan_uav_only
from eace_opt.exploration.config import MissionConfig
from eace_opt.exploration.context import PlanningContext
from eace_opt.exploration.counters import ExploredCounter, map_grid
from eace_opt.exploration.execution import (
    Carrier,
    SensingEvent,
    TourMotion,
    approach_time,
    team_flights,
    tour_log,
    tour_motion,
)
from eace_opt.exploration.gains import GainState, refresh_gains, refresh_ground_gains
from eace_opt.exploration.gaze import choose_yaw, turn_limit
from eace_opt.exploration.invariants import Check, Limits, check_tour_log
from eace_opt.exploration.metrics import Clocks, TracePoint
from eace_opt.exploration.plan import TourPlan
from eace_opt.exploration.plan_checks import plan_checks
from eace_opt.exploration.planners import plan_ours, resolve_solver
from eace_opt.exploration.records import MissionResult, TourRecord
from eace_opt.exploration.trajectory import Event, TourLog, Track
from eace_opt.instance import OPInstance
from eace_opt.io.coupled_json import write_coupled_json
from eace_opt.jsonable import to_jsonable
from eace_opt.mapping.frontiers import heuristic_frontiers
from eace_opt.mapping.gain import GainModel
from eace_opt.mapping.sensors import Sensors
from eace_opt.pair import Pair
from eace_opt.roadmap.geometry import RobotGeometry
from eace_opt.roadmap.prm import DualLayerPRM
from eace_opt.roadmap.rendezvous import clear_rendezvous_volume
from eace_opt.solvers.registry import solve

__all__ = ["PLANNERS", "ExploredCounter", "Mission", "map_grid", "run_mission"]

ProgressFn = Callable[["Mission", TourRecord | None], None]
Planner = Callable[[PlanningContext], TourPlan]

PLANNERS: dict[str, Planner] = {
    "ours": plan_ours,
    "terra": plan_terra,
    "uav-only": plan_uav_only,
}
"""Method name -> per-tour planner."""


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
        self.world = world
        self._triangles = getattr(world, "collision_triangles", None)
        self.cfg = config
        self.rng = np.random.default_rng(config.seed)
        self.map = world.new_map()
        self.sensors = Sensors(world, config.uav, config.ugv)
        self.gain_model = GainModel(config.uav, config.ugv)
        self.prm = DualLayerPRM(
            uav=config.uav, ugv=config.ugv, mission=config.roadmap_mission(), seed=config.seed
        )
        self.geometry = RobotGeometry.from_params(
            config.uav, config.ugv, float(self.map.resolution)
        )
        self.counter = ExploredCounter(
            world.explorable_for(config.uav, config.ugv), map_grid(self.map)
        )
        self.clocks = Clocks()
        self.limits = Limits.from_params(
            config.uav, config.ugv, self.prm.params.projection_radius_m
        )
        self.prologue: TourLog | None = None
        self.prologue_checks: list[Check] = []
        self.trace: list[TracePoint] = []
        self.tours: list[TourRecord] = []
        self.instance_dir = Path(instance_dir) if instance_dir is not None else None
        self.progress = progress
        self._changed: list[np.ndarray] = []
        self._reanchored = False
        self._ugv_moved = False
        rewards = config.rewards if config.method == "ours" else "sum"
        self.gains = GainState.from_model(self.gain_model, rewards)
        sx, sy = (float(v) for v in world.start_xy)
        self.start_ground = np.array([sx, sy, self.geometry.ground_z])
        self.start_air = np.array([sx, sy, self._scan_height()])
        if not self.has_ugv:
            # The static charger and the take-off point above it: a rendezvous pair.
            self.prm.add_anchor(self.start_air)
        # Team state: the release pair of the next tour (None until the roadmap exists).
        self.ugv_node: Hashable | None = None
        self.uav_node: Hashable | None = None
        self.ugv_pos = self.start_ground.copy()
        self.uav_pos = self.start_air.copy()
        # UAV-only keeps its static charger here.
        self.depot: Pair | None = None
        self.stop_reason = ""
        self._warm_up_solver()
        # The gain model compiles each sensor into a visibility tree once; do it now.
        self.gain_model.tree("camera", float(self.map.resolution))
        if self.has_ugv:
            self.gain_model.tree("lidar", float(self.map.resolution))

    def _warm_up_solver(self) -> None:
        """Solve two tiny roadmap OPs (closed and open) before the clocks start, so one-time
        costs (JIT compilation, caches) stay out of the measured computation time."""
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

    @property
    def world_name(self) -> str:
        """Name of the world (``"world"`` when it has none)."""
        return str(getattr(self.world, "name", "world"))

    @property
    def tour_index(self) -> int:
        """Index of the next tour (the number of tours run so far)."""
        return len(self.tours)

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
        refresh_gains(self.gains, self.prm, self.map, changed, ugv=ugv, track_ugv=self.has_ugv)

    def refresh_ground_gains(self) -> None:
        """Bring the ground layer's gains up to date (TERRA's fallback reads them)."""
        refresh_ground_gains(self.gains, self.prm, self.map)

    def candidates(self) -> tuple[Hashable, ...]:
        """GetCandidates: the top-k air nodes by gain with positive gain and a projection."""
        g = self.prm.uav_graph
        proj = self.prm.projection
        cands = [a for a in g.nodes if a in proj and g.nodes[a].get("reward", 0.0) > 0]
        cands.sort(key=lambda a: (-g.nodes[a]["reward"], a))
        return tuple(cands[: self.cfg.num_candidates])

    # ------------------------------------------------------------------ mission
    def initial_scan(self) -> None:
        """V⁰_mapped: the UAV takes off at the start, climbs to the scan height, turns 360°
        sensing at ``initial_scan_yaws`` yaws and lands back; the UGV scans once.

        The scan's duration (climb and descent at the UAV's speed, the turn at
        ``scan_yaw_rate_dps``) is active time; its trajectory is the mission's first log.
        """
        n = self.cfg.initial_scan_yaws
        climb = abs(self.start_air[2] - self.geometry.land_z) / self.cfg.uav.speed_mps
        turn = 360.0 / self.cfg.scan_yaw_rate_dps
        if self.has_ugv:
            self._sense("ugv", self.start_ground)
        for k in range(n):
            self._sense("uav", self.start_air, 2 * math.pi * k / n)
            self._point(extra_active_s=climb + turn * k / n)
        # The space the team stands and takes off in is free, though no sensor saw it.
        self._changed.append(clear_rendezvous_volume(self.map, self.geometry, self.start_air))
        self.counter.update(map_grid(self.map), self._changed[-1])
        self.prologue = self._scan_log(climb, turn)
        self.clocks.active_s += 2 * climb + turn
        self.prologue_checks = check_tour_log(
            self.prologue, self.world.boxes, self.limits, triangles=self._triangles
        )
        self._point()

    def _scan_log(self, climb_s: float, turn_s: float) -> TourLog:
        """The initial scan's trajectory: docked, climb, hover while turning, descent."""
        low = (float(self.start_air[0]), float(self.start_air[1]), self.geometry.land_z)
        high = tuple(float(v) for v in self.start_air)
        t1, t2, t3 = climb_s, climb_s + turn_s, 2 * climb_s + turn_s
        path = [(0.0, low), (0.0, low), (t1, high), (t2, high), (t3, low), (t3, low)]
        modes = ["docked", "air", "air", "air", "air", "docked"]
        uav = Track.of([(t, p, m) for (t, p), m in zip(path, modes, strict=True)])
        carrier = self._carrier()
        ugv = None
        if carrier.charger_xyz is None:
            g = tuple(float(v) for v in self.start_ground)
            ugv = Track.of([(0.0, g, "ground"), (t3, g, "ground")])
        events = [Event("takeoff", 0.0, low), Event("landing", t3, low)]
        kind = "ugv" if carrier.charger_xyz is None else "charger"
        return TourLog(-1, 0.0, t3, uav, ugv, events, kind, carrier.charger_xyz)

    def _carrier(self) -> Carrier:
        """The UGV, or (UAV-only) the static charger at the start."""
        if self.has_ugv:
            return Carrier(self.geometry.land_z)
        x, y, z = (float(v) for v in self.start_ground)
        return Carrier(self.geometry.land_z, (x, y, z))

    def _stop_reason(self, idle: int) -> str:
        """Why the mission stops now ("" while it goes on)."""
        if self.explored >= self.cfg.mission.target_explored - 1e-12:
            return "target"
        cut = self.tours and self.tours[-1].trajectory and self.tours[-1].trajectory.truncated
        if cut or self.clocks.mission_s >= self.cfg.mission.max_mission_time_s:
            return "time limit"
        if len(self.tours) >= self.cfg.max_tours:
            return "max tours"
        if idle >= self.cfg.max_idle_tours:
            return "stalled"
        return ""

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
        while not (reason := self._stop_reason(idle)):
            record = self.tour(planner)
            idle = idle + 1 if record.kind == "idle" else 0
            if self.progress:
                self.progress(self, record)
        self.stop_reason = reason
        return MissionResult(
            world=self.world_name,
            config=self.cfg.to_dict(),
            tours=self.tours,
            trace=self.trace,
            stop_reason=self.stop_reason,
            wall_s=time.perf_counter() - wall0,
            cpu_s=time.process_time() - cpu0,
            explorable_voxels=self.counter.total,
            initial_explored=initial,
            prologue=self.prologue,
            prologue_checks=self.prologue_checks,
            comp_wall_s=self.clocks.comp_wall_s,
        )

    def tour(self, planner: Planner) -> TourRecord:
        """One iteration of Algorithm 3: construct, plan, execute, check, recharge.

        The computation time charged to the mission is the process CPU time of construction
        and planning; the wall time is recorded beside it (``comp_wall_s``).
        """
        index = len(self.tours)
        w0, c0 = time.perf_counter(), time.process_time()
        frontiers = heuristic_frontiers(self.map)
        c1 = time.process_time()
        self.prm.update(self.map, self.uav_pos, self.ugv_pos, frontiers)
        self.after_prm_update()
        c2 = time.process_time()
        # Ground gains are rewards of our UGV-OP only; TERRA needs them in its fallback alone.
        self.update_gains(ugv=self.cfg.method == "ours")
        c3 = time.process_time()
        plan = planner(self)
        c4, w4 = time.process_time(), time.perf_counter()
        if self._reanchored:
            plan.info["ugv_reanchored"] = True
            self._reanchored = False
        breakdown = {"frontiers": c1 - c0, "prm": c2 - c1, "gain": c3 - c2, "plan": c4 - c3}
        comp = c4 - c0
        self.clocks.comp_s += comp
        self.clocks.comp_wall_s += w4 - w0
        plan.info["comp_wall_s"] = w4 - w0
        self._point()
        return self.execute(index, plan, comp, breakdown)

    def _place_charger(self) -> None:
        """UAV-only: keep the static charger (and the UAV on it) on the current roadmap."""
        g: Hashable | None
        a: Hashable | None
        if self.depot is None:
            g = self.prm.nearest_ground(self.start_ground)
            a = self._air_over_start()
            if a is None and g is not None:
                a = self.prm.air_above(g, self.map)
            self.depot = Pair(g, a)
        g, a = self.depot
        if a is None or a not in self.prm.uav_graph:
            # Farther than the projection radius the take-off check reports it.
            a = self._air_over_start() or self.prm.nearest_air(self.start_air)
            self.depot = Pair(g, a)
        self.uav_node = a
        if a is not None:
            self.uav_pos = np.asarray(self.prm.uav_graph.nodes[a]["pos"], float)

    def _air_over_start(self) -> Hashable | None:
        """UAV-only: the air node nearest to the charger's take-off point whose horizontal
        distance to the charger is within the projection radius (None when there is none)."""
        g = self.prm.uav_graph
        if g.number_of_nodes() == 0:
            return None
        ids = list(g.nodes)
        pos = np.array([g.nodes[a]["pos"] for a in ids], dtype=float)
        flat = np.hypot(*(pos[:, :2] - self.start_air[:2]).T)
        ok = np.flatnonzero(flat <= self.limits.projection_radius_m)
        if ok.size == 0:
            return None
        dist = np.linalg.norm(pos[ok] - self.start_air, axis=1)
        return ids[int(ok[np.argmin(dist)])]

    def _release_ground(self, pos: np.ndarray) -> Hashable | None:
        """The ground node the team snaps to near ``pos`` (the UGV drives there straight,
        before its tour's walk): the nearest one that is no dead end and whose approach
        touches no mapped obstacle, else the nearest one.

        A dead end has no ground edge and no air node above it with a UAV edge: a node
        sampled inside the team's cleared take-off volume, ringed by floor and air no sensor
        sees from there (below the LiDAR's and the camera's fields of view). The approach
        crosses space the map may not know yet, but never a voxel it knows occupied."""
        g = self.prm.ugv_graph
        if g.number_of_nodes() == 0:
            return None
        ids = list(g.nodes)
        xyz = np.array([g.nodes[u]["pos"] for u in ids], dtype=float)
        order = np.argsort(np.linalg.norm(xyz - np.asarray(pos, float), axis=1), kind="stable")
        for k in order:
            u = ids[int(k)]
            if self._approach_hits(pos, xyz[int(k)]) or self._dead_end(u):
                continue
            return u
        return ids[int(order[0])]

    def _dead_end(self, ground: Hashable) -> bool:
        """Neither robot could leave ``ground``: no ground edge, no air node above with a UAV
        edge."""
        if self.prm.ugv_graph.degree(ground) > 0:
            return False
        air = self.prm.air_above(ground, self.map)
        return air is None or self.prm.uav_graph.degree(air) == 0

    def _approach_hits(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the UGV's body driven straight from ``a`` to ``b`` touches a voxel the map
        knows occupied."""
        body_a, body_b = np.array(a, dtype=float), np.array(b, dtype=float)
        body_a[2] = body_b[2] = self.geometry.ugv_body_z
        free = self.map.segments_are_free(
            body_a[None], body_b[None], np.asarray(self.geometry.ugv_half), unknown_free=True
        )
        return not bool(np.asarray(free).reshape(-1)[0])

    def after_prm_update(self) -> None:
        """Make sure the release pair exists on the (possibly new) roadmap."""
        if not self.has_ugv:
            self._place_charger()
            return
        # The update may prune nodes the map now shows blocked: re-anchor the team.
        if self.ugv_node is None or self.ugv_node not in self.prm.ugv_graph:
            if self.ugv_node is not None:
                # Logged in the tour record: the UGV snaps to the nearest remaining node.
                self._reanchored = True
            self.ugv_node = self._release_ground(self.ugv_pos)
            self.uav_node = None
        if self.uav_node is not None and (
            self.uav_node not in self.prm.uav_graph
            or self.prm.ground_of(self.uav_node) != self.ugv_node
        ):
            self.uav_node = None
        if self.uav_node is None and self.ugv_node is not None:
            self.uav_node = self.prm.air_above(self.ugv_node, self.map)

    # ------------------------------------------------------------------ execution
    def execute(
        self, index: int, plan: TourPlan, comp_s: float, breakdown: dict[str, float]
    ) -> TourRecord:
        """Run a plan: sense along both walks in time order up to the mission-time limit,
        log and check the trajectory, recharge."""
        cfg = self.cfg
        before = self.explored
        count0 = self.counter.count
        motion = tour_motion(
            self.prm.uav_graph,
            self.prm.ugv_graph,
            plan.uav_walk,
            plan.ugv_walk,
            uav_speed_mps=cfg.uav.speed_mps,
            ugv_speed_mps=cfg.ugv.speed_mps,
            spacing_m=cfg.sense_spacing_m,
            sequential=plan.sequential,
            flights=team_flights(
                self.prm.uav_graph, plan.uav_walks, plan.takeoff_s, plan.dwell_s, cfg.uav.speed_mps
            )
            if plan.uav_walks
            else (),
        )
        start = self.clocks.mission_s
        cutoff = max(cfg.mission.max_mission_time_s, start)
        budget = cutoff - start
        approach = 0.0
        if self.has_ugv:
            approach = approach_time(
                self.prm.ugv_graph, motion.ugv_walk, self.ugv_pos, cfg.ugv.speed_mps
            )
        log = tour_log(
            self.prm.uav_graph,
            self.prm.ugv_graph,
            motion,
            index=index,
            start_s=start,
            ugv_xyz=self.ugv_pos,
            ugv_speed_mps=cfg.ugv.speed_mps,
            carrier=self._carrier(),
            sequential=plan.sequential,
            spacing_m=float(self.map.resolution),
            stop_s=cutoff,
        )
        by_robot = {"uav": 0, "ugv": 0}
        # after a tour in which the UGV stayed, look ahead: that maps the floor it needs
        gaze = cfg.uav_gaze == "gain" and cfg.method == "ours" and self._ugv_moved
        last_yaw, last_t, gaze_cpu = 0.0, 0.0, 0.0
        yaws: dict[int, tuple[float, float]] = {}  # per UAV of a team: last yaw and time
        for e in motion.events():
            if approach + e.t_s > budget + 1e-9:
                break
            yaw = e.yaw
            if e.robot == "uav" and motion.flights:
                last_yaw, last_t = yaws.get(e.unit, (0.0, 0.0))
            if gaze and e.robot == "uav":
                c0 = time.process_time()
                # at a node the UAV turns freely, as in the paper's timing
                limit = (
                    math.pi
                    if e.node is not None
                    else turn_limit(e.t_s - last_t, cfg.scan_yaw_rate_dps)
                )
                yaw = choose_yaw(self.gain_model, self.map, e.position, last_yaw, limit, e.yaw)
                spent = time.process_time() - c0
                gaze_cpu += spent
                self.clocks.comp_s += spent
            if e.robot == "uav":
                last_yaw, last_t = yaw, e.t_s
                yaws[e.unit] = (yaw, e.t_s)
            by_robot[e.robot] += self._sense(e.robot, e.position, yaw)
            self._point(extra_active_s=approach + e.t_s)
        if gaze:
            breakdown["gaze"] = gaze_cpu
        self._ugv_moved = motion.ugv_length_m > 0
        previous = self.tours[-1].trajectory if self.tours else self.prologue
        checks = check_tour_log(
            log,
            self.world.boxes,
            self.limits,
            previous,
            triangles=self._triangles,
            separation_m=self._separation_m,
        )
        checks += plan_checks(plan)
        self.clocks.active_s += min(approach + motion.duration_s, budget)
        flew = motion.uav_length_m > 0 and not log.truncated
        charge = cfg.charge_cycle_s if flew else 0.0
        self.clocks.charge_s += charge
        self._point()
        self._advance(plan, motion.uav_walk, motion.ugv_walk)
        record = self._record(
            index,
            plan,
            motion,
            checks=checks,
            charge_s=charge,
            comp_s=comp_s,
            breakdown=breakdown,
            explored_before=before,
            new_voxels=self.counter.count - count0,
            by_robot=by_robot,
        )
        record.trajectory = log
        if log.truncated and log.end_s <= log.start_s + 1e-9:
            record.kind = "cut-off"
        self.tours.append(record)
        return record

    def _record(
        self,
        index: int,
        plan: TourPlan,
        motion: TourMotion,
        *,
        checks: list[Check],
        charge_s: float,
        comp_s: float,
        breakdown: dict[str, float],
        explored_before: float,
        new_voxels: int,
        by_robot: dict[str, int],
    ) -> TourRecord:
        """The log line of an executed tour (a tour that moved nothing and mapped nothing is
        recorded as ``idle``)."""
        ug, vg = self.prm.uav_graph, self.prm.ugv_graph
        return TourRecord(
            index=index,
            kind=plan.kind if motion.moved or new_voxels > 0 else "idle",
            release=plan.release,
            collect=plan.collect,
            uav_walk=list(motion.uav_walk),
            ugv_walk=list(motion.ugv_walk),
            uav_path=[list(map(float, ug.nodes[u]["pos"])) for u in motion.uav_walk],
            ugv_path=[list(map(float, vg.nodes[u]["pos"])) for u in motion.ugv_walk],
            uav_length_m=motion.uav_length_m,
            ugv_length_m=motion.ugv_length_m,
            uav_time_s=motion.uav_time_s,
            ugv_time_s=motion.ugv_time_s,
            duration_s=motion.duration_s,
            charge_s=charge_s,
            comp_s=comp_s,
            comp_breakdown_s=breakdown,
            planned_uav_gain=float(plan.planned_uav_gain),
            planned_ugv_gain=float(plan.planned_ugv_gain),
            new_voxels=new_voxels,
            explored_before=explored_before,
            explored_after=self.explored,
            mission_end_s=self.clocks.mission_s,
            checks=checks,
            instance_file=self._save_instance(plan, index),
            info=dict(
                plan.info,
                sensing_events=len(motion.ugv_events) + len(motion.uav_events),
                new_voxels_uav=by_robot["uav"],
                new_voxels_ugv=by_robot["ugv"],
                ugv_window_s=_window(motion.ugv_events),
                uav_window_s=_window(motion.uav_events),
                **_team_info(motion, ug),
            ),
        )

    @property
    def _separation_m(self) -> float | None:
        """The UAV-UAV separation the trajectory checks demand (None with one UAV)."""
        if self.cfg.team_uavs == 1:
            return None
        return float(self.cfg.team_params()["separation_m"])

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
            self.uav_node = plan.uav_depot.air
        elif self.ugv_node is not None:
            self.uav_node = self.prm.air_above(self.ugv_node, self.map)
        else:
            self.uav_node = None
        if self.uav_node is not None:
            self.uav_pos = np.asarray(self.prm.uav_graph.nodes[self.uav_node]["pos"], float)
        else:
            self.uav_pos = self.ugv_pos + np.array([0.0, 0.0, self._scan_height()])
            self.uav_pos[2] = self._scan_height()

    def _save_instance(self, plan: TourPlan, index: int) -> str | None:
        if self.instance_dir is None or plan.instance is None:
            return None
        self.instance_dir.mkdir(parents=True, exist_ok=True)
        path = self.instance_dir / f"tour-{index:03d}.json"
        write_coupled_json(plan.instance, path, force=True)
        return path.name


def _window(events: list[SensingEvent]) -> list[float] | None:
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


def _team_info(motion: TourMotion, uav_graph: nx.Graph) -> dict[str, Any]:
    """A team tour's walks, their node positions and times for the tour record (nothing
    for one UAV)."""
    if not motion.flights:
        return {}
    return {
        "uav_walks": [[to_jsonable(u) for u in f.walk] for f in motion.flights],
        "uav_paths": [
            [[float(c) for c in uav_graph.nodes[u]["pos"]] for u in f.walk] for f in motion.flights
        ],
        "takeoff_s": [f.takeoff_s for f in motion.flights],
        "landing_s": [f.landing_s for f in motion.flights],
        "uavs_flying": sum(1 for f in motion.flights if f.walk),
    }
