"""The air layer of a tour with several UAVs: a team orienteering problem (TOP).

Given the collect pair, the k UAV paths v'_rel -> v'_col share one reward set: they are the
TOP on the UAV layer's pruned closure (the same nodes and distances as the one-UAV OP of
:meth:`~eace_opt.coupled.layers.LayerGraph.op_instance`) with ``vehicles = k`` and the
per-UAV budget τ̄·v_uav, solved by a registered team solver (``grasp-top``, or ``milp-top``
when an exact solver is asked for). Each route is expanded to a walk on the layer along
shortest paths; a route that collects nothing beyond its ends is dropped (that UAV stays on
the UGV) unless every route is such, and :func:`~eace_opt.coupled.schedule.schedule_flights`
then times the take-offs so that the flights keep their separation.
"""

from __future__ import annotations

import time
from collections.abc import Hashable, Mapping, Sequence
from typing import Any

import numpy as np

from eace_opt.coupled.fallback import Reach
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.result import CoupledResult, credited_rewards
from eace_opt.coupled.schedule import schedule_flights
from eace_opt.instance import OPInstance
from eace_opt.pair import Pair
from eace_opt.result import Result, Status
from eace_opt.solvers.registry import available_solvers
from eace_opt.solvers.registry import solve as solve_op

__all__ = ["ONLINE_TEAM_ITERATIONS", "solve_air_team", "team_result", "team_solver"]

ONLINE_TEAM_ITERATIONS = 50
"""grasp-top iterations per TOP when neither a time limit nor an iteration budget is given
(the same online budget as one UAV's GRASP)."""

Walk = tuple[Hashable, ...]


def team_solver(solver: str) -> str:
    """The team solver standing for ``solver``: itself when it solves the TOP, ``milp-top``
    for another exact solver, ``grasp-top`` otherwise."""
    infos = available_solvers()
    info = infos.get(solver)
    if info is not None and info.team:
        return solver
    if info is not None and info.exact and "milp-top" in infos:
        return "milp-top"
    return "grasp-top"


def team_options(name: str, time_limit: float | None, options: Mapping[str, Any]) -> dict[str, Any]:
    """``options`` for the team solver ``name`` (single-vehicle-only keys dropped);
    ``grasp-top`` without a limit gets :data:`ONLINE_TEAM_ITERATIONS` iterations."""
    known = set(available_solvers()[name].options)
    out = {k: v for k, v in options.items() if k in known}
    if name == "grasp-top" and time_limit is None and not {"iterations", "stop"} & set(out):
        out["iterations"] = ONLINE_TEAM_ITERATIONS
    return out


def solve_air_team(
    instance: CoupledInstance,
    reach: Reach,
    end: Hashable,
    solver: str,
    *,
    time_limit: float | None,
    seed: int | None,
    options: Mapping[str, Any],
) -> tuple[tuple[Walk, ...], Result | None, dict[str, Any]]:
    """The k UAV walks v'_rel -> ``end`` of the air TOP, the TOP result and stats.

    Without routes from the solver (error, time limit without incumbent) the first UAV takes
    the shortest path and the others stay on the UGV.
    """
    lg = reach.uav
    t0 = time.perf_counter()
    op = lg.op_instance(
        lg.index[instance.release[1]],
        lg.index[end],
        instance.uav_budget_m,
        d_start=reach.d_uav,
        name=f"{instance.name}-uav",
    )
    walks, res, stats = solve_team_op(
        instance, op, solver, time_limit=time_limit, seed=seed, options=options
    )
    stats["uav_op_s"] = time.perf_counter() - t0
    if not (res.is_feasible and res.routes):
        stats["uav_op_message"] = str(res.stats.get("message", "no routes; shortest path kept"))
        return (reach.uav_walk_to(instance, end),) + ((),) * (instance.uavs - 1), res, stats
    return walks, res, stats


