"""The MTZ model of the OP survey (Vansteenwegen, Souffriau & Van Oudheusden 2011, eq. 1-7).

Arc variables ``x_ij``, visit variables ``y_k`` for interior nodes and positions
``1 <= u_k <= m``; subtours are excluded by ``u_i - u_j + 1 <= m (1 - x_ij)``. Its LP bound
is weak, so it is practical only for small instances; it is kept as the transparent reference.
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

__all__ = ["build_mtz"]


def build_mtz(instance: OPInstance) -> tuple[MILPModel, ArcSet]:
    """The MTZ model of ``instance`` and the arc set needed to decode its solutions."""
    arcs = build_arcs(instance)
    na = arcs.num_arcs
    interior = arcs.interior
    m = max(int(interior.size), 1)
    y_of = {int(k): na + i for i, k in enumerate(interior)}
    u_of = {int(k): na + interior.size + i for i, k in enumerate(interior)}
    nv = na + 2 * interior.size
    rows = RowBuilder(nv)
    add_path_rows(rows, arcs, y_of, instance.budget)
    for a in range(na):
        i, j = int(arcs.tails[a]), int(arcs.heads[a])
        if i in u_of and j in u_of:
            rows.add([u_of[i], u_of[j], a], [1.0, -1.0, float(m)], -np.inf, m - 1.0)
    c, offset = visit_objective(instance, arcs, y_of, nv)
    lb = np.zeros(nv)
    ub = np.ones(nv)
    integ = np.ones(nv)
    for k in interior:
        lb[u_of[int(k)]], ub[u_of[int(k)]], integ[u_of[int(k)]] = 1.0, float(m), 0.0
    names = arc_names(arcs, "x")
    names += [f"y[{arcs.nodes[k]}]" for k in interior] + [f"u[{arcs.nodes[k]}]" for k in interior]
    model = rows.model(c, lb, ub, integ, names, offset, {"formulation": "mtz", "num_arcs": na})
    return model, arcs
