"""Bounds per collect candidate of the joint coupled model: ``objective <= Σ_c U_c z_c``.

Let ``U_c`` be an upper bound on the objective of every feasible point with ``z_c = 1`` (for
instance the LP relaxation of the joint model with ``z_c`` fixed to one, every valid cut
added: the LP is a relaxation of that restriction). The row

    Σ_j c_j x_j + offset <= Σ_c U_c z_c

is valid: exactly one ``z_c`` is one (``Σ_c z_c = 1``), so the right side is ``U_c`` of the
chosen candidate, at least the point's objective. Written with the model's objective
coefficients it is ``Σ_j c_j x_j + Σ_c (offset - U_c) z_c <= 0`` (``offset·Σ_c z_c`` is the
offset). Its LP value at most ``max_c U_c``, whereas the mixed LP can mix candidates and
collect more than any single one allows (n200-s1 with two UAVs: 1718 against 1661).

A candidate with ``U_c`` no more than the incumbent's objective holds no strictly better
point: :func:`dominated_candidates` names them, and fixing their ``z_c`` to zero keeps an
optimal solution (the incumbent itself, or a better one elsewhere).
"""

from __future__ import annotations

import numpy as np

from eace_opt.formulations.model import MILPModel, RowBuilder

__all__ = ["candidate_bound_row", "dominated_candidates"]


def candidate_bound_row(model: MILPModel, z: np.ndarray, bounds: np.ndarray) -> RowBuilder:
    """The row ``c·x + Σ_c (offset - U_c) z_c <= 0`` (``U_c = bounds[c]``, all finite)."""
    bounds = np.asarray(bounds, dtype=float)
    if bounds.shape != np.shape(z) or not np.all(np.isfinite(bounds)):
        raise ValueError("one finite bound per candidate is needed")
    coef = np.asarray(model.c, dtype=float).copy()
    coef[np.asarray(z)] += float(model.offset) - bounds
    cols = np.flatnonzero(coef != 0.0)
    rows = RowBuilder(model.num_vars)
    rows.add(cols, coef[cols], -np.inf, 0.0)
    return rows


def dominated_candidates(bounds: np.ndarray, incumbent: float, keep: int) -> np.ndarray:
    """Candidates whose bound is at most ``incumbent`` (they hold no strictly better point),
    candidate ``keep`` (the incumbent's own) excepted."""
    out = np.asarray(bounds, dtype=float) <= incumbent
    if 0 <= keep < out.size:
        out[keep] = False
    return np.flatnonzero(out)
