"""Validation of coupled results: everything re-derived from the instance, never the solver.

:func:`validate_coupled` checks a :class:`~eace_opt.coupled_result.CoupledResult` against its
:class:`~eace_opt.coupled_instance.CoupledInstance`:

- σ_uav uses only UAV-layer edges and σ_ugv only UGV-layer edges (nodes of the right layer);
- both walks start at the release pair and σ_ugv starts at π(start of σ_uav) and ends at
  π(end of σ_uav); the collect pair is a candidate joined by a rendezvous edge;
- flight time length/v_uav <= τ̄ and drive time <= τ̄, with the OP validator's tolerance
  (relative 1e-9, absolute 1e-7 on the lengths);
- rewards (each distinct node once per layer), objective, lengths and times recounted;
- a fallback has σ_uav = ∅, no collect pair, really has no feasible candidate, and its UGV
  walk drives to the target the fallback rule of Algorithm 2 names (no budget applies).
"""

from __future__ import annotations

import itertools
from collections.abc import Hashable, Sequence

import networkx as nx

from eace_opt.coupled_instance import CoupledInstance
from eace_opt.coupled_result import CoupledResult, walk_reward
from eace_opt.result import Status
from eace_opt.validation import OBJECTIVE_TOL, ValidationReport

__all__ = ["validate_coupled"]


def _fits(length: float, budget: float) -> bool:
    return length <= budget + max(1e-7, 1e-9 * abs(budget))


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= max(1e-7, 1e-9 * abs(b))


def _walk_length(graph: nx.Graph, walk: Sequence[Hashable], layer: str, v: list[str]) -> float:
    missing = [u for u in walk if u not in graph]
    if missing:
        v.append(f"{layer} walk passes nodes not in the {layer.upper()} layer: {missing[:5]}")
        return 0.0
    length = 0.0
    for a, b in itertools.pairwise(walk):
        if a == b:
            continue
        if not graph.has_edge(a, b):
            v.append(f"{layer} walk step {a!r} -> {b!r} is not a {layer.upper()}-layer edge")
            continue
        length += float(graph.edges[a, b]["length"])
    return length


def validate_coupled(instance: CoupledInstance, result: CoupledResult) -> ValidationReport:
    """Check ``result`` against ``instance``; ``report.ok`` when no rule is broken.

    The report's ``objective`` is the recounted objective, ``length`` the UAV length and
    ``budget`` the UAV budget (τ̄·v_uav); ``notes`` carry the UGV figures.
    """
    v: list[str] = []
    if result.status is Status.ERROR:
        return ValidationReport(("solver reported an error",), 0.0, 0.0, instance.uav_budget_m)
    v_rel = instance.release[0]
    uav_walk, ugv_walk = list(result.uav_walk), list(result.ugv_walk)
    if not ugv_walk:
        v.append("UGV walk is empty (it must contain at least the release node)")
        return ValidationReport(tuple(v), 0.0, 0.0, instance.uav_budget_m)
    if ugv_walk[0] != v_rel:
        v.append(f"UGV walk starts at {ugv_walk[0]!r}, not at the release node {v_rel!r}")
    uav_len = _walk_length(instance.uav_graph, uav_walk, "uav", v)
    ugv_len = _walk_length(instance.ugv_graph, ugv_walk, "ugv", v)
    if result.fallback or result.collect is None:
        _check_fallback(instance, result, ugv_walk, v)
    else:
        _check_tour(instance, result, uav_walk, ugv_walk, uav_len, ugv_len, v)
    uav_rew = walk_reward(instance.uav_graph, [u for u in uav_walk if u in instance.uav_graph])
    ugv_rew = walk_reward(instance.ugv_graph, [u for u in ugv_walk if u in instance.ugv_graph])
    objective = uav_rew + ugv_rew
    tol = OBJECTIVE_TOL * max(1.0, abs(objective))
    for label, reported, actual in (
        ("uav_reward", result.uav_reward, uav_rew),
        ("ugv_reward", result.ugv_reward, ugv_rew),
        ("objective", result.objective, objective),
    ):
        if abs(reported - actual) > tol:
            v.append(f"reported {label} {reported:g} != recomputed {actual:g}")
    for label, reported, actual in (
        ("uav_length_m", result.uav_length_m, uav_len),
        ("ugv_length_m", result.ugv_length_m, ugv_len),
    ):
        if not _close(reported, actual):
            v.append(f"reported {label} {reported:.9g} != recomputed {actual:.9g}")
    for label, reported, length, speed in (
        ("uav_time_s", result.uav_time_s, uav_len, instance.v_uav),
        ("ugv_time_s", result.ugv_time_s, ugv_len, instance.v_ugv),
    ):
        expected = 0.0 if length == 0 else (length / speed if speed > 0 else float("inf"))
        if not (reported == expected or _close(reported, expected)):
            v.append(f"reported {label} {reported:.9g} != length/speed {expected:.9g}")
    if result.bound is not None and result.bound < objective - tol:
        v.append(f"bound {result.bound:g} is below the objective {objective:g}")
    notes = (f"ugv length {ugv_len:.6g} (budget {instance.ugv_budget_m:g})",)
    return ValidationReport(tuple(v), objective, uav_len, instance.uav_budget_m, notes)


