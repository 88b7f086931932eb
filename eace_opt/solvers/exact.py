"""Exact OP solvers: a formulation solved by a MILP backend, registered as ``milp-*``.

* ``milp-mtz`` — the MTZ model (weak LP bound; small instances only);
* ``milp-flow`` — the single-commodity flow model (polynomial, stronger than MTZ);
* ``milp-gsec`` — the undirected GSEC model with separated subtour cuts: branch-and-cut on
  ``scip`` (the default when PySCIPOpt is installed), a cutting-plane loop on the others.

Every solver takes ``backend=`` (``scipy``, ``highs``, ``cvxpy``, ``scip``; ``cvxpy_solver=``
picks cvxpy's solver) and honours ``time_limit``; ``warm_start`` (``auto``, ``greedy``,
``grasp``) names the start heuristic whose route is the fallback and, for ``milp-gsec``, the
start solution. On the limit the result has status
``time_limit``, the best route found (never worse than the start heuristic's) and the best
bound.

The limit covers everything the solver does (``deadline=``, one
:class:`~eace_opt.deadline.Deadline` passed by :func:`~eace_opt.solvers.registry.solve`):
the size estimate, the kernels' set-up, the model, the start route, the search and the
result. A model estimated not to fit the memory or half the time left is not built; the
answer is then the greedy route with status ``time_limit`` and a message saying what would
fit (:func:`~eace_opt.solvers.fit.model_verdict`), or, without a limit and out of memory, a
:class:`~eace_opt.solvers.fit.ModelTooLargeError`.
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from eace_opt.deadline import WRITE_RESERVE_S, Deadline
from eace_opt.errors import InvalidParameterError, UnknownSolverError
from eace_opt.formulations.arcs import ArcSet, decode_arc_path
from eace_opt.formulations.flow import build_flow
from eace_opt.formulations.model import MILPModel
from eace_opt.formulations.mtz import build_mtz
from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.solvers.cutengine import integer_valued, safe_bound
from eace_opt.solvers.cutloop import (
    MIN_SOLVE_S,
    effective_warm_start,
    parse_cuts,
    prepare_start,
    solve_gsec,
    start_route,
)
from eace_opt.solvers.fit import (
    ModelEstimate,
    ModelTooLargeError,
    estimate_model,
    expired_result,
    fallback_result,
    model_verdict,
    no_route,
    reachable_nodes,
)
from eace_opt.solvers.isolated import ChildFailedError, fork_available, start_child
from eace_opt.solvers.milp.base import BACKENDS, get_backend
from eace_opt.solvers.options import check_choice, check_flag, check_int, check_number
from eace_opt.solvers.registry import SolverFunction, register

__all__ = [
    "check_exact_options",
    "default_gsec_backend",
    "solve_flow",
    "solve_gsec_milp",
    "solve_mtz",
]

WARM_STARTS = ("auto", "greedy", "grasp")
"""Start heuristics of the exact solvers (``warm_start=``)."""

GSEC_FLAGS = (
    "shrink", "reachability", "reduced_cost_fixing", "heuristic_incumbents", "branch_priority",
    "root_converge",
)  # fmt: skip
"""The on/off components of ``milp-gsec`` (see :func:`~eace_opt.solvers.cutloop.solve_gsec`)."""

SCIP_ONLY = ("heuristic_incumbents", "branch_priority")
"""``milp-gsec`` components that need SCIP's callbacks (an error on the other backends when
switched on)."""

GSEC_SEPA_FREQ = 8
"""Default ``sepa_freq`` of ``milp-gsec`` on SCIP: the fractional cut families run at the
root and at every 8th depth of the tree (integer points are always checked for subtours).
Every depth (1) spent most of the time in the Python separator for little bound: Chao 66
budget 85 took 60 CPU s at depth frequency 2, 40 s at 4 and 27 s at 8 (about 9,400 nodes
each) and did not close in 30 s at 1; see ``benchmarks/results/exact_components.md``."""


def check_exact_options(options: Mapping[str, Any]) -> None:
    """Raise :class:`~eace_opt.errors.InvalidParameterError` naming the first option of an
    exact solver out of range (unknown backend or start heuristic, negative gap, ...)."""
    backend = options.get("backend")
    if backend is not None and backend not in BACKENDS:
        raise UnknownSolverError(
            f"unknown MILP backend {backend!r}; known: {', '.join(sorted(BACKENDS))}",
            name=str(backend),
        )
    if "mip_rel_gap" in options:
        check_number(options["mip_rel_gap"], "mip_rel_gap", high=1.0)
    if "warm_start" in options:
        check_choice(options["warm_start"], "warm_start", WARM_STARTS)
    if "root_rounds" in options:
        check_int(options["root_rounds"], "root_rounds")
    if "max_cuts" in options:
        check_int(options["max_cuts"], "max_cuts", low=1)
    if "sepa_freq" in options:
        check_int(options["sepa_freq"], "sepa_freq")
    if "frac_tol" in options:
        check_number(options["frac_tol"], "frac_tol", high=1.0)
    if "early_stop" in options:
        check_flag(options["early_stop"], "early_stop")
    if "cuts" in options:
        parse_cuts(options["cuts"])
    for flag in GSEC_FLAGS:
        if flag in options:
            check_flag(options[flag], flag)
    if "cvxpy_solver" in options and not isinstance(options["cvxpy_solver"], str):
        raise InvalidParameterError(
            f"must be a cvxpy solver name, got {options['cvxpy_solver']!r}", field="cvxpy_solver"
        )


def default_gsec_backend() -> str:
    """``scip`` when PySCIPOpt is installed, else ``highs``.

    Measured in ``benchmarks/exact.py`` (89 classic instances, 30 s each, shared machine):
    branch-and-cut on scip proved 67 optimal (median 4.6 s), the cut loop on scipy and cvxpy
    64, on highs 63; MTZ and flow (10 s) proved at most 20.
    """
    return "scip" if importlib.util.find_spec("pyscipopt") is not None else "highs"


ISOLATE_SETUP_S = 1.0
"""With a time limit, an arc model (MTZ, flow) estimated to take at least this many seconds to
set up is built and solved in a child process that is killed at the deadline
(:mod:`eace_opt.solvers.isolated`): HiGHS does not stop at its own limit inside the first
steps on models of millions of variables, and building them cannot be interrupted. Smaller
models are solved in this process."""

KILL_RESERVE_S = 0.25
"""Seconds before the deadline less the write reserve at which the parent stops waiting for
the child and kills it (reaping a child of gigabytes takes a moment)."""

STOP_MARGIN_S = 0.3
"""Seconds the child leaves between the end of its MILP solve's time limit and the moment
the parent stops waiting for it, for decoding the route and sending it."""


@dataclass
class _ArcSolve:
    """What a solve of an arc model gives the result: the backend's status (None when no
    MILP solve was run, for want of time), the decoded route (None without a point), the
    backend's bound, the bound of every kept node's reward, and the stats."""

    status: Status | None
    route: list[int] | None
    bound: float | None
    trivial: float
    stats: dict[str, Any]


def _solve_built(
    instance: OPInstance,
    model: MILPModel,
    arcs: ArcSet,
    *,
    backend: str,
    left: float | None,
    mip_rel_gap: float,
    options: dict[str, Any],
) -> _ArcSolve:
    """Solve a built arc model with ``left`` seconds (None: no limit) on ``backend``."""
    stats: dict[str, Any] = {"rows": model.num_rows, "vars": model.num_vars}
    trivial = _trivial_bound(instance, model)
    if left is not None and left <= MIN_SOLVE_S:
        return _ArcSolve(None, None, None, trivial, stats)
    sol = get_backend(backend)(
        model, time_limit=None if left is None else max(left, 1e-3), mip_rel_gap=mip_rel_gap,
        **options,
    )  # fmt: skip
    stats = dict(sol.stats, **stats)
    stats.pop("feasible_x", None)
    route = None
    if sol.x is not None:
        route = [int(i) for i in decode_arc_path(arcs, np.asarray(sol.x[: arcs.num_arcs]))]
    return _ArcSolve(sol.status, route, sol.bound, trivial, stats)


def _solve_arc_model(
    instance: OPInstance,
    build: Callable[[OPInstance], tuple[MILPModel, ArcSet]],
    name: str,
    *,
    time_limit: float | None,
    backend: str,
    mip_rel_gap: float,
    options: dict[str, Any],
    deadline: Deadline | None = None,
) -> Result:
    t0 = time.perf_counter()
    clock = Deadline.of(deadline, time_limit)
    warm_start = options.pop("warm_start", "auto")
    if no_route(instance):
        return Result.infeasible(instance, solver=name)
    late = expired_result(instance, name, clock)
    if late is not None:
        return late
    formulation = name.split("/")[0].removeprefix("milp-")
    estimate = estimate_model(instance, formulation, backend)
    reason = model_verdict(estimate, clock, name.split("/")[0])
    if reason is not None and clock.unlimited:
        raise ModelTooLargeError(reason)
    if reason is not None:
        return fallback_result(instance, name, clock, reason, started=t0)
    if not clock.unlimited and estimate.setup_s >= ISOLATE_SETUP_S and fork_available():
        return _solve_in_child(
            instance, build, name, clock, estimate, warm_start,
            backend=backend, mip_rel_gap=mip_rel_gap, options=options,
        )  # fmt: skip
    warm_start = effective_warm_start(warm_start, clock)
    compile_s = prepare_start(warm_start, clock)
    model, arcs = build(instance)
    fallback = _start(instance, warm_start, clock)
    solved = _solve_built(
        instance, model, arcs, backend=backend, left=clock.seconds(WRITE_RESERVE_S),
        mip_rel_gap=mip_rel_gap, options=options,
    )  # fmt: skip
    return _arc_result(instance, name, clock, fallback, solved, compile_s)


def _start(instance: OPInstance, warm_start: str, clock: Deadline) -> list[int]:
    """The start route of an arc model (the fallback answer)."""
    warm = clock.share(0.05, 1.0)
    inner = None if clock.unlimited else clock.early(WRITE_RESERVE_S)
    return start_route(instance, warm_start=warm_start, time_limit=warm, seed=0, deadline=inner)


def _solve_in_child(
    instance: OPInstance,
    build: Callable[[OPInstance], tuple[MILPModel, ArcSet]],
    name: str,
    clock: Deadline,
    estimate: ModelEstimate,
    warm_start: str,
    *,
    backend: str,
    mip_rel_gap: float,
    options: dict[str, Any],
) -> Result:
    """The arc model built and solved in a child process killed at the deadline (less the
    write reserve and :data:`KILL_RESERVE_S`), while this process computes the start route;
    when the child is not done by then, the start route with status ``time_limit`` and the
    bound of every reachable node's reward. A signal (SIGINT, SIGTERM) stops the wait like
    any other step, and the child is killed on the way out."""

    def work() -> _ArcSolve:
        model, arcs = build(instance)
        left = clock.seconds(WRITE_RESERVE_S + KILL_RESERVE_S + STOP_MARGIN_S)
        return _solve_built(
            instance, model, arcs, backend=backend, left=left, mip_rel_gap=mip_rel_gap,
            options=options,
        )  # fmt: skip

    child = start_child(work)
    failure = None
    try:
        warm_start = effective_warm_start(warm_start, clock)
        compile_s = prepare_start(warm_start, clock)
        fallback = _start(instance, warm_start, clock)
        try:
            solved = child.wait(clock.early(WRITE_RESERVE_S + KILL_RESERVE_S))
        except ChildFailedError as exc:  # e.g. killed by the system for its memory
            solved, failure = None, str(exc)
    finally:
        child.stop()
    if solved is not None:
        solved.stats["isolated"] = True
        return _arc_result(instance, name, clock, fallback, solved, compile_s)
    reach = reachable_nodes(instance)
    bound = safe_bound(
        float(instance.rewards[reach].sum()), integer=integer_valued(instance.rewards)
    )
    what = f"{name} on {estimate.nodes:,} reachable nodes (~{estimate.variables:,} variables)"
    message = (
        f"{what}: the model's set-up and MILP solve were not done by the deadline and were "
        "stopped there; returned the start route"
        if failure is None
        else f"{what}: {failure}; returned the start route"
    )
    return Result.from_route(
        instance, fallback, status=Status.TIME_LIMIT, solver=name, runtime_s=clock.elapsed(),
        bound=bound,
        stats={"compile_s": compile_s, "isolated": True, "stopped": True, "message": message},
    )  # fmt: skip


def _arc_result(
    instance: OPInstance,
    name: str,
    clock: Deadline,
    fallback: list[int],
    solved: _ArcSolve,
    compile_s: float,
) -> Result:
    """The answer of an arc model from its solve and the start route ``fallback``."""
    stats = dict(solved.stats, compile_s=compile_s)
    if solved.status is None:
        return Result.from_route(
            instance, fallback, status=Status.TIME_LIMIT, solver=name,
            runtime_s=clock.elapsed(), bound=solved.trivial,
            stats=dict(
                stats, message="no time left for a MILP solve after the model and the start route"
            ),
        )  # fmt: skip
    runtime = clock.elapsed()
    if solved.status is Status.INFEASIBLE:
        return Result(
            (), 0.0, Status.ERROR, name, runtime,
            stats=dict(stats, message="the model is infeasible although d*(start, end) fits"),
        )  # fmt: skip
    if solved.status is Status.ERROR and solved.route is None:
        return Result((), 0.0, Status.ERROR, name, runtime, stats=stats)
    integer = integer_valued(instance.rewards)
    trivial = solved.trivial
    route = fallback
    if solved.route is not None and instance.route_objective(
        solved.route
    ) >= instance.route_objective(fallback):
        route = solved.route
    bound = (
        trivial
        if solved.bound is None
        else min(trivial, safe_bound(solved.bound, integer=integer, rel=1e-6))
    )
    status = solved.status
    if status is Status.OPTIMAL:
        bound = instance.route_objective(route)
    elif status is Status.FEASIBLE:
        status = Status.TIME_LIMIT
    return Result.from_route(
        instance, route, status=status, solver=name, runtime_s=runtime, bound=bound, stats=stats
    )


def _trivial_bound(instance: OPInstance, model: MILPModel) -> float:
    """Every kept node's reward: a valid bound before any LP is solved."""
    integer = integer_valued(instance.rewards)
    return safe_bound(model.offset + float(np.clip(model.c, 0, None).sum()), integer=integer)


