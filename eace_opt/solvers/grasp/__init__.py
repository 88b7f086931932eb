"""GRASP with path relinking for the orienteering problem (after Campos et al., JORS 2014).

Campos, Martí, Sánchez-Oro and Duarte combine several randomised constructions, a local
search over two neighbourhoods and path relinking over an elite pool. Their exact
definitions were not available to us; the choices below are ours and are what a strong OP
heuristic needs.

Design
------
* **Representation.** A route is an int array from start to end; a closed tour repeats the
  depot at both ends, so tours and open paths share every move (endpoints fixed). Roadmap
  instances are solved on their metric closure and expanded by :meth:`Result.from_route`.
  Nodes with zero reward and the endpoints are never inserted. Constructions grow
  :meth:`OPInstance.base_route` (a shortest start-end path when the direct move is too
  long); on a non-metric instance the expanded greedy route of the metric closure
  (:func:`~eace_opt.solvers.greedy.closure_route`) replaces the result when it is better.
* **Constructions** (``construction=``): ``"greedy-random"`` (RCL on reward / cheapest
  detour, threshold ``g_max - alpha (g_max - g_min)``), ``"random-greedy"`` (best ratio in a
  random sample of ``ceil((1 - alpha) |CL|)`` candidates), ``"score"`` (RCL on reward alone),
  ``"segment"`` (greedy-random filling, then insertions that remove a path segment when the
  budget is exceeded, RCL on the reward gain), and ``"mixed"`` (default: one of the four drawn
  per iteration). Each construction alternates filling with 2-opt/or-opt while shortening
  frees budget. ``alpha`` is fixed, or drawn per iteration from U[0, 1] when ``None``
  (default). Iteration 0 is always the pure greedy ratio construction.
* **Elite perturbation** (``perturb=``, default 0.9; our addition, not from the paper): once
  the elite pool is non-empty, an iteration starts with this probability from a random elite
  member with a random path segment (up to 30 % of its nodes) removed and refilled by the
  drawn construction rule with those nodes forbidden, instead of from the empty route. Full
  restarts alone were too slow to reach best-known values on the 200-400-node OPLib
  instances within 10 s; perturbing elite routes keeps GRASP's randomised constructions but
  spends the local search near good solutions.
* **Local search** alternates the two neighbourhoods until neither improves: length at a fixed
  node set (first-improvement 2-opt and or-opt of 1-3 nodes, reversed or not, endpoints
  fixed; 2-opt only when distances are symmetric) and reward (insert the best reward/detour
  node that fits, with O(1) updates of every candidate's cheapest insertion; exchange a
  visited node for an unvisited one when the reward rises, or stays equal with a shorter
  route; remove one or two consecutive nodes and refill greedily with them forbidden,
  accepted when lexicographically better in (reward, -length)).
* **Path relinking.** An elite pool (``elite_size``, default 10) admits a solution better than
  the best, or better than the worst and at least two nodes (symmetric difference) away from
  every member; it replaces the most similar worse member. After each iteration the new
  local optimum is relinked with a random elite member in both directions: insert guiding
  nodes by best ratio, shorten and drop initiating-only nodes with the worst reward / saving
  while over budget; the best intermediate gets the local search.
* **Stopping** through :mod:`eace_opt.solvers.grasp.stop` objects (``stop=``), combined with
  ``time_limit`` (MaxRuntime), ``iterations`` (MaxIterations), ``target`` (TargetObjective)
  and the sum of all rewards (nothing can beat it). Without any of them the search runs
  ``DEFAULT_ITERATIONS`` iterations. The criteria are checked between iterations only, so
  the same seed and the same iteration count give the same route.
* **Randomness** comes from one ``numpy.random.default_rng(seed)``: it draws ``alpha``, the
  construction, the elite partner and arrays of uniforms handed to the compiled kernels.
* **Speed.** Distances are one contiguous matrix (plus its transpose when asymmetric, so
  every insertion scan reads rows); candidate insertion costs are updated in O(1) per
  insertion; the inner loops are compiled with numba, about 120 times faster than the same
  code in plain Python with identical routes (``benchmarks/results/heuristic_numba.md``).
  The kernels are loaded once per process before the clock starts (the first compilation,
  cached on disk, takes tens of seconds; reported as ``compile_s`` in the stats, 0 once
  loaded). Symmetric and asymmetric matrices share one compiled signature.
* **Large instances** (``granular=None`` picks this from :data:`GRANULAR_MIN_NODES` = 401
  nodes on; smaller instances run the dense kernels above, unchanged): the kernels of
  :mod:`.granular` read the instance's own read-only matrix (no copy: for pla7397 a float64
  copy would be 438 MB, a float32 one 219 MB, this 0) and ``k``-nearest neighbour lists
  (``neighbours``, default 12, ``O(n k)`` memory). Insertions, 2-opt and or-opt only try
  moves that create an edge to a neighbour; a node swap finds the cheapest route node to give
  up by binary search over sorted savings; when no node next to the route fits, one
  whole-route pricing pass lets the route reach another cluster (only route edges long
  enough to take a node are scanned). Prices and don't-look bits carry over between the
  steps of a local search: after a move only the nodes next to its changed edges are
  re-priced and looked at again, so a step costs about as much as its change, not
  ``O(n k)``; constructions, which cost ``O(n^2)``, are drawn less often as ``n`` grows
  (:func:`granular_perturb`). The first construction is a
  tour of every node with the worst reward / saving dropped to the budget; later iterations
  perturb elite routes (segments of at most 64 nodes) or grow a route from the depot. There
  is no path relinking on this path (its walk costs ``O(n m)`` per step); instead, after
  ``restart`` (:data:`GRANULAR_RESTART`) iterations without a better route the elite pool is
  emptied, so the search grows a fresh route in another basin (the best is kept). The
  memory GRASP needs beyond the instance is estimated before anything is allocated
  (:func:`memory_estimate`; :class:`eace_opt.memory.InsufficientMemoryError` when it does not
  fit), ``time_to_first_s`` in the stats is the time to the first complete solution, and
  every answer passes the validator before it is returned (:func:`checked`).
* **Modules.** :mod:`.arrays` (the bundled read-only inputs, random stream, route measures),
  :mod:`.moves` (insertion, removal, 2-opt, or-opt), :mod:`.construct`, :mod:`.improve`
  (local search), :mod:`.relink` are the compiled kernels; :mod:`.workspace` feeds them,
  :mod:`.pool` is the elite pool and :mod:`.stop` the stopping criteria.
* **Time.** ``time_limit`` is wall-clock; ``stop=MaxRuntime(s, clock="cpu")`` limits process
  CPU time instead (used by the benchmarks on a shared machine).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from eace_opt.errors import InvalidParameterError
from eace_opt.instance import OPInstance
from eace_opt.memory import check_fits
from eace_opt.result import Result, Status
from eace_opt.solvers.grasp.pool import ElitePool
from eace_opt.solvers.grasp.stop import (
    MaxIterations,
    MaxRuntime,
    MultipleCriteria,
    NoImprovement,
    SearchState,
    StoppingCriterion,
    TargetObjective,
)
from eace_opt.solvers.grasp.workspace import (
    DEFAULT_NEIGHBOURS,
    GRANULAR_MIN_NODES,
    GranularProblem,
    GranularWorkspace,
    Problem,
    Solution,
    Workspace,
    dense_memory_bytes,
    granular_memory_bytes,
)
from eace_opt.solvers.greedy import closure_route
from eace_opt.solvers.options import check_flag, check_int, check_number
from eace_opt.solvers.registry import SolverFunction, register
from eace_opt.validation import validate

__all__ = [
    "CONSTRUCTIONS",
    "DEFAULT_ITERATIONS",
    "DEFAULT_NEIGHBOURS",
    "GRANULAR_MIN_NODES",
    "GRANULAR_RESTART",
    "MaxIterations",
    "MaxRuntime",
    "MultipleCriteria",
    "NoImprovement",
    "SearchState",
    "StoppingCriterion",
    "TargetObjective",
    "check_grasp_options",
    "checked",
    "granular_perturb",
    "memory_estimate",
    "solve_grasp",
    "stopping_rule",
    "warm_up",
]

CONSTRUCTIONS = {"greedy-random": 0, "random-greedy": 1, "score": 2, "segment": 3}
"""Construction methods by name and kernel code; ``"mixed"`` draws one per iteration."""

DEFAULT_ITERATIONS = 200
"""Iterations run when no time limit, iteration count or stopping criterion is given."""


@dataclass(frozen=True)
class _Options:
    """The options that shape each iteration."""

    alpha: float | None
    construction: str
    relink: bool
    perturb: float
    time_limit: float | None


@dataclass
class _Run:
    """Clocks, counters and the best solution of one run."""

    t0: float = field(default_factory=time.perf_counter)
    c0: float = field(default_factory=time.process_time)
    best: Solution | None = None
    best_iter: int = 0
    time_to_best: float = 0.0
    time_to_first: float | None = None
    iterations: int = 0
    relinks: int = 0
    perturbations: int = 0
    restarts: int = 0
    restarted_at: int = 0
    constructions: dict[str, int] = field(default_factory=lambda: dict.fromkeys(CONSTRUCTIONS, 0))

    def elapsed(self) -> float:
        """Wall-clock seconds since the start."""
        return time.perf_counter() - self.t0

    def state(self) -> SearchState:
        """What the stopping criteria see before the next iteration."""
        return SearchState(
            iteration=self.iterations,
            elapsed_s=self.elapsed(),
            best_objective=-np.inf if self.best is None else self.best.reward,
            last_improvement=self.best_iter,
            cpu_s=time.process_time() - self.c0,
        )

    def offer(self, sol: Solution) -> None:
        """Keep ``sol`` if it is the best so far (an improvement counts when reward rises)."""
        if self.time_to_first is None:
            self.time_to_first = self.elapsed()
        if self.best is None or sol.key() > self.best.key():
            if self.best is None or sol.reward > self.best.reward:
                self.best_iter = self.iterations
                self.time_to_best = self.elapsed()
            self.best = sol

    def stats(self, seed: int | None) -> dict[str, Any]:
        """The ``Result.stats`` of the run."""
        return {
            "iterations": self.iterations,
            "best_iteration": self.best_iter,
            "time_to_best_s": self.time_to_best,
            "time_to_first_s": self.time_to_first,
            "relinks": self.relinks,
            "perturbations": self.perturbations,
            "restarts": self.restarts,
            "constructions": self.constructions,
            "seed": seed,
            "cpu_s": time.process_time() - self.c0,
        }


def _rule(run: _Run, rng: np.random.Generator, opts: _Options) -> tuple[str, float]:
    """The construction and ``alpha`` of this iteration (pure greedy first)."""
    if run.iterations == 0:
        return "greedy-random", 0.0
    names = list(CONSTRUCTIONS)
    mixed = opts.construction == "mixed"
    name = names[int(rng.integers(len(names)))] if mixed else opts.construction
    return name, float(rng.random()) if opts.alpha is None else float(opts.alpha)


def _iteration(
    run: _Run, ws: Workspace | GranularWorkspace, pool: ElitePool[Solution], opts: _Options
) -> list[Solution]:
    """One GRASP iteration: construct or perturb, local search, relink with an elite member."""
    rng = ws.rng
    name, a = _rule(run, rng, opts)
    run.constructions[name] += 1
    if opts.perturb > 0 and len(pool) and rng.random() < opts.perturb:
        base = pool.members[int(rng.integers(len(pool)))]
        start = ws.perturb(base, min(CONSTRUCTIONS[name], 2), a)
        run.perturbations += 1
    else:
        start = ws.construct(CONSTRUCTIONS[name], a)
    cands = [ws.local_search(start)]
    timed_out = opts.time_limit is not None and run.elapsed() >= opts.time_limit
    if opts.relink and len(pool) and not timed_out:
        partner = pool.members[int(rng.integers(len(pool)))]
        for x, y in ((cands[0], partner), (partner, cands[0])):
            r = ws.relink(x, y)
            run.relinks += 1
            if r is not None:
                cands.append(r)
    return cands


_warm = False


def warm_up() -> float:
    """Load (or compile) the numba kernels once per process, outside any solver clock; returns
    the seconds it took (0 after the first call).

    The warm-up instances are a symmetric and an asymmetric matrix, tours and paths, so every
    branch of the kernels runs once; :meth:`Problem.of` gives every instance the same array
    types, so no later instance triggers a compilation inside the clock."""
    global _warm
    if _warm:
        return 0.0
    _warm = True
    t0 = time.perf_counter()
    coords = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [0.5, 0.5]])
    sym = OPInstance.from_coords(coords, [0, 1, 2, 1, 3], budget=3.5).dist
    skew = sym + np.triu(np.full_like(sym, 0.25), 1)
    for dist in (sym, skew):
        for end in (0, 3):
            inst = OPInstance.from_matrix(dist, [0, 1, 2, 1, 3], start=0, end=end, budget=3.5)
            solve_grasp(inst, iterations=4, seed=0, construction="segment")
            solve_grasp(inst, iterations=4, seed=0)
            solve_grasp(inst, iterations=6, seed=0, granular=True, neighbours=2)
    return time.perf_counter() - t0


def stopping_rule(
    instance: OPInstance,
    time_limit: float | None,
    iterations: int | None,
    target: float | None,
    stop: StoppingCriterion | None,
) -> MultipleCriteria:
    """The run's stopping rule: the given criteria, the reward total, else the default count."""
    crit: list[StoppingCriterion] = [TargetObjective(float(instance.rewards.sum()))]
    if time_limit is not None:
        crit.append(MaxRuntime(float(time_limit)))
    if iterations is not None:
        crit.append(MaxIterations(iterations))
    if target is not None:
        crit.append(TargetObjective(float(target)))
    if stop is not None:
        if not isinstance(stop, StoppingCriterion):
            raise InvalidParameterError(f"stop must be a StoppingCriterion, got {stop!r}")
        crit.append(stop)
    if time_limit is None and iterations is None and stop is None:
        crit.append(MaxIterations(DEFAULT_ITERATIONS))
    return MultipleCriteria(tuple(crit))


