"""What a tour leaves behind (the planner's :class:`TourPlan` lives in :mod:`.plan`).

A :class:`TourRecord` is one line of the per-tour log: both walks with their node positions,
lengths and times, planned gains, voxels mapped, the clocks spent, the trajectory log of the
executed motion and every check on it. :class:`MissionResult` gathers the records, the
initial scan's log, the coverage trace and the stop reason, and counts checks and violations
(per scope: ``trajectory`` for the executed motion against the ground truth, ``plan`` for
the planner's own claims).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from eace_opt.exploration.invariants import Check
from eace_opt.exploration.metrics import RunMetrics, TracePoint, run_metrics
from eace_opt.exploration.plan import TourPlan
from eace_opt.exploration.trajectory import TourLog

__all__ = ["MissionResult", "TourPlan", "TourRecord"]


@dataclass
class TourRecord:
    """Everything logged about one executed tour (JSON-ready through :meth:`to_dict`)."""

    index: int
    kind: str
    release: tuple | None
    collect: tuple | None
    uav_walk: list
    ugv_walk: list
    uav_path: list[list[float]]
    ugv_path: list[list[float]]
    uav_length_m: float
    ugv_length_m: float
    uav_time_s: float
    ugv_time_s: float
    duration_s: float
    charge_s: float
    comp_s: float
    comp_breakdown_s: dict[str, float]
    planned_uav_gain: float
    planned_ugv_gain: float
    new_voxels: int
    explored_before: float
    explored_after: float
    mission_end_s: float
    checks: list[Check]
    instance_file: str | None = None
    info: dict[str, Any] = field(default_factory=dict)
    trajectory: TourLog | None = None

    @property
    def violations(self) -> list[Check]:
        """The failed checks of this tour."""
        return [c for c in self.checks if not c.ok]

    @property
    def uav_flew(self) -> bool:
        """True when the UAV left the UGV (or the charger) in this tour."""
        return self.uav_length_m > 0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "index": self.index,
            "kind": self.kind,
            "release": _j(self.release),
            "collect": _j(self.collect),
            "uav_walk": _j(self.uav_walk),
            "ugv_walk": _j(self.ugv_walk),
            "uav_path": self.uav_path,
            "ugv_path": self.ugv_path,
            "uav_length_m": self.uav_length_m,
            "ugv_length_m": self.ugv_length_m,
            "uav_time_s": self.uav_time_s,
            "ugv_time_s": self.ugv_time_s,
            "duration_s": self.duration_s,
            "charge_s": self.charge_s,
            "comp_s": self.comp_s,
            "comp_breakdown_s": self.comp_breakdown_s,
            "planned_uav_gain": self.planned_uav_gain,
            "planned_ugv_gain": self.planned_ugv_gain,
            "new_voxels": self.new_voxels,
            "explored_before": self.explored_before,
            "explored_after": self.explored_after,
            "mission_end_s": self.mission_end_s,
            "checks": [c.to_dict() for c in self.checks],
            "instance_file": self.instance_file,
            "info": _j(self.info),
            "trajectory": None if self.trajectory is None else self.trajectory.to_dict(),
        }


@dataclass
class MissionResult:
    """A finished mission: configuration, per-tour records, coverage trace, stop reason."""

    world: str
    config: dict[str, Any]
    tours: list[TourRecord]
    trace: list[TracePoint]
    stop_reason: str
    wall_s: float
    explorable_voxels: int
    initial_explored: float
    cpu_s: float = 0.0
    prologue: TourLog | None = None
    prologue_checks: list[Check] = field(default_factory=list)
    comp_wall_s: float = 0.0

    def all_checks(self, scope: str | None = None) -> list[Check]:
        """Every check of the mission (initial scan first), optionally of one scope."""
        out = list(self.prologue_checks) + [c for t in self.tours for c in t.checks]
        return out if scope is None else [c for c in out if c.scope == scope]

    @property
    def violations(self) -> int:
        """Number of failed checks over the initial scan and all tours."""
        return sum(1 for c in self.all_checks() if not c.ok)

    @property
    def checks(self) -> int:
        """Number of checks evaluated over the initial scan and all tours."""
        return len(self.all_checks())

    @property
    def n_tours(self) -> int:
        """Executed tours (idle planning rounds and a tour planned after the cut-off
        excluded)."""
        return sum(1 for t in self.tours if t.kind not in ("idle", "cut-off"))

    def logs(self) -> list[TourLog]:
        """The trajectory logs in mission order (initial scan, then each tour)."""
        head = [] if self.prologue is None else [self.prologue]
        return head + [t.trajectory for t in self.tours if t.trajectory is not None]

    @property
    def n_flights(self) -> int:
        """Tours in which the UAV flew."""
        return sum(1 for t in self.tours if t.uav_flew)

    def metrics(self, cutoff_s: float | None = None) -> RunMetrics:
        """Table metrics of this run (cut-off: the mission-time limit of the config)."""
        cut = float(self.config["mission"]["max_mission_time_s"]) if cutoff_s is None else cutoff_s
        m = run_metrics(self.trace, n_tours=self.n_tours, cutoff_s=cut, violations=self.violations)
        m.extra.update(
            n_flights=self.n_flights,
            stop_reason=self.stop_reason,
            wall_s=self.wall_s,
            cpu_s=self.cpu_s,
            comp_wall_s=self.comp_wall_s,
            checks=self.checks,
        )
        return m

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready per-tour log with the run summary."""
        m = self.metrics()
        return {
            "world": self.world,
            "config": self.config,
            "stop_reason": self.stop_reason,
            "wall_s": self.wall_s,
            "cpu_s": self.cpu_s,
            "explorable_voxels": self.explorable_voxels,
            "initial_explored": self.initial_explored,
            "final_explored": self.trace[-1].explored if self.trace else 0.0,
            "n_tours": self.n_tours,
            "n_flights": self.n_flights,
            "checks": self.checks,
            "violations": self.violations,
            "checks_by_scope": {
                scope: {
                    "checks": len(cs := self.all_checks(scope)),
                    "violations": sum(1 for c in cs if not c.ok),
                }
                for scope in ("trajectory", "plan")
            },
            "comp_wall_s": self.comp_wall_s,
            "prologue": None if self.prologue is None else self.prologue.to_dict(),
            "prologue_checks": [c.to_dict() for c in self.prologue_checks],
            "metrics": {
                "t_exp80_min": m.t_exp80_min,
                "t_exp95_min": m.t_exp95_min,
                "t_comp95_s": m.t_comp95_s,
                "n_tours": m.n_tours,
                "exp_at_30_pct": m.exp_at_30_pct,
                "final_explored_pct": m.final_explored_pct,
                "mission_min": m.mission_min,
            },
            "tours": [t.to_dict() for t in self.tours],
        }


def _j(x: Any) -> Any:
    """Node ids and tuples to JSON-friendly values."""
    if isinstance(x, dict):
        return {str(k): _j(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_j(v) for v in x]
    if hasattr(x, "item"):
        return x.item()
    return x