def _arc_solver(
    build: Callable[[OPInstance], tuple[MILPModel, ArcSet]],
    label: str,
    default_backend: str,
    doc: str,
) -> SolverFunction:
    """The registered solver function of the arc formulation ``build`` (MTZ or flow)."""

    def solve(
        instance: OPInstance,
        *,
        time_limit: float | None = None,
        seed: int | None = None,
        backend: str = default_backend,
        mip_rel_gap: float = 1e-6,
        deadline: Deadline | None = None,
        **options: Any,
    ) -> Result:
        return _solve_arc_model(
            instance, build, f"milp-{label}/{backend}",
            time_limit=time_limit, backend=backend, mip_rel_gap=mip_rel_gap, options=options,
            deadline=deadline,
        )  # fmt: skip

    solve.__name__ = solve.__qualname__ = f"solve_{label}"
    solve.__doc__ = doc
    return solve


_ARC_OPTIONS = ("backend", "mip_rel_gap", "warm_start", "cvxpy_solver")

solve_mtz = register(
    "milp-mtz",
    exact=True,
    description="MTZ model (Vansteenwegen et al. 2011) on a MILP backend; small instances only",
    options=_ARC_OPTIONS,
    check=check_exact_options,
    deadline=True,
)(_arc_solver(build_mtz, "mtz", "scipy", "Solve ``instance`` exactly with the MTZ formulation."))

