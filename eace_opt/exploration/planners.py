"""Per-tour planner of our method (Algorithm 2, or another coupling, via ``solve_coupled``).

A planner reads the mission state through a
:class:`~eace_opt.exploration.context.PlanningContext` (roadmap with fresh gains, release
pair, generator) and returns a :class:`~eace_opt.exploration.plan.TourPlan`; it never moves
the robots. The baselines live in :mod:`eace_opt.exploration.baselines` and share these
helpers.
"""

from __future__ import annotations

from typing import Any

import networkx as nx

from eace_opt.coupled import CoupledResult, solve_coupled
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.exploration.context import PlanningContext
from eace_opt.exploration.coverage_plan import plan_coverage
from eace_opt.exploration.plan import TourPlan
from eace_opt.pair import Pair
from eace_opt.solvers.registry import available_solvers

__all__ = [
    "EXACT_COUPLINGS",
    "coupled_instance",
    "plan_ours",
    "reposition_plan",
    "resolve_solver",
    "solve_tour",
]


def resolve_solver(name: str) -> str:
    """Registry name of an OP solver; ``"exact"`` means the strongest registered MILP."""
    if name != "exact":
        return name
    names = available_solvers()
    for cand in ("milp-gsec", "milp-flow", "milp-mtz"):
        if cand in names:
            return cand
    raise ValueError("no exact OP solver is registered")


def coupled_instance(m: PlanningContext, release: Pair) -> CoupledInstance:
    """The roadmap's coupled instance of this tour, with GetCandidates' candidate set."""
    name = f"{m.world_name}-{m.cfg.method}-s{m.cfg.seed}-t{m.tour_index:03d}"
    return m.prm.to_coupled_instance(release, candidates=m.candidates(), name=name)


def reposition_plan(m: PlanningContext) -> TourPlan:
    """The UGV has no aerial projection above it: drive to the nearest ground node with one.

    Returns an idle plan when no such node is reachable.
    """
    g = m.prm.ugv_graph
    targets = set(m.prm.projection.values())
    if m.ugv_node is None or m.ugv_node not in g:
        return TourPlan("idle", ugv_walk=(), info={"reason": "UGV is not on the roadmap"})
    dist, paths = nx.single_source_dijkstra(g, m.ugv_node, weight="length")
    reach = [(d, u) for u, d in dist.items() if u in targets and u != m.ugv_node]
    if not reach:
        return TourPlan("idle", ugv_walk=(m.ugv_node,), info={"reason": "no rendezvous node"})
    _, best = min(reach, key=lambda t: (t[0], str(t[1])))
    return TourPlan("reposition", ugv_walk=tuple(paths[best]), info={"target": best})


EXACT_COUPLINGS = ("joint", "exhaustive")
"""Couplings run under ``MissionConfig.coupling_time_limit`` per tour."""


def solve_tour(m: PlanningContext, inst: CoupledInstance) -> CoupledResult:
    """The tour's coupled result with the mission's coupling.

    ``utility`` and ``value`` run under ``solver_time_limit``; the exact couplings under
    ``coupling_time_limit``, and ``joint`` starts from Algorithm 2's tour (same seed).
    """
    coupling, seed = m.cfg.coupling, m.next_seed()
    solver = resolve_solver(m.cfg.solver)

    def run(name: str, time_limit: float | None, **extra: Any) -> CoupledResult:
        return solve_coupled(
            inst,
            coupling=name,
            solver=solver,
            time_limit=time_limit,
            seed=seed,
            solver_options=m.cfg.op_options(),
            **extra,
        )

    if coupling == "value" and m.cfg.lookahead > 0:
        return run(
            coupling,
            m.cfg.solver_time_limit,
            lookahead=m.cfg.lookahead,
            lookahead_m=m.cfg.lookahead_m,
        )
    if coupling not in EXACT_COUPLINGS:
        return run(coupling, m.cfg.solver_time_limit)
    extra: dict[str, Any] = {}
    if coupling == "joint":
        extra["initial"] = run("utility", m.cfg.solver_time_limit)
    return run(coupling, m.cfg.coupling_time_limit, **extra)


def _coupling_info(res: CoupledResult) -> dict[str, Any]:
    """What a non-default coupling adds to the tour record: bound, gap, its own counts."""
    if res.coupling == "utility":
        return {}
    info: dict[str, Any] = {"coupling": res.coupling}
    if res.bound is not None:
        info.update(bound=res.bound, gap=res.gap)
    for key in ("start_objective", "utility_objective", "pairs_evaluated", "pairs_pruned"):
        if key in res.stats:
            info[key] = res.stats[key]
    return info


def plan_ours(m: PlanningContext) -> TourPlan:
    """Our method: Algorithm 2 (or the configured coupling) on the current roadmap."""
    if m.ugv_node is None or m.uav_node is None:
        return reposition_plan(m)
    release = Pair(m.ugv_node, m.uav_node)
    inst = coupled_instance(m, release)
    if m.cfg.team_uavs > 1:
        inst = inst.replace(**m.cfg.team_params())
    if m.cfg.rewards == "coverage":
        return plan_coverage(m, inst)
    res = solve_tour(m, inst)
    candidates = inst.candidates
    assert candidates is not None  # CoupledInstance fills in the default candidate set
    return TourPlan(
        kind="fallback" if res.fallback else "coupled",
        uav_walk=tuple(res.uav_walk),
        ugv_walk=tuple(res.ugv_walk),
        release=release,
        collect=None if res.collect is None else Pair(*res.collect),
        instance=inst,
        result=res,
        planned_uav_gain=res.uav_reward,
        planned_ugv_gain=res.ugv_reward,
        info={
            "status": str(res.status),
            "solver_runtime_s": res.runtime_s,
            "candidates": len(candidates),
            "uav_nodes": inst.uav_graph.number_of_nodes(),
            "ugv_nodes": inst.ugv_graph.number_of_nodes(),
            **_coupling_info(res),
        },
        **(_team_fields(res) if res.is_team else {}),
    )


def _team_fields(res: CoupledResult) -> dict[str, Any]:
    """The team walks and times of a tour with several UAVs (:class:`TourPlan` fields)."""
    return {
        "uav_walks": tuple(tuple(w) for w in res.uav_walks),
        "takeoff_s": tuple(res.takeoff_s),
        "dwell_s": tuple(tuple(d) for d in res.dwell_s),
    }
