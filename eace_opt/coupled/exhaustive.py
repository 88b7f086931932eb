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
from dataclasses import dataclass, field
from typing import Any

from eace_opt.coupled.fallback import Reach, feasible_candidates
from eace_opt.coupled.instance import CoupledInstance
from eace_opt.coupled.result import CoupledResult
from eace_opt.coupled.team import solve_team_op, team_result
from eace_opt.coupled.utility import fallback_result
from eace_opt.instance import OPInstance
from eace_opt.pair import Pair
from eace_opt.result import Result, Status
from eace_opt.solvers.registry import available_solvers
from eace_opt.solvers.registry import solve as solve_op

__all__ = ["default_exact_solver", "solve_exhaustive"]


def default_exact_solver() -> str:
    """``milp-gsec`` when registered, else ``milp-mtz``."""
    return "milp-gsec" if "milp-gsec" in available_solvers() else "milp-mtz"


@dataclass
class _LayerOPs:
    """Each layer's OP per end node, built and solved once (UGV-OPs shared by several air
    nodes with the same projection)."""

    instance: CoupledInstance
    reach: Reach
    solver: str
    seed: int | None
    options: Mapping[str, Any]
    t0: float
    time_limit: float | None
    ops: dict[tuple[str, Hashable], OPInstance] = field(default_factory=dict)
    results: dict[tuple[str, Hashable], Result] = field(default_factory=dict)
    team_walks: dict[Hashable, tuple[tuple[Hashable, ...], ...]] = field(default_factory=dict)

    def op(self, layer: str, end: Hashable) -> OPInstance:
        """The pruned closure OP of ``layer`` from its release node to ``end``."""
        key = (layer, end)
        if key not in self.ops:
            inst, reach = self.instance, self.reach
            lg = reach.uav if layer == "uav" else reach.ugv
            s = inst.release[1] if layer == "uav" else inst.release[0]
            self.ops[key] = lg.op_instance(
                lg.index[s],
                lg.index[end],
                inst.uav_budget_m if layer == "uav" else inst.ugv_budget_m,
                d_start=reach.d_uav if layer == "uav" else reach.d_ugv,
                name=f"{inst.name}-{layer}",
            )
        return self.ops[key]

    def solved(self, layer: str, end: Hashable) -> Result:
        """The OP result of ``layer`` ending at ``end`` (the time left is its limit)."""
        key = (layer, end)
        if key not in self.results:
            tl = self.time_limit
            left = None if tl is None else max(tl - (time.perf_counter() - self.t0), 0)
            if layer == "uav" and self.instance.is_team:
                walks, res, _ = solve_team_op(
                    self.instance, self.op(layer, end), self.solver,
                    time_limit=left, seed=self.seed, options=self.options,
                )  # fmt: skip
                self.team_walks[end], self.results[key] = walks, res
                return res
            self.results[key] = solve_op(
                self.op(layer, end), self.solver, time_limit=left, seed=self.seed, **self.options
            )
        return self.results[key]


@dataclass
class _Search:
    """The best pair so far, the running upper bound and the counts of the candidate scan."""

    best: tuple[float, Hashable, Hashable, Result, Result] | None = None
    bound: float = 0.0
    proven: bool = True
    solved: int = 0
    skipped: int = 0


def solve_exhaustive(
    instance: CoupledInstance,
    *,
    solver: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    solver_options: Mapping[str, Any] | None = None,
    **options: Any,
) -> CoupledResult:
    """Best sum of exact UAV-OP and UGV-OP optima over every feasible candidate.

    ``solver`` is used when it is a registered exact solver; any other name (the CLI default
    ``grasp`` included) is replaced by :func:`default_exact_solver`, recorded in ``stats``.
    ``solver_options`` and any other keyword go to every OP solve.
    """
    t0 = time.perf_counter()
    solvers = available_solvers()
    op_solver = solver if solver in solvers and solvers[solver].exact else default_exact_solver()
    reach = Reach.compute(instance)
    feas = feasible_candidates(instance, reach)
    stats: dict[str, Any] = {
        "candidates": len(instance.candidates or ()),
        "feasible_candidates": len(feas),
        "op_solver": op_solver,
    }
    if not feas:
        return fallback_result(
            instance, reach, coupling="exhaustive", solver=op_solver, t0=t0, stats=stats
        )
    ops = _LayerOPs(
        instance, reach, op_solver, seed, {**(solver_options or {}), **options}, t0, time_limit
    )
    order = []
    for a, _, _ in feas:
        g = instance.projection[a]
        cheap = float(ops.op("uav", a).rewards.sum() + ops.op("ugv", g).rewards.sum())
        order.append((cheap, a, g))
    order.sort(key=lambda t: -t[0])
    search = _scan(order, ops, t0, time_limit)
    stats.update(
        pairs_solved=search.solved, pairs_pruned=search.skipped, ops_solved=len(ops.results)
    )
    return _exhaustive_result(instance, reach, order, search, op_solver, t0, time_limit, stats, ops)


