"""SCIP through PySCIPOpt as a backend, with true branch-and-cut for lazy constraints.

With ``lazy`` given, a constraint handler separates the lazy rows inside SCIP's
branch-and-bound: on fractional LP points of every node (``conssepalp``, cuts go to the
LP and the global cut pool), and on every candidate incumbent (``consenfolp`` /
``consenfops`` add the violated rows as constraints, ``conscheck`` rejects points that
violate one — SCIP's own heuristics hand it arbitrary 0/1 points, so the separator must
not assume anything but bounds). ``initial`` is passed to SCIP as a start solution.
``heuristic`` (a function from the current LP point to a model point, or None) runs as a
primal heuristic plugin after the LP of the root and of every ``heuristic_freq``-th depth,
its points tried as solutions; ``branch_priority`` gives SCIP a branching priority per
variable (higher is branched on first).

PySCIPOpt is an optional dependency (``pip install eace-opt[scip]``).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from eace_opt.formulations.model import MILPModel, RowBuilder
from eace_opt.interrupts import Deferred, deferred_signals
from eace_opt.result import Status
from eace_opt.solvers.milp.base import LazyRows, MILPSolution

try:
    from pyscipopt import (
        SCIP_HEURTIMING,
        SCIP_LPSOLSTAT,
        SCIP_RESULT,
        Conshdlr,
        Heur,
        Model,
        quicksum,
    )
except ImportError as exc:  # pragma: no cover - exercised only without pyscipopt
    raise ImportError("the 'scip' backend needs PySCIPOpt: pip install 'eace-opt[scip]'") from exc

__all__ = ["solve"]


def _row_exprs(vars_: list[Any], rows: RowBuilder | MILPModel) -> list[tuple[Any, float, float]]:
    if isinstance(rows, MILPModel):
        A, lbs, ubs = rows.A, rows.row_lb, rows.row_ub
    else:
        A, lbs, ubs = rows.matrix(), np.asarray(rows.lb), np.asarray(rows.ub)
    out = []
    for r in range(A.shape[0]):
        lo, hi = A.indptr[r], A.indptr[r + 1]
        expr = quicksum(
            float(v) * vars_[int(j)] for j, v in zip(A.indices[lo:hi], A.data[lo:hi], strict=True)
        )
        out.append((expr, float(lbs[r]), float(ubs[r])))
    return out


def _add_cons(model: Any, expr: Any, lb: float, ub: float, **kw: Any) -> None:
    if np.isfinite(lb) and np.isfinite(ub) and lb == ub:
        model.addCons(expr == lb, **kw)
        return
    if np.isfinite(lb):
        model.addCons(expr >= lb, **kw)
    if np.isfinite(ub):
        model.addCons(expr <= ub, **kw)


class _LazyHandler(Conshdlr):
    """Separates ``lazy`` rows on LP points and enforces them on integer points."""

    def __init__(self, vars_: list[Any], lazy: LazyRows, stats: dict[str, Any]) -> None:
        self.vars_ = vars_
        self.lazy = lazy
        self.stats = stats

    def _point(self, sol: Any = None) -> np.ndarray:
        get = self.model.getSolVal
        return np.fromiter((get(sol, v) for v in self.vars_), float, len(self.vars_))

    def _lp_point(self) -> np.ndarray:
        """The current LP solution (``var.getLPSol``: about 4 times faster than
        ``getSolVal(None, var)``, but only meaningful while the LP is solved)."""
        return np.fromiter((v.getLPSol() for v in self.vars_), float, len(self.vars_))

    def _add(self, rows: RowBuilder) -> None:
        for expr, lb, ub in _row_exprs(self.vars_, rows):
            _add_cons(self.model, expr, lb, ub, removable=True)

    def conscheck(
        self, constraints, solution, checkintegrality, checklprows, printreason, completely, **kw
    ):
        rows = self.lazy(self._point(solution), integral=True)
        return {"result": SCIP_RESULT.INFEASIBLE if len(rows) else SCIP_RESULT.FEASIBLE}

    def _enforce(self) -> dict[str, Any]:
        rows = self.lazy(self._point(None), integral=True)
        if not len(rows):
            return {"result": SCIP_RESULT.FEASIBLE}
        self._add(rows)
        self.stats["lazy_rows"] += len(rows)
        return {"result": SCIP_RESULT.CONSADDED}

    def consenfolp(self, constraints, nusefulconss, solinfeasible, **kw):
        return self._enforce()

    def consenfops(self, constraints, nusefulconss, solinfeasible, objinfeasible, **kw):
        return self._enforce()

    def conssepalp(self, constraints, nusefulconss, **kw):
        rows = self.lazy(self._lp_point(), integral=False)
        if not len(rows):
            return {"result": SCIP_RESULT.DIDNOTFIND}
        m = self.model
        A, lbs, ubs = rows.matrix(), rows.lb, rows.ub
        for r in range(A.shape[0]):
            lb, ub = float(lbs[r]), float(ubs[r])
            row = m.createEmptyRowUnspec(
                name="lazy",
                lhs=lb if np.isfinite(lb) else None,
                rhs=ub if np.isfinite(ub) else None,
                local=False,
                modifiable=False,
                removable=True,
            )
            m.cacheRowExtensions(row)
            for j, coef in zip(
                A.indices[A.indptr[r] : A.indptr[r + 1]],
                A.data[A.indptr[r] : A.indptr[r + 1]],
                strict=True,
            ):
                m.addVarToRow(row, self.vars_[int(j)], float(coef))
            m.flushRowExtensions(row)
            if m.addCut(row, forcecut=False):
                return {"result": SCIP_RESULT.CUTOFF}
            m.addPoolCut(row)
        self.stats["cuts"] += len(rows)
        return {"result": SCIP_RESULT.SEPARATED}

    def conslock(self, constraint, locktype, nlockspos, nlocksneg, **kw):
        for v in self.vars_:
            self.model.addVarLocks(v, nlockspos + nlocksneg, nlockspos + nlocksneg)


PointHeuristic = Callable[[np.ndarray], "np.ndarray | None"]
"""A primal heuristic: the model point it builds from an LP point, or None."""


class _PointHeur(Heur):
    """Runs a :data:`PointHeuristic` on the current LP point and tries what it returns."""

    def __init__(self, vars_: list[Any], build: PointHeuristic, stats: dict[str, Any]) -> None:
        self.vars_ = vars_
        self.build = build
        self.stats = stats

    def heurexec(self, heurtiming, nodeinfeasible, **kw):
        m = self.model
        if m.getLPSolstat() != SCIP_LPSOLSTAT.OPTIMAL:
            return {"result": SCIP_RESULT.DIDNOTRUN}
        x = np.fromiter((m.getSolVal(None, v) for v in self.vars_), float, len(self.vars_))
        point = self.build(x)
        self.stats["heuristic_calls"] += 1
        if point is None:
            return {"result": SCIP_RESULT.DIDNOTFIND}
        sol = m.createOrigSol(self)
        for v, val in zip(self.vars_, point, strict=True):
            m.setSolVal(sol, v, float(val))
        if m.trySol(sol, printreason=False, free=True):
            self.stats["heuristic_solutions"] += 1
            return {"result": SCIP_RESULT.FOUNDSOL}
        return {"result": SCIP_RESULT.DIDNOTFIND}


SCIP_MAX_TIME = 1e20
"""The largest ``limits/time`` SCIP accepts; longer limits are this one."""

_STATUS = {
    "optimal": Status.OPTIMAL,
    "gaplimit": Status.OPTIMAL,
    "infeasible": Status.INFEASIBLE,
    "timelimit": Status.TIME_LIMIT,
}


def solve(
    model: MILPModel,
    *,
    time_limit: float | None = None,
    mip_rel_gap: float = 1e-6,
    initial: np.ndarray | None = None,
    lazy: LazyRows | None = None,
    sepa_freq: int = 1,
    threads: int = 1,
    verbose: bool = False,
    params: dict[str, Any] | None = None,
    heuristic: PointHeuristic | None = None,
    heuristic_freq: int = 10,
    branch_priority: np.ndarray | None = None,
    **options: Any,
) -> MILPSolution:
    """Solve ``model`` with SCIP; ``lazy`` rows are separated by branch-and-cut.

    ``gaplimit`` (the relative gap reached ``mip_rel_gap``) maps to ``optimal``, ``timelimit``
    to ``time_limit``, any other limit to ``feasible`` when SCIP holds a solution; Ctrl-C
    (SCIP catches it and stops with ``userinterrupt``) raises :class:`KeyboardInterrupt`, and
    SIGTERM (recorded, the solve interrupted) :class:`~eace_opt.interrupts.Stopped`. ``params``
    are raw SCIP parameters; ``sepa_freq`` is how often (in depth) the lazy separator runs
    on fractional points (0 = root only); ``heuristic``, ``heuristic_freq`` and
    ``branch_priority`` are described in the module docstring.
    """
    if options:
        raise TypeError(f"unknown option(s) for the scip backend: {', '.join(sorted(options))}")
    t0 = time.perf_counter()
    m = Model()
    if not verbose:
        m.hideOutput()
    m.setParam("timing/clocktype", 2)
    m.setParam("limits/gap", float(mip_rel_gap))
    m.setParam("parallel/maxnthreads", int(threads))
    for key, val in (params or {}).items():
        m.setParam(key, val)
    vars_ = _add_vars(m, model)
    m.setMaximize()
    for expr, lb, ub in _row_exprs(vars_, model):
        _add_cons(m, expr, lb, ub)
    stats: dict[str, Any] = {"lazy_rows": 0, "cuts": 0}
    if branch_priority is not None:
        for v, prio in zip(vars_, np.asarray(branch_priority), strict=True):
            if prio:
                m.chgVarBranchPriority(v, int(prio))
    if heuristic is not None:
        stats.update(heuristic_calls=0, heuristic_solutions=0)
        m.includeHeur(
            _PointHeur(vars_, heuristic, stats),
            "pointheur",
            "routes built from the LP point",
            "R",
            priority=-1000,
            freq=int(heuristic_freq),
            timingmask=SCIP_HEURTIMING.AFTERLPNODE,
        )
    if lazy is not None:
        # SCIP's symmetry handling sees only the rows given so far: a permutation of the
        # variables that keeps them may not keep the lazy rows, and breaking it can remove
        # every optimum of the full model (an 8-node closed tour: "optimal" 26 where 27
        # exists). With lazy rows it is off.
        m.setParam("misc/usesymmetry", 0)
        handler = _LazyHandler(vars_, lazy, stats)
        m.includeConshdlr(
            handler,
            "lazyrows",
            "lazy rows separated by a callback",
            sepapriority=100,
            enfopriority=-10,
            chckpriority=-10,
            sepafreq=sepa_freq,
            needscons=False,
        )
    if initial is not None:
        sol = m.createSol()
        for v, val in zip(vars_, np.asarray(initial, dtype=float), strict=True):
            m.setSolVal(sol, v, float(val))
        stats["start_accepted"] = bool(m.addSol(sol, free=True))
    if time_limit is not None:
        elapsed = time.perf_counter() - t0
        m.setParam("limits/time", min(max(float(time_limit) - elapsed, 0.01), SCIP_MAX_TIME))
    with (
        deferred_signals((signal.SIGTERM,), on_signal=lambda _: m.interruptSolve()) as caught,
        _interrupt_from_a_thread(m, caught),
    ):
        m.optimizeNogil()
    caught.raise_if_set()
    return _read_solution(m, model, vars_, stats, t0)


def _add_vars(m: Any, model: MILPModel) -> list[Any]:
    """One SCIP variable per model column (binary when an integer column lies in [0, 1])."""
    vars_ = []
    for j in range(model.num_vars):
        lo, hi = float(model.lb[j]), float(model.ub[j])
        vtype = ("B" if lo >= 0 and hi <= 1 else "I") if model.integrality[j] else "C"
        vars_.append(
            m.addVar(
                name=model.var_names[j],
                vtype=vtype,
                lb=lo if np.isfinite(lo) else None,
                ub=hi if np.isfinite(hi) else None,
                obj=float(model.c[j]),
            )
        )
    return vars_


_STOP_WATCHING = 255
"""The byte that ends :func:`_interrupt_from_a_thread`'s watcher (no signal has this number)."""


