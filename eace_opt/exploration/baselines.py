"""The two baselines of the paper's §IV, on the same map, sensors, roadmap and OP solvers.

- **UAV-only** (single-UAV ablation): no UGV; a static charger at the origin; every tour is a
  closed UAV OP tour from and to the air node above the charger with the same budget τ̄·v_uav.
- **TERRA**, adapted as the paper describes: the UGV picks the next release point by eq. (1)
  with λ = 0 and no budget (the candidate air node of maximum gain among those whose ground
  projection it can reach), drives there sensing with its LiDAR, releases the UAV for a closed
  OP tour returning to the same point and waits (sequential: the UGV is idle while the UAV
  flies). Without a reachable candidate the UGV repositions by Algorithm 2's fallback rule.
"""

from __future__ import annotations

from collections.abc import Hashable

import networkx as nx

from eace_opt.coupled.fallback import Reach, fallback_target
from eace_opt.exploration.context import PlanningContext
from eace_opt.exploration.plan import TourPlan
from eace_opt.exploration.planners import coupled_instance, reposition_plan, resolve_solver
from eace_opt.instance import OPInstance
from eace_opt.pair import Pair
from eace_opt.solvers.registry import solve
from eace_opt.validation import validate

__all__ = ["closed_uav_tour", "plan_terra", "plan_uav_only"]

_TOL = 1e-9


def closed_uav_tour(
    m: PlanningContext, depot: Hashable
) -> tuple[tuple[Hashable, ...], float, dict]:
    """Best closed UAV tour from ``depot`` within τ̄·v_uav by the configured OP solver.

    Only air nodes within half the budget (path length) can lie on a closed tour, so the OP
    is built on that ball of the UAV layer; this is exact, not a heuristic cut. Returns the
    expanded roadmap walk (``(depot,)``: take off and scan only; ``()``: stay), its reward
    and solver info.
    """
    g = m.prm.uav_graph
    budget = m.cfg.uav.budget_m
    dist = nx.single_source_dijkstra_path_length(
        g, depot, cutoff=budget / 2 + _TOL, weight="length"
    )
    rewards = {u: float(g.nodes[u].get("reward", 0.0)) for u in dist}
    if not any(r > 0 for r in rewards.values()):
        return (), 0.0, {"reason": "no positive gain within half the budget"}
    sub = g.subgraph(list(dist))
    inst = OPInstance.from_roadmap(
        sub, rewards, start=depot, end=depot, budget=budget, weight="length", name="uav-tour"
    )
    solver = resolve_solver(m.cfg.solver)
    res = solve(
        inst,
        solver,
        time_limit=m.cfg.solver_time_limit,
        seed=m.next_seed(),
        **m.cfg.op_options(),
    )
    rep = validate(inst, res)
    info = {
        "status": str(res.status),
        "solver_runtime_s": res.runtime_s,
        "op_nodes": inst.num_nodes,
        "op_valid": rep.ok,
        "op_violations": list(rep.violations),
    }
    walk = tuple(res.walk or ())
    if len(walk) < 2:
        # Nothing worth a flight: the UAV only takes off and scans at the depot.
        return ((depot,), rewards[depot], info) if rewards[depot] > 0 else ((), 0.0, info)
    return walk, float(res.objective), info


def plan_uav_only(m: PlanningContext) -> TourPlan:
    """UAV-only: one closed OP tour from the static charger at the origin."""
    if m.depot is None or m.depot.air is None:
        return TourPlan("idle", info={"reason": "no air node at the charger"})
    ground, air = m.depot
    walk, reward, info = closed_uav_tour(m, air)
    return TourPlan(
        "uav-only",
        uav_walk=walk,
        uav_depot=Pair(ground if ground in m.prm.ugv_graph else None, air),
        planned_uav_gain=reward,
        info=info,
    )


def plan_terra(m: PlanningContext) -> TourPlan:
    """TERRA: drive to the best release point (eq. (1), λ = 0, no budget), then a closed tour."""
    if m.ugv_node is None or m.uav_node is None:
        return reposition_plan(m)
    release = Pair(m.ugv_node, m.uav_node)
    inst = coupled_instance(m, release)
    reach = Reach.compute(inst)
    candidates = inst.candidates
    assert candidates is not None  # CoupledInstance fills in the default candidate set
    best: tuple[float, Hashable] | None = None
    for a in candidates:
        g = inst.projection[a]
        if reach.d_ugv[reach.ugv.index[g]] < float("inf"):
            u = inst.uav_reward(a)  # U = S^uav · exp(-0 · Δ) = S^uav
            if best is None or u > best[0]:
                best = (u, a)
    if best is None:
        m.refresh_ground_gains()  # the fallback looks at ground gains too
        inst = coupled_instance(m, release)
        reach = Reach.compute(inst)
        target, reason, node = fallback_target(inst, reach)
        walk = reach.ugv_walk_to(inst, target)
        return TourPlan(
            "fallback",
            ugv_walk=walk,
            release=Pair(*inst.release),
            info={"reason": f"no reachable release candidate; fallback to {reason} {node!r}"},
        )
    air = best[1]
    ground = inst.projection[air]
    drive = reach.ugv_walk_to(inst, ground)
    walk, reward, info = closed_uav_tour(m, air)
    info.update(release_gain=best[0], candidates=len(candidates))
    return TourPlan(
        "terra",
        uav_walk=walk,
        ugv_walk=drive,
        sequential=True,
        release=Pair(ground, air),
        collect=Pair(ground, air),
        uav_depot=Pair(ground, air),
        planned_uav_gain=reward,
        info=info,
    )
