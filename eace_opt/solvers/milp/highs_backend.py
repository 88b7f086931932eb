"""HiGHS through highspy directly: incremental rows, start solutions and callbacks.

:class:`HighsSession` keeps one ``Highs`` object alive so a cut loop can append rows and
re-solve without rebuilding the model. With ``lazy`` given, an improving-solution callback
checks every new incumbent; the first one that violates a lazy row stops the solve (HiGHS
has no way to add rows from a callback), so the caller can add the cuts and solve again.
The stop is signalled from a ``cbMipInterrupt`` handler that always writes the flag
explicitly — interrupting from the improving-solution handler itself leaves later runs on
the same object ending at once as "interrupted". Ctrl-C during a run is caught the same
way (HiGHS would swallow it in its callbacks), and so is SIGTERM: the run stops and
:class:`~eace_opt.interrupts.Stopped` (a :class:`KeyboardInterrupt`) is raised when it returns.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from typing import Any

import highspy
import numpy as np
import scipy.sparse as sp

from eace_opt.formulations.model import MILPModel
from eace_opt.interrupts import Deferred, deferred_signals
from eace_opt.result import Status
from eace_opt.solvers.milp.base import LazyRows, MILPSolution

__all__ = ["HighsSession", "solve"]

_banner_shown = False

_STATUS = {
    highspy.HighsModelStatus.kOptimal: Status.OPTIMAL,
    highspy.HighsModelStatus.kInfeasible: Status.INFEASIBLE,
    highspy.HighsModelStatus.kTimeLimit: Status.TIME_LIMIT,
}
"""HiGHS model statuses with a fixed meaning; any other is feasible with a point, else an error."""


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence the C-level stdout (HiGHS prints a banner when the first object is built)."""
    try:
        fd = os.dup(1)
    except OSError:  # pragma: no cover - no stdout
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(fd, 1)
        os.close(fd)


def _new_highs() -> highspy.Highs:
    global _banner_shown
    if _banner_shown:
        h = highspy.Highs()
    else:
        with _quiet_stdout():
            h = highspy.Highs()
        _banner_shown = True
    h.setOptionValue("output_flag", False)
    return h


def _finite(a: np.ndarray) -> np.ndarray:
    return np.clip(np.asarray(a, dtype=float), -highspy.kHighsInf, highspy.kHighsInf)