@contextlib.contextmanager
def _interrupt_from_a_thread(m: Any, caught: Deferred) -> Iterator[None]:
    """While SCIP solves without the GIL, a watcher thread reads the signal wake-up pipe and
    interrupts the solve on SIGTERM, so a model without Python callbacks stops at once too
    (the Python-level handler only runs when SCIP calls back into Python). Main thread only."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    r, w = os.pipe()
    os.set_blocking(w, False)
    try:
        previous = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
    except ValueError:
        os.close(r)
        os.close(w)
        yield
        return

    def watch() -> None:
        while True:
            data = os.read(r, 64)
            if not data or _STOP_WATCHING in data:
                return
            if int(signal.SIGTERM) in data:
                if caught.signum is None:
                    caught.signum = int(signal.SIGTERM)
                caught.event.set()
                m.interruptSolve()

    watcher = threading.Thread(target=watch, name="scip-signal-watcher", daemon=True)
    watcher.start()
    try:
        yield
    finally:
        signal.set_wakeup_fd(previous)
        os.write(w, bytes([_STOP_WATCHING]))
        watcher.join(timeout=5)
        os.close(w)
        os.close(r)


def _read_solution(
    m: Any, model: MILPModel, vars_: list[Any], stats: dict[str, Any], t0: float
) -> MILPSolution:
    """Status, best point, objective and dual bound of a finished SCIP solve."""
    runtime = time.perf_counter() - t0
    scip_status = m.getStatus()
    if scip_status == "userinterrupt":
        raise KeyboardInterrupt("SCIP was interrupted (Ctrl-C)")
    status = _STATUS.get(scip_status, Status.FEASIBLE)
    x = None
    objective = None
    if m.getNSols() > 0:
        best = m.getBestSol()
        x = np.array([m.getSolVal(best, v) for v in vars_])
        objective = model.objective_value(x)
    elif status is not Status.INFEASIBLE:
        status = Status.TIME_LIMIT if scip_status == "timelimit" else Status.ERROR
    bound = None
    if status is not Status.INFEASIBLE:
        db = m.getDualbound()
        if np.isfinite(db) and abs(db) < 1e19:
            bound = float(db) + model.offset
    if status is Status.OPTIMAL and objective is not None and bound is None:
        bound = objective
    stats.update(message=scip_status, nodes=m.getNNodes(), scip_time_s=m.getSolvingTime())
    return MILPSolution(status, x, objective, bound, runtime, stats)
