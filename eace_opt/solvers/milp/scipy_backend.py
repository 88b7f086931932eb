"""``scipy.optimize.milp`` (HiGHS inside SciPy) as a backend.

SciPy takes no start point and no callbacks; ``initial`` is accepted and ignored.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, OptimizeWarning, milp

from eace_opt.formulations.model import MILPModel
from eace_opt.result import Status
from eace_opt.solvers.milp.base import MILPSolution

__all__ = ["solve"]


def solve(
    model: MILPModel,
    *,
    time_limit: float | None = None,
    mip_rel_gap: float = 1e-6,
    initial: np.ndarray | None = None,
    **options: Any,
) -> MILPSolution:
    """Solve ``model`` with ``scipy.optimize.milp``, mapping its status codes to ours."""
    opts: dict[str, Any] = {"disp": False, "mip_rel_gap": mip_rel_gap, "presolve": True}
    if time_limit is not None:
        opts["time_limit"] = max(float(time_limit), 1e-3)
    opts.update(options)
    constraints = [LinearConstraint(model.A, model.row_lb, model.row_ub)] if model.num_rows else []
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OptimizeWarning)
        res = milp(
            -model.c,
            integrality=model.integrality,
            bounds=Bounds(model.lb, model.ub),
            constraints=constraints,
            options=opts,
        )
    runtime = time.perf_counter() - t0
    x = None if res.x is None else np.asarray(res.x)
    objective = None if x is None else model.objective_value(x)
    dual = getattr(res, "mip_dual_bound", None)
    bound = None if dual is None or not np.isfinite(dual) else -float(dual) + model.offset
    if res.status == 0:
        status = Status.OPTIMAL
        if bound is None and objective is not None:
            bound = objective
    elif res.status == 1:
        status = Status.TIME_LIMIT
    elif res.status == 2:
        status = Status.INFEASIBLE
    else:
        status = Status.ERROR
    stats = {"message": str(res.message), "nodes": getattr(res, "mip_node_count", None)}
    return MILPSolution(status, x, objective, bound, runtime, stats)
