"""Our method with coverage-aware rewards (``MissionConfig(rewards="coverage")``).

The paper's OPs sum node gains, so overlapping views and voxels both robots see count
several times. Here every node carries its coverage set (the unknown voxels it would
observe, :class:`~eace_opt.mapping.coverage.CoverageCache`) and a tour's reward is the
size of the union over both robots' routes:

1. the collect pair is Algorithm 2's (eq. (1) on the current gains);
2. sequential OPs with the union objective (:func:`~eace_opt.solvers.coverage.solve_coverage`):
   the UAV route first, then the UGV route on the voxels the UAV will not see; and the
   reverse order; the order with the larger union is kept (ties: UAV first);
3. the planned gains are the UAV route's union and the UGV route's voxels beyond it (their
   sum is the tour's union), so the planned-vs-realised ratio compares distinct voxels.
"""

from __future__ import annotations

import time
from collections.abc import Hashable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from eace_opt.coupled.fallback import Reach
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.utility import fallback_result, select_collect
from eace_opt.exploration.context import PlanningContext
from eace_opt.exploration.plan import TourPlan
from eace_opt.instance import OPInstance
from eace_opt.mapping.coverage import CoverageCache
from eace_opt.pair import Pair
from eace_opt.result import Status
from eace_opt.roadmap.layers import NodeId
from eace_opt.solvers.coverage import CoverageRoute, route_voxels, solve_coverage

__all__ = ["COVERAGE_ITERATIONS", "SOLVER_NAME", "plan_coverage"]

COVERAGE_ITERATIONS = 10
"""GRASP iterations per coverage OP (two OPs per order, two orders per tour)."""

SOLVER_NAME = "coverage-grasp"


def _caches(m: PlanningContext) -> tuple[CoverageCache[NodeId], CoverageCache[NodeId]]:
    uav, ugv = m.gains.uav, m.gains.ugv
    if not isinstance(uav, CoverageCache) or not isinstance(ugv, CoverageCache):
        raise ValueError("coverage rewards need the gain state built with rewards='coverage'")
    return uav, ugv


def _sets(cache: CoverageCache[NodeId], ids: Sequence[Hashable]) -> list[NDArray[np.int32]]:
    """Coverage set of each closure node (empty for nodes without a cached gain)."""
    empty = np.zeros(0, dtype=np.int32)
    return [cache.voxels(u) if u in cache else empty for u in ids]  # type: ignore[arg-type]


def _sequential(
    first: tuple[OPInstance, list[NDArray[np.int32]]],
    second: tuple[OPInstance, list[NDArray[np.int32]]],
    seed: int,
) -> tuple[CoverageRoute, CoverageRoute]:
    """First robot's union route, then the second's on the voxels the first will not see."""
    a = solve_coverage(first[0], first[1], seed=seed, iterations=COVERAGE_ITERATIONS)
    seen = route_voxels(first[1], a.route)
    b = solve_coverage(second[0], second[1], seen, seed=seed, iterations=COVERAGE_ITERATIONS)
    return a, b


def _fallback_plan(m: PlanningContext, inst: CoupledInstance, reach: Reach, t0: float) -> TourPlan:
    """Algorithm 2's fallback; the planned gain is the union of the UGV walk's sets."""
    res = fallback_result(
        inst, reach, coupling="utility", solver=SOLVER_NAME, t0=t0, stats={"rewards": "coverage"}
    )
    _, ugv = _caches(m)
    gain = len(route_voxels(_sets(ugv, res.ugv_walk), range(len(res.ugv_walk))))
    return TourPlan(
        kind="fallback",
        ugv_walk=tuple(res.ugv_walk),
        release=Pair(*inst.release),
        instance=inst,
        result=res,
        planned_ugv_gain=float(gain),
        info={"status": str(res.status), "rewards": "coverage", "planned_union": gain},
    )


def plan_coverage(m: PlanningContext, inst: CoupledInstance) -> TourPlan:
    """One tour with coverage-aware rewards on the coupled instance ``inst``."""
    t0 = time.perf_counter()
    reach = Reach.compute(inst)
    collect, scored = select_collect(inst, reach)
    if collect is None:
        return _fallback_plan(m, inst, reach, t0)
    uav_cache, ugv_cache = _caches(m)
    rel_ground, rel_air = inst.release
    name = inst.name
    uav_op = reach.uav.op_instance(
        reach.uav.index[rel_air], reach.uav.index[collect.air], inst.uav_budget_m,
        d_start=reach.d_uav, name=f"{name}-uav",
    )  # fmt: skip
    ugv_op = reach.ugv.op_instance(
        reach.ugv.index[rel_ground], reach.ugv.index[collect.ground], inst.ugv_budget_m,
        d_start=reach.d_ugv, name=f"{name}-ugv",
    )  # fmt: skip
    uav = (uav_op, _sets(uav_cache, uav_op.node_ids or ()))
    ugv = (ugv_op, _sets(ugv_cache, ugv_op.node_ids or ()))
    seed = m.next_seed()
    a_uav, b_ugv = _sequential(uav, ugv, seed)
    a_ugv, b_uav = _sequential(ugv, uav, seed)
    uav_first = a_uav.value + b_ugv.value >= a_ugv.value + b_uav.value
    # The robot planned second is credited only with the voxels beyond the first one's.
    r_uav, r_ugv = (a_uav, b_ugv) if uav_first else (b_uav, a_ugv)
    res = CoupledResult.from_walks(
        inst,
        uav_op.expand(r_uav.route),
        ugv_op.expand(r_ugv.route),
        collect=collect,
        status=Status.FEASIBLE,
        coupling="utility",
        solver=SOLVER_NAME,
        runtime_s=time.perf_counter() - t0,
        stats={"rewards": "coverage"},
    )
    info = _info(inst, scored, a_uav.value + b_ugv.value, a_ugv.value + b_uav.value, uav_first)
    return TourPlan(
        kind="coupled",
        uav_walk=tuple(res.uav_walk),
        ugv_walk=tuple(res.ugv_walk),
        release=Pair(rel_ground, rel_air),
        collect=collect,
        instance=inst,
        result=res,
        planned_uav_gain=float(r_uav.value),
        planned_ugv_gain=float(r_ugv.value),
        info=dict(info, solver_runtime_s=res.runtime_s, planned_sum=res.objective),
    )


def _info(
    inst: CoupledInstance,
    scored: list[dict[str, Any]],
    uav_first: int,
    ugv_first: int,
    chose_uav: bool,
) -> dict[str, Any]:
    """Tour record fields of a coverage-aware plan."""
    return {
        "status": str(Status.FEASIBLE),
        "rewards": "coverage",
        "order": "uav-first" if chose_uav else "ugv-first",
        "union_uav_first": uav_first,
        "union_ugv_first": ugv_first,
        "planned_union": max(uav_first, ugv_first),
        "candidates": len(inst.candidates or ()),
        "feasible_candidates": len(scored),
        "uav_nodes": inst.uav_graph.number_of_nodes(),
        "ugv_nodes": inst.ugv_graph.number_of_nodes(),
    }
