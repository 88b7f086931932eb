"""A vehicle-indexed GSEC formulation of the team orienteering problem (TOP).

Anchor: the vehicle-indexed branch-and-cut of Dang, El-Hajj & Moukrim (2013), written on the
undirected single-vehicle GSEC model of Fischetti, Salazar-González & Toth (1998)
(:mod:`eace_opt.formulations.gsec`). It was chosen over a two-index model because each
vehicle keeps its own budget row (a two-index model needs separated path-budget cuts for
that) and over branch-and-price because it reuses, unchanged, the single-vehicle model, its
reductions and its max-flow GSEC separator; its weakness, the symmetry between identical
vehicles, is broken by the ordering rows below.

Variables: one copy of the single-vehicle model per vehicle ``k`` (``x[e,k]`` on the undirected
edges of the reduced graph, ``y[p,k]`` on the kept nodes). Rows:

* every row of the single-vehicle model, per vehicle: degree ``x(δ(p), k) = 2 y[p,k]``, the
  budget ``Σ d_e x[e,k] <= B``, the conflict pairs, the fixed dummy edge of open paths;
* coupling ``Σ_k y[p,k] <= 1`` for every node other than start and end;
* symmetry breaking ``y[p,k] <= Σ_{q<p} y[q,k-1]`` (``k >= 2``, ``p``, ``q`` free nodes in model
  order): a vehicle visits a node only if the vehicle before it visits a smaller one, i.e. the
  lowest node of the routes increases with ``k`` and empty routes come last. Every solution
  has exactly one such ordering of its routes (sort them by lowest node), so no solution is
  lost and no two orderings of one solution survive. This is the "asymmetric
  representatives" ordering of identical machines; an ordering on route rewards would leave
  every tie symmetric and cut nothing from the LP;
* GSECs per vehicle, separated lazily by the single-vehicle code on each vehicle's block.

The objective counts a node's reward once (``Σ_k r_p y[p,k]`` with the coupling row) and the
start and end rewards once. The reachability reductions (nodes with ``d*(s,i) + d*(i,t) > B``
dropped, edges and conflict pairs likewise) are those of the single-vehicle model: the budget
is per vehicle, so a node or pair no single route can take is out of every route.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from eace_opt.errors import InvalidInstanceError
from eace_opt.formulations.gsec import GSECModel, build_gsec
from eace_opt.formulations.model import MILPModel, RowBuilder
from eace_opt.instance import OPInstance

__all__ = ["TeamGSECModel", "build_team_gsec", "shift_rows"]


def shift_rows(rows: RowBuilder, offset: int, out: RowBuilder) -> RowBuilder:
    """Append ``rows`` to ``out`` with every column moved by ``offset`` (a single-vehicle row
    written on one vehicle's block of the team model); returns ``out``."""
    A = rows.matrix()
    for r in range(A.shape[0]):
        lo, hi = A.indptr[r], A.indptr[r + 1]
        out.add(A.indices[lo:hi] + offset, A.data[lo:hi], rows.lb[r], rows.ub[r])
    return out


@dataclass(frozen=True)
class TeamGSECModel:
    """Index maps of the team model: vehicle ``k``'s variables are the single-vehicle model
    ``base`` shifted by ``k * base.num_vars``."""

    base: GSECModel
    vehicles: int

    @property
    def block(self) -> int:
        """Variables per vehicle."""
        return self.base.num_vars

    @property
    def num_vars(self) -> int:
        """All variables, ``vehicles * block``."""
        return self.vehicles * self.block

    def part(self, x: np.ndarray, k: int) -> np.ndarray:
        """Vehicle ``k``'s block of a full variable vector."""
        return np.asarray(x, dtype=float)[k * self.block : (k + 1) * self.block]

    def decode(self, x: np.ndarray) -> list[list[int]]:
        """One instance route per vehicle of an integer point (the root cycle of each block)."""
        return [self.base.decode(np.rint(self.part(x, k))) for k in range(self.vehicles)]

    def order(self, routes: Sequence[Sequence[int]]) -> list[list[int]]:
        """``routes`` in the order the symmetry rows ask for: by lowest model node among the
        free nodes, routes without one last."""
        pos = {int(v): p for p, v in enumerate(self.base.nodes)}
        first = self.base.first_free

        def key(route: Sequence[int]) -> float:
            free = [pos[int(v)] for v in route if pos.get(int(v), -1) >= first]
            return float(min(free)) if free else np.inf

        return [list(r) for r in sorted(routes, key=key)]

    def encode(self, routes: Sequence[Sequence[int]]) -> np.ndarray:
        """The integer point of one route per vehicle, ordered by :meth:`order`; raises
        ``KeyError`` or ``ValueError`` when a route is not representable."""
        if len(routes) != self.vehicles:
            raise ValueError(f"{len(routes)} routes for {self.vehicles} vehicles")
        return np.concatenate([self.base.encode(r) for r in self.order(routes)])


def build_team_gsec(
    instance: OPInstance,
    *,
    logical: bool | str = "lazy",
    conflicts: bool = True,
    reachability: bool = True,
    symmetry: bool = True,
) -> tuple[MILPModel, TeamGSECModel]:
    """The team model of ``instance`` (``instance.vehicles`` copies) without GSECs.

    ``logical``, ``conflicts`` and ``reachability`` act on each vehicle's copy as in
    :func:`~eace_opt.formulations.gsec.build_gsec`; ``symmetry=False`` leaves the ordering
    rows out (an ablation). Raises :class:`InvalidInstanceError` on asymmetric distances.
    """
    d = instance.dist
    if not np.allclose(d, d.T, rtol=1e-9, atol=1e-9):
        raise InvalidInstanceError(
            "the team GSEC model is undirected and needs symmetric distances", field="dist"
        )
    single, gm = build_gsec(
        instance.replace(vehicles=1),
        logical=logical,
        conflicts=conflicts,
        reachability=reachability,
    )
    m, nb = instance.vehicles, single.num_vars
    nv = m * nb
    y0, first = gm.num_edges, gm.first_free
    free = np.arange(first, gm.num_nodes)
    rows = RowBuilder(nv)
    for p in free:
        rows.add(np.arange(m) * nb + y0 + int(p), 1.0, -np.inf, 1.0)
    if symmetry:
        for k in range(1, m):
            for i, p in enumerate(free):
                before = (k - 1) * nb + y0 + free[:i]
                cols = np.append(before, k * nb + y0 + int(p))
                rows.add(cols, np.append(-np.ones(i), 1.0), -np.inf, 0.0)
    A = sp.vstack([sp.block_diag([single.A] * m, format="csr"), rows.matrix()], format="csr")
    model = MILPModel(
        np.tile(single.c, m),
        sp.csr_array(A),
        np.concatenate([np.tile(single.row_lb, m), rows.lb]),
        np.concatenate([np.tile(single.row_ub, m), rows.ub]),
        np.tile(single.lb, m),
        np.tile(single.ub, m),
        np.tile(single.integrality, m),
        [f"{name}#{k + 1}" for k in range(m) for name in single.var_names],
        single.offset,
        {**single.metadata, "formulation": "team-gsec", "vehicles": m, "symmetry": symmetry},
    )
    return model, TeamGSECModel(gm, m)
