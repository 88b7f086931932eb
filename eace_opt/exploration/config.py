"""Settings of one exploration mission: method, solver, robots, stop criteria, execution."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from eace_opt.coupled.instance import CHARGING, SEPARATION_MARGIN_M, TAKEOFF_INTERVAL_S
from eace_opt.coupled.registry import COUPLINGS
from eace_opt.coupled.value import LOOKAHEAD_M
from eace_opt.exploration.gaze import GAZES
from eace_opt.robots import MissionParams, Scenario, UAVParams, UGVParams

__all__ = ["METHODS", "REWARDS", "TEAM_AIR_FAILURES", "MissionConfig"]

METHODS = ("ours", "terra", "uav-only")
"""Our coupled method (Algorithm 3), the TERRA adaptation and the UAV-only ablation."""

TEAM_AIR_FAILURES = 3
"""Factor on N_max^uav (the UAV layer's sampling-failure limit) for a team of k >= 2 UAVs:
with 3 the team's t_exp^95 in Env 1 and Env 2 dropped by 6-17 % on seeds 0-4 (the seeds it
was chosen on) with planning under 2 s per tour for k = 3; 4 gained little more and cost over
2 s per tour in Env 1. One UAV keeps the paper's limit."""

REWARDS = ("sum", "coverage")
"""Route rewards of our method: the paper's sum of node gains, or the union of the nodes'
coverage sets over both robots (:mod:`eace_opt.exploration.coverage_plan`)."""