def _check_options(
    alpha: float | None,
    construction: str,
    elite_size: int,
    perturb: float,
    granular: bool | None = None,
    neighbours: int = DEFAULT_NEIGHBOURS,
    restart: int | None = None,
) -> None:
    """Raise :class:`InvalidParameterError` for an option out of range."""
    if granular is not None and not isinstance(granular, bool):
        raise InvalidParameterError(f"granular must be True, False or None, got {granular!r}")
    if isinstance(neighbours, bool) or not isinstance(neighbours, int) or neighbours < 1:
        raise InvalidParameterError(f"neighbours must be an integer >= 1, got {neighbours!r}")
    if alpha is not None and not (isinstance(alpha, int | float) and 0.0 <= alpha <= 1.0):
        raise InvalidParameterError(f"alpha must be in [0, 1] or None, got {alpha!r}")
    if construction != "mixed" and construction not in CONSTRUCTIONS:
        known = ", ".join([*CONSTRUCTIONS, "mixed"])
        raise InvalidParameterError(f"construction must be one of {known}, got {construction!r}")
    if isinstance(elite_size, bool) or not isinstance(elite_size, int) or elite_size < 0:
        raise InvalidParameterError(f"elite_size must be an integer >= 0, got {elite_size!r}")
    if not (isinstance(perturb, int | float) and 0.0 <= perturb <= 1.0):
        raise InvalidParameterError(f"perturb must be in [0, 1], got {perturb!r}")
    if restart is not None and (
        isinstance(restart, bool) or not isinstance(restart, int) or restart < 0
    ):
        raise InvalidParameterError(f"restart must be an integer >= 0 or None, got {restart!r}")