def _scan(
    order: list[tuple[float, Hashable, Hashable]],
    ops: _LayerOPs,
    t0: float,
    time_limit: float | None,
) -> _Search:
    """Solve the candidates in order of decreasing bound, skipping those that cannot win."""
    sr = _Search()
    for cheap, a, g in order:
        if sr.best is not None and cheap <= sr.best[0] + 1e-9:
            sr.skipped += 1
            sr.bound = max(sr.bound, cheap)
            continue
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            sr.proven = False
            sr.bound = max(sr.bound, cheap)
            continue
        ra, rg = ops.solved("uav", a), ops.solved("ugv", g)
        sr.solved += 1
        if not (ra.is_feasible and rg.is_feasible):
            sr.proven = False
            sr.bound = max(sr.bound, cheap)
            continue
        sr.proven &= ra.status is Status.OPTIMAL and rg.status is Status.OPTIMAL
        ub = (ra.bound if ra.bound is not None else cheap) + (
            rg.bound if rg.bound is not None else cheap
        )
        sr.bound = max(sr.bound, min(ub, cheap))
        total = ra.objective + rg.objective
        if sr.best is None or total > sr.best[0] + 1e-9:
            sr.best = (total, a, g, ra, rg)
    return sr


def _exhaustive_result(
    instance: CoupledInstance,
    reach: Reach,
    order: list[tuple[float, Hashable, Hashable]],
    search: _Search,
    op_solver: str,
    t0: float,
    time_limit: float | None,
    stats: dict[str, Any],
    ops: _LayerOPs,
) -> CoupledResult:
    """The best pair's tour, or shortest paths to the best-bound pair when none was solved."""
    if search.best is None and instance.is_team:
        _, a, g = order[0]
        return team_result(
            instance,
            (reach.uav_walk_to(instance, a),) + ((),) * (instance.uavs - 1),
            reach.ugv_walk_to(instance, g),
            Pair(g, a),
            status=Status.TIME_LIMIT,
            coupling="exhaustive",
            solver=op_solver,
            t0=t0,
            stats=dict(stats, message="no OP solved in time; shortest paths"),
            bound=search.bound,
        )
    if search.best is None:
        _, a, g = order[0]
        return CoupledResult.from_walks(
            instance,
            reach.uav_walk_to(instance, a),
            reach.ugv_walk_to(instance, g),
            collect=Pair(g, a),
            status=Status.TIME_LIMIT,
            coupling="exhaustive",
            solver=op_solver,
            runtime_s=time.perf_counter() - t0,
            bound=search.bound,
            stats=dict(
                stats, message="no OP solved in time; shortest paths to the best-bound pair"
            ),
        )
    total, a, g, ra, rg = search.best
    if search.proven:
        status = Status.OPTIMAL
    else:
        status = Status.TIME_LIMIT if time_limit else Status.FEASIBLE
    if instance.is_team:
        assert rg.walk is not None
        return team_result(
            instance,
            ops.team_walks[a],
            tuple(rg.walk),
            Pair(g, a),
            status=status,
            coupling="exhaustive",
            solver=op_solver,
            t0=t0,
            stats=stats,
            bound=max(search.bound, total),
        )
    assert ra.walk is not None and rg.walk is not None
    return CoupledResult.from_walks(
        instance,
        ra.walk,
        rg.walk,
        collect=Pair(g, a),
        status=status,
        coupling="exhaustive",
        solver=op_solver,
        runtime_s=time.perf_counter() - t0,
        bound=max(search.bound, total),
        stats=stats,
    )
