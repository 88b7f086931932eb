"""The one budget tolerance: how far a route may exceed its budget and still count as feasible.

Floating-point sums of edge lengths differ in the last bits between solvers, readers and the
validator; every feasibility test in the toolkit goes through :func:`budget_slack` so they
agree on what "fits" means (relative 1e-9, absolute 1e-7).
"""

from __future__ import annotations

__all__ = ["ABS_TOL", "REL_TOL", "budget_slack", "close", "fits_budget"]

REL_TOL = 1e-9
ABS_TOL = 1e-7


def budget_slack(budget: float) -> float:
    """The largest length that still fits ``budget``: ``budget + max(1e-7, 1e-9 |budget|)``."""
    return budget + max(ABS_TOL, REL_TOL * abs(budget))


def fits_budget(length: float, budget: float) -> bool:
    """Whether a route of ``length`` respects ``budget`` within the shared tolerance."""
    return length <= budget_slack(budget)


def close(a: float, b: float) -> bool:
    """Whether two lengths or objectives agree within the shared tolerance (relative to ``b``)."""
    return abs(a - b) <= max(ABS_TOL, REL_TOL * abs(b))
