"""GRASP with path relinking for the team orienteering problem (``grasp-top``).

After the GRASP-PR of Souffriau, Vansteenwegen, Vanden Berghe & Van Oudheusden (Networks
2010) for the TOP, on this package's single-vehicle kernels:

* **Construction** fills ``m`` routes in parallel: each step draws a node from the restricted
  candidate list of reward / cheapest feasible detour over every route (``alpha`` drawn per
  iteration from U[0, 1], 0 at iteration 0: pure greedy), then every route is shortened and
  filling resumes while shortening frees budget.
* **Elite perturbation** (``perturb``, default 0.9): once the elite pool is filled, an
  iteration starts with this probability from a random elite member that loses, with even
  odds, a random segment of every route (up to 60 % of its interior) or up to 60 % of all its
  visited nodes drawn at random, and is refilled without them. Up to 60 % rather than the
  single-vehicle GRASP's 30 %: on the 100-node p4 instances at 2 s the mean gap to the best
  known fell from 1.1 % to 0.1 % (8 runs, a loaded machine; 15 % gave 2.0 %, 90 % 0.2 %).
* **Local search** alternates the single-vehicle local search on each route (2-opt, or-opt,
  insert, exchange, insert-and-drop, remove-and-refill) with one visited set for the whole
  team, and moves between routes that shorten the pair (relocate one node, swap two), which
  frees budget for the next insertions; until neither improves.
* **Route recombination** (our addition, a fifth of the iterations once the pool holds two
  members): a team assembled from the elite's routes, greedily the route with the most
  reward from nodes not yet taken (with those nodes removed), then refilled.
* **Path relinking** from the new local optimum towards a random elite member (guiding nodes
  inserted by best ratio over all routes; over-budget routes shortened, then lose their
  worst initiating-only nodes); the best feasible intermediate gets the local search.
* **Stopping**: ``time_limit``, ``iterations``, ``target``, ``stop`` (the objects of
  :mod:`eace_opt.solvers.grasp.stop`) and the sum of all reachable rewards; checked between
  iterations, so a seed and an iteration count give the same routes.

The instance needs the direct start -> end move within the budget when ``m > 1`` (every
vehicle may then stay on it); instances whose vehicles would all need a detour through shared
nodes are refused in one line. At ``m = 1`` the answer is that of one vehicle's search.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any, cast

import numpy as np

from eace_opt.errors import InvalidParameterError
from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.solvers.grasp import stopping_rule, warm_up
from eace_opt.solvers.grasp.pool import ElitePool
from eace_opt.solvers.grasp.stop import (
    MultipleCriteria,
    SearchState,
    StoppingCriterion,
    TargetObjective,
)
from eace_opt.solvers.grasp.workspace import Problem
from eace_opt.solvers.options import check_flag, check_int, check_number
from eace_opt.solvers.registry import SolverFunction, register
from eace_opt.solvers.team_grasp.team import TeamSolution, TeamWorkspace

__all__ = ["check_team_grasp_options", "solve_grasp_top", "warm_up_team"]

RECOMBINE = 0.2
"""Share of the iterations that start from a team recombined from the elite's routes."""


def _reachable(instance: OPInstance, prob: Problem) -> Problem:
    """``prob`` with only the nodes some route can visit left insertable."""
    fits = instance.from_start + instance.to_end <= prob.arrays.limit
    prob.allowed &= fits
    return prob


