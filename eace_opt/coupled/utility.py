"""Algorithm 2 of the paper: utility-driven collect selection, then two independent OPs.

For every candidate air node v'_cand with projection v_cand the distances Δ^uav (v'_rel ->
v'_cand on G_uav) and Δ^ugv (v_rel -> v_cand on G_ugv) come from one single-source Dijkstra
per layer. Candidates within both budgets (τ̄·v_uav, τ̄·v_ugv) are scored by eq. (1),
U = S^uav(v'_cand) · exp(-λ·Δ^ugv); the best becomes the collect pair (ties: the first in
``instance.candidates`` order). The UGV-OP v_rel -> v_col and the UAV-OP v'_rel -> v'_col
are then solved by any registered OP solver on pruned closures (see ``layers``). Without a
feasible candidate the fallback of ``fallback`` applies.
"""

from __future__ import annotations

import math
import time
from collections.abc import Hashable, Mapping
from typing import Any, NamedTuple

from eace_opt.coupled.fallback import Reach, fallback_target, feasible_candidates
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.layers import LayerGraph
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.team import solve_air_team, team_result
from eace_opt.pair import Pair
from eace_opt.result import Result, Status
from eace_opt.solvers.registry import solve as solve_op

__all__ = [
    "ONLINE_GRASP_ITERATIONS",
    "Selection",
    "fallback_result",
    "online_options",
    "select",
    "select_collect",
    "solve_layer_op",
    "solve_utility",
]

ONLINE_GRASP_ITERATIONS = 50
"""GRASP iterations per OP when neither a time limit nor an iteration budget is given: the
online budget of one tour (GRASP's own default of 200 is meant for offline solving)."""


def select_collect(
    instance: CoupledInstance, reach: Reach
) -> tuple[Pair | None, list[dict[str, Any]]]:
    """Algorithm 2 lines 1-11: the best collect ``Pair(ground, air)`` or None, and the list L."""
    scored = []
    best: tuple[float, Hashable] | None = None
    for a, da, dg in feasible_candidates(instance, reach):
        u = instance.uav_reward(a) * math.exp(-instance.lambda_ * dg)
        scored.append(
            {"air": a, "ground": instance.projection[a], "d_uav": da, "d_ugv": dg, "U": u}
        )
        if best is None or u > best[0]:
            best = (u, a)
    if best is None:
        return None, scored
    return Pair(instance.projection[best[1]], best[1]), scored


class Selection(NamedTuple):
    """Algorithm 2's choice: the layers' reach, the collect pair (None: no candidate is
    feasible), the list L and the stats every coupling starting from it reports."""

    reach: Reach
    collect: Pair | None
    scored: list[dict[str, Any]]
    stats: dict[str, Any]


def select(instance: CoupledInstance) -> Selection:
    """Reach and :func:`select_collect` on ``instance``, with the candidate counts as stats."""
    reach = Reach.compute(instance)
    collect, scored = select_collect(instance, reach)
    stats: dict[str, Any] = {
        "candidates": len(instance.candidates or ()),
        "feasible_candidates": len(scored),
    }
    return Selection(reach, collect, scored, stats)


def online_options(
    solver: str, time_limit: float | None, options: Mapping[str, Any]
) -> dict[str, Any]:
    """A copy of ``options`` where GRASP without a time limit or an iteration budget gets
    :data:`ONLINE_GRASP_ITERATIONS` iterations."""
    out = dict(options)
    if solver == "grasp" and time_limit is None and not {"iterations", "stop"} & set(out):
        out["iterations"] = ONLINE_GRASP_ITERATIONS
    return out


def solve_layer_op(
    instance: CoupledInstance,
    layer: str,
    reach: Reach,
    end: Hashable,
    solver: str,
    *,
    time_limit: float | None,
    seed: int | None,
    options: Mapping[str, Any],
) -> tuple[tuple[Hashable, ...], Result | None, dict[str, Any]]:
    """Solve one layer's OP (start = release node of the layer, end given) with ``solver``.

    Returns the expanded walk, the OP result and stats. A solver that returns no route
    (error, time limit without incumbent) leaves the shortest path to ``end``, which always
    fits because the candidate passed the reachability test.
    """
    lg: LayerGraph = reach.uav if layer == "uav" else reach.ugv
    start = instance.release[1] if layer == "uav" else instance.release[0]
    budget = instance.uav_budget_m if layer == "uav" else instance.ugv_budget_m
    d_start = reach.d_uav if layer == "uav" else reach.d_ugv
    t0 = time.perf_counter()
    op = lg.op_instance(
        lg.index[start], lg.index[end], budget, d_start=d_start, name=f"{instance.name}-{layer}"
    )
    res = solve_op(op, solver, time_limit=time_limit, seed=seed, **dict(options))
    stats: dict[str, Any] = {
        f"{layer}_op_nodes": op.num_nodes,
        f"{layer}_op_status": res.status.value,
        f"{layer}_op_s": time.perf_counter() - t0,
    }
    if res.bound is not None:
        stats[f"{layer}_op_bound"] = res.bound
    if res.is_feasible and res.walk is not None:
        return tuple(res.walk), res, stats
    stats[f"{layer}_op_message"] = str(res.stats.get("message", "no route; shortest path kept"))
    walk = reach.uav_walk_to(instance, end) if layer == "uav" else reach.ugv_walk_to(instance, end)
    return walk, res, stats