def solve_grasp(
    instance: OPInstance,
    *,
    time_limit: float | None = None,
    seed: int | None = None,
    iterations: int | None = None,
    alpha: float | None = None,
    construction: str = "mixed",
    elite_size: int = 10,
    stop: StoppingCriterion | None = None,
    target: float | None = None,
    relink: bool = True,
    perturb: float = 0.9,
    granular: bool | None = None,
    neighbours: int = DEFAULT_NEIGHBOURS,
    restart: int | None = None,
) -> Result:
    """Solve ``instance`` with GRASP and path relinking.

    Parameters
    ----------
    time_limit
        Wall-clock limit in seconds (checked between iterations).
    seed
        Seed of the one random generator of the run.
    iterations
        Maximum number of GRASP iterations.
    alpha
        RCL parameter in [0, 1] (0 greedy, 1 random); ``None`` draws it per iteration.
    construction
        One of :data:`CONSTRUCTIONS` or ``"mixed"``.
    elite_size
        Size of the elite pool used by path relinking (0 disables relinking).
    stop
        An extra stopping criterion.
    target
        Stop as soon as this objective is reached.
    relink
        Whether to run path relinking.
    perturb
        Probability in [0, 1] that an iteration starts from a perturbed elite route (on the
        granular path the chance of a construction instead shrinks with ``n``:
        :func:`granular_perturb`).
    granular
        Use the granular kernels (neighbour lists, no matrix copy, no relinking); ``None``
        chooses them from :data:`GRANULAR_MIN_NODES` nodes on, so smaller instances run
        exactly the dense kernels.
    neighbours
        Neighbour-list length of the granular kernels.
    restart
        Empty the elite pool after this many iterations without a better route (0: never),
        so the search starts again from a fresh construction in another basin while the best
        route is kept; ``None``: :data:`GRANULAR_RESTART` on the granular path, 0 on the
        dense one (whose path relinking diversifies).
    """
    _check_options(alpha, construction, elite_size, perturb, granular, neighbours, restart)
    if instance.is_trivially_infeasible:
        return Result.infeasible(instance, solver="grasp")
    if time_limit is not None and time_limit <= 0:
        return _no_time(instance)
    run = _Run()  # the clock starts before the kernels load: their loading counts in the limit
    compile_s = warm_up()
    if (
        time_limit is not None
        and run.elapsed() >= time_limit
        and instance.num_nodes > ONE_LATE_ITERATION_MAX_NODES
    ):
        return _no_time(instance, loading_s=run.elapsed())
    criteria = stopping_rule(instance, time_limit, iterations, target, stop)
    use_granular = instance.num_nodes >= GRANULAR_MIN_NODES if granular is None else granular
    need = memory_estimate(instance.num_nodes, use_granular, neighbours, elite_size)
    check_fits(need, f"grasp ({'granular' if use_granular else 'dense'}, n={instance.num_nodes})")
    prob: Problem | GranularProblem
    ws: Workspace | GranularWorkspace
    if use_granular:
        prob = GranularProblem.of(instance, neighbours)
        ws = GranularWorkspace(prob, np.random.default_rng(seed))
        relink = False
    else:
        prob = Problem.of(instance)
        ws = Workspace(prob, np.random.default_rng(seed))
    pool: ElitePool[Solution] = ElitePool(elite_size)
    if use_granular:
        perturb = granular_perturb(perturb, instance.num_nodes)
    opts = _Options(alpha, construction, relink, perturb, time_limit)
    if restart is None:
        restart = GRANULAR_RESTART if use_granular else 0
    detour = closure_route(instance)
    while run.iterations == 0 or not criteria.should_stop(run.state()):
        for sol in _iteration(run, ws, pool, opts):
            if sol.length <= prob.arrays.limit:
                pool.add(sol)
                run.offer(sol)
        run.iterations += 1
        if restart and run.iterations - max(run.best_iter, run.restarted_at) >= restart:
            pool.clear()
            run.restarts += 1
            run.restarted_at = run.iterations
    route = [int(v) for v in prob.base] if run.best is None else [int(v) for v in run.best.route]
    stats = dict(run.stats(seed), compile_s=compile_s, granular=use_granular)
    if use_granular:
        stats["neighbours"] = int(cast(GranularProblem, prob).arrays.nb.shape[1])
    stats["memory_estimate_bytes"] = need
    if detour is not None and instance.route_objective(detour) > instance.route_objective(route):
        route, stats["closure_route"] = detour, True
    result = Result.from_route(
        instance,
        route,
        status=Status.FEASIBLE,
        solver="grasp",
        runtime_s=run.elapsed(),
        stats=stats,
    )
    return checked(instance, result)