def _check_tour(
    instance: CoupledInstance,
    result: CoupledResult,
    uav_walk: list[Hashable],
    ugv_walk: list[Hashable],
    uav_len: float,
    ugv_len: float,
    v: list[str],
) -> None:
    va_rel = instance.release[1]
    assert result.collect is not None
    col_g, col_a = result.collect
    if not uav_walk:
        v.append("UAV walk is empty but a collect pair is given (not a fallback)")
        return
    if uav_walk[0] != va_rel:
        v.append(f"UAV walk starts at {uav_walk[0]!r}, not at the release air node {va_rel!r}")
    proj = instance.projection
    if proj.get(uav_walk[0]) != ugv_walk[0]:
        v.append(f"UGV walk starts at {ugv_walk[0]!r}, not at π({uav_walk[0]!r})")
    if proj.get(uav_walk[-1]) != ugv_walk[-1]:
        v.append(f"UGV walk ends at {ugv_walk[-1]!r}, not at π({uav_walk[-1]!r})")
    if uav_walk[-1] != col_a:
        v.append(f"UAV walk ends at {uav_walk[-1]!r}, not at the collect air node {col_a!r}")
    if ugv_walk[-1] != col_g:
        v.append(f"UGV walk ends at {ugv_walk[-1]!r}, not at the collect ground node {col_g!r}")
    if proj.get(col_a) != col_g:
        v.append(f"collect pair ({col_g!r}, {col_a!r}) has no rendezvous edge")
    if col_a not in instance.candidates:
        v.append(f"collect air node {col_a!r} is not a candidate")
    if not _fits(uav_len, instance.uav_budget_m):
        v.append(
            f"UAV flight time {uav_len / instance.v_uav:.6g} s exceeds τ̄ = "
            f"{instance.max_flight_time_s:g} s (length {uav_len:.9g} > {instance.uav_budget_m:.9g})"
        )
    if not _fits(ugv_len, instance.ugv_budget_m):
        v.append(
            f"UGV drive time {ugv_len / instance.v_ugv:.6g} s exceeds τ̄ = "
            f"{instance.max_flight_time_s:g} s (length {ugv_len:.9g} > {instance.ugv_budget_m:.9g})"
        )


def _check_fallback(
    instance: CoupledInstance, result: CoupledResult, ugv_walk: list[Hashable], v: list[str]
) -> None:
    from eace_opt.solvers.coupled.fallback import Reach, fallback_target, feasible_candidates

    if result.uav_walk:
        v.append("fallback result has a UAV walk; the UAV must stay on the UGV (σ_uav = ∅)")
    if result.collect is not None or not result.fallback:
        v.append("fallback must have collect = None and fallback = True")
    if any(u not in instance.ugv_graph for u in ugv_walk):
        return
    reach = Reach.compute(instance)
    feas = feasible_candidates(instance, reach)
    if feas:
        v.append(
            f"fallback taken but candidate {feas[0][0]!r} is reachable by both robots "
            "within the flight time"
        )
    target, reason, node = fallback_target(instance, reach)
    if ugv_walk[-1] != target:
        v.append(
            f"fallback UGV walk ends at {ugv_walk[-1]!r}, not at {target!r} "
            f"({reason}{'' if node is None else f' node {node!r}'})"
        )
