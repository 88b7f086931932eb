"""The GSEC cutting-plane loop and its primal side (start route, subtour repair).

:func:`solve_gsec` solves the GSEC model of :mod:`eace_opt.formulations.gsec`:

* ``scip``: one branch-and-cut solve; GSECs are separated inside SCIP's tree (max-flow on
  fractional points, components on integer ones), the heuristic route is the start solution.
* any other backend: the cutting-plane loop of :mod:`eace_opt.solvers.cutengine`. Root rounds
  solve the LP relaxation with HiGHS and add max-flow GSECs until the bound stalls (five
  rounds); then MILP rounds solve the model, separate the subtours of the integer solution by
  connected components, add them and solve again, until a solution has no subtour. Cuts are
  kept across rounds, the best route so far is passed as the start solution, and on a backend
  with live sessions (``highs``) a round stops as soon as an incumbent with a subtour appears.

Every round's dual bound is an upper bound on the OP optimum (each round solves a relaxation),
so the loop keeps the smallest one. Subtour solutions are repaired into routes (the root's
cycle, then greedy insertion), so a time-limited run always returns a feasible route; the
time limit covers all rounds, and no MILP solve starts with less than :data:`MIN_SOLVE_S` left.
The start heuristic's one-time set-up (numba kernels) runs inside the limit, once per
process, and is reported as ``compile_s``; with little time left it is skipped for a greedy
start (:func:`effective_warm_start`), and so is the search when the separation kernels cannot
be loaded in time (:func:`ensure_separation`). Everything counts in one
:class:`~eace_opt.deadline.Deadline`; a model too large for the time or the memory is not
built (:mod:`eace_opt.solvers.fit`).

The components of the branch-and-cut (Fischetti, Salazar-González & Toth 1998; Kobeaga,
Merino & Lozano's revisited branch-and-cut) are switchable for ablations: the cut families
(:data:`CUT_FAMILIES`), shrinking before the max-flow, the reachability reductions, and on
``scip`` reduced-cost fixing, LP-guided heuristic routes, branching priority on ``y`` and a
root cut loop run to convergence (see :func:`solve_gsec`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from functools import partial
from typing import Any

import numpy as np

from eace_opt.deadline import WRITE_RESERVE_S, Deadline
from eace_opt.errors import InvalidParameterError
from eace_opt.formulations.gsec import GSECModel, build_gsec
from eace_opt.formulations.model import MILPModel, RowBuilder
from eace_opt.formulations.separation import prepare_separation
from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.solvers.cutengine import CutLoop, CutLoopSettings, integer_valued, safe_bound
from eace_opt.solvers.fit import (
    ModelTooLargeError,
    estimate_model,
    expired_result,
    fallback_result,
    model_verdict,
)
from eace_opt.solvers.greedy import greedy_route, insert_greedily
from eace_opt.solvers.milp.base import MILPSolution, get_backend
from eace_opt.solvers.registry import find_solver
from eace_opt.tolerance import budget_slack

__all__ = [
    "CUT_FAMILIES",
    "DEFAULT_CUTS",
    "FREE_S_PER_VAR",
    "GRASP_SETUP_S",
    "GSEC_STALL_ROUNDS",
    "MIN_SOLVE_S",
    "NO_KERNEL_TIME",
    "SEPARATION_SETUP_S",
    "GSECLazy",
    "LPRoutes",
    "effective_warm_start",
    "ensure_separation",
    "improve_route",
    "parse_cuts",
    "prepare_start",
    "solve_gsec",
    "start_route",
    "warm_start_patience",
]

GSEC_STALL_ROUNDS = 5
"""Root LP rounds of the OP GSEC loop end after this many rounds without bound progress."""


SCIP_GSEC_PARAMS: dict[str, Any] = {
    f"separating/{name}/freq": -1
    for name in (
        "gomory", "gomorymi", "strongcg", "lagromory", "cmir", "aggregation", "flowcover",
        "knapsackcover", "zerohalf", "clique", "mcf", "impliedbounds",
    )
}  # fmt: skip
"""SCIP's generic cut separators, switched off for the GSEC model: on the OP they add little
to the GSECs and cost LP rounds (OPLib st70-gen2: 6.8 CPU s with them, 4.4 s without). On
Chao set 64 with budget 30 they did help the root bound (496-505 against 501-512, optimum
474), so this is a trade-off measured on few instances; pass ``params={}`` to keep SCIP's
defaults."""


FREE_S_PER_VAR = 1e-6
"""Seconds per model variable left at the end of the limit for freeing the model (its names,
rows and the backend's copy): 0.5 s for the 500,000 variables of a 1000-node GSEC model."""

MIN_SOLVE_S = 0.05
"""Seconds a MILP solve needs to be started at all: with less time left after the start route
and the model are built, the solver returns the start route (status ``time_limit``) rather
than overrun the limit by SCIP's set-up time."""


def improve_route(instance: OPInstance, route: Sequence[int]) -> list[int]:
    """Greedy ratio insertion of unvisited nodes into a feasible ``route``, with 2-opt."""
    return insert_greedily(instance, route)


_TINY = OPInstance.from_coords([[0, 0], [1, 0], [0, 1]], [0, 1, 1], budget=3.5, name="warm-up")
"""The instance :func:`prepare_start` runs the start heuristic on."""


GRASP_SETUP_S = 3.0
"""Seconds the first run of the ``grasp`` start heuristic in a process may take to load its
numba kernels from the disk cache (about 2 s on a busy 2-core machine; compiling them without
a cache takes longer). With less time left, ``warm_start="auto"`` starts from greedy."""

_prepared = False

SEPARATION_SETUP_S = 2.0
"""Seconds the first load of the max-flow and component kernels in a process may take (about
0.2 s from numba's disk cache on a quiet machine, 1.6 s on a busy one). With less time left,
no MILP solve is started (the start route is the answer)."""

_separation_ready = False


NO_KERNEL_TIME = (
    f"no MILP solve: loading the separation kernels takes up to {SEPARATION_SETUP_S:g} s "
    "once per process and less was left; the start route is the answer (a larger limit "
    "leaves time for the search)"
)
"""The message of a solve whose limit left no time to load the separation kernels."""


def ensure_separation(deadline: Deadline | None = None) -> bool:
    """Load the separation kernels once per process (:func:`prepare_separation`) unless the
    ``deadline`` leaves less than :data:`SEPARATION_SETUP_S` for it; whether they are ready."""
    global _separation_ready
    if not _separation_ready:
        if deadline is not None and deadline.remaining() < SEPARATION_SETUP_S:
            return False
        prepare_separation()
        _separation_ready = True
    return True


def prepare_start(warm_start: str = "auto", deadline: Deadline | None = None) -> float:
    """Run the start heuristic once on a 3-node instance, so its one-time set-up (loading or
    compiling the numba kernels of ``grasp``) is done once per process; returns the seconds it
    took (about a millisecond once set up). With a ``deadline`` of less than
    :data:`GRASP_SETUP_S` left and the set-up not done yet, nothing is run (see
    :func:`effective_warm_start`)."""
    global _prepared
    t0 = time.perf_counter()
    info = find_solver("grasp")
    if warm_start in ("auto", "grasp") and info is not None:
        if effective_warm_start(warm_start, deadline) == "greedy":
            return 0.0
        info.function(_TINY, seed=0, iterations=1)
        _prepared = True
    return time.perf_counter() - t0


def effective_warm_start(warm_start: str, deadline: Deadline | None) -> str:
    """``warm_start``, except ``"auto"`` becomes ``"greedy"`` when the grasp kernels are not
    loaded yet and the ``deadline`` leaves less than :data:`GRASP_SETUP_S` for loading them."""
    if warm_start != "auto" or _prepared or deadline is None or deadline.unlimited:
        return warm_start
    return "greedy" if deadline.remaining() < GRASP_SETUP_S else warm_start


def warm_start_patience(n: int) -> int:
    """GRASP iterations without improvement after which the warm start stops before its time
    limit: 10 per node, at least 100. A 20-node instance then costs about 30 ms instead of the
    whole limit; from about 100 nodes the time limit binds first, as before."""
    return max(100, 10 * n)


def start_route(
    instance: OPInstance,
    *,
    warm_start: str = "auto",
    time_limit: float = 1.0,
    seed: int | None = 0,
    deadline: Deadline | None = None,
) -> list[int]:
    """A feasible start route: ``greedy``, or the registered ``grasp`` (``"auto"`` uses grasp
    when it is registered, within ``time_limit`` seconds or :func:`warm_start_patience`
    iterations without improvement, and keeps the better route). With a ``deadline`` the
    greedy insertions stop when it passes and grasp gets at most the seconds left."""
    route = greedy_route(instance, deadline)
    if deadline is not None and not deadline.unlimited:
        time_limit = min(time_limit, deadline.remaining())
        if time_limit <= 0 and warm_start == "auto":
            return route
    if warm_start in ("auto", "grasp"):
        info = find_solver("grasp")
        if info is not None:
            from eace_opt.solvers.grasp.stop import NoImprovement

            patience = NoImprovement(warm_start_patience(instance.num_nodes))
            res = info.function(instance, time_limit=time_limit, seed=seed, stop=patience)
            if res.is_feasible and res.objective > instance.route_objective(route):
                route = list(res.route)
        elif warm_start == "grasp":
            raise KeyError("warm_start='grasp' but no solver 'grasp' is registered")
    elif warm_start != "greedy":
        raise ValueError(f"unknown warm_start {warm_start!r}; use 'auto', 'greedy' or 'grasp'")
    return route


CUT_FAMILIES = ("gsec", "logical", "conflict", "blossom", "cover")
"""Cut families of ``milp-gsec`` (``cuts=``): fractional GSECs (max-flow), logical rows
``x_e <= y_v`` (separated), conflict pairs ``y_i + y_j <= 1`` (in the model), 2-matching
(blossom) parity cuts and triple cover cuts on the budget. GSECs on integer points are always
separated: without them a subtour would be accepted."""

DEFAULT_CUTS = ("gsec", "logical", "conflict")
"""The families on by default (see ``benchmarks/results/exact_components.md``)."""


def parse_cuts(value: Any) -> tuple[str, ...]:
    """The cut families named by ``value``: a comma-separated string (``""`` or ``"none"`` for
    none) or a sequence of names; raises :class:`~eace_opt.errors.InvalidParameterError`."""
    if isinstance(value, str):
        names = [] if value.strip() in ("", "none") else [v.strip() for v in value.split(",")]
    elif isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        names = list(value)
    else:
        raise InvalidParameterError(
            f"must be a comma-separated list of {', '.join(CUT_FAMILIES)}, got {value!r}",
            field="cuts",
        )
    unknown = [v for v in names if v not in CUT_FAMILIES]
    if unknown:
        raise InvalidParameterError(
            f"unknown cut family {unknown[0]!r}; known: {', '.join(CUT_FAMILIES)}", field="cuts"
        )
    return tuple(dict.fromkeys(names))


class GSECLazy:
    """The lazy rows of a GSEC model (the :class:`~eace_opt.solvers.milp.base.LazyRows`
    protocol): GSECs by components on rounded integer points; on fractional ones the
    max-flow GSECs (``gsec``, on the shrunk graph with ``shrink``), the violated logical rows
    when the model leaves them out (``logical``), 2-matching parity cuts (``blossom``) and
    triple covers (``cover``)."""

    def __init__(
        self,
        gm: GSECModel,
        *,
        frac_tol: float = 1e-3,
        max_cuts: int = 100,
        logical: bool = True,
        skip_covered: bool = False,
        heuristic: Sequence[float] = (),
        gsec: bool = True,
        blossom: bool = False,
        cover: bool = False,
        shrink: bool = False,
    ) -> None:
        self.gm = gm
        self.heuristic = tuple(heuristic)
        self.skip_covered = skip_covered
        self.frac_tol = frac_tol
        self.max_cuts = max_cuts
        self.logical = logical
        self.gsec, self.blossom, self.cover, self.shrink = gsec, blossom, cover, shrink
        self.calls = 0
        self.found = dict.fromkeys(("gsec", "logical", "blossom", "cover"), 0)
        """Rows separated on fractional points, per family."""

    def __call__(self, x: np.ndarray, *, integral: bool) -> RowBuilder:
        """The violated rows at ``x``."""
        self.calls += 1
        gm, tol = self.gm, self.frac_tol
        if integral:
            return gm.cut_rows(gm.separate(np.rint(x), exact=False, tol=1e-6))
        rows = RowBuilder(gm.num_vars)
        if self.gsec:
            cuts = gm.separate(
                x, exact=True, tol=tol, max_cuts=self.max_cuts,
                skip_covered=self.skip_covered, heuristic=self.heuristic, shrink=self.shrink,
            )  # fmt: skip
            rows = gm.cut_rows(cuts)
        self.found["gsec"] += len(rows)
        for family, on, separate in (
            ("logical", self.logical, gm.logical_rows),
            ("blossom", self.blossom, partial(gm.parity_rows, max_cuts=self.max_cuts)),
            ("cover", self.cover, partial(gm.cover_rows, max_cuts=self.max_cuts)),
        ):
            if on:
                before = len(rows)
                separate(x, tol=tol, rows=rows)
                self.found[family] += len(rows) - before
        return rows


class LPRoutes:
    """Routes built from LP points, for SCIP's heuristic plugin: the nodes with ``y`` above
    ``threshold`` by decreasing ``y``, each put at its cheapest place when it still fits,
    then greedy ratio insertion with 2-opt (:func:`improve_route`). A route better than the
    incumbent is offered to it and returned as a model point; each node order is tried once."""

    def __init__(self, gm: GSECModel, inc: _Incumbent, *, threshold: float = 0.1) -> None:
        self.gm, self.inc, self.threshold = gm, inc, threshold
        self.tried: set[tuple[int, ...]] = set()

    def route(self, x: np.ndarray) -> list[int] | None:
        """The route of LP point ``x`` (None when this node order was tried before)."""
        gm, inst = self.gm, self.gm.instance
        _, yv = gm.split(x)
        first = gm.first_free
        order = first + np.argsort(-yv[first:], kind="stable")
        key = tuple(int(p) for p in order[yv[order] > self.threshold])
        if key in self.tried:
            return None
        self.tried.add(key)
        d = inst.dist
        route = [inst.start, inst.end]
        length = float(d[inst.start, inst.end])
        slack = budget_slack(inst.budget)
        for p in key:
            v = int(gm.nodes[p])
            r = np.asarray(route)
            detour = d[r[:-1], v] + d[v, r[1:]] - d[r[:-1], r[1:]]
            pos = int(np.argmin(detour))
            if length + detour[pos] <= slack:
                route.insert(pos + 1, v)
                length += float(detour[pos])
        return improve_route(inst, route) if inst.fits(inst.route_length(route)) else None

    def __call__(self, x: np.ndarray) -> np.ndarray | None:
        """The model point of an improving route built from ``x``, else None."""
        route = self.route(x)
        if route is None or not self.inc.offer(route):
            return None
        try:
            return self.gm.encode(route)
        except (KeyError, ValueError):
            return None


class _Incumbent:
    """The best feasible route so far (the cut engine's ``Incumbent``)."""

    def __init__(self, instance: OPInstance, gm: GSECModel) -> None:
        self.instance, self.gm = instance, gm
        self.route: list[int] = []
        self.objective = -np.inf

    def offer(self, route: Sequence[int]) -> bool:
        route = list(route)
        inst = self.instance
        if not inst.fits(inst.route_length(route)):
            return False
        obj = inst.route_objective(route)
        if obj > self.objective + 1e-9:
            self.route, self.objective = route, obj
            return True
        return False

    def offer_point(self, x: np.ndarray) -> None:
        """The root cycle of an integer point, improved by insertion."""
        try:
            route = self.gm.decode(np.rint(x))
        except ValueError:
            return
        if self.instance.fits(self.instance.route_length(route)):
            self.offer(improve_route(self.instance, route))

    @property
    def x(self) -> np.ndarray | None:
        try:
            return self.gm.encode(self.route)
        except (KeyError, ValueError):
            return None


def solve_gsec(
    instance: OPInstance,
    *,
    backend: str = "scip",
    time_limit: float | None = None,
    seed: int | None = None,
    mip_rel_gap: float = 1e-6,
    warm_start: str = "auto",
    root_rounds: int = 200,
    root_time_share: float = 0.3,
    early_stop: bool = True,
    frac_tol: float = 1e-3,
    max_cuts: int = 100,
    logical: bool | str = "lazy",
    skip_covered: bool = False,
    heuristic_levels: Sequence[float] = (),
    cuts: str | Sequence[str] = DEFAULT_CUTS,
    shrink: bool = False,
    reachability: bool = True,
    reduced_cost_fixing: bool = True,
    heuristic_incumbents: bool = False,
    branch_priority: bool = False,
    root_converge: bool = True,
    deadline: Deadline | None = None,
    check_fit: bool = True,
    **options: Any,
) -> Result:
    """Solve ``instance`` with the GSEC model; see the module docstring.

    ``deadline`` (default: one for ``time_limit`` from now) counts everything: the fit
    check, the kernels' set-up, the reductions, the model, the start route, the search and
    the result. Before building, the model is estimated (:mod:`eace_opt.solvers.fit`): one
    that does not fit the memory or half the time left is not built; the greedy route grown
    until the deadline is returned with status ``time_limit`` and a message saying what
    would fit (without a limit, :class:`~eace_opt.solvers.fit.ModelTooLargeError` when it
    does not fit the memory). ``check_fit=False`` skips the check when there is no limit.

    ``root_rounds`` caps the LP cut rounds (0 skips them), ``root_time_share`` the share of the
    time limit they may use; ``logical`` goes to
    :func:`~eace_opt.formulations.gsec.build_gsec` (``"lazy"``: separated, not in the
    model); ``early_stop`` stops a HiGHS round at the first incumbent with a subtour; other
    ``options`` go to the backend (e.g. ``cvxpy_solver``, or ``params`` for SCIP).

    The components (each can be switched off for an ablation): ``cuts`` names the cut
    families (:data:`CUT_FAMILIES`; without ``logical`` no logical rows at all, without
    ``conflict`` no conflict rows); ``shrink`` shrinks edges at value 1 before the max-flow;
    ``reachability`` drops the nodes and edges no route within the budget can use. On
    ``scip`` only: ``reduced_cost_fixing`` keeps SCIP's reduced-cost propagators (the root
    one fixes variables against every new incumbent), ``heuristic_incumbents`` adds the
    :class:`LPRoutes` heuristic plugin, ``branch_priority`` makes SCIP branch on node
    variables ``y`` before edge variables, ``root_converge`` lets the root's cut loop run
    until no cut is found (SCIP otherwise stops it after 10 rounds without bound progress).
    """
    families = parse_cuts(cuts)
    components = {
        "cuts": ",".join(families), "shrink": shrink, "reachability": reachability,
        "reduced_cost_fixing": reduced_cost_fixing,
        "heuristic_incumbents": heuristic_incumbents, "branch_priority": branch_priority,
        "root_converge": root_converge,
    }  # fmt: skip
    t0 = time.perf_counter()
    clock = Deadline.of(deadline, time_limit)
    name = f"milp-gsec/{backend}"
    late = expired_result(instance, name, clock)
    if late is not None:
        return late
    if not clock.unlimited or check_fit:
        estimate = estimate_model(instance, "gsec", backend)
        reason = model_verdict(estimate, clock, "milp-gsec")
        if reason is not None and clock.unlimited:
            raise ModelTooLargeError(reason)
        if reason is not None:
            return fallback_result(
                instance, name, clock, reason, started=t0, stats={"components": components}
            )
    warm_start = effective_warm_start(warm_start, clock)
    compile_s = prepare_start(warm_start, clock)
    end = clock.end if clock.clock is time.perf_counter else t0 + clock.remaining()
    if "logical" not in families:
        logical = False
    model, gm = build_gsec(
        instance, logical=logical, conflicts="conflict" in families, reachability=reachability
    )
    lazy = GSECLazy(
        gm, frac_tol=frac_tol, max_cuts=max_cuts, logical=logical == "lazy",
        skip_covered=skip_covered, heuristic=heuristic_levels, gsec="gsec" in families,
        blossom="blossom" in families, cover="cover" in families, shrink=shrink,
    )  # fmt: skip
    inc = _Incumbent(instance, gm)
    warm_limit = clock.share(0.05, 1.0)
    inc.offer(
        start_route(
            instance,
            warm_start=warm_start,
            time_limit=warm_limit,
            seed=seed,
            deadline=None if clock.unlimited else clock.early(WRITE_RESERVE_S),
        )
    )
    stats: dict[str, Any] = {"start_objective": inc.objective, "compile_s": compile_s}
    if backend == "scip":
        options = _scip_components(
            gm, inc, options, reduced_cost_fixing=reduced_cost_fixing,
            heuristic_incumbents=heuristic_incumbents, branch_priority=branch_priority,
            root_converge=root_converge,
        )  # fmt: skip
    integer = integer_valued(instance.rewards)
    # Every kept node's reward: a valid bound before any LP is solved.
    bound = safe_bound(model.offset + float(np.clip(model.c, 0, None).sum()), integer=integer)
    proven = False

    reserve = WRITE_RESERVE_S + FREE_S_PER_VAR * model.num_vars
    deadline_s = math.inf if clock.unlimited else end - reserve

    def left() -> float:
        return deadline_s - time.perf_counter()

    if left() <= MIN_SOLVE_S:
        stats.update(rounds=0, message="no time left for a MILP solve after the start route")
    elif not ensure_separation(clock):
        stats.update(rounds=0, message=NO_KERNEL_TIME)
    elif backend == "scip":
        limit = None if clock.unlimited else left()
        sol = _branch_and_cut(model, lazy, inc, limit, left(), mip_rel_gap, options)
        if sol.bound is not None:
            bound = min(bound, safe_bound(sol.bound, integer=integer, rel=1e-6))
        proven = sol.status is Status.OPTIMAL
        stats.update(sol.stats, rounds=1)
    else:
        loop = CutLoop(
            model, lazy, inc, deadline=deadline_s, stats=stats,
            settings=CutLoopSettings(stall_rounds=GSEC_STALL_ROUNDS, integer=integer),
        )  # fmt: skip
        loop.root(root_rounds, root_time_share * (left() if not clock.unlimited else 60.0))
        proven = loop.closed() or loop.milp(
            backend, mip_rel_gap=mip_rel_gap, early_stop=early_stop, options=options
        )
        bound = min(bound, loop.bound)
    if inc.objective >= bound - 1e-9:
        proven = True
    status = Status.OPTIMAL if proven else Status.TIME_LIMIT
    stats.update(
        rows=model.num_rows, vars=model.num_vars, lazy_calls=lazy.calls,
        separated={k: v for k, v in lazy.found.items() if v}, components=components,
    )  # fmt: skip
    route, objective = inc.route, inc.objective
    del model, gm, lazy, inc, options  # freed inside the limit, not after it
    return Result.from_route(
        instance,
        route,
        status=status,
        solver=name,
        runtime_s=clock.elapsed(),
        bound=objective if proven else bound,
        stats=stats,
    )


SCIP_REDCOST_OFF: dict[str, Any] = {
    "propagating/redcost/freq": -1,
    "propagating/rootredcost/freq": -1,
}
"""SCIP parameters that switch off its reduced-cost fixing (the LP reduced costs against the
incumbent's cutoff at every node, and the root's reduced costs against each new incumbent)."""

SCIP_ROOT_CONVERGE: dict[str, Any] = {"separating/maxstallroundsroot": -1}
"""SCIP parameters that let the root's separation rounds go on while cuts are found. SCIP's
default (stop after 10 rounds without progress of the dual bound) left the root bound of
Chao 66 budget 80 at 1257 instead of 1217 (optimum 1215), and of budget 65 at 1080 instead
of 1021 (optimum 980); see ``benchmarks/results/exact_components.md``."""

BRANCH_PRIORITY_Y = 10
"""SCIP branching priority of the node variables ``y`` with ``branch_priority`` (edges: 0)."""


def _scip_components(
    gm: GSECModel,
    inc: _Incumbent,
    options: dict[str, Any],
    *,
    reduced_cost_fixing: bool,
    heuristic_incumbents: bool,
    branch_priority: bool,
    root_converge: bool,
) -> dict[str, Any]:
    """The SCIP backend options of the switchable components."""
    options = dict(options)
    params = {
        **(SCIP_ROOT_CONVERGE if root_converge else {}),
        **({} if reduced_cost_fixing else SCIP_REDCOST_OFF),
    }
    if params:
        options["params"] = {**params, **options.get("params", {})}
    if heuristic_incumbents:
        options["heuristic"] = LPRoutes(gm, inc)
    if branch_priority:
        prio = np.zeros(gm.num_vars, dtype=int)
        prio[gm.num_edges + gm.first_free : gm.num_vars] = BRANCH_PRIORITY_Y
        options["branch_priority"] = prio
    return options


def _branch_and_cut(
    model: MILPModel,
    lazy: GSECLazy,
    inc: _Incumbent,
    time_limit: float | None,
    left: float,
    mip_rel_gap: float,
    options: dict[str, Any],
) -> MILPSolution:
    """One SCIP solve separating the GSECs in its tree; a subtour-free point is offered."""
    options["params"] = {**SCIP_GSEC_PARAMS, **options.get("params", {})}
    sol = get_backend("scip")(
        model,
        time_limit=None if time_limit is None else max(left, 0.01),
        mip_rel_gap=mip_rel_gap,
        initial=inc.x,
        lazy=lazy,
        **options,
    )
    if sol.x is not None and not len(lazy(sol.x, integral=True)):
        inc.offer(inc.gm.decode(np.rint(sol.x)))
    return sol