def solve_team_op(
    instance: CoupledInstance,
    op: OPInstance,
    solver: str,
    *,
    time_limit: float | None,
    seed: int | None,
    options: Mapping[str, Any],
    rival: bool = True,
) -> tuple[tuple[Walk, ...], Result, dict[str, Any]]:
    """The TOP with ``instance.uavs`` vehicles on the one-UAV closure OP ``op`` (a roadmap
    OP of the UAV layer), its walks (``()`` when the solver gave no routes) and stats.

    A heuristic team solver's answer is compared with :func:`sequential_routes` unless
    ``rival`` is off (the value coupling's screening of other pairs: the pair it keeps is
    solved again with the rival, so the guarantee holds for every answer it returns)."""
    top = OPInstance(
        rewards=op.rewards,
        dist=op.dist,
        start=op.start,
        end=op.end,
        budget=op.budget,
        vehicles=instance.uavs,
        name=f"{instance.name}-uav-top",
        coords=op.coords,
        node_ids=op.node_ids,
    )
    name = team_solver(solver)
    share = None if time_limit is None else time_limit / 2
    res = solve_op(top, name, time_limit=share, seed=seed, **team_options(name, share, options))
    one_by_one = None
    if rival and not available_solvers()[name].exact and not op.is_trivially_infeasible:
        one_by_one = sequential_routes(top, solver, time_limit=share, seed=seed, options=options)
        if one_by_one.objective > res.objective + 1e-9 or not res.is_feasible:
            res = one_by_one
    stats: dict[str, Any] = {
        "uav_op_nodes": top.num_nodes,
        "uav_op_status": res.status.value,
        "uav_team_solver": name,
    }
    if res.bound is not None:
        stats["uav_op_bound"] = res.bound
    k = instance.uavs
    if not (res.is_feasible and res.routes):
        return ((),) * k, res, stats
    routes = [tuple(r) for r in res.routes] + [()] * (k - len(res.routes))
    useful = [r for r in routes if r and len(set(r) - {op.start, op.end}) > 0]
    if not useful:
        useful = [routes[0] or (op.start, op.end)]
    walks = tuple(op.expand(r) for r in useful) + ((),) * (k - len(useful))
    return walks, res, stats


def sequential_routes(
    top: OPInstance,
    solver: str,
    *,
    time_limit: float | None,
    seed: int | None,
    options: Mapping[str, Any],
) -> Result:
    """One route per vehicle in turn, each by the one-vehicle ``solver`` on the rewards the
    earlier routes left (the first is the one-UAV answer): the team heuristic's rival, so a
    team never collects less than one UAV would for the same collect pair."""
    infos = available_solvers()
    name = solver if solver in infos and not infos[solver].team else "grasp"
    known = set(available_solvers()[name].options)
    opts = {k: v for k, v in options.items() if k in known}
    if name == "grasp" and time_limit is None and not {"iterations", "stop"} & set(opts):
        opts["iterations"] = ONLINE_TEAM_ITERATIONS
    t0 = time.perf_counter()
    rewards = np.array(top.rewards, dtype=float)
    routes: list[tuple[int, ...]] = []
    each = None if time_limit is None else time_limit / top.vehicles
    for _ in range(top.vehicles):
        one = top.replace(vehicles=1, rewards=rewards.copy())
        res = solve_op(one, name, time_limit=each, seed=seed, **opts)
        trivial = (top.start,) if top.start == top.end else (top.start, top.end)
        route = tuple(res.route) if res.is_feasible and res.route else trivial
        routes.append(route)
        rewards[list(route)] = 0.0
    return Result.from_routes(
        top, routes, status=Status.FEASIBLE, solver=f"{name}-sequential",
        runtime_s=time.perf_counter() - t0,
    )  # fmt: skip


def team_result(
    instance: CoupledInstance,
    walks: Sequence[Walk],
    ugv_walk: Walk,
    collect: Pair,
    *,
    status: Status,
    coupling: str,
    solver: str,
    t0: float,
    stats: dict[str, Any],
    bound: float | None = None,
) -> CoupledResult:
    """The team result of ``walks``: a walk that adds no reward to the ones before it stays
    on the UGV (one walk always flies), then take-offs are scheduled and repaired for
    separation."""
    ugv_time = instance.path_length("ugv", ugv_walk) / instance.v_ugv if instance.v_ugv else 0.0
    credits = credited_rewards(instance.uav_graph, walks)
    kept = [w if c > 0 else () for w, c in zip(walks, credits, strict=True)]
    if not any(kept):
        kept = [next((w for w in walks if w), ())] + [()] * (len(walks) - 1)
    sched = schedule_flights(instance, kept, ugv_time)
    stats = dict(stats, grounded=sched.grounded, schedule_delays=sched.delays)
    if sched.grounded and status is Status.OPTIMAL:
        status = Status.FEASIBLE
    return CoupledResult.from_team_walks(
        instance,
        sched.walks,
        ugv_walk,
        takeoff_s=sched.takeoff_s,
        landing_s=sched.landing_s,
        dwell_s=sched.dwell_s,
        collect=collect,
        status=status,
        coupling=coupling,
        solver=solver,
        runtime_s=time.perf_counter() - t0,
        bound=bound,
        stats=stats,
    )
