"""SCIP branch-and-cut of the joint coupled model: the switchable components and the solve.

The joint model's GSECs are separated inside SCIP's tree by the backend's constraint handler
(max-flow GSECs of both layers on the fractional LP point of every node, components on
integer points; the separator is :class:`~eace_opt.coupled.joint.JointSeparator`, built on
:mod:`eace_opt.formulations.separation`). The components below shape the rest of the solve;
each one can be switched off for an ablation:

* ``generic_cuts`` keeps SCIP's generic cut separators (Gomory, MIR, ...). Off by default:
  on the joint model they cost most of the time and add little to the GSECs (n100-s2:
  16 CPU s with them, 2.1 s without; the same switch as ``milp-gsec``'s
  ``SCIP_GSEC_PARAMS``).
* ``branch_on_z`` makes SCIP branch on the collect choice ``z`` before the arcs and visits:
  once ``z`` is fixed the model splits into two independent OPs whose LP bounds are far
  tighter than the mixed one.
* ``reduced_cost_fixing`` keeps SCIP's reduced-cost propagators, which fix arcs and visits
  against the incumbent (the start tour of Algorithm 2's kind is passed as the first one).
* ``root_converge`` lets the root's cut loop run while cuts are found.
* ``restarts`` allows SCIP's restarts after root fixings (re-presolving the smaller model).
* ``costly_heuristics`` keeps SCIP's diving, random-rounding and ALNS heuristics, and
  ``probing`` its probing presolver. Both off by default: on n200-s0 they took 6 and 3 of
  30 s and found no solution (the start tour is within 0.3 % of the optimum there).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from eace_opt.result import Status
from eace_opt.solvers.cutengine import CutLoop
from eace_opt.solvers.cutloop import SCIP_GSEC_PARAMS, SCIP_REDCOST_OFF, SCIP_ROOT_CONVERGE
from eace_opt.solvers.milp.base import get_backend

__all__ = [
    "BRANCH_PRIORITY_Z",
    "JOINT_SCIP_FLAGS",
    "SCIP_COSTLY_HEURISTICS_OFF",
    "SCIP_PROBING_OFF",
    "branch_and_cut",
    "scip_options",
]

JOINT_SCIP_FLAGS: dict[str, bool] = {
    "generic_cuts": False,
    "branch_on_z": True,
    "reduced_cost_fixing": True,
    "root_converge": False,
    "restarts": True,
    "costly_heuristics": False,
    "probing": False,
}
"""The switchable SCIP components of the joint model and their defaults (module docstring)."""

SCIP_COSTLY_HEURISTICS_OFF: dict[str, Any] = {
    f"heuristics/{name}/freq": -1
    for name in ("farkasdiving", "conflictdiving", "randrounding", "alns")
}
"""SCIP parameters that switch off the heuristics ``costly_heuristics`` names."""

SCIP_PROBING_OFF: dict[str, Any] = {"propagating/probing/maxprerounds": 0}
"""SCIP parameters that switch off probing in presolve."""

BRANCH_PRIORITY_Z = 10
"""SCIP branching priority of the collect choice ``z`` with ``branch_on_z`` (others: 0)."""


def scip_options(
    num_vars: int, z: np.ndarray, flags: dict[str, bool], options: dict[str, Any]
) -> dict[str, Any]:
    """The SCIP backend options of the components switched on in ``flags`` (raw ``params``
    in ``options`` win over the components' own)."""
    on = {**JOINT_SCIP_FLAGS, **flags}
    params: dict[str, Any] = {
        **({} if on["generic_cuts"] else SCIP_GSEC_PARAMS),
        **({} if on["reduced_cost_fixing"] else SCIP_REDCOST_OFF),
        **(SCIP_ROOT_CONVERGE if on["root_converge"] else {}),
        **({} if on["restarts"] else {"presolving/maxrestarts": 0}),
        **({} if on["costly_heuristics"] else SCIP_COSTLY_HEURISTICS_OFF),
        **({} if on["probing"] else SCIP_PROBING_OFF),
    }
    out = dict(options)
    out["params"] = {**params, **options.get("params", {})}
    if on["branch_on_z"]:
        prio = np.zeros(num_vars, dtype=int)
        prio[z] = BRANCH_PRIORITY_Z
        out["branch_priority"] = prio
    return out


def branch_and_cut(
    loop: CutLoop, z: np.ndarray, *, mip_rel_gap: float, flags: dict[str, bool], **options: Any
) -> bool:
    """One SCIP solve of the loop's model with its lazy rows separated in the tree, started
    from the loop's incumbent; the loop's bound is tightened. True if proven optimal."""
    inc = loop.inc
    left = loop.left()
    sol = get_backend("scip")(
        loop.model,
        time_limit=None if not math.isfinite(left) else max(left, 1e-3),
        mip_rel_gap=mip_rel_gap,
        lazy=loop.lazy,
        initial=inc.x,
        **scip_options(loop.model.num_vars, z, flags, options),
    )
    loop.stats.update(
        rounds=1,
        nodes=sol.stats.get("nodes"),
        tree_cuts=sol.stats.get("cuts"),
        tree_lazy_rows=sol.stats.get("lazy_rows"),
        start_accepted=sol.stats.get("start_accepted"),
    )
    if sol.bound is not None and sol.status is not Status.ERROR:
        loop.tighten(sol.bound, loop.settings.milp_rel)
    if sol.x is not None and not len(loop.lazy(sol.x, integral=True)):
        inc.offer_point(sol.x)
    return sol.status is Status.OPTIMAL and inc.objective > -math.inf
