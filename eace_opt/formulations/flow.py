"""Single-commodity flow formulation of the OP (research notes §3.3).

On the reduced arc set of :mod:`eace_opt.formulations.arcs` (a tour is a path to a copy of
the depot) the arc variables ``x_a``, visit variables ``y_k`` and degree/budget rows are those
of the MTZ model; subtours are excluded by a flow ``f_a >= 0`` of *visits*: the source emits
one unit for each visited node after it (the end included), every visited interior node
absorbs one unit and the end absorbs the last one, and flow may only use chosen arcs:

    Σ_out f(s) = 1 + Σ_k y_k,    Σ_in f(k) - Σ_out f(k) = y_k,    Σ_in f(t) = 1,
    x_a <= f_a <= M_a x_a        (M_a = m + 1 on arcs out of the source, m elsewhere).

A cycle avoiding the source cannot carry flow (it would have to absorb units it never
receives), so every solution is one path. ``f_a >= x_a`` holds because the head of a used
arc, or the end behind it, still has to receive a unit; it tightens the LP. The model is of
polynomial size; its LP bound lies between MTZ's and the GSEC model's.
"""

from __future__ import annotations

import numpy as np

from eace_opt.formulations.arcs import (
    ArcSet,
    add_path_rows,
    arc_names,
    build_arcs,
    visit_objective,
)
from eace_opt.formulations.model import MILPModel, RowBuilder
from eace_opt.instance import OPInstance

__all__ = ["build_flow"]


def build_flow(instance: OPInstance) -> tuple[MILPModel, ArcSet]:
    """The flow model of ``instance`` and the arc set needed to decode its solutions.

    Variables: ``x_a`` (arc ``a``), then ``y_k`` (interior nodes), then ``f_a``.
    """
    arcs = build_arcs(instance)
    na = arcs.num_arcs
    interior = arcs.interior
    m = int(interior.size)
    y_of = {int(k): na + i for i, k in enumerate(interior)}
    f0 = na + m
    nv = na + m + na
    rows = RowBuilder(nv)
    out_arcs, in_arcs = add_path_rows(rows, arcs, y_of, instance.budget)
    src, snk = arcs.source, arcs.sink
    ys = np.array([y_of[int(k)] for k in interior], dtype=int)
    rows.add(np.concatenate([f0 + out_arcs[src], ys]),
             np.concatenate([np.ones(out_arcs[src].size), -np.ones(m)]), 1.0, 1.0)  # fmt: skip
    for k in interior:
        cols = np.concatenate([f0 + in_arcs[k], f0 + out_arcs[k], [y_of[int(k)]]])
        vals = np.concatenate([np.ones(in_arcs[k].size), -np.ones(out_arcs[k].size), [-1.0]])
        rows.add(cols, vals, 0.0, 0.0)
    rows.add(f0 + in_arcs[snk], 1.0, 1.0, 1.0)
    for a in range(na):
        big = float(m + 1 if int(arcs.tails[a]) == src else max(m, 1))
        rows.add([f0 + a, a], [1.0, -big], -np.inf, 0.0)
        rows.add([f0 + a, a], [1.0, -1.0], 0.0, np.inf)
    c, offset = visit_objective(instance, arcs, y_of, nv)
    lb, ub = np.zeros(nv), np.ones(nv)
    ub[f0:] = m + 1.0
    integ = np.ones(nv)
    integ[f0:] = 0.0
    names = arc_names(arcs, "x") + [f"y[{arcs.nodes[k]}]" for k in interior] + arc_names(arcs, "f")
    model = rows.model(c, lb, ub, integ, names, offset, {"formulation": "flow", "num_arcs": na})
    return model, arcs