class HighsSession:
    """A live HiGHS model of a :class:`MILPModel`; rows can be added between runs.

    ``relax=True`` drops integrality (an LP session for root cut rounds). ``threads`` is left
    to HiGHS by default: its thread scheduler is process-wide, and asking for a different
    count after another HiGHS user (e.g. cvxpy) started it makes every run fail.
    """

    def __init__(
        self, model: MILPModel, *, relax: bool = False, threads: int | None = None
    ) -> None:
        self.model = model
        self.relax = relax
        self.h = _new_highs()
        if threads is not None:
            self.h.setOptionValue("threads", int(threads))
        lp = highspy.HighsLp()
        lp.num_col_ = model.num_vars
        lp.num_row_ = model.num_rows
        lp.col_cost_ = np.asarray(model.c, dtype=float)
        lp.col_lower_ = _finite(model.lb)
        lp.col_upper_ = _finite(model.ub)
        lp.row_lower_ = _finite(model.row_lb)
        lp.row_upper_ = _finite(model.row_ub)
        lp.offset_ = float(model.offset)
        lp.sense_ = highspy.ObjSense.kMaximize
        A = sp.csr_array(model.A)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
        lp.a_matrix_.num_col_ = model.num_vars
        lp.a_matrix_.num_row_ = model.num_rows
        lp.a_matrix_.start_ = A.indptr.astype(np.int32)
        lp.a_matrix_.index_ = A.indices.astype(np.int32)
        lp.a_matrix_.value_ = A.data.astype(float)
        if not relax:
            lp.integrality_ = [
                highspy.HighsVarType.kInteger if f else highspy.HighsVarType.kContinuous
                for f in model.integrality
            ]
        self.h.passModel(lp)
        self.num_rows = model.num_rows
        self._stop = False
        self._stopped_x: np.ndarray | None = None
        self._feasible_x: np.ndarray | None = None
        self._lazy: LazyRows | None = None
        self._sigint = Deferred()
        self.h.cbMipImprovingSolution.subscribe(self._on_solution)
        self.h.cbMipInterrupt.subscribe(self._on_interrupt)

    def _on_solution(self, e: Any) -> None:
        if self._lazy is None or self._stop:
            return
        x = np.asarray(e.data_out.mip_solution, dtype=float)
        if len(self._lazy(x, integral=True)):
            self._stop = True
            self._stopped_x = x.copy()
        else:
            self._feasible_x = x.copy()

    def _on_interrupt(self, e: Any) -> None:
        e.interrupt(bool(self._stop) or self._sigint.is_set())

    def add_rows(self, A: sp.sparray, lb: np.ndarray, ub: np.ndarray) -> None:
        """Append rows ``lb <= A x <= ub`` to the live model."""
        A = sp.csr_array(A)
        if A.shape[0] == 0:
            return
        self.h.addRows(
            A.shape[0],
            _finite(lb),
            _finite(ub),
            A.nnz,
            A.indptr[:-1].astype(np.int32),
            A.indices.astype(np.int32),
            A.data.astype(float),
        )
        self.num_rows += A.shape[0]

    def run(
        self,
        *,
        time_limit: float | None = None,
        mip_rel_gap: float = 1e-6,
        initial: np.ndarray | None = None,
        lazy: LazyRows | None = None,
        options: dict[str, Any] | None = None,
    ) -> MILPSolution:
        """Solve the current model; with ``lazy``, stop at the first violating incumbent.

        A stopped run has ``stats['stopped'] = True``, ``x`` the violating incumbent and
        ``bound`` the dual bound reached so far (valid for the current model); the last
        incumbent that satisfied every lazy row, if any, is ``stats['feasible_x']``.
        """
        h = self.h
        limit = float(time_limit) if time_limit is not None else highspy.kHighsInf
        h.setOptionValue("time_limit", max(limit, 1e-3))
        h.setOptionValue("mip_rel_gap", float(mip_rel_gap))
        for key, val in (options or {}).items():
            h.setOptionValue(key, val)
        self._stop, self._stopped_x, self._feasible_x, self._lazy = False, None, None, lazy
        if initial is not None and not self.relax:
            x0 = np.asarray(initial, dtype=float)
            h.setSolution(x0.size, np.arange(x0.size, dtype=np.int32), x0)
        t0 = time.perf_counter()
        with deferred_signals() as self._sigint:
            h.run()
        self._sigint.raise_if_set()
        runtime = time.perf_counter() - t0
        ms = h.getModelStatus()
        info = h.getInfo()
        stats: dict[str, Any] = {"message": h.modelStatusToString(ms)}
        sol = h.getSolution()
        x = np.asarray(sol.col_value, dtype=float) if sol.value_valid else None
        if x is not None and x.size != self.model.num_vars:
            x = None
        if self._stopped_x is not None:
            x = self._stopped_x
            stats["stopped"] = True
        if self._feasible_x is not None:
            stats["feasible_x"] = self._feasible_x
        status = _STATUS.get(ms, Status.FEASIBLE if x is not None else Status.ERROR)
        objective = None if x is None else self.model.objective_value(x)
        if self.relax:
            bound = objective if status is Status.OPTIMAL else None
        else:
            db = float(info.mip_dual_bound)
            bound = db if np.isfinite(db) and abs(db) < highspy.kHighsInf else None
            if status is Status.OPTIMAL and bound is None and objective is not None:
                bound = objective
            stats["nodes"] = int(info.mip_node_count)
        return MILPSolution(status, x, objective, bound, runtime, stats)


def solve(
    model: MILPModel,
    *,
    time_limit: float | None = None,
    mip_rel_gap: float = 1e-6,
    initial: np.ndarray | None = None,
    lazy: LazyRows | None = None,
    threads: int | None = None,
    **options: Any,
) -> MILPSolution:
    """Solve ``model`` once with highspy (``options`` are raw HiGHS options).

    ``lazy`` stops the run at the first incumbent that violates a lazy row (see
    :class:`HighsSession`); a complete method re-solves after adding the cuts.
    """
    t0 = time.perf_counter()
    session = HighsSession(model, threads=threads)
    left = None if time_limit is None else max(float(time_limit) - (time.perf_counter() - t0), 1e-3)
    sol = session.run(
        time_limit=left, mip_rel_gap=mip_rel_gap, initial=initial, lazy=lazy, options=options
    )
    sol.runtime_s = time.perf_counter() - t0
    return sol
