"""One validation harness for every OP solver: it knows the instance, never the solver.

:func:`validate` re-derives everything a result claims from the instance alone: the route
starts and ends where it must, uses valid ids, visits no node twice (coordinate instances),
walks along roadmap edges (roadmap instances), fits the budget, and its reported objective
and length equal the recomputed ones. An ``infeasible`` claim is checked too: it holds exactly
when the shortest-path distance ``d*(start, end)`` exceeds the budget (a shortest path is a
route, and on a non-metric ``dist`` it can be shorter than the direct move). Claimed objectives,
lengths and bounds must be finite numbers.

On an instance with several vehicles (the team OP) a result carries one route per vehicle:
there must be exactly ``vehicles`` of them, each a feasible start→end route within the
per-vehicle budget, no node but start and end on two routes, the objective the reward of the
distinct visited nodes, the length the sum of the route lengths.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import numpy as np

from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.tolerance import close

if TYPE_CHECKING:
    import networkx as nx

__all__ = ["OBJECTIVE_TOL", "ValidationReport", "validate", "walk_length"]

OBJECTIVE_TOL = 1e-6
"""Relative tolerance when comparing a reported objective with the recomputed one."""


@dataclass(frozen=True)
class ValidationReport:
    """Outcome of :func:`validate`: ``ok`` when ``violations`` is empty."""

    violations: tuple[str, ...] = ()
    objective: float = 0.0
    length: float = 0.0
    budget: float = 0.0
    notes: tuple[str, ...] = field(default=())
    longest: float | None = None
    """The longest route of a team solution (``length`` is then the sum), else None."""

    @property
    def ok(self) -> bool:
        """True when no rule is broken."""
        return not self.violations

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        if self.ok and self.longest is not None:
            return (
                f"feasible: objective {self.objective:g}, "
                f"longest route {self.longest:.6g} <= {self.budget:g}"
            )
        if self.ok:
            return (
                f"feasible: objective {self.objective:g}, "
                f"length {self.length:.6g} <= {self.budget:g}"
            )
        return "infeasible:\n" + "\n".join(f"  - {v}" for v in self.violations)


def validate(
    instance: OPInstance, solution: Result | Sequence[int] | Sequence[Sequence[int]]
) -> ValidationReport:
    """Check a result (or a bare route of node indices; on a team instance, a list of routes)
    against ``instance``.

    A :class:`Result` with status ``infeasible`` is valid when its route is empty and the
    instance really has ``d*(start, end) > budget`` (shortest-path distance). For any other
    result the route must be a feasible route and ``objective`` and ``length`` must match the
    recomputed values.
    """
    if instance.is_team or (isinstance(solution, Result) and solution.is_team):
        return _validate_team(instance, solution)
    if isinstance(solution, Result):
        result: Result | None = solution
        route = list(solution.route)
    else:
        result, route = None, [int(i) for i in cast(Sequence[int], solution)]
    v: list[str] = []
    if result is not None and result.status is Status.INFEASIBLE:
        return _infeasible_claim(instance, bool(route))
    if result is not None and result.status is Status.ERROR:
        return ValidationReport(("solver reported an error",), 0.0, 0.0, instance.budget)

    n = instance.num_nodes
    if not route:
        return ValidationReport(("route is empty",), 0.0, 0.0, instance.budget)
    out_of_range = [i for i in route if not 0 <= i < n]
    if out_of_range:
        v.append(f"node ids out of range 0..{n - 1}: {sorted(set(out_of_range))}")
        return ValidationReport(tuple(v), 0.0, 0.0, instance.budget)
    if route[0] != instance.start:
        v.append(f"route starts at {route[0]}, not at start {instance.start}")
    if route[-1] != instance.end:
        v.append(f"route ends at {route[-1]}, not at end {instance.end}")
    inner = route[1:-1] if len(route) > 1 else []
    repeated = _repeated([*inner, route[0]]) if instance.is_tour else _repeated(route)
    if repeated:
        v.append(f"nodes visited more than once: {repeated}")

    if instance.roadmap is None:
        objective = instance.route_objective(route)
        length = instance.route_length(route)
    else:
        walk = (
            list(result.walk)
            if result is not None and result.walk is not None
            else list(instance.expand(route))
        )
        objective, length = _check_walk(instance, route, walk, v)

    if not instance.fits(length):
        v.append(f"length {length:.9g} exceeds the budget {instance.budget:.9g}")
    if result is not None:
        _check_claims(result, objective, length, v)
    return ValidationReport(tuple(v), objective, length, instance.budget)


def _infeasible_claim(instance: OPInstance, carries_route: bool) -> ValidationReport:
    """Check an ``infeasible`` status: no route given, and none exists."""
    v = []
    if carries_route:
        v.append("status is infeasible but a route is given")
    if not instance.is_trivially_infeasible:
        v.append(
            "status is infeasible but the shortest start->end path "
            f"({instance.shortest_start_end:g}) fits the budget {instance.budget:g}"
        )
    return ValidationReport(tuple(v), 0.0, 0.0, instance.budget)


def _validate_team(
    instance: OPInstance, solution: Result | Sequence[int] | Sequence[Sequence[int]]
) -> ValidationReport:
    """The team rules: ``vehicles`` routes, each feasible, disjoint but for start and end."""
    if isinstance(solution, Result):
        result: Result | None = solution
        routes = [list(r) for r in solution.routes]
    else:
        result = None
        routes = [[int(i) for i in r] for r in cast(Sequence[Sequence[int]], solution)]
    if result is not None and result.status is Status.INFEASIBLE:
        return _infeasible_claim(instance, any(routes))
    if result is not None and result.status is Status.ERROR:
        return ValidationReport(("solver reported an error",), 0.0, 0.0, instance.budget)
    v: list[str] = []
    m, n = instance.vehicles, instance.num_nodes
    if len(routes) != m:
        v.append(f"{len(routes)} routes for {m} vehicles")
    total = longest = 0.0
    owner: dict[int, int] = {}
    for k, route in enumerate(routes, start=1):
        if not route:
            v.append(f"route {k} is empty")
            continue
        bad = sorted({i for i in route if not 0 <= i < n})
        if bad:
            v.append(f"route {k}: node ids out of range 0..{n - 1}: {bad}")
            continue
        if route[0] != instance.start:
            v.append(f"route {k} starts at {route[0]}, not at start {instance.start}")
        if route[-1] != instance.end:
            v.append(f"route {k} ends at {route[-1]}, not at end {instance.end}")
        inner = route[1:-1] if len(route) > 1 else []
        repeated = _repeated([*inner, route[0]]) if instance.is_tour else _repeated(route)
        if repeated:
            v.append(f"route {k} visits nodes more than once: {repeated}")
        length = instance.route_length(route)
        total += length
        longest = max(longest, length)
        if not instance.fits(length):
            v.append(f"route {k}: length {length:.9g} exceeds the budget {instance.budget:.9g}")
        for i in set(route) - {instance.start, instance.end}:
            if i in owner and owner[i] != k:
                v.append(f"node {i} is on routes {owner[i]} and {k}")
            owner.setdefault(i, k)
    visited = sorted({i for r in routes for i in r if 0 <= i < n})
    objective = instance.route_objective(visited)
    if result is not None:
        _check_claims(result, objective, total, v)
    return ValidationReport(tuple(v), objective, total, instance.budget, longest=longest)


def _check_claims(result: Result, objective: float, length: float, v: list[str]) -> None:
    """Reported objective, length and bound against the recomputed ones."""
    for label, claim in (("objective", result.objective), ("length", result.length)):
        if not math.isfinite(claim):
            v.append(f"reported {label} {claim} is not a finite number")
    if result.bound is not None and not math.isfinite(result.bound):
        v.append(f"reported bound {result.bound} is not a finite number")
    tol = OBJECTIVE_TOL * max(1.0, abs(objective))
    if abs(result.objective - objective) > tol:
        v.append(f"reported objective {result.objective:g} != recomputed {objective:g}")
    if not close(result.length, length):
        v.append(f"reported length {result.length:.9g} != recomputed {length:.9g}")
    if result.bound is not None and result.bound < objective - tol:
        v.append(f"bound {result.bound:g} is below the objective {objective:g}")


def _repeated(nodes: Sequence[int]) -> list[int]:
    vals, counts = np.unique(np.asarray(nodes, dtype=int), return_counts=True)
    return [int(x) for x in vals[counts > 1]]


def walk_length(
    graph: nx.Graph,
    walk: Sequence[Hashable],
    edge_length: Callable[[Hashable, Hashable], float],
    v: list[str],
    *,
    walk_name: str,
    where: str,
) -> float | None:
    """Length of ``walk`` along the edges of ``graph`` (``where`` names it in messages).

    A step that is not an edge is reported in ``v`` and adds nothing; a node outside the
    graph is reported and gives None. Repeated nodes (a wait in place) cost nothing.
    """
    missing = [u for u in walk if u not in graph]
    if missing:
        v.append(f"{walk_name} passes nodes not in the {where}: {missing[:5]}")
        return None
    length = 0.0
    for a, b in itertools.pairwise(walk):
        if a == b:
            continue
        if not graph.has_edge(a, b):
            v.append(f"{walk_name} step {a!r} -> {b!r} is not a {where.replace(' ', '-')} edge")
            continue
        length += edge_length(a, b)
    return length


def _check_walk(
    instance: OPInstance, route: Sequence[int], walk: Sequence[Hashable], v: list[str]
) -> tuple[float, float]:
    """Check a roadmap walk edge by edge; return its objective and length."""
    roadmap = instance.roadmap
    assert roadmap is not None
    graph = roadmap.graph
    closure = roadmap.closure_nodes
    if not walk:
        v.append("walk is empty")
        return 0.0, 0.0
    if walk[0] != closure[instance.start]:
        v.append(f"walk starts at {walk[0]!r}, not at {closure[instance.start]!r}")
    if walk[-1] != closure[instance.end]:
        v.append(f"walk ends at {walk[-1]!r}, not at {closure[instance.end]!r}")
    length = walk_length(graph, walk, roadmap.edge_length, v, walk_name="walk", where="roadmap")
    if length is None:
        return 0.0, 0.0
    visited = set(walk)
    skipped = [closure[i] for i in route if closure[i] not in visited]
    if skipped:
        v.append(f"walk does not pass route nodes {skipped[:5]}")
    return instance.walk_objective(walk), length
