"""What every solver returns: one :class:`Result` type with a :class:`Status`."""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from eace_opt.instance import OPInstance
from eace_opt.jsonable import to_jsonable

__all__ = ["Result", "Status", "relative_gap", "summary_text"]


class Status(StrEnum):
    """How a solve ended."""

    OPTIMAL = "optimal"
    """The route is proven optimal (bound equals objective within the solver's gap)."""
    FEASIBLE = "feasible"
    """A feasible route without an optimality proof (heuristics, early stops)."""
    TIME_LIMIT = "time_limit"
    """The time limit ended an exact search; the best route and the best bound are kept."""
    INFEASIBLE = "infeasible"
    """No route fits the budget (e.g. ``d(start, end) > budget``); the route is empty."""
    ERROR = "error"
    """The solver failed; ``stats['message']`` says why."""

    def __str__(self) -> str:
        return self.value


def relative_gap(objective: float | None, bound: float | None) -> float | None:
    """``(bound - objective) / |bound|`` for a maximisation, 0 when both are 0, else None."""
    if objective is None or bound is None or not math.isfinite(bound):
        return None
    if abs(bound) < 1e-12:
        return 0.0 if abs(objective) < 1e-12 else None
    return max(0.0, (bound - objective) / abs(bound))


def summary_text(lines: list[str], stats: Mapping[str, Any]) -> str:
    """``lines`` of a result's summary, and the message in ``stats`` if any, as one string."""
    if "message" in stats:
        lines = [*lines, f"message   {stats['message']}"]
    return "\n".join(lines)


@dataclass(frozen=True)
class Result:
    """A solver's answer for one :class:`~eace_opt.instance.OPInstance`.

    ``route`` lists instance node indices from start to end (the closure route on roadmap
    instances); ``walk`` is the expanded roadmap walk (node ids) on roadmap instances, else
    None. ``objective`` is the recounted reward of the route (of the walk on roadmap
    instances); ``bound`` an upper bound on the optimum or None; ``gap`` is derived from them.

    ``routes`` holds one route per vehicle. A single-vehicle result has ``routes ==
    (route,)`` (or ``()`` without a route); a team result (:meth:`from_routes`, instances
    with ``vehicles > 1``) has one route per vehicle, ``route == ()``, ``objective`` the
    reward of the distinct nodes of all routes and ``length`` the sum of their lengths.
    """

    route: tuple[int, ...]
    objective: float
    status: Status
    solver: str
    runtime_s: float
    bound: float | None = None
    length: float = 0.0
    walk: tuple[Hashable, ...] | None = None
    stats: Mapping[str, Any] = field(default_factory=dict)
    routes: tuple[tuple[int, ...], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "route", tuple(int(i) for i in self.route))
        routes = tuple(tuple(int(i) for i in r) for r in self.routes)
        if not routes and self.route:
            routes = (self.route,)
        object.__setattr__(self, "routes", routes)
        object.__setattr__(self, "status", Status(self.status))
        object.__setattr__(self, "objective", float(self.objective))
        if self.bound is not None:
            object.__setattr__(self, "bound", float(self.bound))
        object.__setattr__(self, "stats", dict(self.stats))

    @property
    def gap(self) -> float | None:
        """Relative gap between bound and objective, None without a bound."""
        if self.status is Status.INFEASIBLE:
            return None
        return relative_gap(self.objective, self.bound)

    @property
    def is_feasible(self) -> bool:
        """True when the result carries a route (any status but infeasible and error)."""
        carries = any(len(r) > 0 for r in self.routes)
        return self.status not in (Status.INFEASIBLE, Status.ERROR) and carries

    @property
    def is_team(self) -> bool:
        """True for a result with one route per vehicle of a team (:meth:`from_routes`)."""
        return bool(self.routes) and not self.route

    @classmethod
    def from_routes(
        cls,
        instance: OPInstance,
        routes: Sequence[Sequence[int]],
        *,
        status: Status,
        solver: str,
        runtime_s: float,
        bound: float | None = None,
        stats: Mapping[str, Any] | None = None,
    ) -> Result:
        """A team result, one route per vehicle: recounts the reward of the distinct visited
        nodes and sums the lengths (each route's length is in ``stats['route_lengths']``)."""
        if instance.roadmap is not None:
            raise ValueError("team results are defined on matrix and coordinate instances")
        rs = tuple(tuple(int(i) for i in r) for r in routes)
        visited = sorted({i for r in rs for i in r})
        objective = instance.route_objective(visited)
        lengths = [instance.route_length(r) for r in rs]
        if bound is not None and bound < objective:
            bound = objective
        return cls(
            route=(),
            objective=objective,
            status=status,
            solver=solver,
            runtime_s=runtime_s,
            bound=bound,
            length=float(sum(lengths)),
            stats=dict(stats or {}, route_lengths=lengths),
            routes=rs,
        )

    @classmethod
    def from_route(
        cls,
        instance: OPInstance,
        route: Sequence[int],
        *,
        status: Status,
        solver: str,
        runtime_s: float,
        bound: float | None = None,
        stats: Mapping[str, Any] | None = None,
    ) -> Result:
        """Build a result from a closure route: expands it and recounts objective and length."""
        route = tuple(int(i) for i in route)
        if instance.roadmap is not None and route:
            walk = instance.expand(route)
            objective = instance.walk_objective(walk)
            length = instance.walk_length(walk)
        else:
            walk = None
            objective = instance.route_objective(route)
            length = instance.route_length(route)
        if bound is not None and bound < objective:
            bound = objective
        return cls(
            route=route,
            objective=objective,
            status=status,
            solver=solver,
            runtime_s=runtime_s,
            bound=bound,
            length=length,
            walk=walk,
            stats=dict(stats or {}),
        )

    @classmethod
    def infeasible(
        cls, instance: OPInstance, *, solver: str, runtime_s: float = 0.0, reason: str = ""
    ) -> Result:
        """The answer for an instance on which no route fits the budget."""
        d = instance.shortest_start_end
        msg = reason or f"d*(start, end) = {d:g} exceeds the budget {instance.budget:g}"
        return cls(
            route=(),
            objective=0.0,
            status=Status.INFEASIBLE,
            solver=solver,
            runtime_s=runtime_s,
            stats={"message": msg},
        )

    def summary(self) -> str:
        """A few human-readable lines describing the result."""
        gap = self.gap
        lines = [
            f"solver    {self.solver}",
            f"status    {self.status}",
            f"objective {self.objective:g}",
            f"bound     {'-' if self.bound is None else f'{self.bound:g}'}",
            f"gap       {'-' if gap is None else f'{100 * gap:.2f} %'}",
            f"length    {self.length:.6g}",
            f"runtime   {self.runtime_s:.3f} s",
        ]
        if self.is_team:
            lines += [
                f"route {k + 1:<3} {' '.join(map(str, r))}" for k, r in enumerate(self.routes)
            ]
        else:
            lines.append(f"route     {' '.join(map(str, self.route)) or '(none)'}")
        return summary_text(lines, self.stats)

    def __str__(self) -> str:
        return self.summary()

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (the solution file format's body)."""
        return {
            "solver": self.solver,
            "status": self.status.value,
            "objective": self.objective,
            "bound": self.bound,
            "gap": self.gap,
            "runtime_s": self.runtime_s,
            "length": self.length,
            "route": list(self.route),
            "walk": None if self.walk is None else [to_jsonable(u) for u in self.walk],
            "stats": {k: to_jsonable(v) for k, v in self.stats.items()},
        } | ({"routes": [list(r) for r in self.routes]} if self.is_team else {})
