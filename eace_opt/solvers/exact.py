"""Exact OP solvers: a formulation solved by a MILP backend, registered as ``milp-*``."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from eace_opt.formulations.arcs import decode_arc_path
from eace_opt.formulations.mtz import build_mtz
from eace_opt.instance import OPInstance
from eace_opt.result import Result, Status
from eace_opt.solvers.milp.base import get_backend
from eace_opt.solvers.registry import register

__all__ = ["solve_mtz"]


@register(
    "milp-mtz",
    exact=True,
    description="MTZ model (Vansteenwegen et al. 2011) on a MILP backend; small instances only",
    options=("backend", "mip_rel_gap"),
)
def solve_mtz(
    instance: OPInstance,
    *,
    time_limit: float | None = None,
    seed: int | None = None,
    backend: str = "scipy",
    mip_rel_gap: float = 1e-6,
    **options: Any,
) -> Result:
    """Solve ``instance`` exactly with the MTZ formulation."""
    t0 = time.perf_counter()
    model, arcs = build_mtz(instance)
    sol = get_backend(backend)(model, time_limit=time_limit, mip_rel_gap=mip_rel_gap, **options)
    name = f"milp-mtz/{backend}"
    runtime = time.perf_counter() - t0
    if sol.status is Status.INFEASIBLE:
        return Result.infeasible(instance, solver=name, runtime_s=runtime)
    if sol.x is None:
        return Result(
            (),
            0.0,
            Status.ERROR if sol.status is Status.ERROR else sol.status,
            name,
            runtime,
            bound=sol.bound,
            stats=dict(sol.stats),
        )
    route = decode_arc_path(arcs, np.asarray(sol.x[: arcs.num_arcs]))
    return Result.from_route(
        instance,
        route,
        status=sol.status,
        solver=name,
        runtime_s=runtime,
        bound=sol.bound,
        stats=dict(sol.stats, rows=model.num_rows, vars=model.num_vars),
    )
