"""The exhaustive reference: both OPs solved exactly for every feasible collect candidate.

Given the collect pair the UAV-OP and the UGV-OP are independent, so the best coupled tour
is ``max_c OPT_uav(c) + OPT_ugv(π(c))`` over the feasible candidates ``c``. Each candidate's
sum is first bounded by the total reward of the two pruned closures; candidates whose bound
cannot beat the incumbent are skipped (exactness is kept), the others are solved in order of
decreasing bound. UGV-OPs are cached by their end node (several air nodes may share one).
"""

from __future__ import annotations

import time
from collections.abc import Hashable, Mapping
from typing import Any

from eace_opt.coupled_instance import CoupledInstance
from eace_opt.coupled_result import CoupledResult
from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.solvers.coupled.fallback import Reach, feasible_candidates
from eace_opt.solvers.coupled.utility import fallback_result
from eace_opt.solvers.registry import available_solvers
from eace_opt.solvers.registry import solve as solve_op

__all__ = ["default_exact_solver", "solve_exhaustive"]


def default_exact_solver() -> str:
    """``milp-gsec`` when registered, else ``milp-mtz``."""
    return "milp-gsec" if "milp-gsec" in available_solvers() else "milp-mtz"


def solve_exhaustive(
    instance: CoupledInstance,
    *,
    solver: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    solver_options: Mapping[str, Any] | None = None,
) -> CoupledResult:
    """Best sum of exact UAV-OP and UGV-OP optima over every feasible candidate.

    ``solver`` is used when it is a registered exact solver; any other name (the CLI default
    ``grasp`` included) is replaced by :func:`default_exact_solver`, recorded in ``stats``.
    """
    t0 = time.perf_counter()
    solvers = available_solvers()
    op_solver = solver if solver in solvers and solvers[solver].exact else default_exact_solver()
    reach = Reach.compute(instance)
    feas = feasible_candidates(instance, reach)
    stats: dict[str, Any] = {
        "candidates": len(instance.candidates),
        "feasible_candidates": len(feas),
        "op_solver": op_solver,
    }
    if not feas:
        return fallback_result(
            instance, reach, coupling="exhaustive", solver=op_solver, t0=t0, stats=stats
        )
    options = dict(solver_options or {})
    ops: dict[tuple[str, Hashable], OPInstance] = {}

    def op(layer: str, end: Hashable) -> OPInstance:
        key = (layer, end)
        if key not in ops:
            lg = reach.uav if layer == "uav" else reach.ugv
            s = instance.release[1] if layer == "uav" else instance.release[0]
            ops[key] = lg.op_instance(
                lg.index[s],
                lg.index[end],
                instance.uav_budget_m if layer == "uav" else instance.ugv_budget_m,
                d_start=reach.d_uav if layer == "uav" else reach.d_ugv,
                name=f"{instance.name}-{layer}",
            )
        return ops[key]

    order = []
    for a, _, _ in feas:
        g = instance.projection[a]
        cheap = float(op("uav", a).rewards.sum() + op("ugv", g).rewards.sum())
        order.append((cheap, a, g))
    order.sort(key=lambda t: -t[0])
    results: dict[tuple[str, Hashable], Result] = {}

    def solved(layer: str, end: Hashable) -> Result:
        key = (layer, end)
        if key not in results:
            left = None if time_limit is None else max(time_limit - (time.perf_counter() - t0), 0)
            results[key] = solve_op(
                op(layer, end), op_solver, time_limit=left, seed=seed, **options
            )
        return results[key]

    best: tuple[float, Hashable, Hashable, Result, Result] | None = None
    bound = 0.0
    proven = True
    solved_pairs = skipped = 0
    for cheap, a, g in order:
        if best is not None and cheap <= best[0] + 1e-9:
            skipped += 1
            bound = max(bound, cheap)
            continue
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            proven = False
            bound = max(bound, cheap)
            continue
        ra, rg = solved("uav", a), solved("ugv", g)
        solved_pairs += 1
        if not (ra.is_feasible and rg.is_feasible):
            proven = False
            bound = max(bound, cheap)
            continue
        proven &= ra.status is Status.OPTIMAL and rg.status is Status.OPTIMAL
        ub = (ra.bound if ra.bound is not None else cheap) + (
            rg.bound if rg.bound is not None else cheap
        )
        bound = max(bound, min(ub, cheap))
        total = ra.objective + rg.objective
        if best is None or total > best[0] + 1e-9:
            best = (total, a, g, ra, rg)
    stats.update(pairs_solved=solved_pairs, pairs_pruned=skipped, ops_solved=len(results))
    if best is None:
        reach_ = reach
        return CoupledResult.from_walks(
            instance,
            reach_.uav_walk_to(instance, order[0][1]),
            reach_.ugv_walk_to(instance, order[0][2]),
            collect=(order[0][2], order[0][1]),
            status=Status.TIME_LIMIT,
            coupling="exhaustive",
            solver=op_solver,
            runtime_s=time.perf_counter() - t0,
            bound=bound,
            stats=dict(
                stats, message="no OP solved in time; shortest paths to the best-bound pair"
            ),
        )
    _, a, g, ra, rg = best
    assert ra.walk is not None and rg.walk is not None
    return CoupledResult.from_walks(
        instance,
        ra.walk,
        rg.walk,
        collect=(g, a),
        status=Status.OPTIMAL if proven else Status.TIME_LIMIT if time_limit else Status.FEASIBLE,
        coupling="exhaustive",
        solver=op_solver,
        runtime_s=time.perf_counter() - t0,
        bound=max(bound, best[0]),
        stats=stats,
    )
