"""Pair covers of the joint coupled model: two nodes no path to the chosen end can both visit.

On one layer of the joint model (start 0, budget ``B``, metric distances ``d``), nodes ``i``
and ``j`` can both lie on the path that ends at ``e_c`` (candidate ``c`` chosen) only if

    min(d(0, i) + d(i, j) + d(j, e_c), d(0, j) + d(j, i) + d(i, e_c)) <= B,

since on a metric closure every path visiting both, in either order, is at least that long.
With ``C(i, j)`` the candidates where this holds and ``Σ_c z_c = 1``,

    y_i + y_j <= 1 + Σ_{c ∈ C(i, j)} z_c

is valid for every feasible point (both visited forces the chosen ``c`` into ``C(i, j)``); for
``C(i, j) = ∅`` it is the classic conflict ``y_i + y_j <= 1``. It links the visits of both
layers to the collect choice ``z`` more tightly than the single-node reach rows
``y_k <= Σ_{c: d(0,k) + d(k,e_c) <= B} z_c`` of :mod:`eace_opt.formulations.coupled_joint`.
There are quadratically many, so they are separated on fractional points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eace_opt.formulations.coupled_joint import JointLayer, LayerData
from eace_opt.formulations.model import RowBuilder
from eace_opt.tolerance import budget_slack

__all__ = ["PairCovers"]


@dataclass(frozen=True)
class PairCovers:
    """The pair covers of one layer: ``y_pairs[r]`` the variable indices of ``y_i`` and
    ``y_j``, ``fits[r, c]`` whether candidate ``c`` leaves room for both; only pairs some
    candidate excludes are kept."""

    y_pairs: np.ndarray
    fits: np.ndarray
    z: np.ndarray
    num_vars: int

    @classmethod
    def build(cls, layer: LayerData, jl: JointLayer, z: np.ndarray, num_vars: int) -> PairCovers:
        """The covers of layer ``layer`` inside the joint model (``jl`` its index maps)."""
        d = np.asarray(layer.dist, dtype=float)[np.ix_(jl.nodes, jl.nodes)]
        slack = budget_slack(layer.budget)
        inner = np.flatnonzero(jl.y_var >= 0)
        ii, jj = np.triu_indices(inner.size, k=1)
        i, j = inner[ii], inner[jj]
        ends = jl.end_of
        via_ij = d[0, i][:, None] + d[i, j][:, None] + d[j][:, ends]
        via_ji = d[0, j][:, None] + d[j, i][:, None] + d[i][:, ends]
        fits = np.minimum(via_ij, via_ji) <= slack
        some_out = ~fits.all(axis=1)
        y_pairs = np.stack([jl.y_var[i], jl.y_var[j]], axis=1)[some_out]
        return cls(y_pairs, fits[some_out], np.asarray(z), num_vars)

    @property
    def size(self) -> int:
        """Number of pairs with a cover."""
        return int(self.y_pairs.shape[0])

    def violations(self, x: np.ndarray) -> np.ndarray:
        """``y_i + y_j - 1 - Σ_{c ∈ C(i,j)} z_c`` at ``x`` for every pair."""
        x = np.asarray(x, dtype=float)
        if not self.size:
            return np.zeros(0)
        return x[self.y_pairs].sum(axis=1) - 1.0 - self.fits @ x[self.z]

    def rows(
        self, x: np.ndarray, *, tol: float = 1e-6, max_cuts: int | None = None, rows: RowBuilder
    ) -> int:
        """Append the covers violated by more than ``tol`` at ``x`` to ``rows`` (most violated
        first, at most ``max_cuts``); the number appended."""
        viol = self.violations(x)
        hit = np.flatnonzero(viol > tol)
        hit = hit[np.argsort(-viol[hit], kind="stable")][:max_cuts]
        for r in hit:
            zs = self.z[self.fits[r]]
            cols = np.concatenate([self.y_pairs[r], zs])
            vals = np.concatenate([[1.0, 1.0], -np.ones(zs.size)])
            rows.add(cols, vals, -np.inf, 1.0)
        return int(hit.size)
