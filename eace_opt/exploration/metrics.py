"""Mission clocks, the coverage trace and the metrics of the paper's Tables II and III.

The paper keeps three clocks apart: active exploration time (robots moving and sensing),
charging time (τ_c per recharge) and computation time (process CPU time of planning, so
machine load does not change it; the wall time is kept beside it). Mission time is their
sum; the 30-minute cut-off and the coverage figure use mission time, the tables use active
time. Every sensor reading appends one :class:`TracePoint`; nothing after the cut-off
counts (:func:`run_metrics` reads the trace up to it).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from eace_opt.atomic import atomic_open
from eace_opt.errors import InstanceFormatError

__all__ = [
    "Clocks",
    "RunMetrics",
    "TracePoint",
    "mean_sd",
    "read_trace_csv",
    "run_metrics",
    "trace_on_grid",
    "write_trace_csv",
]


@dataclass
class Clocks:
    """The three mission clocks in seconds; ``mission_s`` is their sum. ``comp_wall_s`` is
    the wall time of the same computation, reported beside ``comp_s`` and never summed."""

    active_s: float = 0.0
    charge_s: float = 0.0
    comp_s: float = 0.0
    comp_wall_s: float = 0.0

    @property
    def mission_s(self) -> float:
        """Total mission time: active + charging + computation."""
        return self.active_s + self.charge_s + self.comp_s


@dataclass(frozen=True)
class TracePoint:
    """Explored fraction after one map update, stamped with every clock."""

    tour: int
    mission_s: float
    active_s: float
    comp_s: float
    charge_s: float
    explored: float

    @classmethod
    def at(cls, tour: int, clocks: Clocks, explored: float, extra_active_s: float = 0.0):
        """A point at the current clocks plus ``extra_active_s`` of active time."""
        return cls(
            tour,
            clocks.mission_s + extra_active_s,
            clocks.active_s + extra_active_s,
            clocks.comp_s,
            clocks.charge_s,
            float(explored),
        )


@dataclass(frozen=True)
class RunMetrics:
    """Per-run metrics (times in the units of the paper's tables).

    ``t_exp80_min`` / ``t_exp95_min``: active time (minutes) when the explored fraction first
    reached 80 % / 95 %, None when never reached within the mission. ``t_comp95_s``: total
    computation time (s) until 95 % (None when not reached). ``exp_at_30_pct``: percent
    explored at the mission-time cut-off. ``n_tours``: tours until termination.
    ``t_exp50_min``: like ``t_exp80_min`` at 50 % (not in the paper; used to compare methods
    where neither reaches 95 %).
    """

    t_exp80_min: float | None
    t_exp95_min: float | None
    t_comp95_s: float | None
    n_tours: int
    exp_at_30_pct: float
    final_explored_pct: float
    mission_min: float
    violations: int = 0
    t_exp50_min: float | None = None
    extra: dict = field(default_factory=dict)


def _first_reach(trace: Sequence[TracePoint], level: float) -> TracePoint | None:
    for p in trace:
        if p.explored >= level - 1e-12:
            return p
    return None


def explored_at(trace: Sequence[TracePoint], mission_s: float) -> float:
    """Explored fraction at mission time ``mission_s`` (last point not later than it)."""
    best = 0.0
    for p in trace:
        if p.mission_s <= mission_s + 1e-9:
            best = p.explored
        else:
            break
    return best


def run_metrics(
    trace: Sequence[TracePoint],
    *,
    n_tours: int,
    cutoff_s: float = 1800.0,
    violations: int = 0,
) -> RunMetrics:
    """Table metrics of one run from its coverage trace (points in time order)."""
    if not trace:
        raise ValueError("empty coverage trace")
    p50 = _first_reach(trace, 0.50)
    p80 = _first_reach(trace, 0.80)
    p95 = _first_reach(trace, 0.95)
    if p50 is not None and p50.mission_s > cutoff_s + 1e-9:
        p50 = None
    if p80 is not None and p80.mission_s > cutoff_s + 1e-9:
        p80 = None
    if p95 is not None and p95.mission_s > cutoff_s + 1e-9:
        p95 = None
    return RunMetrics(
        t_exp80_min=None if p80 is None else p80.active_s / 60.0,
        t_exp95_min=None if p95 is None else p95.active_s / 60.0,
        t_comp95_s=None if p95 is None else p95.comp_s,
        n_tours=int(n_tours),
        exp_at_30_pct=100.0 * explored_at(trace, cutoff_s),
        final_explored_pct=100.0 * trace[-1].explored,
        mission_min=trace[-1].mission_s / 60.0,
        violations=int(violations),
        t_exp50_min=None if p50 is None else p50.active_s / 60.0,
    )


def mean_sd(values: Iterable[float | None]) -> tuple[float | None, float | None, int]:
    """Mean and sample standard deviation of the values that are not None, and their count.

    A single value has sd 0; no value gives ``(None, None, 0)``.
    """
    xs = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    if not xs:
        return None, None, 0
    sd = float(np.std(xs, ddof=1)) if len(xs) > 1 else 0.0
    return float(np.mean(xs)), sd, len(xs)


def trace_on_grid(trace: Sequence[TracePoint], grid_s: np.ndarray) -> np.ndarray:
    """Explored fraction of a run sampled at mission times ``grid_s`` (step function).

    After the run ended the last value is carried forward, so runs that stopped at 95 % stay
    there in averaged curves.
    """
    t = np.array([p.mission_s for p in trace])
    e = np.array([p.explored for p in trace])
    idx = np.searchsorted(t, np.asarray(grid_s, dtype=float), side="right") - 1
    out = np.where(idx >= 0, e[np.clip(idx, 0, len(e) - 1)], 0.0)
    return out


_TRACE_FIELDS = [f.name for f in fields(TracePoint)]


def write_trace_csv(trace: Sequence[TracePoint], path: str | Path) -> None:
    """Write the coverage trace as CSV (one row per map update), atomically."""
    with atomic_open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=_TRACE_FIELDS)
        w.writeheader()
        for p in trace:
            row = asdict(p)
            w.writerow({k: (f"{v:.6f}" if isinstance(v, float) else v) for k, v in row.items()})


def read_trace_csv(path: str | Path) -> list[TracePoint]:
    """Read a coverage trace written by :func:`write_trace_csv`."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for i, r in enumerate(rows, start=2):
        try:
            out.append(
                TracePoint(
                    int(r["tour"]),
                    float(r["mission_s"]),
                    float(r["active_s"]),
                    float(r["comp_s"]),
                    float(r["charge_s"]),
                    float(r["explored"]),
                )
            )
        except (KeyError, ValueError) as exc:
            raise InstanceFormatError(f"bad trace row: {exc}", path=str(path), line=i) from exc
    return out
