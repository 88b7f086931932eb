"""cvxpy as a backend: its HIGHS and SCIPY solvers, or any installed MILP solver by name.

``cvxpy_solver`` names the solver (default ``"HIGHS"``); time limit and gap are passed in
each solver's own dialect for HIGHS, SCIPY and SCIP, and not at all for other solvers (they
then run to completion). No start point is passed (``initial`` is ignored).

Status decisions (cvxpy statuses are coarser than ours):

* ``optimal`` → ``optimal``;
* ``user_limit`` (HIGHS on its time limit) → ``time_limit``;
* ``optimal_inaccurate`` → ``time_limit``, unless the solver's own statistics report a
  relative gap within ``mip_rel_gap`` (then ``optimal``): SCIPY reports a stopped MILP this
  way, with a UserWarning, so it must not be read as a proof;
* ``infeasible`` / ``infeasible_inaccurate`` → ``infeasible``; anything else → ``error``;
* a ``SolverError`` raised once the time limit has (almost) passed → ``time_limit`` without a
  point (cvxpy's SCIP interface fails this way when SCIP stops without a solution).

**Bound sign:** for a ``Maximize`` problem cvxpy hands HiGHS the negated objective, and the
``mip_dual_bound`` in ``solver_stats.extra_stats`` is in that minimisation sign; it is negated
back here.
"""

from __future__ import annotations

import functools
import operator
import time
import warnings
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from eace_opt.formulations.model import MILPModel
from eace_opt.result import Status
from eace_opt.solvers.milp.base import MILPSolution

__all__ = ["build_problem", "solve"]


def build_problem(
    model: MILPModel, *, relax: bool = False
) -> tuple[cp.Problem, cp.Variable | None, cp.Variable | None, np.ndarray, np.ndarray]:
    """The cvxpy problem of ``model`` (integer and continuous parts as two variables).

    Returns the problem, the integer and continuous variables (None when empty) and their
    column indices in the model.
    """
    integ = np.flatnonzero(model.integrality > 0) if not relax else np.array([], dtype=int)
    cont = np.setdiff1d(np.arange(model.num_vars), integ)
    A = sp.csc_array(model.A)
    parts: list[Any] = []
    cons: list[Any] = []
    xi = xc = None
    for cols, is_int in ((integ, True), (cont, False)):
        if cols.size == 0:
            continue
        v = cp.Variable(cols.size, integer=is_int)
        if is_int:
            xi = v
        else:
            xc = v
        lo, hi = model.lb[cols], model.ub[cols]
        if np.isfinite(lo).any():
            f = np.flatnonzero(np.isfinite(lo))
            cons.append(v[f] >= lo[f])
        if np.isfinite(hi).any():
            f = np.flatnonzero(np.isfinite(hi))
            cons.append(v[f] <= hi[f])
        parts.append((cols, v))
    obj = _total([model.c[cols] @ v for cols, v in parts])
    if model.num_rows:
        Ax = _total([sp.csr_array(A[:, cols]) @ v for cols, v in parts])
        lb, ub = model.row_lb, model.row_ub
        eq = np.flatnonzero(lb == ub)
        lo = np.flatnonzero(np.isfinite(lb) & (lb != ub))
        hi = np.flatnonzero(np.isfinite(ub) & (lb != ub))
        if eq.size:
            cons.append(Ax[eq] == lb[eq])
        if lo.size:
            cons.append(Ax[lo] >= lb[lo])
        if hi.size:
            cons.append(Ax[hi] <= ub[hi])
    return cp.Problem(cp.Maximize(obj), cons), xi, xc, integ, cont


def _total(terms: list[Any]) -> Any:
    """The sum of cvxpy expressions, itself an expression (``sum`` would start from the int 0)."""
    return functools.reduce(operator.add, terms)


def _solver_kwargs(solver: str, time_limit: float | None, gap: float) -> dict[str, Any]:
    if solver == "HIGHS":
        kw: dict[str, Any] = {"mip_rel_gap": gap}
        if time_limit is not None:
            kw["time_limit"] = float(time_limit)
        return kw
    if solver == "SCIPY":
        opts: dict[str, Any] = {"mip_rel_gap": gap}
        if time_limit is not None:
            opts["time_limit"] = float(time_limit)
        return {"scipy_options": opts}
    if solver == "SCIP":
        params: dict[str, Any] = {"limits/gap": gap}
        if time_limit is not None:
            params["limits/time"] = float(time_limit)
        return {"scip_params": params}
    return {}


def _extra(prob: cp.Problem, key: str) -> float | None:
    extra = getattr(prob.solver_stats, "extra_stats", None)
    if extra is None:
        return None
    val = extra.get(key) if isinstance(extra, dict) else getattr(extra, key, None)
    if val is None:
        return None
    try:
        val = float(val)
    except (TypeError, ValueError):
        return None
    return val if np.isfinite(val) and abs(val) < 1e20 else None


def solve(
    model: MILPModel,
    *,
    time_limit: float | None = None,
    mip_rel_gap: float = 1e-6,
    initial: np.ndarray | None = None,
    cvxpy_solver: str = "HIGHS",
    **options: Any,
) -> MILPSolution:
    """Solve ``model`` through cvxpy with ``cvxpy_solver``; extra ``options`` go to ``solve``."""
    t0 = time.perf_counter()
    solver = cvxpy_solver.upper()
    if solver not in cp.installed_solvers():
        raise ValueError(
            f"cvxpy solver {cvxpy_solver!r} is not installed; installed: "
            f"{', '.join(cp.installed_solvers())}"
        )
    prob, xi, xc, integ, cont = build_problem(model)
    left = None if time_limit is None else max(float(time_limit) - (time.perf_counter() - t0), 1e-3)
    kwargs = dict(_solver_kwargs(solver, left, mip_rel_gap), **options)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=solver, **kwargs)
    except cp.error.SolverError as exc:
        runtime = time.perf_counter() - t0
        hit_limit = left is not None and runtime >= 0.9 * left
        return MILPSolution(
            Status.TIME_LIMIT if hit_limit else Status.ERROR, None, None, None, runtime,
            {"message": str(exc)},
        )  # fmt: skip
    runtime = time.perf_counter() - t0
    x = None
    if (xi is None or xi.value is not None) and (xc is None or xc.value is not None):
        x = np.zeros(model.num_vars)
        if xi is not None:
            x[integ] = xi.value
        if xc is not None:
            x[cont] = xc.value
    objective = None if x is None else model.objective_value(x)
    dual = _extra(prob, "mip_dual_bound")
    bound = None if dual is None else -dual + model.offset
    gap = _extra(prob, "mip_gap")
    st = prob.status
    if st == cp.OPTIMAL:
        status = Status.OPTIMAL
    elif st == cp.USER_LIMIT:
        status = Status.TIME_LIMIT
    elif st == cp.OPTIMAL_INACCURATE:
        status = Status.OPTIMAL if gap is not None and gap <= mip_rel_gap else Status.TIME_LIMIT
    elif st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        status = Status.INFEASIBLE
    else:
        status = Status.ERROR
    if status is Status.OPTIMAL and bound is None and objective is not None:
        bound = objective
    if x is None and status is not Status.INFEASIBLE:
        status = Status.ERROR if status is Status.OPTIMAL else status
    stats = {"message": st, "cvxpy_solver": solver}
    return MILPSolution(status, x, objective, bound, runtime, stats)
