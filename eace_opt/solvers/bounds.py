"""Certified LP upper bounds on the OP optimum, for any formulation.

:func:`lp_bound` solves the LP relaxation of a formulation (for ``gsec`` with rounds of
max-flow GSEC separation, the same root cut loop the exact solver runs) with cvxpy + CLARABEL
(interior point), cvxpy + HIGHS, or highspy directly, and returns an upper bound valid for
every route of the instance — so it certifies the gap of any solution, heuristic ones
included.

**Why the value is safe.** An interior-point LP value is only approximately optimal and may
lie slightly *below* the true LP optimum. The bound returned is therefore not the LP value
but a Lagrangian bound computed from the solver's row duals ``λ``: for *any* ``λ``,

    c·x = (c - Aᵀλ)·x + λ·(A x) <= Σ_j max(r_j lb_j, r_j ub_j) + Σ_i max(λ_i l_i, λ_i u_i)

for every ``x`` with ``lb <= x <= ub`` and ``l <= A x <= u`` (``r = c - Aᵀλ``; components of
``λ`` whose side is infinite are set to 0). This holds whatever the dual accuracy, so only the
floating-point evaluation needs a margin (added as ``1e-9`` of the summed magnitudes). Since
solvers disagree on dual sign conventions, the bound is evaluated for the sign choices of
each row block and the smallest is kept — each one is valid on its own.
"""

from __future__ import annotations

import itertools
import math
import time
from typing import Any

import numpy as np

from eace_opt.formulations.flow import build_flow
from eace_opt.formulations.gsec import build_gsec
from eace_opt.formulations.model import MILPModel
from eace_opt.formulations.mtz import build_mtz
from eace_opt.instance import OPInstance
from eace_opt.solvers.cutloop import GSECLazy

__all__ = ["certified_bound", "lp_bound", "solve_lp"]

FORMULATIONS = ("gsec", "flow", "mtz")
SOLVERS = ("CLARABEL", "HIGHS", "highspy")


def certified_bound(model: MILPModel, duals: np.ndarray) -> float:
    """The Lagrangian upper bound of ``max c·x + offset`` over the model's LP for row duals
    ``duals`` (any vector; see the module docstring). ``inf`` when a needed bound is missing."""
    lam = np.asarray(duals, dtype=float).copy()
    lam[(lam > 0) & ~np.isfinite(model.row_ub)] = 0.0
    lam[(lam < 0) & ~np.isfinite(model.row_lb)] = 0.0
    r = model.c - model.A.T @ lam
    with np.errstate(invalid="ignore"):
        box = np.maximum(r * model.lb, r * model.ub)
    box[r == 0] = 0.0
    with np.errstate(invalid="ignore"):
        rows = np.where(lam > 0, lam * model.row_ub, np.where(lam < 0, lam * model.row_lb, 0.0))
    terms = np.concatenate([box, rows])
    if not np.all(np.isfinite(terms)):
        return math.inf
    total = float(math.fsum(terms)) + model.offset
    return total + 1e-9 * (float(np.abs(terms).sum()) + abs(model.offset)) + 1e-9


def solve_lp(model: MILPModel, solver: str = "CLARABEL") -> tuple[np.ndarray, float]:
    """Solve the LP relaxation of ``model``; returns the primal point and a certified bound."""
    if solver == "highspy":
        from eace_opt.solvers.milp.highs_backend import HighsSession

        session = HighsSession(model, relax=True)
        sol = session.run()
        if sol.x is None:
            raise RuntimeError(f"the LP relaxation was not solved: {sol.stats.get('message')}")
        duals = np.asarray(session.h.getSolution().row_dual, dtype=float)
        candidates = [duals, -duals]
        return sol.x, min(certified_bound(model, d) for d in candidates)
    import cvxpy as cp

    from eace_opt.solvers.milp.cvxpy_backend import build_problem

    if solver not in cp.installed_solvers():
        raise ValueError(f"cvxpy solver {solver!r} is not installed")
    prob, _, xc, _, cont = build_problem(model, relax=True)
    prob.solve(solver=solver)
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or xc is None or xc.value is None:
        raise RuntimeError(f"the LP relaxation was not solved: status {prob.status}")
    x = np.zeros(model.num_vars)
    x[cont] = xc.value
    return x, _bound_from_cvxpy(model, prob)


def _bound_from_cvxpy(model: MILPModel, prob: Any) -> float:
    """Certified bound from the duals of the row constraints ``build_problem`` created."""
    lb, ub = model.row_lb, model.row_ub
    blocks = [
        np.flatnonzero(lb == ub),
        np.flatnonzero(np.isfinite(lb) & (lb != ub)),
        np.flatnonzero(np.isfinite(ub) & (lb != ub)),
    ]
    present = [b for b in blocks if b.size]
    row_cons = prob.constraints[-len(present) :] if present else []
    duals = [np.atleast_1d(np.asarray(c.dual_value, dtype=float)) for c in row_cons]
    best = math.inf
    for signs in itertools.product((1.0, -1.0), repeat=len(present)):
        lam = np.zeros(model.num_rows)
        for idx, d, s in zip(present, duals, signs, strict=True):
            lam[idx] += s * d
        best = min(best, certified_bound(model, lam))
    return best


def lp_bound(
    instance: OPInstance,
    formulation: str = "gsec",
    solver: str = "CLARABEL",
    *,
    max_rounds: int = 100,
    time_limit: float | None = None,
) -> float:
    """A certified upper bound on the optimum of ``instance`` from an LP relaxation.

    ``formulation`` is ``gsec`` (with up to ``max_rounds`` rounds of GSEC and logical-row
    separation, stopping early when no cut is violated, the bound stalls or ``time_limit``
    passes), ``flow`` or ``mtz``; ``solver`` is a cvxpy LP solver (``CLARABEL``, ``HIGHS``)
    or ``highspy``. An instance with ``d*(start, end) > budget`` (shortest path) has no route;
    its bound is 0.
    """
    if formulation not in FORMULATIONS:
        raise ValueError(f"unknown formulation {formulation!r}; use one of {FORMULATIONS}")
    if instance.is_team:
        raise ValueError(
            "lp_bound relaxes the single-vehicle OP; the instance has several vehicles"
        )
    if instance.is_trivially_infeasible:
        return 0.0
    t0 = time.perf_counter()
    if formulation != "gsec":
        model = (build_flow if formulation == "flow" else build_mtz)(instance)[0]
        return solve_lp(model, solver)[1]
    model, gm = build_gsec(instance, logical="lazy")
    lazy = GSECLazy(gm, frac_tol=1e-4, max_cuts=200, logical=True)
    best, prev, stall = math.inf, math.inf, 0
    for _ in range(max(1, max_rounds)):
        x, bound = solve_lp(model, solver)
        best = min(best, bound)
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            break
        rows = lazy(x, integral=False)
        if not len(rows):
            break
        stall = stall + 1 if prev - bound < 1e-5 * max(1.0, abs(bound)) else 0
        if stall >= 5:
            break
        prev = bound
        model.add_rows(rows.matrix(), rows.lb, rows.ub)
    return best