GRANULAR_RESTART = 2000
"""Iterations without a better route after which the granular path empties its elite pool
(the ``restart`` option's default there)."""


ONE_LATE_ITERATION_MAX_NODES = 2000
"""Up to this many nodes GRASP still runs its one iteration when loading the kernels used
the limit up (pr1002 at a 1 s limit: 1.8 s for the whole command); above it, the start->end
route (one iteration on pcb3038, 3038 nodes, ended the command at 2.1-3.0 s of a 1 s limit's
3 s allowance)."""


def granular_perturb(perturb: float, n: int) -> float:
    """The perturbation probability on the granular path for ``n`` nodes: a fresh
    construction there costs ``O(n^2)`` (a tour of every node, or a route grown from the depot
    with rescue scans) against about ``O(n)`` for a perturbation and its local search, so the
    chance of a construction, ``1 - perturb``, is scaled by ``GRANULAR_MIN_NODES / n``. That
    keeps the share of time spent constructing near its share at 401 nodes (measured:
    without it, constructions took about two thirds of the search time on 5934-7397 nodes).
    ``perturb = 0`` still means constructions only."""
    if perturb <= 0.0:
        return perturb
    return 1.0 - (1.0 - perturb) * min(1.0, GRANULAR_MIN_NODES / n)


def _no_time(instance: OPInstance, loading_s: float | None = None) -> Result:
    """The answer when the limit is spent before GRASP's search starts (start-up and reading
    charged to it, or loading the kernels, ``loading_s``): the start->end route at once,
    status ``time_limit`` (one iteration on thousands of nodes would run seconds past the
    limit)."""
    spent = (
        "before grasp started (start-up, reading)"
        if loading_s is None
        else f"by the start-up, the reading and loading grasp's kernels ({loading_s:.2f} s)"
    )
    message = f"no time left: the limit was used up {spent}; the start->end route is the answer"
    result = Result.from_route(
        instance,
        list(instance.base_route()),
        status=Status.TIME_LIMIT,
        solver="grasp",
        runtime_s=loading_s or 0.0,
        stats={"message": message, "iterations": 0},
    )
    return checked(instance, result)


