"""Coupled UAV/UGV orienteering (paper §III-C): one entry point, three ways to couple.

- ``coupling="utility"``: Algorithm 2 — collect pair by eq. (1), then the UGV-OP and the
  UAV-OP solved independently by a registered OP solver (``solver``, GRASP by default).
- ``coupling="joint"``: one exact MILP choosing the collect pair and both paths at once,
  maximising S^uav + S^ugv (``eace_opt.formulations.coupled_joint``), GSEC cut loop.
- ``coupling="exhaustive"``: both OPs solved exactly for every feasible candidate; the best
  sum is kept. Given a collect pair the two OPs are independent, so it equals ``joint``.

All three share the fallback of Algorithm 2 when no candidate is feasible.
"""

from __future__ import annotations

from typing import Any

from eace_opt.coupled_instance import CoupledInstance
from eace_opt.coupled_result import COUPLINGS, CoupledResult

__all__ = ["COUPLINGS", "CoupledResult", "solve_coupled"]


def solve_coupled(
    instance: CoupledInstance,
    *,
    coupling: str = "utility",
    solver: str = "grasp",
    time_limit: float | None = None,
    seed: int | None = None,
    **options: Any,
) -> CoupledResult:
    """Solve one coupled tour.

    Parameters
    ----------
    instance
        The coupled instance (both layers, projection, release pair, limits).
    coupling
        ``"utility"`` (Algorithm 2), ``"joint"`` (exact MILP) or ``"exhaustive"``.
    solver
        OP solver for ``utility`` (any registered name). For ``exhaustive`` the exact OP solver
        (default: ``milp-gsec`` when registered, else ``milp-mtz``; a non-exact name is refused).
        Ignored by ``joint``.
    time_limit
        Seconds (``utility``: shared by the two OPs; ``joint``: measured from the start of the
        call, checked before each LP/MILP round, so the model preparation and the last round's
        bookkeeping may exceed it slightly; ``exhaustive``: checked before each OP).
    seed
        Passed to the OP solver.
    options
        ``utility``/``exhaustive``: ``solver_options`` (a dict) and any other keyword are passed
        to every OP solve (e.g. ``iterations=`` for GRASP, ``backend=`` for milp-*).
        ``joint``: ``backend`` (MILP backend, default ``highs``), ``mip_rel_gap``,
        ``root_rounds``; other keywords are raw backend options.
    """
    if not isinstance(instance, CoupledInstance):
        raise TypeError(f"expected a CoupledInstance, got {type(instance).__name__}")
    if coupling in ("utility", "exhaustive"):
        op_options = dict(options.pop("solver_options", None) or {})
        op_options.update(options)
        if coupling == "utility":
            from eace_opt.solvers.coupled.utility import solve_utility

            return solve_utility(
                instance, solver=solver, time_limit=time_limit, seed=seed, solver_options=op_options
            )
        from eace_opt.solvers.coupled.exhaustive import solve_exhaustive

        return solve_exhaustive(
            instance, solver=solver, time_limit=time_limit, seed=seed, solver_options=op_options
        )
    if coupling == "joint":
        from eace_opt.solvers.coupled.joint import solve_joint

        return solve_joint(instance, time_limit=time_limit, **options)
    raise ValueError(f"unknown coupling {coupling!r}; expected one of {', '.join(COUPLINGS)}")