solve_flow = register(
    "milp-flow",
    exact=True,
    description="single-commodity flow model on a MILP backend",
    options=_ARC_OPTIONS,
    check=check_exact_options,
    deadline=True,
)(
    _arc_solver(
        build_flow,
        "flow",
        "highs",
        "Solve ``instance`` exactly with the single-commodity flow formulation.",
    )
)


@register(
    "milp-gsec",
    exact=True,
    description="undirected GSEC model (Fischetti et al. 1998): branch-and-cut on scip, "
    "cutting-plane loop on the other backends",
    options=(
        "backend",
        "mip_rel_gap",
        "warm_start",
        "root_rounds",
        "early_stop",
        "frac_tol",
        "max_cuts",
        "sepa_freq",
        "cvxpy_solver",
        "cuts",
        *GSEC_FLAGS,
    ),
    check=check_exact_options,
    deadline=True,
)
def solve_gsec_milp(
    instance: OPInstance,
    *,
    time_limit: float | None = None,
    seed: int | None = None,
    backend: str | None = None,
    deadline: Deadline | None = None,
    **options: Any,
) -> Result:
    """Solve ``instance`` exactly with the GSEC model (see :mod:`eace_opt.solvers.cutloop`).

    ``cuts`` (e.g. ``"gsec,logical,conflict,blossom,cover"``) and the flags of
    :data:`GSEC_FLAGS` switch the branch-and-cut components; :data:`SCIP_ONLY` ones need
    ``backend="scip"``. ``sepa_freq`` (SCIP only, default :data:`GSEC_SEPA_FREQ`) is the
    depth frequency of the fractional separation in the tree (0: root only, 1: every node).
    ``deadline`` (default: one for ``time_limit``, started now) counts everything from here:
    the fit check, the model, the start route, loading the max-flow kernels (once per
    process; skipped with the search when the limit leaves no time for it) and the search.
    """
    clock = Deadline.of(deadline, time_limit)
    backend = backend or default_gsec_backend()
    if backend == "scip":
        options.setdefault("sepa_freq", GSEC_SEPA_FREQ)
    elif "sepa_freq" in options:
        raise InvalidParameterError(
            f"needs the scip backend (its tree), not {backend!r}", field="sepa_freq"
        )
    for flag in SCIP_ONLY:
        if options.get(flag) and backend != "scip":
            raise InvalidParameterError(
                f"needs the scip backend (SCIP's callbacks), not {backend!r}", field=flag
            )
    if no_route(instance):
        return Result.infeasible(instance, solver=f"milp-gsec/{backend}")
    return solve_gsec(
        instance, backend=backend, time_limit=clock.seconds(), seed=seed, deadline=clock,
        **options,
    )  # fmt: skip