def memory_estimate(
    n: int, granular: bool, neighbours: int = DEFAULT_NEIGHBOURS, elite_size: int = 10
) -> int:
    """Bytes GRASP allocates on ``n`` nodes beyond the instance itself (an upper estimate for
    symmetric distances; the dense path adds one more matrix when they are asymmetric)."""
    if granular:
        return granular_memory_bytes(n, neighbours, elite_size)
    return dense_memory_bytes(n)


def checked(instance: OPInstance, result: Result) -> Result:
    """``result`` once the validator accepts it; raises ``RuntimeError`` naming the first
    violation otherwise (a GRASP answer is never returned unchecked)."""
    report = validate(instance, result)
    if not report.ok:
        raise RuntimeError(f"grasp produced an invalid route: {report.violations[0]}")
    return result


def check_grasp_options(options: Mapping[str, Any]) -> None:
    """Raise :class:`InvalidParameterError` naming the first option of ``options`` out of range."""
    if options.get("iterations") is not None:
        check_int(options["iterations"], "iterations")
    if options.get("target") is not None:
        check_number(options["target"], "target", low=-math.inf)
    if "relink" in options:
        check_flag(options["relink"], "relink")
    stop = options.get("stop")
    if stop is not None and not isinstance(stop, StoppingCriterion):
        raise InvalidParameterError(f"must be a StoppingCriterion, got {stop!r}", field="stop")
    _check_options(
        options.get("alpha"),
        options.get("construction", "mixed"),
        options.get("elite_size", 10),
        options.get("perturb", 0.9),
        options.get("granular"),
        options.get("neighbours", DEFAULT_NEIGHBOURS),
        options.get("restart"),
    )


register(
    "grasp",
    exact=False,
    check=check_grasp_options,
    description="GRASP with path relinking (Campos et al. 2014), numba local search",
    options=(
        "iterations",
        "alpha",
        "construction",
        "elite_size",
        "stop",
        "target",
        "relink",
        "perturb",
        "granular",
        "neighbours",
        "restart",
    ),
)(cast(SolverFunction, solve_grasp))