def solve_grasp_top(
    instance: OPInstance,
    *,
    time_limit: float | None = None,
    seed: int | None = None,
    iterations: int | None = None,
    elite_size: int = 10,
    stop: StoppingCriterion | None = None,
    target: float | None = None,
    relink: bool = True,
    perturb: float = 0.9,
) -> Result:
    """Solve a team instance (``instance.vehicles`` routes) with GRASP and path relinking."""
    t0, c0 = time.perf_counter(), time.process_time()  # kernel loading counts in the limit
    compile_s = warm_up() + warm_up_team()
    if instance.is_team and not instance.fits(float(instance.dist[instance.start, instance.end])):
        raise InvalidParameterError(
            "grasp-top needs the direct start -> end move within the budget when there are "
            f"several vehicles (d = {instance.dist[instance.start, instance.end]:g} > "
            f"budget {instance.budget:g})",
            field="budget",
        )
    prob = _reachable(instance, Problem.of(instance))
    ws = TeamWorkspace(prob, instance.vehicles, np.random.default_rng(seed))
    total = ws.fixed + float(prob.arrays.rewards[prob.allowed].sum())
    base = stopping_rule(instance, time_limit, iterations, target, stop)
    criteria = MultipleCriteria((base, TargetObjective(total)))
    pool: ElitePool[TeamSolution] = ElitePool(elite_size)
    best: TeamSolution | None = None
    it = best_it = relinks = perturbations = recombinations = 0
    time_to_best = 0.0
    while it == 0 or not criteria.should_stop(
        SearchState(
            iteration=it,
            elapsed_s=time.perf_counter() - t0,
            best_objective=-math.inf if best is None else best.reward,
            last_improvement=best_it,
            cpu_s=time.process_time() - c0,
        )
    ):
        rng = ws.rng
        draw = rng.random()
        if it and len(pool.members) >= 2 and draw < RECOMBINE:
            start = ws.recombine(pool.members)
            recombinations += 1
        elif it and perturb > 0 and pool.members and rng.random() < perturb:
            start = ws.perturb(pool.members[int(rng.integers(len(pool.members)))])
            perturbations += 1
        else:
            start = ws.construct(0.0 if it == 0 else float(rng.random()))
        found = [ws.local_search(start)]
        if relink and pool.members:
            guide = pool.members[int(rng.integers(len(pool.members)))]
            linked = ws.relink(found[0], guide)
            relinks += 1
            if linked is not None:
                found.append(linked)
        for sol in found:
            pool.add(sol)
            if best is None or sol.key() > best.key():
                if best is None or sol.reward > best.reward:
                    best_it, time_to_best = it, time.perf_counter() - t0
                best = sol
        it += 1
    assert best is not None
    stats = {
        "iterations": it,
        "best_iteration": best_it,
        "time_to_best_s": time_to_best,
        "relinks": relinks,
        "perturbations": perturbations,
        "recombinations": recombinations,
        "seed": seed,
        "cpu_s": time.process_time() - c0,
        "compile_s": compile_s,
    }
    return Result.from_routes(
        instance,
        [[int(v) for v in r] for r in best.routes],
        status=Status.FEASIBLE,
        solver="grasp-top",
        runtime_s=time.perf_counter() - t0,
        stats=stats,
    )


_warm = False


def warm_up_team() -> float:
    """Load (or compile) the team kernels once per process, outside any solver clock; returns
    the seconds it took (0 after the first call)."""
    global _warm
    if _warm:
        return 0.0
    _warm = True
    t0 = time.perf_counter()
    coords = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 1.0], [1.0, -1.0], [2.0, -1.0], [3.0, 0.0]])
    inst = OPInstance.from_coords(coords, [0, 1, 2, 1, 3, 0], end=5, budget=5.0, vehicles=2)
    solve_grasp_top(inst, iterations=4, seed=0)
    return time.perf_counter() - t0


def check_team_grasp_options(options: Mapping[str, Any]) -> None:
    """Raise :class:`InvalidParameterError` naming the first option out of range."""
    if options.get("iterations") is not None:
        check_int(options["iterations"], "iterations", low=1)
    if options.get("target") is not None:
        check_number(options["target"], "target", low=-math.inf)
    if "relink" in options:
        check_flag(options["relink"], "relink")
    if "elite_size" in options:
        check_int(options["elite_size"], "elite_size")
    if "perturb" in options:
        check_number(options["perturb"], "perturb", high=1.0)
    stop = options.get("stop")
    if stop is not None and not isinstance(stop, StoppingCriterion):
        raise InvalidParameterError(f"must be a StoppingCriterion, got {stop!r}", field="stop")


register(
    "grasp-top",
    exact=False,
    team=True,
    check=check_team_grasp_options,
    description="GRASP with path relinking for the team OP (Souffriau et al. 2010), "
    "on the single-vehicle kernels",
    options=("iterations", "elite_size", "stop", "target", "relink", "perturb"),
)(cast(SolverFunction, solve_grasp_top))
