"""Checks of a planner's claim (scope ``plan``), kept apart from the trajectory invariants.

Our method's coupled result is re-validated against its own instance by the self-contained
coupled validator (flight budget on the instance's distances, the rendezvous edges, the
UGV reaching the collect node in time); it can fail when a solver returns a result its
instance does not admit. The executed motion is checked separately, against the ground
truth, by :mod:`eace_opt.exploration.invariants`.
"""

from __future__ import annotations

from eace_opt.coupled.validation import validate_coupled
from eace_opt.exploration.invariants import Check
from eace_opt.exploration.plan import TourPlan

__all__ = ["plan_checks"]


def plan_checks(plan: TourPlan) -> list[Check]:
    """The ``rendezvous`` check of a coupled plan (nothing for plans without a result)."""
    if plan.instance is None or plan.result is None:
        return []
    rep = validate_coupled(plan.instance, plan.result)
    detail = "valid" if rep.ok else "; ".join(rep.violations)
    return [Check("rendezvous", rep.ok, detail, scope="plan")]