@dataclass(frozen=True)
class MissionConfig:
    """Everything that decides a mission besides the world.

    Parameters
    ----------
    method
        ``"ours"``, ``"terra"`` or ``"uav-only"``.
    seed
        Seeds the roadmap sampling and every solver call (through one generator).
    solver, coupling, solver_time_limit, solver_options
        OP solver (registry name), coupling of the two OPs (``utility`` = Algorithm 2, the
        default; ``value``, ``joint``, ``exhaustive``: see :mod:`eace_opt.coupled.registry`),
        seconds per planning call (None: solver default) and extra options.
    coupling_time_limit
        Seconds per tour for the exact couplings (``joint``, ``exhaustive``); the others use
        ``solver_time_limit``.
    lookahead, lookahead_m
        ``coupling="value"`` only: weight of the collect pair's next-tour potential in its
        score (0: none, the plain value coupling) and its decay length in metres
        (:mod:`eace_opt.coupled.value`).
    uav_gaze
        Our method's UAV camera yaw between nodes: ``"heading"`` (along the direction of
        travel, the paper's) or ``"gain"`` (towards the most unknown voxels, turning at
        ``scan_yaw_rate_dps``; :mod:`eace_opt.exploration.gaze`).
    rewards
        ``"sum"`` (the paper's, default) or ``"coverage"`` (union of coverage sets, with
        Algorithm 2's collect choice, so only with ``coupling="utility"``); the baselines
        ignore it.
    uav, ugv, mission
        Table I parameters and the stop criterion (95 % or 30 min of mission time).
    num_candidates
        GetCandidates keeps the top-k air nodes by gain (with a projection, gain > 0).
    sense_spacing_m
        Distance between sensor readings along an edge.
    initial_scan_yaws
        Yaws of the initial 360° UAV scan at take-off (V⁰_mapped).
    scan_yaw_rate_dps
        Yaw rate of that scan: 30 °/s, a cautious rate for a small quadrotor turning in
        place, so the turn takes 12 s (plus the climb and descent at the UAV's speed).
    max_tours, max_idle_tours
        Safety stops: a hard tour limit, and consecutive tours in which neither robot moved.
    uavs, charging
        Our method only (the baselines keep one UAV): UAVs carried by the UGV (default 1,
        the paper's team) and their
        charging model between tours, ``"sequential"`` (one pad, k·τ_c) or ``"parallel"``
        (k pads, τ_c); see :mod:`eace_opt.coupled.schedule` for how they are kept apart.
    """

    method: str = "ours"
    seed: int = 0
    solver: str = "grasp"
    coupling: str = "utility"
    solver_time_limit: float | None = None
    coupling_time_limit: float = 2.0
    lookahead: float = 0.0
    lookahead_m: float = LOOKAHEAD_M
    uav_gaze: str = "heading"
    rewards: str = "sum"
    solver_options: Mapping[str, Any] = field(default_factory=dict)
    grasp_iterations: int = 30
    uav: UAVParams = field(default_factory=UAVParams)
    ugv: UGVParams = field(default_factory=UGVParams)
    mission: MissionParams = field(default_factory=MissionParams)
    num_candidates: int = 30
    sense_spacing_m: float = 0.5
    initial_scan_yaws: int = 8
    scan_yaw_rate_dps: float = 30.0
    max_tours: int = 400
    max_idle_tours: int = 3
    uavs: int = 1
    charging: str = "sequential"

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.coupling not in COUPLINGS:
            raise ValueError(
                f"coupling must be one of {', '.join(COUPLINGS)}, got {self.coupling!r}"
            )
        if self.uav_gaze not in GAZES:
            raise ValueError(f"uav_gaze must be one of {', '.join(GAZES)}, got {self.uav_gaze!r}")
        if self.rewards not in REWARDS:
            raise ValueError(f"rewards must be one of {', '.join(REWARDS)}, got {self.rewards!r}")
        if self.rewards == "coverage" and self.coupling != "utility":
            raise ValueError("rewards='coverage' needs coupling 'utility' (Algorithm 2's collect)")
        if not (0 <= self.lookahead < float("inf")) or not self.lookahead_m > 0:
            raise ValueError(
                f"need lookahead >= 0 and lookahead_m > 0, got {self.lookahead} and "
                f"{self.lookahead_m}"
            )
        if self.lookahead > 0 and self.coupling != "value":
            raise ValueError("lookahead needs coupling 'value'")
        if not self.coupling_time_limit > 0:
            raise ValueError(f"coupling_time_limit must be > 0, got {self.coupling_time_limit}")
        if self.num_candidates < 1:
            raise ValueError(f"num_candidates must be >= 1, got {self.num_candidates}")
        if self.sense_spacing_m <= 0:
            raise ValueError(f"sense_spacing_m must be > 0, got {self.sense_spacing_m}")
        if self.initial_scan_yaws < 1:
            raise ValueError(f"initial_scan_yaws must be >= 1, got {self.initial_scan_yaws}")
        if not self.scan_yaw_rate_dps > 0:
            raise ValueError(f"scan_yaw_rate_dps must be > 0, got {self.scan_yaw_rate_dps}")
        if self.grasp_iterations < 1:
            raise ValueError(f"grasp_iterations must be >= 1, got {self.grasp_iterations}")
        if self.max_tours < 1 or self.max_idle_tours < 1:
            raise ValueError("max_tours and max_idle_tours must be >= 1")
        if isinstance(self.uavs, bool) or not isinstance(self.uavs, int) or self.uavs < 1:
            raise ValueError(f"uavs must be an integer >= 1, got {self.uavs!r}")
        if self.charging not in CHARGING:
            raise ValueError(f"charging must be one of {', '.join(CHARGING)}")
        if self.uavs > 1 and self.method == "ours" and self.rewards != "sum":
            raise ValueError("several UAVs need rewards 'sum'")
        object.__setattr__(self, "solver_options", dict(self.solver_options))

    @property
    def team_uavs(self) -> int:
        """UAVs this mission flies: ``uavs`` for our method, 1 for the baselines."""
        return self.uavs if self.method == "ours" else 1

    def team_params(self) -> dict[str, Any]:
        """The coupled instance's team fields: k, the charging model, the separation (the
        body, 2·``body_half_m``, plus the margin) and a take-off interval in which the first
        UAV flies 1.25 separations (at least the default interval)."""
        sep = 2 * self.uav.body_half_m + SEPARATION_MARGIN_M
        interval = max(TAKEOFF_INTERVAL_S, 1.25 * sep / self.uav.speed_mps)
        return {
            "uavs": self.team_uavs,
            "charging": self.charging,
            "separation_m": sep,
            "takeoff_interval_s": interval,
        }

    def roadmap_mission(self) -> MissionParams:
        """The mission parameters the roadmap samples with: ``mission`` itself for one UAV;
        for a team the UAV layer's failure limit N_max^uav times :data:`TEAM_AIR_FAILURES`,
        so the air layer holds enough rewarded nodes in the known free space a tour reaches
        for several routes (with the paper's limit one UAV already collects nearly all)."""
        if self.team_uavs == 1:
            return self.mission
        failures = TEAM_AIR_FAILURES * self.mission.max_failures_uav
        return replace(self.mission, max_failures_uav=failures)

    @property
    def charge_cycle_s(self) -> float:
        """Charging time after a tour in which the UAVs flew: τ_c, or k·τ_c on one pad."""
        factor = self.team_uavs if self.charging == "sequential" else 1
        return float(factor * self.mission.charge_time_s)

    def with_scenario(self, scenario: Scenario) -> MissionConfig:
        """A copy with a scenario's robot and mission parameters; the mission-time limit
        stays this configuration's (the command line sets it)."""
        mission = replace(scenario.mission, max_mission_time_s=self.mission.max_mission_time_s)
        return replace(self, uav=scenario.uav, ugv=scenario.ugv, mission=mission)

    def op_options(self) -> dict[str, Any]:
        """Options handed to every OP solve of the mission."""
        opts = dict(self.solver_options)
        if self.solver == "grasp" and self.solver_time_limit is None:
            opts.setdefault("iterations", self.grasp_iterations)
        return opts

    def replace(self, **changes: Any) -> MissionConfig:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (robot parameters flattened per robot)."""
        return {
            "method": self.method,
            "seed": self.seed,
            "solver": self.solver,
            "coupling": self.coupling,
            "solver_time_limit": self.solver_time_limit,
            "coupling_time_limit": self.coupling_time_limit,
            "lookahead": self.lookahead,
            "lookahead_m": self.lookahead_m,
            "uav_gaze": self.uav_gaze,
            "rewards": self.rewards,
            "solver_options": dict(self.solver_options),
            "grasp_iterations": self.grasp_iterations,
            "uav": asdict(self.uav),
            "ugv": asdict(self.ugv),
            "mission": asdict(self.mission),
            "num_candidates": self.num_candidates,
            "sense_spacing_m": self.sense_spacing_m,
            "initial_scan_yaws": self.initial_scan_yaws,
            "scan_yaw_rate_dps": self.scan_yaw_rate_dps,
            "max_tours": self.max_tours,
            "max_idle_tours": self.max_idle_tours,
            **({"uavs": self.uavs, "charging": self.charging} if self.team_uavs > 1 else {}),
        }