def fallback_result(
    instance: CoupledInstance,
    reach: Reach,
    *,
    coupling: str,
    solver: str,
    t0: float,
    stats: Mapping[str, Any],
) -> CoupledResult:
    """Algorithm 2 lines 14-20: UAV stays on the UGV, UGV moves towards the max-gain node."""
    target, reason, node = fallback_target(instance, reach)
    walk = reach.ugv_walk_to(instance, target)
    stats = dict(
        stats,
        message="no candidate reachable by both robots within the flight time; fallback",
        fallback_reason=reason,
        fallback_node=node,
    )
    if instance.is_team:
        k = instance.uavs
        return CoupledResult.from_team_walks(
            instance,
            ((),) * k,
            walk,
            takeoff_s=(0.0,) * k,
            landing_s=(0.0,) * k,
            collect=None,
            status=Status.FEASIBLE,
            coupling=coupling,
            solver=solver,
            runtime_s=time.perf_counter() - t0,
            stats=stats,
        )
    return CoupledResult.from_walks(
        instance,
        (),
        walk,
        collect=None,
        status=Status.FEASIBLE,
        coupling=coupling,
        solver=solver,
        runtime_s=time.perf_counter() - t0,
        stats=stats,
    )


def solve_utility(
    instance: CoupledInstance,
    *,
    solver: str = "grasp",
    time_limit: float | None = None,
    seed: int | None = None,
    solver_options: Mapping[str, Any] | None = None,
    **options: Any,
) -> CoupledResult:
    """Algorithm 2 with ``solver`` for both OPs; ``time_limit`` is shared by the two OPs.

    With several UAVs the collect pair is chosen by eq. (1) as for one (it is the shared end
    of every UAV path), the UGV-OP is solved as before and the UAV-OP becomes the air TOP
    (:func:`~eace_opt.coupled.team.solve_air_team`), whose walks are then timed for
    separation (:mod:`eace_opt.coupled.schedule`).

    ``solver_options`` and any other keyword go to both OP solves. With ``solver="grasp"`` and
    no time limit or iteration budget, each OP gets :data:`ONLINE_GRASP_ITERATIONS` iterations.
    """
    t0 = time.perf_counter()
    reach, collect, scored, stats = select(instance)
    stats["select_s"] = time.perf_counter() - t0
    if collect is None:
        return fallback_result(
            instance, reach, coupling="utility", solver=solver, t0=t0, stats=stats
        )
    stats["utility"] = next(c["U"] for c in scored if c["air"] == collect.air)
    options = online_options(solver, time_limit, {**(solver_options or {}), **options})
    half = None if time_limit is None else max(time_limit - (time.perf_counter() - t0), 0.0) / 2
    ugv_walk, _, s_g = solve_layer_op(
        instance, "ugv", reach, collect.ground, solver, time_limit=half, seed=seed, options=options
    )
    if instance.is_team:
        uav_walks, uav_res, s_a = solve_air_team(
            instance, reach, collect.air, solver, time_limit=half, seed=seed, options=options
        )
        uav_walk = uav_walks[0]
    else:
        uav_walk, uav_res, s_a = solve_layer_op(
            instance, "uav", reach, collect.air, solver, time_limit=half, seed=seed, options=options
        )
    stats.update(s_g)
    stats.update(s_a)
    if instance.is_team:
        return team_result(
            instance,
            uav_walks,
            ugv_walk,
            collect,
            status=Status.FEASIBLE,
            coupling="utility",
            solver=stats["uav_team_solver"],
            t0=t0,
            stats=stats,
        )
    solver_name = uav_res.solver if uav_res is not None else solver
    return CoupledResult.from_walks(
        instance,
        uav_walk,
        ugv_walk,
        collect=collect,
        status=Status.FEASIBLE,
        coupling="utility",
        solver=solver_name,
        runtime_s=time.perf_counter() - t0,
        stats=stats,
    )
